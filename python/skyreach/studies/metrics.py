"""What a study measures of each run, computed where the run happens so that only summaries travel.

:data:`METRICS` is the one list: each metric's name, its extra dimensions, dtype, unit and meaning. The
results' data variables, the docs' table (docs/guides/studies.md) and the plots read it. Every metric
is measured against the ideal skyhook run beside the platform in the same simulation (``target_*``
channels), over the final window ``[duration - window, duration)`` unless said.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from .. import _core, analysis
from ..scenario import Scenario
from ..simulation import CHANNELS, COLUMN_DIMS, Run
from .spec import MetricSettings, Study

__all__ = ["METRICS", "METRIC_CHANNELS", "Metric", "STATUS_NAMES", "measure", "metric_functions", "record_widths"]

#: The channels the built-in metrics read: a run records only these (and the study's [records]) unless a
#: user metric, which may read any, is given. (Fewer channels: a paper-10hz run takes 0.10 s, not 0.15.)
METRIC_CHANNELS: tuple[str, ...] = (
    "platform_velocity",
    "target_velocity",
    "base_velocity",
    "platform_displacement",
    "target_displacement",
    "base_displacement",
    "params",
    "status",
    "control",
)

#: The controller's step statuses (``skyreach.StepStatus``), the ``status`` coordinate of
#: ``status_counts``.
_BY_CODE = sorted(_core.StepStatus.__members__.values(), key=int)
if [int(s) for s in _BY_CODE] != list(range(len(_BY_CODE))):  # pragma: no cover - bincount needs 0..n-1
    raise ImportError("skyreach.StepStatus codes are not 0..n-1; status_counts counts by code")
STATUS_NAMES: tuple[str, ...] = tuple(s.name for s in _BY_CODE)
_SATURATED = int(_core.StepStatus.SATURATED)
_FAULTS = np.array([_core.is_fault(s) for s in _BY_CODE])


@dataclass(frozen=True)
class Metric:
    """One per-run result: ``dims`` are its dimensions besides the study's (``dof``, ``actuator``,
    ``parameter``, ``status``)."""

    name: str
    dims: tuple[str, ...]
    dtype: str
    units: str
    description: str


#: Every built-in metric, in the order of the results' data variables.
METRICS: tuple[Metric, ...] = (
    Metric(
        "ratio",
        ("dof",),
        "float64",
        "1",
        "platform / ideal-skyhook velocity over the final window: the amplitude ratio at the excitation "
        "frequency (sine), or the rms ratio in the excitation band (random); 1 is the target reached",
    ),
    Metric(
        "transmissibility_error_db",
        ("dof",),
        "float64",
        "dB",
        "x/x0 of the platform against the ideal skyhook's: 20 log10 of the ratio at the excitation "
        "frequency (sine), or the largest |difference| over the band of the Welch estimates (random)",
    ),
    Metric(
        "phase_error_deg",
        ("dof",),
        "float64",
        "deg",
        "phase of the platform's velocity against the ideal skyhook's at the excitation frequency (sine; "
        "NaN for random)",
    ),
    Metric(
        "settling_time",
        ("dof",),
        "float64",
        "s",
        "from the engage until the ratio over settling_window windows stays within tolerance of 1 "
        "(NaN: not settled by the end, or never engaged)",
    ),
    Metric(
        "estimate_error",
        ("parameter",),
        "float64",
        "1",
        "(a-hat - a) / |a| at the end of the run, per parameter (NaN where a = 0 or unknown)",
    ),
    Metric("max_abs_u", ("actuator",), "float64", "V", "max |u| of the engaged samples"),
    Metric("saturated_fraction", (), "float64", "1", "fraction of the engaged samples with status SATURATED"),
    Metric(
        "status_counts",
        ("status",),
        "int64",
        "samples",
        "engaged samples per step status (skyreach.StepStatus); the faults are those is_fault() names",
    ),
    Metric("fault_samples", (), "int64", "samples", "engaged samples whose status is a fault (is_fault)"),
    Metric(
        "diverged",
        (),
        "bool",
        "",
        "the loop diverged: something recorded is not finite, or over the final window the platform velocity "
        "rms exceeds divergence_ratio times the base velocity rms or the output is saturated on more than "
        "saturation_limit of the samples",
    ),
    Metric("platform_rms", ("dof",), "float64", "m/s", "rms platform velocity over the final window"),
    Metric("wall_time", (), "float64", "s", "wall-clock time of the simulation"),
)
_BY_NAME = {m.name: m for m in METRICS}


def metric_functions(study: Study, given: Mapping[str, Callable[[Run], Any]] | None = None) -> dict[str, Any]:
    """The user metrics: the study's ``metrics.functions`` ("module:function", imported here) and the
    callables given from Python, by name. A name that clashes with a built-in metric is refused."""
    out: dict[str, Callable[[Run], Any]] = {}
    for spec in study.metrics.functions:
        module, _, attr = spec.partition(":")
        try:
            fn = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as e:
            raise ValueError(f"metrics.functions: cannot import {spec!r}: {e}") from None
        if not callable(fn):
            raise ValueError(f"metrics.functions: {spec!r} is not callable")
        out[attr] = fn
    for name, fn in (given or {}).items():
        if not callable(fn):
            raise TypeError(f"metrics: {name!r} is not a callable f(run) -> number")
        out[str(name)] = fn
    for name in out:
        if name in _BY_NAME or not name.isidentifier():
            raise ValueError(
                f"metrics: {name!r} is a built-in metric's name or not an identifier; name your metric otherwise"
            )
    return out


def record_widths(sc: Scenario) -> dict[str, tuple[str, int]]:
    """The column dimension and width of each channel: ``(dim, n)``, dim "" for a one-column channel."""
    sizes = {"dof": sc.n_dof, "actuator": sc.n_actuators, "parameter": sc.n_params}
    out: dict[str, tuple[str, int]] = {}
    for name, c in CHANNELS.items():
        dims = COLUMN_DIMS[c.width]
        out[name] = (dims[0], sizes[dims[0]]) if dims else ("", 1)
    return out


def _window(run: Run, s: MetricSettings) -> tuple[int, int, float]:
    fs = run.sample_rate_hz
    n = run.samples
    k0 = max(0, n - int(round(s.window * fs)))
    return k0, n, fs


def _band(sc: Scenario, s: MetricSettings) -> tuple[float, float]:
    if s.band_hz is not None:
        return s.band_hz
    return float(sc.get_key("excitation.band_low_hz")), float(sc.get_key("excitation.band_high_hz"))


def _band_rms(x: NDArray[np.float64], fs: float, band: tuple[float, float]) -> NDArray[np.float64]:
    """Rms of each column of x in the band (integrated Welch PSD; 1-s Hann segments, or shorter)."""
    nper = min(x.shape[0], int(fs))
    f, pxx = scipy.signal.welch(x, fs=fs, nperseg=nper, axis=0)
    sel = (f >= band[0]) & (f <= band[1])
    return np.asarray(np.sqrt(np.trapezoid(pxx[sel], f[sel], axis=0)))


def measure(run: Run, study: Study, functions: Mapping[str, Callable[[Run], Any]]) -> dict[str, Any]:
    """Every metric of one run, as numpy values shaped by :data:`METRICS` (plus the user metrics)."""
    s = study.metrics
    sc = run.scenario
    k0, k1, fs = _window(run, s)
    t0, t1 = k0 / fs, k1 / fs
    v = np.asarray(run["platform_velocity"], dtype=float)
    tv = np.asarray(run["target_velocity"], dtype=float)
    bv = np.asarray(run["base_velocity"], dtype=float)
    n = v.shape[1]
    out: dict[str, Any] = {}

    finite = all(np.all(np.isfinite(np.asarray(run[c]))) for c in run.channels if CHANNELS[c].kind == "real")
    plat_rms = np.sqrt(np.mean(v[k0:k1] ** 2, axis=0))
    base_rms = np.sqrt(np.mean(bv[k0:k1] ** 2, axis=0))
    saturated_final = float(np.mean(np.asarray(run["status"])[k0:k1] == _SATURATED)) if k1 > k0 else 0.0
    diverged = (
        (not finite)
        or bool(np.any(plat_rms > s.divergence_ratio * np.maximum(base_rms, 1e-300)))
        or saturated_final > s.saturation_limit
    )
    out["platform_rms"] = plat_rms
    out["diverged"] = np.bool_(diverged)

    kind = sc.get_key("excitation.kind")
    nan_dof = np.full(n, np.nan)
    engage = run.engage_index
    if kind == "sine" and finite:
        f = s.frequency_hz if s.frequency_hz is not None else float(sc.get_key("excitation.frequency_hz"))
        rel = _ratio_sine(v, tv, fs, f, t0, t1)
        out["ratio"] = np.abs(rel)
        out["transmissibility_error_db"] = 20.0 * np.log10(np.abs(rel))
        out["phase_error_deg"] = np.degrees(np.angle(rel))
        out["settling_time"] = _settling(run, s, lambda a, b: np.abs(_ratio_sine(v, tv, fs, f, a / fs, b / fs)))
    elif finite:
        band = _band(sc, s)
        out["ratio"] = _band_rms(v[k0:k1], fs, band) / _band_rms(tv[k0:k1], fs, band)
        out["transmissibility_error_db"] = _transmissibility_error(run, k0, k1, fs, band)
        out["phase_error_deg"] = nan_dof
        out["settling_time"] = _settling(
            run, s, lambda a, b: _band_rms(v[a:b], fs, band) / _band_rms(tv[a:b], fs, band)
        )
    else:
        out["ratio"] = out["transmissibility_error_db"] = out["phase_error_deg"] = out["settling_time"] = nan_dof

    params = np.asarray(run["params"], dtype=float)
    true = np.asarray(run["true_params"], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out["estimate_error"] = np.where(true != 0, (params[-1] - true) / np.abs(true), np.nan)

    status = np.asarray(run["status"])
    u = np.asarray(run["control"], dtype=float)
    if engage is not None:
        st = status[engage:]
        out["max_abs_u"] = np.max(np.abs(u[engage:]), axis=0)
        out["saturated_fraction"] = np.float64(np.mean(st == _SATURATED)) if st.size else np.float64(np.nan)
        counts = np.bincount(st.astype(np.int64), minlength=len(STATUS_NAMES))[: len(STATUS_NAMES)]
    else:
        out["max_abs_u"] = np.zeros(u.shape[1])
        out["saturated_fraction"] = np.float64(np.nan)
        counts = np.zeros(len(STATUS_NAMES), dtype=np.int64)
    out["status_counts"] = counts.astype(np.int64)
    out["fault_samples"] = np.int64(counts[_FAULTS].sum())
    out["wall_time"] = np.float64(run.wall_time)

    for name, fn in functions.items():
        value = fn(run)
        try:
            out[name] = np.float64(float(value))
        except (TypeError, ValueError):
            raise TypeError(f"metric {name!r} returned {value!r}; a metric returns one number") from None
    return out


def _ratio_sine(
    v: NDArray[np.float64], tv: NDArray[np.float64], fs: float, f: float, a: float, b: float
) -> NDArray[np.complex128]:
    pv = np.asarray(analysis.phasor(v, fs, f, a, b, axis=0))
    pt = np.asarray(analysis.phasor(tv, fs, f, a, b, axis=0))
    return np.asarray(pv / pt).reshape(v.shape[1])


def _settling(run: Run, s: MetricSettings, ratio: Callable[[Any, Any], NDArray[np.float64]]) -> NDArray[np.float64]:
    """Time from the engage until the per-window ratio stays within tolerance of 1, per DOF.
    ``ratio(k0, k1)``: the ratio over the samples k0 <= k < k1."""
    n = run.n_dof
    engage = run.engage_index
    fs = run.sample_rate_hz
    w = int(round(s.settling_window * fs))
    if engage is None or w < 3 or run.samples - engage < w:
        return np.full(n, np.nan)
    starts = np.arange(engage, run.samples - w + 1, w)
    series = np.array([ratio(k, k + w) for k in starts])  # (windows, n)
    st = analysis.settling_time(series, fs / w, 0.0, reference=1.0, rtol=s.tolerance, axis=0)
    return np.where(np.atleast_1d(st.settled), np.atleast_1d(st.time), np.nan).astype(float)


def _transmissibility_error(run: Run, k0: int, k1: int, fs: float, band: tuple[float, float]) -> NDArray[np.float64]:
    """Largest |dB difference| over the band between the Welch x/x0 of the platform and of the ideal
    skyhook (the same estimator on the same base record, so its bias cancels)."""
    base = np.asarray(run["base_displacement"], dtype=float)[k0:k1]
    plat = np.asarray(run["platform_displacement"], dtype=float)[k0:k1]
    targ = np.asarray(run["target_displacement"], dtype=float)[k0:k1]
    nper = min(base.shape[0], int(2 * fs))
    out = np.empty(base.shape[1])
    for j in range(base.shape[1]):
        tp = analysis.transfer_function(base[:, j], plat[:, j], fs, nperseg=nper).band(*band)
        tt = analysis.transfer_function(base[:, j], targ[:, j], fs, nperseg=nper).band(*band)
        out[j] = float(np.max(np.abs(20.0 * np.log10(np.abs(tp.response) / np.abs(tt.response)))))
    return out


def metrics_markdown() -> str:
    """The rows of the docs' metrics table (``variable | dims | unit | meaning``), from :data:`METRICS`."""
    rows = []
    for m in METRICS:
        dims = ", ".join(m.dims) if m.dims else "–"
        text = m.description.replace("|", "\\|")  # a bar in a cell would end it
        rows.append(f"| `{m.name}` | {dims} | {m.units or '–'} | {text} |")
    return "\n".join(rows)
