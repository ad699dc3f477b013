"""Figures of ``skyreach paper``, numbered as the paper's (matplotlib, Agg backend, PNG).

Only plotting happens here: the runs' arrays and the :class:`~skyreach.paper.metrics.Results` are
drawn as they are.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from ..simulation import Run
from .metrics import Results
from .settings import BASELINES, PaperSettings

__all__ = ["write_figures"]

_UM = 1e6  # m/s -> um/s


def _plt() -> Any:
    # matplotlib is imported here, when the figures are drawn, so that `import skyreach` stays light.
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _velocities(ax: Any, run: Run, t0: float | None = None, t1: float | None = None) -> None:
    """Base (dot), platform (solid), target skyhook (dash), as in the paper's captions."""
    t = np.asarray(run["t"])
    sel: slice | np.ndarray = slice(None)
    if t0 is not None and t1 is not None:
        sel = (t >= t0) & (t < t1)
    ax.plot(t[sel], np.asarray(run["base_velocity"])[sel, 0] * _UM, ":", lw=0.9, color="0.45", label="base")
    ax.plot(t[sel], np.asarray(run["platform_velocity"])[sel, 0] * _UM, "-", lw=0.8, color="C0", label="platform")
    ax.plot(t[sel], np.asarray(run["target_velocity"])[sel, 0] * _UM, "--", lw=1.0, color="C3", label="target skyhook")
    te = run.engage_time
    if te is not None and (t0 is None or t0 <= te < (t1 or math.inf)):
        ax.axvline(te, color="0.6", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("velocity (µm/s)")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, alpha=0.3)


def _estimates(axes: Any, runs: list[tuple[Run, str, str]]) -> None:
    """k, c, m, f estimates over time against the plant's true values (one panel each)."""
    units = {"k": "N/m", "c": "N s/m", "m": "kg", "f": "N"}
    first = runs[0][0]
    names = [str(n) for n in first.param_names]
    for j, ax in enumerate(axes):
        for run, style, label in runs:
            ax.plot(run["t"], np.asarray(run["params"])[:, j], style, lw=0.9, label=label)
        ax.axhline(float(np.asarray(first["true_params"])[j]), color="k", lw=0.8, ls=":", label="true (plant)")
        ax.set_ylabel(f"{names[j]}-hat ({units.get(names[j], '')})")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("time (s)")


def _save(fig: Any, path: Path) -> Path:
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path


