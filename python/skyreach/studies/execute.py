"""Running a study on Dask: every run a task, its metrics written to a zarr store as it finishes.

The default is a local cluster in this process, one worker with a thread per core: the C++
simulation releases the GIL, so threads run in parallel without pickling the runs. ``client=`` (a
``dask.distributed.Client``) or ``scheduler=`` (an address) runs the same tasks on any
dask.distributed cluster instead; its workers need skyreach installed.

The store (zarr format 2, consolidated metadata, readable by ``xarray.open_zarr``) is created in full
before the first run, every value at its fill (NaN, 0, ""), ``run_state`` 0 (pending). Finished
runs are written in batches at most ``write_every`` seconds apart, ``run_state`` last, and zarr
replaces each chunk file atomically: a study killed at any moment leaves a store whose runs marked
done are complete. ``resume=True`` opens it, checks that it is the same study, and runs only the
pending runs.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from ..simulation import CHANNELS, Run, RunInterrupted, simulate
from .metrics import METRIC_CHANNELS, METRICS, STATUS_NAMES, measure, metric_functions, record_widths
from .spec import SAMPLE_DIM, Study, StudyError

__all__ = ["RUN_STATES", "open_results", "run_channels", "run_study"]

#: ``run_state`` of each run (CF flag_values / flag_meanings).
RUN_STATES = ("pending", "done", "failed")
PENDING, DONE, FAILED = 0, 1, 2
#: Characters of a failed run's message kept in ``error``.
MESSAGE_CHARS = 400
_FILL = {"float64": np.nan, "int64": 0, "bool": False}


def _zarr_format() -> dict[str, Any]:
    """Zarr format 2 (stable, with consolidated metadata, read by every zarr and xarray): zarr 3 is told
    so; zarr 2 (Python 3.10) writes nothing else."""
    import zarr

    return {"zarr_format": 2} if int(zarr.__version__.split(".")[0]) >= 3 else {}


def run_channels(study: Study, functions: Mapping[str, Any]) -> list[str] | None:
    """What each run of the study records: the metrics' channels and the [records] ones, or every
    channel (None) when a user metric, which may read any, is given."""
    if functions:
        return None
    extra = [c for c in (study.records.channels if study.records else ()) if c not in METRIC_CHANNELS]
    return [*METRIC_CHANNELS, *extra]


def _evaluate(study: Study, index: int, functions: Mapping[str, Callable[[Run], Any]]) -> dict[str, Any]:
    """One run and its metrics (on a worker). Never raises for a run that fails: the result then says
    so, with the message."""
    try:
        sc = study.run_scenario(index, channels=run_channels(study, functions))
        try:
            run = simulate(sc)
        except RunInterrupted:  # Ctrl-C in the client's process: this run stays pending
            return {"index": index, "state": PENDING, "values": {}, "error": ""}
        out = measure(run, study, functions)
        if study.records is not None:
            rec = run.decimated(study.records.every, list(study.records.channels))
            for c in study.records.channels:
                out[f"record_{c}"] = np.asarray(rec[c])
        out["seed"] = np.int64(sc.get_key("simulation.seed"))
        return {"index": index, "state": DONE, "values": out, "error": ""}
    except KeyboardInterrupt:
        raise
    except Exception as e:  # a run that raises is recorded as failed, and the study goes on
        text = f"{type(e).__name__}: {e}" if str(e) else "".join(traceback.format_exception_only(e)).strip()
        return {"index": index, "state": FAILED, "values": {}, "error": text[:MESSAGE_CHARS]}


class _Results:
    """The study's results in memory (numpy arrays by variable) and, with a store, on disk."""

    def __init__(self, study: Study, functions: Mapping[str, Any], store: Path | None, resume: bool) -> None:
        import xarray as xr

        self.study, self.store = study, store
        base = study.run_scenario(0)
        self.n_dof, self.n_act = base.n_dof, base.n_actuators
        self.param_names = [str(n) for n in base.to_config().param_names()]
        self.dims, shape = study.dims, study.shape
        self.extra = {"dof": self.n_dof, "actuator": self.n_act, "parameter": len(self.param_names)}
        self.extra["status"] = len(STATUS_NAMES)
        self.arrays: dict[str, np.ndarray] = {}
        self.var_dims: dict[str, tuple[str, ...]] = {}
        self.attrs: dict[str, dict[str, Any]] = {}
        for m in METRICS:
            self._add(m.name, m.dims, m.dtype, {"units": m.units, "description": m.description})
        for name in functions:
            self._add(name, (), "float64", {"description": f"user metric {name}(run)"})
        self._add(
            "seed", (), "int64", {"description": "simulation.seed of the run (from the study seed and run index)"}
        )
        self._add(
            "run_state",
            (),
            "int8",
            {"flag_values": list(range(len(RUN_STATES))), "flag_meanings": " ".join(RUN_STATES)},
        )
        self.arrays["error"] = np.full(shape, "", dtype=f"<U{MESSAGE_CHARS}")
        self.var_dims["error"] = self.dims
        self.attrs["error"] = {"description": "why a failed run failed (its exception)"}
        self.rows = 0
        if study.records is not None:
            # The simulator's own count of samples and rows (a run's decimated record has exactly these).
            every = study.records.every
            cfg = base.with_overrides({"simulation.record_every": every}).to_config()
            self.rows = int(cfg.record_rows(cfg.samples))
            self.record_time = np.arange(self.rows) * every / float(base.get_key("controller.sample_rate_hz"))
            widths = record_widths(base)
            for c in study.records.channels:
                dim, _ = widths[c]
                self._add(
                    f"record_{c}",
                    ("time", dim) if dim else ("time",),
                    "float64",
                    {"units": str(CHANNELS[c].unit), "description": f"{c}, every {study.records.every}th sample"},
                )
        self.functions = list(functions)
        if store is not None and resume:
            self._open(xr)
        elif store is not None:
            if store.exists():
                raise StudyError(
                    "out", f"{store} exists; continue that study with resume (--resume), or choose another store"
                )
            self.dataset().to_zarr(store, mode="w-", consolidated=True, encoding=self._encoding(), **_zarr_format())

    def _add(self, name: str, extra: tuple[str, ...], dtype: str, attrs: dict[str, Any]) -> None:
        shape = (*self.study.shape, *(self.rows if d == "time" else self.extra[d] for d in extra))
        fill = _FILL.get(dtype, 0)
        self.arrays[name] = np.full(shape, fill, dtype=dtype)
        self.var_dims[name] = (*self.dims, *extra)
        self.attrs[name] = attrs

    def _encoding(self) -> dict[str, dict[str, Any]]:
        # Records: one chunk per run (a batch rewrites only its runs'); the rest: one chunk per variable.
        enc: dict[str, dict[str, Any]] = {}
        for name, a in self.arrays.items():
            if name.startswith("record_"):
                enc[name] = {"chunks": (*(1 for _ in self.dims), *a.shape[len(self.dims) :])}
            else:
                enc[name] = {"chunks": a.shape}
        return enc

    def _open(self, xr: Any) -> None:
        assert self.store is not None
        if not self.store.exists():
            raise StudyError("out", f"{self.store}: no such store to resume; run the study without resume first")
        ds = xr.open_zarr(self.store, consolidated=True)
        stored = ds.attrs.get("study")
        if stored != self.study.to_json():
            raise StudyError(
                "resume",
                f"{self.store} holds another study (or another skyreach version's); resume the same study file, "
                "or write this one to another store",
            )
        missing = [n for n in self.arrays if n not in ds]
        if missing:
            raise StudyError("resume", f"{self.store} lacks {missing[0]!r}; it was not written by this study")
        for name in self.arrays:
            self.arrays[name] = np.asarray(ds[name].values).astype(self.arrays[name].dtype)

    def pending(self, retry_failed: bool = False) -> list[int]:
        """The runs to do: the pending ones, and with ``retry_failed`` the failed ones too (whose
        results and message are cleared first)."""
        state = self.arrays["run_state"]
        if retry_failed:
            failed = state == FAILED
            self.arrays["error"][failed] = ""
            state[failed] = PENDING
        return [int(i) for i in np.flatnonzero(state.reshape(-1) == PENDING)]

    def counts(self) -> tuple[int, int]:
        state = self.arrays["run_state"]
        return int(np.sum(state == DONE)), int(np.sum(state == FAILED))

    def put(self, result: Mapping[str, Any]) -> tuple[int, ...]:
        where = tuple(int(i) for i in np.unravel_index(result["index"], self.study.shape))
        for name, value in result["values"].items():
            self.arrays[name][where] = value
        self.arrays["error"][where] = result["error"]
        self.arrays["run_state"][where] = result["state"]
        return where

    def write(self, points: list[tuple[int, ...]]) -> None:
        """Writes a batch: the records of its runs, every other variable whole, ``run_state`` last."""
        if self.store is None or not points:
            return
        import zarr

        g = zarr.open_group(self.store, mode="r+", **_zarr_format())

        def array(name: str) -> Any:
            a = g[name]
            assert isinstance(a, zarr.Array), name
            return a

        for name, a in self.arrays.items():
            if name.startswith("record_"):
                for p in points:
                    array(name)[p] = a[p]
        for name, a in self.arrays.items():
            if not name.startswith("record_") and name != "run_state":
                array(name)[...] = a
        array("run_state")[...] = self.arrays["run_state"]

    def dataset(self) -> Any:
        import xarray as xr

        coords: dict[str, Any] = dict(self.study.coords)
        coords["dof"] = np.arange(self.n_dof)
        coords["actuator"] = np.arange(self.n_act)
        coords["parameter"] = self.param_names
        coords["status"] = list(STATUS_NAMES)
        if self.rows:
            coords["time"] = ("time", self.record_time, {"units": "s"})
        for key, values in self.study.draws.items():
            coords[key] = (SAMPLE_DIM, list(values), {"description": f"draws of {key}: {self.study.random[key].kind}"})
        data = {n: (self.var_dims[n], a, self.attrs[n]) for n, a in self.arrays.items()}
        ds = xr.Dataset(data, coords=coords)
        ds.attrs.update(
            {
                "study": self.study.to_json(),
                "name": self.study.name,
                "description": self.study.description,
                "scenario": self.study.scenario,
                "skyreach_version": str(_core.__version__),
                "user_metrics": " ".join(self.functions),
            }
        )
        return ds


