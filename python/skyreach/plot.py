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
        raise FileError(path, f"cannot write an image of type {p.suffix or '(no suffix)'!r}; use one of "
                              f"{', '.join('.' + f for f in sorted(formats))}", what)
    return p


def plot_run(run: Run, path: str | os.PathLike[str], dof: int = 0) -> Path:
    """Writes a figure of ``run`` to ``path`` (format from the suffix, e.g. .png, .pdf):
    velocities of the base, the platform and the target skyhook (DOF ``dof``), the control output,
    and the parameter estimates relative to their true values."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    t = run["t"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True, constrained_layout=True)
    ax = axes[0]
    ax.plot(t, run["base_velocity"][:, dof] * 1e6, ":", lw=0.8, label="base")
    ax.plot(t, run["platform_velocity"][:, dof] * 1e6, "-", lw=0.8, label="platform")
    ax.plot(t, run["target_velocity"][:, dof] * 1e6, "--", lw=0.8, label="target skyhook")
    engage = run.engage_index
    for a in axes:
        if engage is not None:
            a.axvline(t[engage], color="0.5", lw=0.8)
    ax.set_ylabel("velocity (µm/s)")
    ax.legend(loc="upper right")
    ax.set_title(f"{run.scenario_name}: DOF {dof}")

    axes[1].plot(t, run["control"], lw=0.6)
    axes[1].set_ylabel("control u (V)")

    # Estimates relative to the true values (parameters whose true value is 0 are left out).
    params, true = run["params"], run["true_params"]
    shown = [j for j in range(len(true)) if true[j] != 0]
    for j in shown:
        axes[2].plot(t, params[:, j] / abs(true[j]), lw=0.8, label=run.param_names[j])
    axes[2].axhline(1.0, color="0.5", lw=0.6)
    ratios = params[:, shown] / np.abs(true[shown]) if shown else np.zeros((1, 1))
    low, high = np.nanpercentile(ratios, [1, 99])
    low, high = min(low, float(np.min(ratios[-1]))), max(high, float(np.max(ratios[-1])))  # keep the finals
    axes[2].set_ylim(max(min(low, -0.5), -10.0) - 0.1, min(max(high, 1.5), 10.0) + 0.1)
    axes[2].set_ylabel("estimate / |true|")
    axes[2].set_xlabel("time (s)")
    if len(shown) <= 8:
        axes[2].legend(loc="upper right", ncols=min(4, max(1, len(shown))))
    out = Path(path)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
