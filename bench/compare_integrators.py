"""The README's paper-10hz and untuned-plant numbers, measured with the exact integrator and with
the RK4 reference side by side (issue 9).

    python bench/compare_integrators.py [--json FILE]

Each case runs twice with the same seed, `simulation.integrator = "exact"` and `"rk4"`, and prints
the quantities the README's "Results on paper-10hz" tables quote: the platform/target amplitude
ratio at the excitation frequency over the acceptance windows, the passive amplification, the
final estimates, and the wall time. The two integrators draw the sensor noise differently by
construction (once per sample with the exact covariance, or held per RK4 step), and a quantised
loop follows another trajectory once one ADC or DAC code differs, so the columns agree to the
scatter of the windows (<= 0.011), not to the last digit; tests/cpp/test_sim_exact.cpp compares
the integrators on the same deterministic loop.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

import skyreach
from skyreach import analysis


def ratio(run: skyreach.Run, f: float, t0: float, t1: float, dof: int = 0) -> float:
    fs = run.sample_rate_hz
    return analysis.tone_amplitude(
        np.asarray(run["platform_velocity"])[:, dof], fs, f, t0, t1
    ) / analysis.tone_amplitude(np.asarray(run["target_velocity"])[:, dof], fs, f, t0, t1)


def passive(run: skyreach.Run, f: float, t0: float, t1: float) -> float:
    fs = run.sample_rate_hz
    return analysis.tone_amplitude(np.asarray(run["platform_velocity"])[:, 0], fs, f, t0, t1) / analysis.tone_amplitude(
        np.asarray(run["base_velocity"])[:, 0], fs, f, t0, t1
    )


def transfer_ratio(run: skyreach.Run, t0: float, t1: float, lo: float, hi: float, nseg: int = 2**14) -> float:
    t = np.asarray(run["t"])
    sel = (t >= t0) & (t < t1)
    u = np.asarray(run["base_velocity"])[sel, 0]
    win = np.hanning(nseg)

    def h1(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s_uu = np.zeros(nseg // 2 + 1)
        s_uy = np.zeros(nseg // 2 + 1, dtype=complex)
        for i in range(0, len(u) - nseg + 1, nseg // 2):
            U = np.fft.rfft(win * u[i : i + nseg])
            s_uu += np.abs(U) ** 2
            s_uy += np.conj(U) * np.fft.rfft(win * y[i : i + nseg])
        return np.fft.rfftfreq(nseg, 1.0 / run.sample_rate_hz), s_uy / s_uu

    f, hp = h1(np.asarray(run["platform_velocity"])[sel, 0])
    _, ht = h1(np.asarray(run["target_velocity"])[sel, 0])
    s = (f >= lo) & (f <= hi)
    return float(np.mean(np.abs(hp[s])) / np.mean(np.abs(ht[s])))


CASES = [
    # label, overrides, the measured quantity
    ("paper-10hz: passive 10 Hz platform/base (2.5-4.5 s)", {}, lambda r: passive(r, 10.0, 2.5, 4.5)),
    ("paper-10hz: platform/target at 10 Hz (15-25 s)", {}, lambda r: ratio(r, 10.0, 15.0, 25.0)),
    ("paper-10hz: final k-hat (true 5685)", {}, lambda r: float(r["params"][-1, 0])),
    ("paper-10hz: final c-hat (true 4.52)", {}, lambda r: float(r["params"][-1, 1])),
    ("paper-10hz: final m-hat (true 1)", {}, lambda r: float(r["params"][-1, 2])),
    ("paper-10hz: final f-hat (true 0.004)", {}, lambda r: float(r["params"][-1, 3])),
    (
        "2 kg, 8 Hz, zeta 0.05, F 0.05 N: platform/target (100-150 s)",
        {
            "plant.mass": 2.0,
            "plant.natural_frequency_hz": 8.0,
            "plant.damping_ratio": 0.05,
            "plant.friction": 0.05,
            "simulation.duration": 150.0,
        },
        lambda r: ratio(r, 10.0, 100.0, 150.0),
    ),
    (
        "paper plant, 6 Hz base: platform/target (20-40 s)",
        {"excitation.frequency_hz": 6.0, "simulation.duration": 40.0},
        lambda r: ratio(r, 6.0, 20.0, 40.0),
    ),
    (
        "0.5 kg, 15 Hz, Stribeck, 6 Hz base: platform/target (20-40 s)",
        {
            "plant.mass": 0.5,
            "plant.natural_frequency_hz": 15.0,
            "plant.friction_model": "stribeck",
            "excitation.frequency_hz": 6.0,
            "simulation.duration": 40.0,
        },
        lambda r: ratio(r, 6.0, 20.0, 40.0),
    ),
    (
        "random base, 2 kg, 8 Hz: |T_platform|/|T_target| 3-12 Hz (10-25 s)",
        {"excitation.kind": "random", "plant.mass": 2.0, "plant.natural_frequency_hz": 8.0},
        lambda r: transfer_ratio(r, 10.0, 25.0, 3.0, 12.0),
    ),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", help="also write the table as JSON")
    args = ap.parse_args()
    runs: dict[tuple[str, str], tuple[skyreach.Run, float]] = {}
    rows = []
    print(f"{'quantity':<70} {'exact':>10} {'rk4':>10} {'diff':>8}")
    for label, overrides, measure in CASES:
        values = {}
        for integ in ("exact", "rk4"):
            key = (json.dumps(overrides, sort_keys=True), integ)
            if key not in runs:
                start = time.perf_counter()
                run = skyreach.simulate("paper-10hz", {**overrides, "simulation.integrator": integ})
                runs[key] = (run, time.perf_counter() - start)
            values[integ] = measure(runs[key][0])
        diff = values["exact"] / values["rk4"] - 1.0 if values["rk4"] else math.nan
        print(f"{label:<70} {values['exact']:>10.5g} {values['rk4']:>10.5g} {100 * diff:>+7.2f}%")
        rows.append({"quantity": label, **values})
    for (ov, integ), (run, wall) in sorted(runs.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        print(
            f"wall {integ:>5} {wall:7.2f} s for {run.duration:g} s simulated "
            f"({run.duration / wall:.0f}x real time): {ov}"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(
                {
                    "rows": rows,
                    "wall": [
                        {"overrides": ov, "integrator": i, "wall_s": w, "simulated_s": r.duration}
                        for (ov, i), (r, w) in runs.items()
                    ],
                },
                f,
                indent=1,
            )


if __name__ == "__main__":
    main()
