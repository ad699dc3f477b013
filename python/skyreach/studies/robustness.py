"""The built-in robustness study's analysis: the measured stability boundary beside the analytic delay
margin of the k_d velocity loop, and its report and figure.

The loop that a delay destabilises is the high-gain velocity loop u = -k_d s of eq. (9): on the
platform (mass m) it is L(s) = k_d / (m s) with its crossover at omega_c = k_d / m (480 Hz for the
paper's k_d = 3000 and m = 1 kg). A delay tau costs omega tau of phase, so the loop keeps a positive
phase margin while omega_c tau < pi / 2, i.e. for m > 2 k_d tau / pi. The rig's delay is
``sensors.delay_samples`` samples plus half a sample of the DAC's zero-order hold, and the
anti-aliasing filter in front of the ADC adds its own phase at omega_c; :func:`delay_margin_mass`
gives the boundary with and without it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import scipy.optimize

__all__ = ["boundary_table", "delay_margin_mass", "phase_margin", "report_markdown", "write_figure"]

_MASS, _FRICTION, _DELAY, _VARIANT = "plant.mass", "plant.friction", "sensors.delay_samples", "variant"


def phase_margin(
    m: float, kd: float, fs: float, delay_samples: float, aa_hz: float | None = None, aa_zeta: float = 0.7071
) -> float:
    """Phase margin (rad) of L(s) = k_d / (m s) e^{-s tau} A(s), tau = (delay_samples + 1/2) / fs, A the
    second-order anti-aliasing low-pass (``aa_hz``, ``aa_zeta``; None: left out)."""
    tau = (delay_samples + 0.5) / fs

    def aa(w: float) -> complex:
        if aa_hz is None:
            return 1.0 + 0j
        wa = 2.0 * math.pi * aa_hz
        s = 1j * w
        return complex(wa * wa / (s * s + 2.0 * aa_zeta * wa * s + wa * wa))

    wc0 = kd / m
    # |L(j w)| = 1: the crossover, at or just below k_d/m (|A| <= 1 there).
    wc = float(scipy.optimize.brentq(lambda w: kd / (m * w) * abs(aa(w)) - 1.0, 1e-3 * wc0, 10.0 * wc0))
    phase = -math.pi / 2 - wc * tau + math.atan2(aa(wc).imag, aa(wc).real)
    return math.pi + phase


def delay_margin_mass(
    kd: float, fs: float, delay_samples: float, aa_hz: float | None = None, aa_zeta: float = 0.7071
) -> float:
    """The lightest platform mass (kg) whose k_d loop keeps a positive phase margin with this delay:
    2 k_d tau / pi without the anti-aliasing filter, else where :func:`phase_margin` crosses 0."""
    if aa_hz is None:
        return 2.0 * kd * (delay_samples + 0.5) / (math.pi * fs)
    return float(
        scipy.optimize.brentq(lambda m: phase_margin(m, kd, fs, delay_samples, aa_hz, aa_zeta), 1e-4, 1e4, xtol=1e-9)
    )


def _settings(ds: Any) -> dict[str, Any]:
    from ..scenario import load_scenario

    study = json.loads(ds.attrs["study"])
    sc = load_scenario(study["scenario"], study["set"] or None)
    return {
        "kd": float(np.atleast_1d(np.asarray(sc.get_key("controller.kd"), dtype=float)).ravel()[0]),
        "fs": float(sc.get_key("controller.sample_rate_hz")),
        "aa_hz": float(sc.get_key("sensors.anti_aliasing_hz")) if sc.get_key("sensors.anti_aliasing") else None,
        "aa_zeta": float(sc.get_key("sensors.anti_aliasing_damping")),
        "tolerance": float(study["metrics"]["tolerance"]),
    }


def _stable(ds: Any) -> Any:
    """True where the run finished and did not diverge."""
    return (ds["run_state"] == 1) & ~ds["diverged"]


def boundary_table(ds: Any) -> list[dict[str, Any]]:
    """Per variant and delay: the analytic lightest stable mass (delay and ZOH only; with the
    anti-aliasing filter) and the measured one (the lightest grid mass from which every heavier one is
    stable at every friction), and the (mass, friction) points within tolerance of the target."""
    st = _settings(ds)
    stable = _stable(ds).all(dim=_FRICTION)  # a mass is stable at a delay if it is at every friction
    within = _stable(ds) & (abs(ds["ratio"].isel(dof=0) - 1.0) <= st["tolerance"])  # per mass and friction
    masses = np.asarray(ds[_MASS].values, dtype=float)
    rows = []
    for variant in ds[_VARIANT].values:
        for d in ds[_DELAY].values:
            s = np.asarray(stable.sel({_VARIANT: variant, _DELAY: d}).values, dtype=bool)
            w = np.asarray(within.sel({_VARIANT: variant, _DELAY: d}).values, dtype=bool)
            rows.append(
                {
                    "variant": str(variant),
                    "delay_samples": int(d),
                    "analytic_delay_only": delay_margin_mass(st["kd"], st["fs"], float(d)),
                    "analytic_with_aa": delay_margin_mass(st["kd"], st["fs"], float(d), st["aa_hz"], st["aa_zeta"])
                    if st["aa_hz"] is not None
                    else math.nan,
                    "measured_min_stable": _lightest_from(masses, s),
                    "measured_max_unstable": float(masses[~s].max()) if (~s).any() else math.nan,
                    "stable_points": int(s.sum()),
                    "within_tolerance_points": int(w.sum()),
                    "masses": int(masses.size),
                    "points": int(w.size),
                }
            )
    return rows


def _lightest_from(masses: np.ndarray, ok: np.ndarray) -> float:
    """The lightest mass from which ``ok`` holds for every heavier mass (NaN if not even the heaviest)."""
    order = np.argsort(masses)
    m, o = masses[order], ok[order]
    if not o[-1]:
        return math.nan
    bad = np.flatnonzero(~o)
    return float(m[bad[-1] + 1]) if bad.size else float(m[0])


def _fmt(v: float) -> str:
    return "–" if not math.isfinite(v) else f"{v:.3g}"


def report_markdown(ds: Any, wall_time: float | None = None, serial_time: float | None = None) -> str:
    """The report: the boundary table and per-variant counts (markdown)."""
    st = _settings(ds)
    rows = boundary_table(ds)
    n_runs = int(ds["run_state"].size)
    lines = [
        f"# Robustness study: {ds.attrs.get('description', '')}",
        "",
        f"{n_runs} runs; k_d = {st['kd']:g} N s/m, fs = {st['fs']:g} Hz, anti-aliasing "
        f"{_fmt(st['aa_hz'] or math.nan)} Hz. Stable: finished and not diverged at every friction of the grid.",
        "",
        "| variant | delay (samples) | lightest stable m, analytic: delay + ZOH (kg) | analytic: + anti-aliasing (kg) "
        "| measured: lightest stable grid m (kg) | heaviest unstable grid m (kg) | masses stable at every friction "
        f"| (mass, friction) points within {100 * st['tolerance']:g} % of the skyhook |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        cells = [
            r["variant"],
            str(r["delay_samples"]),
            _fmt(r["analytic_delay_only"]),
            _fmt(r["analytic_with_aa"]),
            _fmt(r["measured_min_stable"]),
            _fmt(r["measured_max_unstable"]),
            f"{r['stable_points']}/{r['masses']}",
            f"{r['within_tolerance_points']}/{r['points']}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    failed = int((ds["run_state"] == 2).sum())
    lines += ["", f"Failed runs: {failed}."]
    if wall_time is not None:
        rate = n_runs / wall_time
        text = f"Wall time {wall_time:.1f} s ({rate:.2f} runs/s)"
        if serial_time is not None:
            text += (
                f"; the same runs one by one in one process: {serial_time:.1f} s "
                f"({n_runs / serial_time:.2f} runs/s), {serial_time / wall_time:.2f}x"
            )
        lines += ["", text + "."]
    return "\n".join(lines) + "\n"


def write_figure(ds: Any, path: str | Path, frictions: Sequence[float] | None = None) -> Path:
    """Heat maps of the ratio over mass x delay (one column per variant, at the lightest and the
    heaviest friction), diverged points crossed, the 5 % region outlined, the analytic boundaries drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import heat_map

    st = _settings(ds)
    variants = [str(v) for v in ds[_VARIANT].values]
    fr = list(frictions) if frictions is not None else [float(ds[_FRICTION].values[0]), float(ds[_FRICTION].values[-1])]
    fig, axes = plt.subplots(len(fr), len(variants), figsize=(4.2 * len(variants), 3.4 * len(fr)), squeeze=False)
    delays = np.asarray(ds[_DELAY].values, dtype=float)
    dd = np.linspace(delays.min() - 0.5, delays.max() + 0.5, 50)
    for i, f in enumerate(fr):
        for j, v in enumerate(variants):
            ax = axes[i][j]
            sub = ds.sel({_VARIANT: v, _FRICTION: f})
            heat_map(ax, sub, _MASS, _DELAY, "ratio", st["tolerance"], log_x=True)
            ax.plot(
                [delay_margin_mass(st["kd"], st["fs"], d) for d in dd], dd, "g--", lw=1.4, label="analytic: delay + ZOH"
            )
            if st["aa_hz"] is not None:
                ax.plot(
                    [delay_margin_mass(st["kd"], st["fs"], d, st["aa_hz"], st["aa_zeta"]) for d in dd],
                    dd,
                    "g-",
                    lw=1.4,
                    label="analytic: + anti-aliasing",
                )
            ax.set_xlim(float(ds[_MASS].min()) / 1.08, float(ds[_MASS].max()) * 1.08)
            ax.set_ylim(delays.min() - 0.5, delays.max() + 0.5)
            ax.set_title(f"{v}, friction {f:g} N", fontsize=9)
            if i == 0 and j == 0:
                ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(
        "platform / ideal skyhook at 10 Hz (last 5 s); x: diverged; outlined: within 5 %; green: analytic k_d-loop "
        "boundary (stable to its right)",
        fontsize=10,
    )
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