def run_study(
    study: Study,
    *,
    store: str | os.PathLike[str] | None = None,
    resume: bool = False,
    client: Any = None,
    scheduler: str | None = None,
    workers: int | None = None,
    metrics: Mapping[str, Callable[[Run], Any]] | None = None,
    progress: bool = False,
    write_every: float = 1.0,
    retry_failed: bool = False,
) -> Any:
    """Runs ``study`` and returns its results as an ``xarray.Dataset`` (see :mod:`skyreach.studies`).

    ``store``: a zarr directory written as runs finish (``resume``: continue the study in it).
    ``client`` / ``scheduler``: an existing dask.distributed ``Client``, or a scheduler's address;
    neither: a local cluster of ``workers`` threads (default: one per core). ``metrics``: user metrics
    ``{name: f(run) -> number}`` (picklable for a cluster of processes). ``progress``: a progress bar
    on stderr (runs done, failed, time left). Ctrl-C stops the study; what finished is in the store.
    ``retry_failed`` (with ``resume``): run the failed runs again too, e.g. those a dying worker took
    with it (``KilledWorker``: Dask gives a task up after it was on 1 + ``allowed-failures`` workers
    that died, and the runs queued behind it on those workers go with it).
    """
    from dask.distributed import Client, LocalCluster

    functions = metric_functions(study, metrics)
    if write_every <= 0 or not math.isfinite(write_every):
        raise ValueError(f"write_every: expected seconds > 0, got {write_every!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers: expected a number of threads >= 1, got {workers!r}")
    if client is not None and scheduler is not None:
        raise ValueError("scheduler: give a client or a scheduler address, not both")
    path = Path(store) if store is not None else None
    results = _Results(study, functions, path, resume)
    if retry_failed and not resume:
        raise ValueError("retry_failed: only with resume (a new study has no failed runs)")
    todo = results.pending(retry_failed)
    done0, failed0 = results.counts()
    cluster = None
    own = client is None
    bar = _progress_bar(study.size, done0 + failed0, failed0) if progress else None
    stop = _CtrlC()
    try:
        if todo:
            if client is None and scheduler is not None:
                client = Client(scheduler)
            elif client is None:
                cluster = LocalCluster(
                    n_workers=1,
                    threads_per_worker=workers or os.cpu_count() or 1,
                    processes=False,
                    dashboard_address=None,
                )
                client = Client(cluster)
            _run_tasks(client, study, todo, functions, results, bar, write_every, stop, failed0)
    finally:
        stop.restore()
        if bar is not None:
            bar.close()
        if own and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    if stop.pressed:
        raise KeyboardInterrupt
    return results.dataset()


