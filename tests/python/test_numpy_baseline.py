"""The NumPy baseline of the benchmarks (bench/numpy_baseline.py) is the same closed loop as the C++
simulator, so that bench/python_bench.py compares like with like.

Both run 0.5 s of paper-10hz, engaged at 0.1 s (4000 engaged samples in which k-hat climbs from 0
to ~5.7e3), with a deterministic input: the 10 Hz base sine alone (no ambient, which only the C++
simulator generates) and no sensor noise (the two draw it from different generators). Everything
else is the paper's chain: RK4 at 100 kHz with u held, the geophone of eq. (15), 3 kHz anti-aliasing,
one sample of delay, Coulomb friction and the adaptive controller. Two cases: the paper's 16-bit ADC
and 14-bit DAC, and ideal converters.

Tolerance: |difference| <= 1e-9 x the record's peak, for the platform velocity, the control and the
estimates. The two loops do the same operations, but the NumPy plant sums its state derivative as
one matrix product (A @ y) instead of term by term, which changes the continuous states at the
rounding level (measured: ~1e-15 of the peak). With the quantisers in the loop those differences
are rounded away before the controller sees them (the measured samples, the control and the
estimates come out identical) unless a sample falls within ~1e-16 of a code boundary (about 1e-7
odds over the run; it would show as a ~1e-3 difference). 1e-9 sits six decades above the rounding
level and two or more below any change to the loop: the second test changes one element at a time
in the C++ run (delay, anti-aliasing, friction, RK4 step, geophone, correction network, estimator,
target, gains, engage sample, converter resolution) and checks that the bound catches each one.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import skyreach

BASELINE = Path(__file__).resolve().parents[2] / "bench" / "numpy_baseline.py"

SHORT = {
    "simulation.integrator": "rk4",  # the NumPy loop is the RK4 reference
    "simulation.duration": 0.5,
    "simulation.engage_at": 0.1,
    "sensors.geophone_noise_density": 0.0,
    "sensors.gap_noise_density": 0.0,
    "excitation.ambient_rms": 0.0,
}
CASES = {"quantised": {}, "ideal-converters": {"sensors.quantise": False}}
TOL = 1e-9
COMPARED = ("platform_velocity", "control", "params")


def rel_diff(reference: np.ndarray, other: np.ndarray) -> float:
    """max |reference - other| over the record, relative to max |reference| (per column, worst)."""
    scale = np.abs(reference).max(axis=0)
    assert np.all(scale > 0)
    return float((np.abs(reference - other).max(axis=0) / scale).max())


@pytest.fixture(scope="module")
def baseline() -> Any:
    spec = importlib.util.spec_from_file_location("numpy_baseline", BASELINE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def numpy_runs(baseline: Any) -> dict[str, dict[str, np.ndarray]]:
    return {case: baseline.simulate_numpy("paper-10hz", {**SHORT, **extra}) for case, extra in CASES.items()}


@pytest.mark.parametrize("case", list(CASES))
def test_numpy_baseline_is_the_same_closed_loop(case: str, numpy_runs: dict[str, dict[str, np.ndarray]]) -> None:
    cpp = skyreach.simulate("paper-10hz", {**SHORT, **CASES[case]})
    npy = numpy_runs[case]
    assert npy["platform_velocity"].shape == cpp["platform_velocity"].shape == (5000, 1)
    assert int(npy["engage_index"]) == cpp.engage_index == 1000
    # The window exercises the adaptive loop: engaged, not saturated, the estimates moving.
    assert np.array_equal(npy["status"], cpp["status"])
    assert np.count_nonzero(cpp["status"] == 0) == 4000
    k_hat = cpp["params"][:, 0]
    assert k_hat[1000] < 100.0 and k_hat[-1] > 3000.0
    # The NumPy base sine (np.sin) against the C++ one (a rotation re-anchored on std::sin every
    # 1024 samples, base_motion.hpp: within 1e-13 of the amplitude).
    assert rel_diff(cpp["base_velocity"], npy["base_velocity"]) <= 1e-12
    # The loop has discontinuities: the converters' codes and the regressor's sgn(d') (eq. 5). The
    # two implementations round differently in the last bits (the C++ RK4 steps a dense matrix
    # model, the NumPy loop its components), and once that puts one sample on the other side of a
    # code or of sgn's zero the loops follow different, equally valid trajectories (measured: the
    # first such tie on paper-10hz is a sgn(d') flip at sample 1975). So the quantised loops are
    # compared up to the first sample where the controller's output parts (by more than TOL of its
    # peak), which must come well after the engage; the ideal-converter loops over the whole record.
    n = len(cpp["t"])
    if case == "quantised":
        peak = np.max(np.abs(cpp["control"]))
        parted = np.flatnonzero(np.abs(cpp["control"][:, 0] - npy["control"][:, 0]) > TOL * peak)
        if parted.size:
            n = int(parted[0])
            assert n >= 1200, f"the loops part at sample {n}, within 20 ms of the engage"
    diffs = {name: rel_diff(cpp[name][:n], npy[name][:n]) for name in COMPARED}
    print(
        f"\n[numpy baseline] {case}: relative differences over {n} samples "
        + ", ".join(f"{k} {v:.2e}" for k, v in diffs.items())
    )
    for name, d in diffs.items():
        assert d <= TOL, f"{name}: NumPy and C++ differ by {d:.3g} of the peak (> {TOL:g})"


# One element of the loop changed in the C++ run only; each must break the bound by 1000x.
PERTURBATIONS = [
    ("ideal-converters", "sensors.delay_samples", 0),
    ("ideal-converters", "sensors.anti_aliasing", False),
    ("ideal-converters", "plant.friction", 0.0),
    ("ideal-converters", "simulation.substeps", 5),
    ("ideal-converters", "sensors.geophone_frequency_hz", 5.5),
    ("ideal-converters", "controller.geophone_frequency_hz", 5.5),
    ("ideal-converters", "controller.relative_velocity_pole_hz", 750.0),
    ("ideal-converters", "controller.target_damping", 0.75),
    ("ideal-converters", "controller.kd", 3300.0),
    ("ideal-converters", "controller.P", [1e14, 1e10, 3e8, 1e2]),
    ("ideal-converters", "simulation.engage_at", 0.1001),
    ("quantised", "sensors.quantise", False),
    ("quantised", "sensors.adc_bits", 18),
    ("quantised", "sensors.dac_bits", 16),
]


@pytest.mark.parametrize("case,key,value", PERTURBATIONS, ids=[f"{c}:{k}" for c, k, _ in PERTURBATIONS])
def test_the_tolerance_detects_a_different_loop(
    case: str, key: str, value: Any, numpy_runs: dict[str, dict[str, np.ndarray]]
) -> None:
    cpp = skyreach.simulate("paper-10hz", {**SHORT, **CASES[case], key: value})
    npy = numpy_runs[case]
    worst = max(rel_diff(cpp[name], npy[name]) for name in ("platform_velocity", "control"))
    assert worst > 1e3 * TOL, f"{key} = {value!r} changes the loop by only {worst:.3g}"
