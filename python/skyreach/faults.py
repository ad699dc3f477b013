"""The report of a run with injected faults (``[[faults]]``, docs/guides/fault-injection.md).

For each fault of the run's table, from the run's records (every sample: ``record_every = 1``):

- **detected**: the first sample k >= its first sample with a fault ``StepStatus``
  (``skyreach.is_fault``: input fault, clipped, frozen, spike, disconnected geophone, ...), looked
  for until the next fault starts (or the run ends), and the latency (k - first) / fs;
- **bounded output**: max |u| over the fault's samples (``control``, the controller's output
  before the delay), the fraction of its samples from detection to its end that were faulted, and
  whether every faulted sample from its start to the next fault's held the safe output (0 for
  ``controller.fault_output = "zero"``, the last good output for ``"hold_last"``), and whether the
  law disengaged itself (``controller.disengage_after_faults``);
- **a-hat held**: max |a-hat_j - a-hat_j(start)| over the fault's samples (a-hat(start): after the
  sample before its first), per parameter and as the largest relative change (relative to the
  larger of |a-hat_j(start)| and the true |a_j|), and whether a-hat stayed exactly constant from
  detection to the fault's end;
- **recovery**: the time from the fault's end until, up to the next fault's start (or the run's
  end), every status is ok or saturated (the law running) and the rms of the velocity error
  ||x' - xs'|| over every ``window`` seconds from then on is within ``band``. The band is given,
  or ``band_factor`` x the rms of that error over the ``reference`` seconds before the first fault
  (the converged, fault-free level). NaN: not recovered within the window.

:func:`fault_report` returns a :class:`FaultReport`: a read-only mapping of column name -> numpy
array with one entry per fault (like :class:`~skyreach.Run`), and :meth:`FaultReport.table`, the
text table ``skyreach faults`` prints.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from . import _core
from .simulation import Run

__all__ = ["FaultReport", "fault_report", "REPORT_COLUMNS"]

#: The columns of a report, one entry per fault, and what each holds.
REPORT_COLUMNS: dict[str, str] = {
    "kind": "the fault's kind (str)",
    "channel": "its channel: gap, geophone or actuator (str)",
    "index": "its DOF or actuator",
    "start": "t of its first sample (s)",
    "end": "t of the first sample after it (s)",
    "first_sample": "its first control sample",
    "end_sample": "the first control sample after it",
    "detected_sample": "first sample at or after first_sample (before the next fault) with a fault status; -1: none",
    "latency": "(detected_sample - first_sample) / fs (s); NaN: not detected",
    "detected_as": "the StepStatus of detected_sample ('' if not detected)",
    "max_abs_u": "max |u| over the fault's samples (V)",
    "faulted_fraction": "fraction of the samples from detection to the fault's end with a fault status",
    "safe_output": "every faulted sample from the fault's start to the next fault's held the safe output",
    "tripped": "the law disengaged itself (disengage_after_faults) before the next fault",
    "param_change": "max |a-hat_j - a-hat_j(start)| over the fault's samples, per parameter (faults x p)",
    "param_drift": "the largest of param_change_j / max(|a-hat_j(start)|, |true a_j|) (relative; 0: a-hat held)",
    "params_held": "a-hat exactly constant from detection to the fault's end",
    "status_recovery": "from the fault's end to the first sample with an ok or saturated status (s); NaN: none",
    "recovery": "from the fault's end until status ok and the velocity error within the band (s); NaN: not",
}

_OK = (int(_core.StepStatus.OK), int(_core.StepStatus.SATURATED))
_DISENGAGED = int(_core.StepStatus.DISENGAGED)


def _status_names() -> dict[int, str]:
    return {
        int(v): str(_core.StepStatus(v)).split(".")[-1].lower().replace("_", " ")
        for v in _core.StepStatus.__members__.values()
    }


def _fault_table() -> np.ndarray:
    """is_fault per status code (0..255; unknown codes count as faults: nothing the law produced)."""
    table = np.ones(256, dtype=bool)
    for v in _core.StepStatus.__members__.values():
        table[int(v)] = bool(_core.is_fault(v))
    return table


class FaultReport(Mapping[str, np.ndarray]):
    """The per-fault report of a run (:func:`fault_report`): column name -> array, one entry per
    fault (:data:`REPORT_COLUMNS`), plus the band and window used (:attr:`band`, :attr:`window`,
    :attr:`reference_error`)."""

    def __init__(
        self,
        columns: Mapping[str, np.ndarray],
        band: float,
        window: float,
        reference_error: float,
        param_names: list[str],
        sample_rate_hz: float,
    ) -> None:
        self._columns = dict(columns)
        #: The velocity-error band of the recovery test (m/s rms over `window`).
        self.band = band
        #: The window of the recovery test's rms (s).
        self.window = window
        #: The rms velocity error of the reference window before the first fault (m/s; NaN if the
        #: band was given and the run has no such window).
        self.reference_error = reference_error
        #: The columns of ``param_change``.
        self.param_names = param_names
        #: The control rate fs (Hz).
        self.sample_rate_hz = sample_rate_hz

    def __getitem__(self, name: str) -> np.ndarray:
        return self._columns[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    @property
    def faults(self) -> int:
        """The number of faults reported."""
        return int(self._columns["kind"].shape[0])

    def __repr__(self) -> str:
        return f"FaultReport(faults={self.faults}, band={self.band:.3g} m/s, window={self.window:g} s)"

    def rows(self) -> list[dict[str, Any]]:
        """One dict per fault (plain Python values), e.g. for JSON."""
        out = []
        for i in range(self.faults):
            row: dict[str, Any] = {}
            for k, a in self._columns.items():
                v = a[i]
                row[k] = v.tolist() if isinstance(v, np.ndarray) else v.item() if hasattr(v, "item") else v
            out.append(row)
        return out

    def table(self) -> str:
        """The report as a text table (what ``skyreach faults`` prints)."""
        c = self._columns
        head = (
            f"{'#':>2}  {'kind':<10} {'channel':<11} {'start s':>8} {'dur. ms':>8} {'detected':>9} "
            f"{'lat. ms':>7}  {'as':<21} {'max|u| V':>8} {'safe':>5} {'a-hat drift':>11} {'recovery s':>10}"
        )
        lines = [head, "-" * len(head)]

        def safe(i: int) -> str:
            if not bool(np.any(c["detected_sample"][i] >= 0)):
                return "-"
            return "yes" if c["safe_output"][i] else "no"

        for i in range(self.faults):
            detected = int(c["detected_sample"][i])
            lat = float(c["latency"][i])
            rec = float(c["recovery"][i])
            drift = float(c["param_drift"][i])
            duration = (float(c["end"][i]) - float(c["start"][i])) * 1e3
            lines.append(
                f"{i:>2}  {c['kind'][i]:<10} {c['channel'][i] + '[' + str(int(c['index'][i])) + ']':<11} "
                f"{float(c['start'][i]):8.3f} {duration:8.1f} {detected if detected >= 0 else '-':>9} "
                f"{f'{lat * 1e3:7.1f}' if math.isfinite(lat) else '-':>7}  {c['detected_as'][i] or '-':<21} "
                f"{float(c['max_abs_u'][i]):8.3f} {safe(i):>5} "
                f"{'held' if c['params_held'][i] and drift == 0 else f'{100 * drift:.3g} %':>11} "
                f"{f'{rec:10.3f}' if math.isfinite(rec) else 'none':>10}{'  (tripped)' if c['tripped'][i] else ''}"
            )
        lines.append(
            f"recovery: status ok and the rms velocity error |x' - xs'| over every {self.window:g} s "
            f"within {self.band:.3g} m/s"
            + (
                f" ({self.band / self.reference_error:.3g} x the {self.reference_error:.3g} m/s before the first fault)"
                if math.isfinite(self.reference_error) and self.reference_error > 0
                else ""
            )
        )
        return "\n".join(lines)


_NEEDED = ("status", "control", "params", "platform_velocity", "target_velocity")


def fault_report(
    run: Run, *, band: float | None = None, band_factor: float = 2.0, reference: float = 1.0, window: float = 0.1
) -> FaultReport:
    """The per-fault report of ``run`` (module docstring: what each column measures).

    ``band`` (m/s) is the recovery test's bound on the rms velocity error over ``window`` seconds;
    None: ``band_factor`` x its rms over the ``reference`` seconds before the first fault (which
    must lie after engagement). Raises ``ValueError`` naming the argument, or what the run lacks.
    """
    for name, v in (("band_factor", band_factor), ("reference", reference), ("window", window)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"{name}: expected a finite number > 0, got {v!r}")
    if band is not None and (
        isinstance(band, bool) or not isinstance(band, (int, float)) or not math.isfinite(band) or band <= 0
    ):
        raise ValueError(f"band: expected a finite velocity-error rms > 0 (m/s), got {band!r}")
    if run.record_every != 1:
        raise ValueError(
            f"fault report: needs every sample recorded (simulation.record_every = 1), this run records "
            f"every {run.record_every}th"
        )
    missing = [c for c in _NEEDED if c not in run]
    if missing:
        raise ValueError(
            f"fault report: the run does not record {', '.join(missing)} (simulation.record must "
            f"include {', '.join(_NEEDED)})"
        )
    scenario = run.scenario
    faults = scenario.faults
    if not faults:
        raise ValueError("fault report: the run has no injected faults ([[faults]] is empty)")
    fs = run.sample_rate_hz
    spans = scenario.to_config().fault_spans()
    N = run.samples
    status = np.asarray(run["status"][:N]).astype(np.intp)
    u = np.asarray(run["control"][:N], dtype=float)
    params = np.asarray(run["params"][:N], dtype=float)
    err = np.sqrt(
        np.sum(
            (
                np.asarray(run["platform_velocity"][:N], dtype=float)
                - np.asarray(run["target_velocity"][:N], dtype=float)
            )
            ** 2,
            axis=1,
        )
    )
    faulted = _fault_table()[status]
    true = np.asarray(run["true_params"], dtype=float)
    running = np.isin(status, _OK)
    names = _status_names()
    F, p = len(faults), params.shape[1]
    w = max(1, int(round(window * fs)))

    firsts = np.array([min(s[0], N) for s in spans], dtype=np.int64)
    ends = np.array([min(s[1], N) for s in spans], dtype=np.int64)
    # The reference level and the band.
    k0 = int(firsts.min())
    ref = max(0, k0 - int(round(reference * fs)))
    engage = run.engage_index
    reference_error = math.nan
    if engage is not None and ref >= engage and k0 > ref:
        reference_error = float(np.sqrt(np.mean(err[ref:k0] ** 2)))
    if band is None:
        if not math.isfinite(reference_error) or reference_error <= 0:
            raise ValueError(
                f"band: the {reference:g} s before the first fault (t = {k0 / fs:g} s) are not all "
                "engaged, so there is no fault-free reference level; start the first fault later, "
                "shorten reference, or give band (m/s)"
            )
        band = band_factor * reference_error
    # rms of the error over [k, k + w): from the cumulative sum of e^2.
    csum = np.concatenate(([0.0], np.cumsum(err**2)))
    rms = np.sqrt(np.maximum(csum[w:] - csum[:-w], 0.0) / w) if N >= w else np.zeros(0)

    col: dict[str, Any] = {k: [] for k in REPORT_COLUMNS}
    for f, first, end in zip(faults, firsts, ends, strict=True):
        first, end = int(first), int(end)
        later = firsts[firsts >= end]
        horizon = int(later.min()) if later.size else N  # the next fault's start, or the run's end
        col["kind"].append(f["kind"])
        col["channel"].append(f["channel"])
        col["index"].append(int(f.get("index", 0)))
        col["start"].append(first / fs)
        col["end"].append(end / fs)
        col["first_sample"].append(first)
        col["end_sample"].append(end)
        hits = np.flatnonzero(faulted[first : max(horizon, end)])
        det = first + int(hits[0]) if hits.size else -1
        col["detected_sample"].append(det)
        col["latency"].append((det - first) / fs if det >= 0 else math.nan)
        col["detected_as"].append(names.get(int(status[det]), str(int(status[det]))) if det >= 0 else "")
        span = slice(first, end)
        col["max_abs_u"].append(float(np.max(np.abs(u[span]))) if end > first else math.nan)
        # The safe output of each faulted sample up to the next fault (a fault's consequences, a
        # clipped reading after an actuator burst, come after it): 0, or (hold_last) the output of
        # the last sample the law ran on (0 if none).
        after = slice(first, max(horizon, end))
        if scenario.get_key("controller.fault_output") == "hold_last":
            stop = max(horizon, end)
            idx = np.where(running[:stop], np.arange(stop), -1)
            last = np.maximum.accumulate(idx)[after]
            safe_u = np.where((last >= 0)[:, None], u[np.maximum(last, 0)], 0.0)
        else:
            safe_u = np.zeros_like(u[after])
        fs_mask = faulted[after]
        col["safe_output"].append(bool(np.all(u[after][fs_mask] == safe_u[fs_mask])) if fs_mask.any() else False)
        col["tripped"].append(
            bool(np.any(status[after] == _DISENGAGED)) if engage is not None and first >= engage else False
        )
        col["faulted_fraction"].append(float(np.mean(faulted[det:end])) if 0 <= det < end else 0.0)
        a0 = params[first - 1] if first > 0 else params[0]
        change = np.max(np.abs(params[span] - a0), axis=0) if end > first else np.zeros(p)
        col["param_change"].append(change)
        scale = np.fmax(np.abs(a0), np.abs(true))  # fmax: a NaN true value (a state-space plant) is ignored
        col["param_drift"].append(
            float(
                np.max(np.where(scale > 0, change / np.where(scale > 0, scale, 1.0), np.where(change > 0, np.inf, 0.0)))
            )
            if p
            else 0.0
        )
        col["params_held"].append(bool(det >= 0 and det < end and np.all(params[det:end] == params[det])))
        ok = np.flatnonzero(running[end:horizon])
        col["status_recovery"].append(ok[0] / fs if ok.size else math.nan)
        # Recovered at k: from k to the horizon every status is ok or saturated, and every window
        # [j, j + w) within it has its rms error within the band.
        last_window = horizon - w
        recovered = math.nan
        if last_window >= end:
            bad = ~running[end:horizon]
            bad[: last_window - end + 1] |= rms[end : last_window + 1] > band
            where_bad = np.flatnonzero(bad)
            k = end if where_bad.size == 0 else end + int(where_bad[-1]) + 1
            if k <= last_window:
                recovered = (k - end) / fs
        col["recovery"].append(recovered)

    arrays: dict[str, np.ndarray] = {}
    for name, v in col.items():
        if name in ("kind", "channel", "detected_as"):
            arrays[name] = np.array(v, dtype=str)
        elif name == "param_change":
            arrays[name] = np.array(v, dtype=float).reshape(F, p)
        elif name in ("index", "first_sample", "end_sample", "detected_sample"):
            arrays[name] = np.array(v, dtype=np.int64)
        elif name in ("safe_output", "params_held", "tripped"):
            arrays[name] = np.array(v, dtype=bool)
        else:
            arrays[name] = np.array(v, dtype=float)
    return FaultReport(arrays, float(band), float(window), reference_error, run.param_names, fs)
