"""Running a scenario: one call into the C++ simulator, and the result as a small object.

The simulation itself (plant, sensors, delay, controller, ideal skyhook) runs in C++
(``skyreach._core.simulate``), in one call; this module only builds the configuration, times the
call, and wraps the arrays it returns in a :class:`Run`.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from . import _core
from ._files import FileError, MissingFileError, atomic_write, numeric_array, read_bytes, read_npz, read_table, sha256
from .scenario import RECORDED_ARRAYS, Scenario, ScenarioError, describe, load_scenario

if TYPE_CHECKING:
    import xarray

__all__ = [
    "Run",
    "RunInterrupted",
    "simulate",
    "CHANNELS",
    "RUN_ARRAYS",
    "MODEL_REFERENCE_ARRAYS",
    "RECORDED_ARRAYS",
    "RUN_FILE",
]

#: The channels a run records, in record order (``_core.record_channels()``, from the C++ list in
#: cpp/include/skyreach/sim/record.hpp): name -> the channel's description.
CHANNELS: dict[str, _core.RecordChannel] = {c.name: c for c in _core.record_channels()}
#: Arrays of a run as returned by the C++ simulator (row i: control sample k = i * record_every,
#: at t_k = k / fs): every channel of either law, and the parameters' names and true values.
RUN_ARRAYS: tuple[str, ...] = tuple(n for n, c in CHANNELS.items() if not c.model_reference_only) + (
    "param_names",
    "true_params",
)
#: Arrays a run has only with ``controller.law = "model_reference"``: its reference model.
MODEL_REFERENCE_ARRAYS: tuple[str, ...] = tuple(n for n, c in CHANNELS.items() if c.model_reference_only)

#: The file of a record directory (``record_dir``) that describes the run; its arrays are the
#: ``<channel>.npy`` files next to it.
RUN_FILE = "run.json"

# What a run knows besides its arrays, as 0-d arrays of a saved run (and keys of run.json): the C++
# list (``_core.run_facts()``, SKYREACH_RUN_FACTS in cpp/include/skyreach/sim/simulation.hpp).
_FACTS: tuple[str, ...] = tuple(name for name, _, _ in _core.run_facts())
_INT_FACTS: tuple[str, ...] = tuple(name for name, kind, _ in _core.run_facts() if kind == "int")
if set(_FACTS) - set(_INT_FACTS) != {"interrupted"}:  # pragma: no cover - a new bool fact needs a reader
    raise ImportError(
        "skyreach._core.run_facts() has a bool fact other than 'interrupted'; simulation.py reads only that one"
    )

ScenarioLike = Union[Scenario, str, "os.PathLike[str]", Mapping[str, Any], "_core.SimulationConfig", None]


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C (or ``_core.stop_all_runs()``) stopped :func:`simulate`. A ``KeyboardInterrupt``
    whose :attr:`run` holds the samples simulated so far::

        try:
            run = skyreach.simulate("paper-10hz", {"simulation.duration": 3600})
        except KeyboardInterrupt as e:
            if isinstance(e, skyreach.RunInterrupted):
                e.run.save("partial.npz")
    """

    def __init__(self, run: Run) -> None:
        #: The partial run: ``run.samples`` of ``run.planned_samples`` control samples.
        self.run = run
        super().__init__(f"interrupted after {run.samples} of {run.planned_samples} samples")