class _CtrlC:
    """Ctrl-C during a study: a flag the loop polls (so that it never lands inside Dask's machinery),
    and the runs in progress in this process stopped (their worker threads see no signal of their own)."""

    def __init__(self) -> None:
        self.pressed = False
        self._old: Any = None
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, self._handler)

    def _handler(self, signum: int, frame: Any) -> None:
        self.pressed = True
        _core.stop_all_runs()

    def restore(self) -> None:
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
            self._old = None


def _run_tasks(
    client: Any,
    study: Study,
    todo: list[int],
    functions: Mapping[str, Any],
    results: _Results,
    bar: Any,
    write_every: float,
    stop: _CtrlC,
    failed: int,
) -> None:
    """Submits the runs, and writes their results as they finish, until all are in or Ctrl-C."""
    from dask.distributed import as_completed

    tag = f"{os.getpid()}-{id(results)}"
    # The study reaches the workers as a task's result, not scattered: the scheduler recomputes a task
    # whose holder died, while scattered data lost with its workers cancels every run that needs it.
    shared = client.submit(_the_study, study, pure=False, key=f"skyreach-study-{tag}")
    futures = [client.submit(_evaluate, shared, i, functions, pure=False, key=f"skyreach-run-{i}-{tag}") for i in todo]
    batch: list[tuple[int, ...]] = []
    last = time.monotonic()
    finished = as_completed(futures)
    try:
        while not finished.is_empty() and not stop.pressed:
            ready = finished.next_batch(block=False)
            if not ready:
                time.sleep(0.02)
            for fut in ready:
                try:
                    result = fut.result()
                except Exception as e:  # a worker died with it (KilledWorker), or the cluster failed it
                    index = int(str(fut.key).split("-")[2])
                    result = {"index": index, "state": FAILED, "values": {}, "error": f"{type(e).__name__}: {e}"}
                    result["error"] = result["error"][:MESSAGE_CHARS]
                fut.release()
                if result["state"] == PENDING:  # stopped by Ctrl-C: runs again on --resume
                    continue
                batch.append(results.put(result))
                failed += result["state"] == FAILED
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"failed {failed}", refresh=False)
            if batch and time.monotonic() - last >= write_every:
                results.write(batch)
                batch, last = [], time.monotonic()
    finally:
        results.write(batch)  # what finished, also on Ctrl-C or an error
        if stop.pressed:
            client.cancel(futures)  # the queued runs: dropped, not run at close


def _the_study(study: Study) -> Study:
    return study


def _progress_bar(total: int, initial: int, failed: int) -> Any:
    from tqdm import tqdm

    tty = sys.stderr.isatty()
    bar = tqdm(
        total=total,
        initial=initial,
        unit="run",
        file=sys.stderr,
        mininterval=0.5 if tty else 10.0,
        dynamic_ncols=tty,
        desc="sweep",
    )
    bar.set_postfix_str(f"failed {failed}", refresh=False)
    return bar


def open_results(store: str | os.PathLike[str]) -> Any:
    """A study's results from its zarr store, loaded (an ``xarray.Dataset``; runs not finished are
    ``run_state`` 0)."""
    import xarray as xr

    path = Path(store)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such study store")
    return xr.open_zarr(path, consolidated=True).load()
