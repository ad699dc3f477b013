"""Plots of a run, in the manner of the paper's Fig. 4 and Fig. 8 (matplotlib, no display needed)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .simulation import Run

__all__ = ["plot_run", "check_image_path"]


def check_image_path(path: str | os.PathLike[str], what: str = "image") -> Path:
    """Checks, before any work, that ``path`` can be written as an image: a format matplotlib
    writes (from the suffix) and a writable folder. ``what`` names the option in the error."""
    from matplotlib.backend_bases import FigureCanvasBase

    from ._files import FileError, check_output_path

    p = check_output_path(path, what)
    formats = FigureCanvasBase.get_supported_filetypes()
    fmt = p.suffix.lower().lstrip(".")
    if fmt not in formats:
        raise FileError(
            path,
            f"cannot write an image of type {p.suffix or '(no suffix)'!r}; use one of "
            f"{', '.join('.' + f for f in sorted(formats))}",
            what,
        )
    return p


def plot_run(run: Run, path: str | os.PathLike[str], dof: int = 0) -> Path:
    """Writes a figure of ``run`` to ``path`` (format from the suffix, e.g. .png, .pdf):
    velocities of the base, the platform and the target skyhook (DOF ``dof``), the control output,
    and the parameter estimates relative to their true values. A run that records a subset of the
    channels (``simulation.record``) shows those it has; a decimated one its rows."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    velocities = [
        (k, style, label)
        for k, style, label in (
            ("base_velocity", ":", "base"),
            ("platform_velocity", "-", "platform"),
            ("target_velocity", "--", "target skyhook"),
        )
        if k in run
    ]
    panels = [
        p
        for p, present in (("velocity", bool(velocities)), ("control", "control" in run), ("params", "params" in run))
        if present
    ]
    if not panels:
        raise ValueError(
            f"{run.scenario_name}: the run records none of base_velocity, platform_velocity, "
            "target_velocity, control, params (simulation.record); nothing to plot"
        )
    t = run["t"]
    fig, axes = plt.subplots(
        len(panels), 1, figsize=(9, 3 * len(panels)), sharex=True, constrained_layout=True, squeeze=False
    )
    axes = axes[:, 0]
    engage = run.engage_time
    for a in axes:
        if engage is not None:
            a.axvline(engage, color="0.5", lw=0.8)
    title = f"{run.scenario_name}: DOF {dof}" + (f", every {run.record_every}th sample" if run.record_every > 1 else "")
    axes[0].set_title(title)
    for ax, panel in zip(axes, panels, strict=True):
        if panel == "velocity":
            for k, style, label in velocities:
                ax.plot(t, run[k][:, dof] * 1e6, style, lw=0.8, label=label)
            ax.set_ylabel("velocity (µm/s)")
            ax.legend(loc="upper right")
        elif panel == "control":
            ax.plot(t, run["control"], lw=0.6)
            ax.set_ylabel("control u (V)")
        else:
            # Estimates relative to the true values (parameters whose true value is 0 are left out).
            params, true = np.asarray(run["params"], dtype=float), run["true_params"]
            shown = [j for j in range(len(true)) if true[j] != 0]
            for j in shown:
                ax.plot(t, params[:, j] / abs(true[j]), lw=0.8, label=run.param_names[j])
            ax.axhline(1.0, color="0.5", lw=0.6)
            ratios = params[:, shown] / np.abs(true[shown]) if shown else np.zeros((1, 1))
            low, high = np.nanpercentile(ratios, [1, 99])
            low, high = min(low, float(np.min(ratios[-1]))), max(high, float(np.max(ratios[-1])))  # keep the finals
            ax.set_ylim(max(min(low, -0.5), -10.0) - 0.1, min(max(high, 1.5), 10.0) + 0.1)
            ax.set_ylabel("estimate / |true|")
            if len(shown) <= 8:
                ax.legend(loc="upper right", ncols=min(4, max(1, len(shown))))
    axes[-1].set_xlabel("time (s)")
    out = Path(path)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
