"""Pictures of a study: a heat map over two grid keys, or scatter / box plots for random studies, with
the runs within tolerance of the target outlined and the diverged ones crossed.

``skyreach sweep plot STORE --x KEY --y KEY --metric NAME [--sel KEY=VALUE ...] --out PNG``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["heat_map", "plot_study"]


def _edges(c: Any, log: bool) -> Any:
    """Cell edges around the centres ``c`` (geometric means on a log axis)."""
    c = np.asarray(c, dtype=float)
    if c.size == 1:
        return np.array([c[0] / 1.2, c[0] * 1.2]) if log and c[0] > 0 else np.array([c[0] - 0.5, c[0] + 0.5])
    if log:
        lc = np.log(c)
        mid = (lc[1:] + lc[:-1]) / 2
        return np.exp(np.concatenate([[2 * lc[0] - mid[0]], mid, [2 * lc[-1] - mid[-1]]]))
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


def _scalar(da: Any) -> Any:
    """A metric with a dof/actuator/parameter/status dimension: its first entry (say which with --sel)."""
    for d in ("dof", "actuator", "parameter", "status"):
        if d in da.dims:
            da = da.isel({d: 0})
    return da


def _ok(sub: Any) -> Any:
    return (sub["run_state"] == 1) & ~sub["diverged"]


def heat_map(ax: Any, sub: Any, x: str, y: str, metric: str, tolerance: float, log_x: bool = False) -> Any:
    """Draws ``metric`` of ``sub`` (dimensions x and y left) on ``ax``; returns the mesh."""
    from matplotlib.colors import TwoSlopeNorm
    from matplotlib.patches import Rectangle
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    da = _scalar(sub[metric]).transpose(y, x)
    xs, ys = np.asarray(sub[x].values, dtype=float), np.asarray(sub[y].values, dtype=float)
    values = np.asarray(da.values, dtype=float)
    xe, ye = _edges(xs, log_x), _edges(ys, False)
    if metric == "ratio":
        # Centred on the target (1): the interesting range is a few tolerances wide; beyond it, saturated.
        span = max(10.0 * tolerance, 0.2)
        mesh = ax.pcolormesh(
            xe,
            ye,
            np.ma.masked_invalid(values),
            norm=TwoSlopeNorm(vcenter=1.0, vmin=1.0 - span / 2, vmax=1.0 + span),
            cmap="RdBu_r",
            shading="flat",
        )
        ax.figure.colorbar(mesh, ax=ax, label="ratio (platform / skyhook)", extend="both")
    else:
        mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(values), cmap="viridis", shading="flat")
        ax.figure.colorbar(mesh, ax=ax, label=metric)
    if log_x:
        ax.set_xscale("log")
        ax.set_xticks(xs[:: max(1, xs.size // 6)])
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
    if np.allclose(ys, np.round(ys)):
        ax.set_yticks(ys)
    ok = np.asarray(_ok(sub).transpose(y, x).values, dtype=bool)
    ratio = np.asarray(_scalar(sub["ratio"]).transpose(y, x).values, dtype=float)
    within = ok & (np.abs(ratio - 1.0) <= tolerance)
    diverged = np.asarray((sub["diverged"] & (sub["run_state"] == 1)).transpose(y, x).values, dtype=bool)
    failed = np.asarray((sub["run_state"] == 2).transpose(y, x).values, dtype=bool)
    for (iy, ix), w in np.ndenumerate(within):
        if w:
            ax.add_patch(
                Rectangle((xe[ix], ye[iy]), xe[ix + 1] - xe[ix], ye[iy + 1] - ye[iy], fill=False, ec="k", lw=0.8)
            )
    gx, gy = np.meshgrid(xs, ys)
    if diverged.any():
        ax.plot(gx[diverged], gy[diverged], "kx", ms=7, mew=1.8, label="diverged")
    if failed.any():
        ax.plot(gx[failed], gy[failed], "ks", ms=5, mfc="none", label="failed")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    return mesh


def _tolerance(ds: Any) -> float:
    try:
        return float(json.loads(ds.attrs["study"])["metrics"]["tolerance"])
    except (KeyError, ValueError, TypeError):
        return 0.05


def plot_study(
    ds: Any,
    x: str,
    y: str | None,
    metric: str,
    out: str | Path,
    sel: Mapping[str, Any] | None = None,
    log_x: bool = False,
) -> Path:
    """Writes the figure of ``metric``: a heat map over grid keys ``x`` and ``y``; for a random study
    (``sample`` dimension) a scatter of the metric against ``x`` (a grid key or a random key), coloured
    by ``y``, or box plots per value of a grid key ``x`` when ``y`` is None. Every other dimension must
    be fixed by ``sel`` ({key: value}); a dimension of length 1 is taken as it is."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if metric not in ds:
        names = [n for n in ds.data_vars if n not in ("run_state", "error", "seed") and not n.startswith("record_")]
        raise ValueError(f"--metric: the study has no metric {metric!r}; it has {', '.join(names)}")
    known = set(ds.dims) | set(ds.coords)
    for name in (x, y):
        if name is not None and name not in known:
            dims = ", ".join(sorted(map(str, ds.dims)))
            raise ValueError(f"--x/--y: {name!r} is not a dimension or swept key of the study; it has {dims}")
    sub = ds
    for k, v in (sel or {}).items():
        if k not in ds.dims:
            raise ValueError(f"--sel: {k!r} is not a dimension of the study ({', '.join(map(str, ds.dims))})")
        coord = ds[k].values
        value = v if coord.dtype.kind == "U" else np.asarray(v).astype(coord.dtype).item()
        sub = sub.sel({k: value})
    keep = {x, y, "sample", "dof", "actuator", "parameter", "status", "time"} - {None}
    for d in list(sub.dims):
        if d not in keep and sub.sizes[d] == 1:
            sub = sub.isel({d: 0})
    left = [d for d in sub[metric].dims if d not in keep]
    if left:
        raise ValueError(
            f"--sel: fix {', '.join(left)} (e.g. --sel {left[0]}={sub[left[0]].values[0]!s}); the figure shows "
            "only --x and --y"
        )
    tol = _tolerance(ds)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if "sample" not in sub.dims:
        if y is None:
            raise ValueError("--y: a grid study's heat map needs --y, a second grid key")
        heat_map(ax, sub, x, y, metric, tol, log_x)
    else:
        ok = np.asarray(_ok(sub).values, dtype=bool).ravel()
        vals = np.asarray(_scalar(sub[metric]).values, dtype=float).ravel()
        if y is None and x in sub.dims and x != "sample":
            groups = [np.asarray(_scalar(sub[metric]).sel({x: c}).values, dtype=float).ravel() for c in sub[x].values]
            ax.boxplot([g[np.isfinite(g)] for g in groups], tick_labels=[str(c) for c in sub[x].values])
            ax.set_xlabel(x)
        else:
            xv = np.asarray(
                _scalar(sub[metric]).coords[x].broadcast_like(_scalar(sub[metric])).values, dtype=float
            ).ravel()
            colour = (
                np.asarray(_scalar(sub[metric])[y].broadcast_like(_scalar(sub[metric])).values, dtype=float).ravel()
                if y is not None
                else None
            )
            sc = ax.scatter(xv[ok], vals[ok], c=None if colour is None else colour[ok], s=14, cmap="viridis")
            if colour is not None:
                fig.colorbar(sc, ax=ax, label=y)
            ratio = np.asarray(_scalar(sub["ratio"]).values, dtype=float).ravel()
            within = ok & (np.abs(ratio - 1.0) <= tol)
            ax.scatter(
                xv[within], vals[within], s=40, facecolors="none", edgecolors="g", label=f"within {100 * tol:g} %"
            )
            bad = ~ok
            if bad.any():
                ax.scatter(
                    xv[bad],
                    np.where(np.isfinite(vals[bad]), vals[bad], np.nanmax(vals[ok]) if ok.any() else 0),
                    marker="x",
                    c="r",
                    label="diverged / failed",
                )
            ax.set_xlabel(x)
            if log_x:
                ax.set_xscale("log")
            ax.legend(fontsize=8)
        ax.set_ylabel(metric)
    ax.set_title(f"{ds.attrs.get('name', 'study')}: {metric}", fontsize=10)
    fig.tight_layout()
    path = Path(out)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