class Run(Mapping[str, np.ndarray]):
    """The result of one simulation: a read-only mapping of array name -> numpy array.

    Keys: the recorded channels (:data:`CHANNELS`; all of them unless ``simulation.record``
    names a subset), one row per recorded control sample k = 0, m, 2m, ... (m =
    ``simulation.record_every``); ``param_names`` and ``true_params``; what the run knows besides
    (0-d: ``samples``, ``record_every``, ``completed_samples``, ``interrupted``, ``engage_index``,
    ``friction_events``, ``substepped_samples``); ``config`` (the resolved scenario as a JSON
    string, 0-d), ``scenario`` (its name, 0-d), ``version`` (skyreach version, 0-d) and
    ``wall_time`` (seconds the C++ call took, 0-d). ``run.save(path)`` writes them all to a
    .npz; :meth:`Run.load` reads one back, :meth:`Run.open` a record directory.
    """

    def __init__(
        self,
        arrays: Mapping[str, Any],
        scenario: Scenario | None = None,
        record_dir: str | os.PathLike[str] | None = None,
    ) -> None:
        self._arrays: dict[str, np.ndarray] = {
            k: np.asarray(v) if not isinstance(v, np.ndarray) else v for k, v in arrays.items()
        }
        self._scenario = scenario
        self._record_dir = Path(record_dir) if record_dir is not None else None

    # ---- mapping protocol ----
    def __getitem__(self, name: str) -> np.ndarray:
        return self._arrays[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    def __repr__(self) -> str:
        return (
            f"Run(scenario={self.scenario_name!r}, samples={self.samples}, rows={self.rows}, "
            f"n_dof={self.n_dof}, duration={self.duration:g} s)"
        )

    # ---- facts ----
    def _fact(self, name: str, default: int) -> int:
        return int(self._arrays[name][()]) if name in self._arrays else default

    @property
    def scenario_name(self) -> str:
        """Name of the scenario that was run."""
        return str(self._arrays["scenario"][()]) if "scenario" in self._arrays else "custom"

    @property
    def config_json(self) -> str:
        """The resolved scenario the run used, as JSON (``load_scenario`` accepts it as a .json file)."""
        return str(self._arrays["config"][()])

    @property
    def scenario(self) -> Scenario:
        """The resolved scenario the run used (parsed back from ``config`` for a loaded run, with
        the recorded base motion the run stores, so ``simulate(run.scenario)`` repeats the run)."""
        if self._scenario is None:
            sc = Scenario.from_json(self.config_json, name=self.scenario_name)
            motion = {k: self._arrays[k] for k in RECORDED_ARRAYS if k in self._arrays}
            if motion:
                sc._attach_motion(
                    motion, sc.get_key("excitation.recorded_file"), sc.get_key("excitation.recorded_sha256")
                )
            self._scenario = sc
        return self._scenario

    @property
    def samples(self) -> int:
        """Control samples simulated: all of the run's (:attr:`planned_samples`) unless it was
        interrupted. (A run saved before issue 9 records every sample: its rows.)"""
        return self._fact("completed_samples", self._fact("samples", self.rows))

    @property
    def planned_samples(self) -> int:
        """Control samples N of the whole run, as configured (or as long as the recorded motion)."""
        return self._fact("samples", self.samples)

    @property
    def interrupted(self) -> bool:
        """True if Ctrl-C stopped the run after :attr:`samples` of :attr:`planned_samples`."""
        return bool(self._arrays["interrupted"][()]) if "interrupted" in self._arrays else False

    @property
    def record_every(self) -> int:
        """m: the rows are the control samples k = 0, m, 2m, ... (``simulation.record_every``)."""
        return self._fact("record_every", 1)

    @property
    def rows(self) -> int:
        """Recorded rows: ceil(samples / record_every)."""
        return int(self._arrays["t"].shape[0])

    @property
    def channels(self) -> list[str]:
        """The recorded channels, in record order."""
        return [n for n in CHANNELS if n in self._arrays]

    @property
    def n_dof(self) -> int:
        """Degrees of freedom n."""
        return self.scenario.n_dof

    @property
    def n_actuators(self) -> int:
        """Actuators r."""
        return self.scenario.n_actuators

    @property
    def sample_rate_hz(self) -> float:
        """Control rate fs (Hz): ``controller.sample_rate_hz`` of the run's configuration."""
        return float(self.scenario.get_key("controller.sample_rate_hz"))

    @property
    def row_rate_hz(self) -> float:
        """Rate of the recorded rows (Hz): fs / record_every."""
        return self.sample_rate_hz / self.record_every

    @property
    def duration(self) -> float:
        """Simulated time (s): samples / fs."""
        return self.samples / self.sample_rate_hz

    @property
    def record_dir(self) -> Path | None:
        """The directory whose .npy files hold the records (written to disk as the run went:
        ``record_dir``, or records too big for memory), or None for records in memory."""
        return self._record_dir

    @property
    def wall_time(self) -> float:
        """Wall-clock seconds the simulation took (NaN if unknown)."""
        return float(self._arrays["wall_time"][()]) if "wall_time" in self._arrays else float("nan")

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.duration / self.wall_time if self.wall_time > 0 else float("inf")

    @property
    def engage_index(self) -> int | None:
        """Control sample k at which the controller engages (None if never, or not reached)."""
        if "engage_index" in self._arrays:
            k = int(self._arrays["engage_index"][()])
            return k if 0 <= k < self.samples else None
        engaged = self._arrays.get("engaged")  # a run saved before issue 9: every sample recorded
        idx = np.flatnonzero(engaged) if engaged is not None else np.zeros(0, dtype=int)
        return int(idx[0]) if idx.size else None

    @property
    def engage_time(self) -> float | None:
        """t of the engage sample (s), None if never engaged."""
        k = self.engage_index
        return None if k is None else k / self.sample_rate_hz

    @property
    def engage_row(self) -> int | None:
        """The first recorded row at or after engagement (== engage_index when every sample is
        recorded), None if there is none."""
        k = self.engage_index
        if k is None:
            return None
        row = -(-k // self.record_every)
        return row if row < self.rows else None

    @property
    def param_names(self) -> list[str]:
        """Names of the estimated parameters, in the order of ``params``' columns."""
        return [str(s) for s in self._arrays["param_names"]]

    def final_estimates(self) -> dict[str, tuple[float, float]]:
        """``{name: (estimate at the last recorded row, true value)}`` per parameter; {} if
        ``params`` is not recorded."""
        if "params" not in self._arrays:
            return {}
        params = self._arrays["params"]
        final = params[-1] if params.shape[0] else np.full(len(self.param_names), np.nan)
        return {
            n: (float(a), float(b))
            for n, a, b in zip(self.param_names, final, self._arrays["true_params"], strict=True)
        }

    def summary(self, out_path: str | os.PathLike[str] | None = None) -> str:
        """A few lines for a person: duration, wall time, x real time, final estimates vs true."""
        n, r = self.n_dof, self.n_actuators
        engage = self.engage_index
        engaged = f"engaged at {self.engage_time:g} s" if engage is not None else "never engaged"
        lines = [
            f"scenario   {self.scenario_name}",
            f"simulated  {self.duration:g} s: {self.samples} samples at {self.sample_rate_hz:g} Hz, "
            f"{n} DOF, {r} actuator{'s' if r != 1 else ''}, {engaged}",
            f"wall time  {self.wall_time:.3f} s ({self.realtime_factor:.1f}x real time)",
        ]
        if self.interrupted:
            lines.append(f"stopped    by Ctrl-C after {self.samples} of {self.planned_samples} samples")
        every = self.record_every
        channels = self.channels
        dtypes = sorted({str(self._arrays[c].dtype) for c in channels if CHANNELS[c].kind == "real"})
        if (
            every != 1
            or len(channels)
            < len([c for c in CHANNELS.values() if not c.model_reference_only or c.name in self._arrays])
            or dtypes == ["float32"]
        ):
            lines.append(
                f"recorded   {self.rows} rows ({'every sample' if every == 1 else f'every {every}th sample'}"
                f"), {len(channels)} channels{', ' + dtypes[0] if len(dtypes) == 1 else ''}"
            )
        if self._record_dir is not None:
            lines.append(f"records    {self._record_dir}")
        status, row = self._arrays.get("status"), self.engage_row
        if status is not None and status.size and row is not None:
            sat = float(np.mean(status[row:] == int(_core.StepStatus.SATURATED)))
            if sat > 0:
                lines.append(f"saturated  {100 * sat:.1f}% of the engaged {'samples' if every == 1 else 'rows'}")
        estimates = self.final_estimates()
        if estimates:
            lines.append(f"estimates  {'param':>8} {'final':>13} {'true':>13} {'error':>8}")
        for name, (est, true) in estimates.items():
            err = (est - true) / abs(true) if true != 0 else float("nan")
            err_text = f"{100 * err:+7.1f}%" if np.isfinite(err) else "      -"
            lines.append(f"           {name:>8} {est:13.5g} {true:13.5g} {err_text}")
        if out_path is not None:
            lines.append(f"written    {out_path}")
        return "\n".join(lines)

    # ---- compact records ----
    def decimated(self, record_every: int, record: Sequence[str] | None = None, record_dtype: str | None = None) -> Run:
        """This run as the simulator records it with ``simulation.record_every = record_every``
        (a multiple of this run's), ``simulation.record = record`` (a subset of its channels;
        None: the same) and ``simulation.record_dtype`` (None: the same; float32 from float64
        only). The arrays are the matching rows (cast), and the configuration says so: re-running
        ``run.scenario`` gives these arrays exactly."""
        every = self.record_every
        if (
            isinstance(record_every, bool)
            or not isinstance(record_every, int)
            or record_every < every
            or record_every % every
        ):
            raise ValueError(
                f"record_every: expected a multiple of this run's record_every ({every}), got {record_every!r}"
            )
        factor = record_every // every
        names = self.channels if record is None else ["t", *(c for c in record if c != "t")]
        missing = [c for c in names if c not in self._arrays]
        if missing:
            raise ValueError(
                f"record: this run has no {', '.join(repr(c) for c in missing)} (it records {', '.join(self.channels)})"
            )
        real = {str(self._arrays[c].dtype) for c in self.channels if CHANNELS[c].kind == "real"}
        dtype = record_dtype if record_dtype is not None else (real.pop() if len(real) == 1 else "float64")
        if dtype not in ("float64", "float32"):
            raise ValueError(f"record_dtype: expected 'float64' or 'float32', got {dtype!r}")
        if dtype == "float64" and "float32" in {str(self._arrays[c].dtype) for c in names}:
            raise ValueError("record_dtype: this run records float32; float64 cannot be recovered from it")
        overrides: dict[str, Any] = {"simulation.record_every": record_every, "simulation.record_dtype": dtype}
        if record is not None:
            overrides["simulation.record"] = names
        sc = self.scenario.with_overrides(overrides)
        arrays: dict[str, Any] = {}
        for c in (n for n in CHANNELS if n in names):
            a = self._arrays[c][::factor]
            arrays[c] = np.ascontiguousarray(a, dtype=dtype if CHANNELS[c].kind == "real" else a.dtype)
        for k, v in self._arrays.items():
            if k not in CHANNELS:
                arrays[k] = v
        arrays["record_every"] = np.array(record_every)
        arrays["config"] = np.array(sc.to_json())
        return Run(arrays, scenario=sc)

    # ---- interop ----
    def to_xarray(self) -> xarray.Dataset:
        """The run as an ``xarray.Dataset``, labelled: one data variable per recorded channel
        (:attr:`channels`), along ``time`` (the coordinate: the recorded ``t``, s) and the channel's
        columns, ``dof`` (0..n-1), ``actuator`` (0..r-1) or ``parameter`` (:attr:`param_names`);
        ``true_params`` along ``parameter``. Each variable's ``long_name`` and ``units`` are the
        channel's (:data:`CHANNELS`, the C++ list; the flags and codes, which have no unit, have no
        ``units``), ``status`` has CF ``flag_values``/``flag_meanings`` (:class:`StepStatus`). The
        Dataset's attrs: the facts (``samples``, ``record_every``, ``completed_samples``,
        ``engage_index`` (-1: never), ``friction_events``, ``substepped_samples``, ``interrupted``
        as 0/1: netCDF has no bool), ``sample_rate_hz``, ``scenario``, ``version``, ``wall_time``
        (s) and ``config`` (the resolved scenario as JSON), so ``ds.to_netcdf(path)`` keeps them.

        The arrays are not copied: the variables wrap the run's own (float32 stays float32; a
        record directory's stay memory-mapped, read as they are used). A decimated run's ``time``
        is its rows' t = k / fs, k = 0, m, 2m, ... ``recorded_base_*`` (the given motion, one row
        per control sample) is left out. Needs xarray (``pip install "skyreach[sweep]"``)."""
        try:
            import xarray
        except ImportError as e:
            raise ImportError('Run.to_xarray() needs xarray: pip install "skyreach[sweep]"') from e
        coords: dict[str, Any] = {
            "time": ("time", self._arrays["t"], _xarray_attrs(CHANNELS["t"])),
            "dof": ("dof", np.arange(self.n_dof)),
            "actuator": ("actuator", np.arange(self.n_actuators)),
            "parameter": ("parameter", np.asarray(self.param_names, dtype=str)),
        }
        data_vars: dict[str, Any] = {}
        for name in self.channels:
            if name == "t":
                continue
            channel = CHANNELS[name]
            if channel.width not in COLUMN_DIMS:  # pragma: no cover - a new width in record.hpp
                raise ValueError(
                    f"channel {name!r} has width {channel.width!r}, which to_xarray() has no dimension for"
                )
            var_attrs = _xarray_attrs(channel)
            if name == "status":
                codes = sorted((int(v), k) for k, v in _core.StepStatus.__members__.items())
                var_attrs["flag_values"] = np.array([v for v, _ in codes], dtype=self._arrays[name].dtype)
                var_attrs["flag_meanings"] = " ".join(k for _, k in codes)
            data_vars[name] = (("time", *COLUMN_DIMS[channel.width]), self._arrays[name], var_attrs)
        data_vars["true_params"] = (
            ("parameter",),
            self._arrays["true_params"],
            {
                "long_name": "true value of each parameter (the plant's K, C, M, F, eq. 18)",
                "units": CHANNELS["params"].unit,
            },
        )
        attrs: dict[str, Any] = {k: int(self._arrays[k][()]) for k in _FACTS if k in self._arrays}
        attrs["sample_rate_hz"] = self.sample_rate_hz
        attrs["scenario"] = self.scenario_name
        if "version" in self._arrays:
            attrs["version"] = str(self._arrays["version"][()])
        attrs["wall_time"] = self.wall_time
        attrs["config"] = self.config_json
        return xarray.Dataset(data_vars, coords=coords, attrs=attrs)

    # ---- files ----
    @staticmethod
    def save_path(path: str | os.PathLike[str]) -> Path:
        """The file :meth:`save` writes for ``path`` (``.npz`` appended if missing)."""
        path = Path(path)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    def save(self, path: str | os.PathLike[str], compress: bool = False) -> Path:
        """Writes every array to a .npz (``np.savez``; ``compress`` for ``np.savez_compressed``).
        The file loads with ``np.load(path)`` (no pickle needed) or :meth:`Run.load`. It is written
        to a temporary file and renamed, so an interrupted save leaves no truncated run."""
        path = self.save_path(path)
        arrays: dict[str, Any] = dict(self._arrays)  # no object arrays: the file needs no pickle
        savez = np.savez_compressed if compress else np.savez
        atomic_write(path, lambda f: savez(f, **arrays))
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Run:
        """Reads a run written by :meth:`save` (or, given a record directory, :meth:`open`). Raises a
        ``FileError`` (``ValueError``) naming the file and what is wrong with it: not a zip,
        truncated, a missing array, a wrong dtype or shape."""
        if Path(path).is_dir() and (Path(path) / RUN_FILE).exists():
            return cls.open(path)
        arrays = read_npz(path)
        _check_run(arrays, path)
        return cls(arrays)

    @classmethod
    def open(cls, record_dir: str | os.PathLike[str]) -> Run:
        """Opens a record directory (``record_dir``: one ``<channel>.npy`` per channel and
        ``run.json``), its arrays memory-mapped (read-only). Raises a ``FileError`` naming the
        directory or file at fault."""
        folder = Path(record_dir)
        meta_path = folder / RUN_FILE
        if not folder.is_dir():
            raise (
                MissingFileError(folder, "record directory not found")
                if not folder.exists()
                else FileError(folder, "is not a directory (a record directory holds run.json and .npy files)")
            )
        if not meta_path.exists():
            raise FileError(
                folder,
                f"has no {RUN_FILE}: not a skyreach record directory (or its run was killed "
                "before it finished; its .npy files still load with numpy.load)",
            )
        try:
            meta = json.loads(read_bytes(meta_path).decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as e:
            raise FileError(meta_path, f"not valid JSON: {e}") from None
        if not isinstance(meta, dict) or meta.get("format") != _RUN_FORMAT:
            raise FileError(meta_path, f'not a skyreach {RUN_FILE} (no "format": "{_RUN_FORMAT}")')
        arrays: dict[str, Any] = {}
        try:
            for name in (*meta.get("channels", []), *meta.get("arrays", [])):
                arrays[name] = _open_npy(folder / f"{name}.npy")
            arrays["config"] = np.array(json.dumps(meta["config"], allow_nan=False))
            arrays["scenario"] = np.array(str(meta["scenario"]))
            arrays["version"] = np.array(str(meta["version"]))
            arrays["param_names"] = np.array([str(n) for n in meta["param_names"]], dtype=str)
            arrays["true_params"] = np.array(meta["true_params"], dtype=float)
            arrays["wall_time"] = np.array(float(meta.get("wall_time", math.nan)))
            for k in _INT_FACTS:
                arrays[k] = np.array(int(meta[k]))
            arrays["interrupted"] = np.array(bool(meta["interrupted"]))
        except (KeyError, TypeError, ValueError) as e:
            if isinstance(e, FileError):
                raise
            raise FileError(meta_path, f"missing or invalid entry: {e}") from None
        _check_run(arrays, folder)
        return cls(arrays, record_dir=folder)

    def _write_run_file(self, folder: Path) -> None:
        """Writes run.json into a record directory (and the recorded base motion as .npy)."""
        extra = [k for k in RECORDED_ARRAYS if k in self._arrays]
        for k in extra:
            np.save(folder / f"{k}.npy", self._arrays[k])
        meta: dict[str, Any] = {
            "format": _RUN_FORMAT,
            "version": str(self._arrays["version"][()]),
            "scenario": self.scenario_name,
            "config": json.loads(self.config_json),
            "param_names": self.param_names,
            "true_params": [float(v) for v in self._arrays["true_params"]],
            "wall_time": self.wall_time,
            **{k: int(self._arrays[k][()]) for k in _INT_FACTS},
            "interrupted": self.interrupted,
            "channels": self.channels,
            "arrays": extra,
            "shapes": {c: list(self._arrays[c].shape) for c in self.channels},
            "dtypes": {c: str(self._arrays[c].dtype) for c in self.channels},
        }
        text = json.dumps(meta, indent=1, allow_nan=False) + "\n"
        atomic_write(folder / RUN_FILE, lambda f: f.write(text.encode("utf-8")))


_RUN_FORMAT = "skyreach-run-1"

#: The dimension of a channel's columns, by ``RecordChannel.width`` (to_xarray(), the studies' records).
COLUMN_DIMS: dict[str, tuple[str, ...]] = {
    "one": (),
    "dofs": ("dof",),
    "actuators": ("actuator",),
    "parameters": ("parameter",),
}


def _xarray_attrs(channel: _core.RecordChannel) -> dict[str, Any]:
    """A channel's CF attributes: long_name its description, units its unit (none if it has none)."""
    attrs: dict[str, Any] = {"long_name": channel.description}
    if channel.unit:
        attrs["units"] = channel.unit
    return attrs


def _open_npy(path: Path) -> np.ndarray:
    """One .npy of a record directory, memory-mapped read-only (read whole if it has no rows)."""
    if not path.exists():
        raise MissingFileError(path, "file not found (listed in run.json)")
    try:
        a = np.load(path, mmap_mode="r", allow_pickle=False)
    except ValueError as e:
        if "empty" not in str(e) and "cannot mmap" not in str(e):
            raise FileError(path, f"not a valid .npy array: {' '.join(str(e).split())}") from None
        try:
            a = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as e2:
            raise FileError(path, f"not a valid .npy array: {' '.join(str(e2).split())}") from None
    except OSError as e:
        raise FileError(path, f"cannot read it: {e.strerror or e}") from None
    if not isinstance(a, np.ndarray):  # pragma: no cover - np.load of a .npy always is
        raise FileError(path, "not a .npy array")
    return a


def _as_scenario(scenario: ScenarioLike, overrides: Mapping[str, Any] | Iterable[str] | None) -> Scenario:
    from . import _core

    if isinstance(scenario, _core.SimulationConfig):
        scenario = Scenario.from_config(scenario)
    if isinstance(scenario, Scenario):
        return scenario.with_overrides(overrides) if overrides else scenario
    if scenario is None or isinstance(scenario, (str, os.PathLike, Mapping)):
        return load_scenario(scenario, overrides)
    raise TypeError(
        f"scenario: expected a Scenario, a SimulationConfig, a scenario name or path, or a mapping; got "
        f"{type(scenario).__name__}"
    )


_RUN_REQUIRED = ("t", "true_params", "param_names", "config")

# Channels whose columns are the DOF, the actuators, the parameters.
_WIDTH_OF = {n: c.width for n, c in CHANNELS.items()}


def _check_run(arrays: Mapping[str, np.ndarray], path: str | os.PathLike[str]) -> None:
    """Checks that ``arrays`` are a run: ``t``, the configuration and the parameters' names and
    true values, and every channel present (a run may record a subset) of the right kind, with one
    row per row of ``t`` and consistent columns. The arrays are checked without being read in full
    (a record directory's are memory-mapped)."""
    for k in _RUN_REQUIRED:
        if k not in arrays:
            raise FileError(path, f"not a skyreach run (no {k!r} array)")
    for k in ("config", "scenario", "version"):
        if k in arrays and (arrays[k].dtype.kind != "U" or arrays[k].ndim != 0):
            raise FileError(
                path, f"array {k!r} has dtype {arrays[k].dtype} and shape {arrays[k].shape}; expected a 0-d string"
            )
    try:
        json.loads(str(arrays["config"][()]))
    except (json.JSONDecodeError, RecursionError):
        raise FileError(path, "array 'config' is not valid JSON") from None
    for k in _FACTS:
        if k in arrays and (arrays[k].ndim != 0 or arrays[k].dtype.kind not in "biu"):
            raise FileError(
                path, f"array {k!r} has dtype {arrays[k].dtype} and shape {arrays[k].shape}; expected a 0-d integer"
            )
    names = arrays["param_names"]
    if names.dtype.kind != "U" or names.ndim != 1:
        raise FileError(
            path, f"array 'param_names' has dtype {names.dtype} and shape {names.shape}; expected 1-D strings"
        )
    t = arrays["t"]
    if t.dtype.kind != "f" or t.ndim != 1:
        raise FileError(path, f"array 't' has dtype {t.dtype} and shape {t.shape}; expected (rows,) float64")
    N, p = t.shape[0], names.shape[0]
    if N < 1:
        raise FileError(path, "array 't' is empty: the run has no samples")
    numeric_array(arrays, "true_params", path, None, ndims=(1,), finite=False)
    if arrays["true_params"].shape != (p,):
        raise FileError(
            path,
            f"array 'true_params' has shape {arrays['true_params'].shape}; expected ({p},), one "
            "per name in 'param_names'",
        )
    columns: dict[str, tuple[int, str]] = {"parameters": (p, "param_names")}
    for k, width in _WIDTH_OF.items():
        if k not in arrays or k == "t":
            continue
        a = arrays[k]
        if width == "one":
            if a.dtype.kind not in "biu" or a.shape != (N,):
                raise FileError(
                    path,
                    f"array {k!r} has dtype {a.dtype} and shape {a.shape}; expected ({N},) "
                    "booleans or integers, one per row of 't'",
                )
            continue
        if a.dtype.kind != "f" or a.ndim != 2:
            raise FileError(
                path,
                f"array {k!r} has dtype {a.dtype} and shape {a.shape}; expected (rows, columns) float64 or float32",
            )
        if a.shape[0] != N:
            raise FileError(path, f"array {k!r} has {a.shape[0]} rows; expected {N}, one per row of 't'")
        if width in columns and a.shape[1] != columns[width][0]:
            want, of = columns[width]
            raise FileError(path, f"array {k!r} has {a.shape[1]} columns; expected {want}, as {of!r}")
        columns.setdefault(width, (a.shape[1], k))


_RECORDED_KEY = "excitation.recorded_file"


def _recorded_base_motion(sc: Scenario) -> tuple[np.ndarray, np.ndarray | None, str]:
    """Reads excitation.recorded_file: .npz (base_displacement [, base_velocity]) or a text table.
    Returns the displacement, the velocity (or None) and the SHA-256 of the file's content."""
    name = sc.get_key(_RECORDED_KEY)
    if name is None:
        raise ScenarioError(
            _RECORDED_KEY,
            "excitation.kind = 'recorded' needs a file of base motion (or pass base_displacement to simulate())",
        )
    path = Path(name)  # absolute: load_scenario resolved it against the scenario file's folder
    data = read_bytes(path, _RECORDED_KEY)  # read once: the hash and the arrays are of the same bytes
    digest = sha256(data)
    vel = None
    if path.suffix.lower() == ".npz":
        arrays = read_npz(path, _RECORDED_KEY, data)
        disp = numeric_array(arrays, "base_displacement", path, _RECORDED_KEY)
        if "base_velocity" in arrays:
            vel = numeric_array(arrays, "base_velocity", path, _RECORDED_KEY)
    else:
        disp = read_table(path, _RECORDED_KEY, data)
    if disp.ndim == 1:
        disp = disp[:, None]
    if vel is not None and vel.ndim == 1:
        vel = vel[:, None]
    n = sc.n_dof
    what = "'base_displacement'" if path.suffix.lower() == ".npz" else "the table"
    if disp.shape[0] < 2 or disp.shape[1] not in (1, n):
        want = (
            "(samples >= 2, 1): one column"
            if n == 1
            else f"(samples >= 2, {n}) or (samples >= 2, 1): one column per DOF, or one for all"
        )
        raise FileError(
            path,
            f"{what} has shape {disp.shape}; expected {want} (no time column: the samples are at "
            "controller.sample_rate_hz)",
            _RECORDED_KEY,
        )
    if vel is not None and vel.shape != disp.shape:
        raise FileError(
            path, f"'base_velocity' has shape {vel.shape}; expected {disp.shape}, as 'base_displacement'", _RECORDED_KEY
        )
    return disp, vel, digest


def _motion_argument(name: str, value: Any) -> np.ndarray:
    """A base motion passed to simulate(): (samples, n) or (samples,) real numbers, as float64."""
    scalar = TypeError(f"{name}: expected an array of samples, shape (samples, n) or (samples,), got {describe(value)}")
    if isinstance(value, (str, bytes, Mapping)):
        raise scalar
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise TypeError(
            f"{name}: expected an array of real numbers, shape (samples, n) or (samples,): {' '.join(str(e).split())}"
        ) from None
    if a.ndim == 0:
        raise scalar
    if a.ndim not in (1, 2):
        raise ValueError(f"{name}: expected shape (samples, n) or (samples,), got {a.shape}")
    return np.ascontiguousarray(a.reshape(a.shape[0], -1))


# A plant given by its SDOF keys reaches C++ as matrices: an error there about one of them is about
# the key it was made from (plant.sdof: k = m (2 pi f)^2, c = 2 zeta sqrt(k m)).
_SDOF_SOURCE = {
    "plant.K": ("plant.natural_frequency_hz", "k = m (2 pi f)^2"),
    "plant.C": ("plant.damping_ratio", "c = 2 zeta sqrt(k m)"),
    "plant.M": ("plant.mass", "m"),
}


def _scenario_error(e: ValueError, sc: Scenario) -> ValueError:
    """A C++ configuration error (the core names every field as the scenario does) about a plant
    matrix that the scenario described by its SDOF keys: named by the SDOF key it was made from."""
    text = str(e)
    field, _, message = text.partition(": ")
    if field in _SDOF_SOURCE and "M" not in sc["plant"]:
        key, formula = _SDOF_SOURCE[field]
        return ValueError(f"{key}: {message} ({field} is {formula} from the SDOF keys)")
    return ValueError(text)


def validate_scenario(sc: Scenario) -> None:
    """What :func:`simulate` would refuse of ``sc``, without running it: the C++ core's
    ``SimulationConfig.validate()``, its error named by the scenario key (``ScenarioError`` for a
    value of the wrong kind, ``ValueError("<key>: ...")`` for one the core refuses)."""
    try:
        sc.to_config().validate()
    except ValueError as e:
        if isinstance(e, ScenarioError):
            raise
        raise _scenario_error(e, sc) from None


def simulate(
    scenario: ScenarioLike = None,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
    *,
    base_displacement: np.ndarray | None = None,
    base_velocity: np.ndarray | None = None,
    record_dir: str | os.PathLike[str] | None = None,
    progress: Callable[[int, int], Any] | None = None,
) -> Run:
    """Runs a scenario in C++ and returns the :class:`Run`.

    ``scenario`` is a :class:`Scenario`, a built-in name or scenario path (``None``: paper-10hz), a
    mapping of sections, or a bound ``SimulationConfig`` (recorded via :meth:`Scenario.from_config`);
    ``overrides`` as for :func:`load_scenario`. For ``excitation.kind =
    "recorded"``, ``base_displacement`` (samples x n, m, at the control rate) and optionally
    ``base_velocity`` give the base motion (else ``excitation.recorded_file`` is read).

    To run your own identified plant, give it to the scenario:
    ``simulate(load_scenario("paper-10hz").with_plant(ss, B=...))``, where ``ss`` is a continuous
    ``scipy.signal.StateSpace`` (or python-control ``StateSpace``, or ``(A, B, C, D)``) with inputs
    ``[u (r); x0 (n); x0' (n)]`` and outputs ``[gap (n); absolute velocity (n)]``; see
    :meth:`Scenario.with_plant`. A discrete-time system or wrong input/output counts are refused
    with a ``ScenarioError`` naming ``plant.ss_A``, ``plant.ss_B`` or ``plant.ss_C``.

    The records stay in memory if they fit (``simulation.memory_limit_gb``); else, or with
    ``record_dir`` (a new or empty directory), they are written to disk as the run goes, one
    ``<channel>.npy`` per channel plus ``run.json`` (see :meth:`Run.open`), records too big for
    memory into a fresh directory under ``tempfile.gettempdir()``; ``run.record_dir`` says where.
    ``progress(done, total)`` is called with the control samples done, at most ~5 times a second,
    from the thread that runs the simulation. The C++ run releases the GIL, so runs in other
    threads go on in parallel.

    Raises ``ValueError`` naming the offending field if the configuration is refused, ``OSError``
    if the records cannot be written, and :class:`RunInterrupted` (a ``KeyboardInterrupt``) on
    Ctrl-C, whose ``.run`` holds the samples simulated so far.
    """
    sc = _as_scenario(scenario, overrides)
    kwargs: dict[str, Any] = {}
    if base_displacement is not None:
        kwargs["base_displacement"] = _motion_argument("base_displacement", base_displacement)
    if base_velocity is not None:
        kwargs["base_velocity"] = _motion_argument("base_velocity", base_velocity)
    if sc.get_key("excitation.kind") == "recorded" and base_displacement is None:
        stored = sc.recorded_motion()
        if stored:  # re-running a run: the motion it stores, whatever the file holds now
            kwargs["base_displacement"] = stored["recorded_base_displacement"]
            if base_velocity is None and "recorded_base_velocity" in stored:
                kwargs["base_velocity"] = stored["recorded_base_velocity"]
        else:
            disp, rec_vel, digest = _recorded_base_motion(sc)
            want = sc.get_key("excitation.recorded_sha256")
            if want is not None and want != digest:
                raise FileError(
                    sc.get_key(_RECORDED_KEY),
                    f"the file's content has changed since the run was recorded (sha256 {want} "
                    f"recorded, {digest} now); restore the file, or set excitation.recorded_file "
                    "again to use its new content",
                    _RECORDED_KEY,
                )
            if want is None:
                sc = sc.with_overrides({"excitation.recorded_sha256": digest})
            kwargs["base_displacement"] = np.ascontiguousarray(disp)
            if base_velocity is None and rec_vel is not None:
                kwargs["base_velocity"] = np.ascontiguousarray(rec_vel)
    if record_dir is not None:
        if not isinstance(record_dir, (str, os.PathLike)):
            raise TypeError(f"record_dir: expected a directory path, got {describe(record_dir)}")
        kwargs["record_dir"] = os.fspath(record_dir)
    if progress is not None:
        if not callable(progress):
            raise TypeError(f"progress: expected a callable progress(done, total), got {describe(progress)}")
        kwargs["progress"] = progress
    config = sc.to_config()
    start = time.perf_counter()
    try:
        result = _core.simulate(config, **kwargs)
    except ValueError as e:
        raise _scenario_error(e, sc) from None
    wall = time.perf_counter() - start

    arrays: dict[str, Any] = {}
    for name in CHANNELS:  # the recorded channels, in record order, as stored (float32 stays float32)
        if name in result:
            arrays[name] = result[name]
    arrays["param_names"] = np.array([str(s) for s in result["param_names"]], dtype=str)
    arrays["true_params"] = np.asarray(result["true_params"], dtype=float)
    for name in _INT_FACTS:
        arrays[name] = np.array(int(result[name]), dtype=np.int64)
    arrays["interrupted"] = np.array(bool(result["interrupted"]))
    if sc.get_key("excitation.kind") == "recorded":  # the motion given, so a re-run needs no file
        arrays["recorded_base_displacement"] = kwargs["base_displacement"]
        if "base_velocity" in kwargs:
            arrays["recorded_base_velocity"] = kwargs["base_velocity"]
    arrays["config"] = np.array(sc.to_json())
    arrays["scenario"] = np.array(sc.name)
    arrays["version"] = np.array(str(_core.__version__))
    arrays["wall_time"] = np.array(wall)
    folder = result["record_dir"]
    run = Run(arrays, scenario=sc, record_dir=folder)
    if folder is not None:
        run._write_run_file(Path(folder))
    if run.interrupted:
        raise RunInterrupted(run)
    return run