def write_figures(runs: Mapping[str, Run], results: Results, s: PaperSettings, out: Path) -> dict[str, Path]:
    """Writes every figure into ``out``; returns {figure key: path}."""
    plt = _plt()
    figs: dict[str, Path] = {}
    sine, nofric, small_p, rnd = runs["sine"], runs["sine_no_friction"], runs["sine_small_p"], runs["random"]
    t_end = sine.duration
    z0 = t_end - s.converged_window + s.zoom[0]
    z1 = t_end - s.converged_window + s.zoom[1]

    # ---- Fig. 2: analytic transmissibility; achieved vs predicted ----
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.6), constrained_layout=True)
    r = np.logspace(-1, 1.5, 600)  # frequency / natural frequency (omega = 1)
    for zeta, style in ((0.7, "-"), (0.1, "--")):
        sky = _core.SkyhookTarget(1.0, zeta).transmissibility(r / (2 * math.pi))
        a.loglog(r, np.abs(sky), style, color="C0", label=f"skyhook, ζ = {zeta}")
    for zeta, style in ((0.7, "-."), (0.1, ":")):
        cls = _core.classical_transmissibility(1.0, zeta, r / (2 * math.pi))
        a.loglog(r, np.abs(cls), style, color="C3", label=f"classical, ζ = {zeta}")
    a.set_xlabel("frequency / natural frequency (c = 2ζω, k = ω²)")
    a.set_ylabel("|x / x0|")
    a.set_title("Fig. 2: vibration transmission from ground to platform")
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
    tr = results.random["random"].transmissibility
    f = tr.frequencies
    keep = (f >= 0.5) & (f <= 60.0)
    g = results.geophone
    target = _core.SkyhookTarget.from_hz(g.target_frequency_hz, g.target_damping)
    wg = 2 * math.pi * g.corrected_frequency_hz
    ff = np.logspace(math.log10(0.5), math.log10(60.0), 400)
    b.semilogx(
        f[keep],
        20 * np.log10(np.abs(tr.response[keep])),
        ".",
        ms=3,
        color="C0",
        label="achieved (adaptive loop, H1 from simulated random base motion)",
    )
    b.semilogx(
        ff,
        20 * np.log10(np.abs(target.transmissibility(ff))),
        "-",
        color="k",
        lw=1.0,
        label=f"ideal skyhook {g.target_frequency_hz:g} Hz, ζ = {g.target_damping:g}",
    )
    b.semilogx(
        ff,
        20 * np.log10(np.abs(_core.manifold_transmissibility(target, wg, g.corrected_damping, ff))),
        "--",
        color="C1",
        lw=1.2,
        label=f"on the manifold with the {g.corrected_frequency_hz:g} Hz corrected geophone (eq. 16)",
    )
    b.axvspan(*s.band, color="0.9", zorder=0, label=f"comparison band {s.band[0]:g}-{s.band[1]:g} Hz")
    b.set_xlabel("frequency (Hz)")
    b.set_ylabel("|x / x0| (dB)")
    b.set_title("What the loop achieves")
    b.grid(True, which="both", alpha=0.3)
    b.legend(fontsize=7, loc="lower left")
    figs["fig2"] = _save(fig, out / "fig2_transmissibility.png")

    # ---- Fig. 4: engaging under 10 Hz excitation ----
    fig, ax = plt.subplots(figsize=(10, 4), constrained_layout=True)
    _velocities(ax, sine)
    ax.set_title("Fig. 4: control engaged under 10 Hz base excitation")
    figs["fig4"] = _save(fig, out / "fig4_engage_10hz.png")

    # ---- Fig. 5 / 6: zoomed, without and with the friction term ----
    for key, run, title in (
        ("fig5", nofric, "Fig. 5: zoomed, without the friction term in the model"),
        ("fig6", sine, "Fig. 6: zoomed, with the friction term (same P, k_d)"),
    ):
        fig, ax = plt.subplots(figsize=(10, 4), constrained_layout=True)
        _velocities(ax, run, z0, z1)
        ax.set_title(title)
        figs[key] = _save(fig, out / f"{key}_zoom_{'no_friction' if run is nofric else 'friction'}.png")

    # ---- Fig. 7: control effort ----
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 6), constrained_layout=True)
    for run, style, label in ((sine, "-", "with friction compensation"), (nofric, "--", "without")):
        a.plot(run["t"], np.asarray(run["control"])[:, 0], style, lw=0.6, label=label)
        t = np.asarray(run["t"])
        sel = (t >= z0) & (t < z1)
        b.plot(t[sel], np.asarray(run["control"])[sel, 0], style, lw=0.9, label=label)
    for ax in (a, b):
        ax.set_ylabel("control u (V)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    a.set_title("Fig. 7: control effort under 10 Hz base excitation")
    b.set_xlabel("time (s)")
    figs["fig7"] = _save(fig, out / "fig7_control_effort.png")

    # ---- Fig. 8: estimates ----
    fig, axes = plt.subplots(4, 1, figsize=(10, 9), sharex=True, constrained_layout=True)
    _estimates(axes, [(sine, "-", "estimate")])
    axes[0].set_title("Fig. 8: parameter estimates under 10 Hz base excitation")
    figs["fig8"] = _save(fig, out / "fig8_estimates.png")

    # ---- Fig. 9: random excitation ----
    fig, ax = plt.subplots(figsize=(10, 4), constrained_layout=True)
    _velocities(ax, rnd)
    ax.set_title("Fig. 9: control engaged under band-limited random base excitation")
    figs["fig9"] = _save(fig, out / "fig9_random.png")

    # ---- Fig. 10 / 11: P / 10 ----
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 7), constrained_layout=True)
    _velocities(a, small_p)
    a.set_title("Fig. 10: control engaged with P / 10, 10 Hz base excitation")
    for key, label, style in (("sine", "P (paper)", "-o"), ("sine_small_p", "P / 10", "-s")):
        st = results.sine[key].settling
        assert st is not None  # an engaged run
        b.plot(st.window_start, st.ratio, style, ms=3, lw=0.8, label=label)
        if st.settling_time is not None:
            b.axvline(st.settling_time, ls=":", color=b.lines[-1].get_color())
    b.axhspan(
        1 - s.settling_tolerance, 1 + s.settling_tolerance, color="0.9", zorder=0, label=f"1 ± {s.settling_tolerance:g}"
    )
    b.set_yscale("log")
    b.set_xlabel("time after engagement (s)")
    b.set_ylabel(f"10 Hz ratio to skyhook\n(high-passed, {s.settling_window:g}-s fits)")
    b.grid(True, which="both", alpha=0.3)
    b.legend(fontsize=8)
    figs["fig10"] = _save(fig, out / "fig10_small_p.png")

    fig, axes = plt.subplots(4, 1, figsize=(10, 9), sharex=True, constrained_layout=True)
    _estimates(axes, [(small_p, "-", "P / 10"), (sine, "--", "P (paper)")])
    axes[0].set_title("Fig. 11: parameter estimates with P / 10 (dashed: the paper's P)")
    figs["fig11"] = _save(fig, out / "fig11_small_p_estimates.png")

    # ---- Baselines: 10 Hz zoom and transmissibility ----
    fig, axes = plt.subplots(
        len(BASELINES), 1, figsize=(10, 2.2 * len(BASELINES)), sharex=True, constrained_layout=True
    )
    for ax, (suffix, label) in zip(axes, BASELINES, strict=True):
        run = runs[f"sine{suffix}"]
        t = np.asarray(run["t"])
        sel = (t >= z0) & (t < z1)
        ax.plot(t[sel], np.asarray(run["platform_velocity"])[sel, 0] * _UM, "-", lw=0.8, label="platform")
        ax.plot(
            t[sel], np.asarray(run["target_velocity"])[sel, 0] * _UM, "--", lw=1.0, color="C3", label="target skyhook"
        )
        ax.set_title(label, fontsize=9)
        ax.set_ylabel("µm/s")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("time (s)")
    figs["baselines_sine"] = _save(fig, out / "baselines_10hz.png")

    fig, ax = plt.subplots(figsize=(9, 5), constrained_layout=True)
    for suffix, label in BASELINES:
        tr = results.random[f"random{suffix}"].transmissibility
        f = tr.frequencies
        keep = (f >= 0.5) & (f <= 60.0)
        ax.semilogx(f[keep], 20 * np.log10(np.abs(tr.response[keep])), lw=1.0, label=label)
    ax.semilogx(ff, 20 * np.log10(np.abs(target.transmissibility(ff))), "k--", lw=1.2, label="ideal skyhook")
    ax.axvspan(*s.band, color="0.92", zorder=0)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|x / x0| (dB)")
    ax.set_title("Baselines: transmissibility achieved under random base excitation")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    figs["baselines_transmissibility"] = _save(fig, out / "baselines_transmissibility.png")
    return figs
