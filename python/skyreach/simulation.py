"""Running a scenario: one call into the C++ simulator, and the result as a small object.

The simulation itself (plant, sensors, delay, controller, ideal skyhook) runs in C++
(``skyreach._core.simulate``), in one call; this module only builds the configuration, times the
call, and wraps the arrays it returns in a :class:`Run`.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from ._files import FileError, atomic_write, numeric_array, read_bytes, read_npz, read_table, sha256
from .scenario import RECORDED_ARRAYS, Scenario, ScenarioError, _describe, keys, load_scenario

if TYPE_CHECKING:
    from . import _core

__all__ = ["Run", "simulate", "RUN_ARRAYS", "MODEL_REFERENCE_ARRAYS", "RECORDED_ARRAYS"]

#: Arrays of a run as returned by the C++ simulator (row k: control sample at t_k = k / fs).
RUN_ARRAYS = (
    "t", "base_displacement", "base_velocity", "platform_displacement", "platform_velocity",
    "measured_velocity", "corrected_velocity", "relative_displacement", "measured_relative_displacement",
    "sigma", "control", "applied_control", "params", "param_names", "true_params", "target_displacement",
    "target_velocity", "measured_base_velocity", "regressor_displacement", "regressor_relative_velocity",
    "regressor_mass_signal", "regressor_friction_signal", "engaged", "status",
)
#: Arrays a run has only with ``controller.law = "model_reference"``: its reference model.
MODEL_REFERENCE_ARRAYS = ("reference_displacement", "reference_velocity")

ScenarioLike = Union[Scenario, str, "os.PathLike[str]", Mapping[str, Any], "_core.SimulationConfig", None]


class Run(Mapping[str, np.ndarray]):
    """The result of one simulation: a read-only mapping of array name -> numpy array.

    Keys: the simulator's arrays (:data:`RUN_ARRAYS`), plus ``config`` (the resolved scenario as a
    JSON string, 0-d), ``scenario`` (its name, 0-d), ``version`` (skyreach version, 0-d) and
    ``wall_time`` (seconds the C++ call took, 0-d). ``run.save(path)`` writes them all to a .npz;
    :meth:`Run.load` reads one back.
    """

    def __init__(self, arrays: Mapping[str, Any], scenario: Scenario | None = None) -> None:
        self._arrays: dict[str, np.ndarray] = {k: np.asarray(v) for k, v in arrays.items()}
        self._scenario = scenario

    # ---- mapping protocol ----
    def __getitem__(self, name: str) -> np.ndarray:
        return self._arrays[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    def __repr__(self) -> str:
        return (f"Run(scenario={self.scenario_name!r}, samples={self.samples}, n_dof={self.n_dof}, "
                f"duration={self.duration:g} s)")

    # ---- facts ----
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
                sc._attach_motion(motion, sc.get_key("excitation.recorded_file"),
                                  sc.get_key("excitation.recorded_sha256"))
            self._scenario = sc
        return self._scenario

    @property
    def samples(self) -> int:
        """Number of control samples N."""
        return int(self._arrays["t"].shape[0])

    @property
    def n_dof(self) -> int:
        """Degrees of freedom n."""
        return int(self._arrays["platform_velocity"].shape[1])

    @property
    def sample_rate_hz(self) -> float:
        """Control rate fs (Hz), from ``t``."""
        t = self._arrays["t"]
        return float((len(t) - 1) / (t[-1] - t[0])) if len(t) > 1 else float("nan")

    @property
    def duration(self) -> float:
        """Simulated time (s): N / fs."""
        t = self._arrays["t"]
        return float(len(t) / self.sample_rate_hz) if len(t) > 1 else 0.0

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
        """First sample at which the controller is engaged (None if never)."""
        idx = np.flatnonzero(self._arrays["engaged"])
        return int(idx[0]) if idx.size else None

    @property
    def param_names(self) -> list[str]:
        """Names of the estimated parameters, in the order of ``params``' columns."""
        return [str(s) for s in self._arrays["param_names"]]

    def final_estimates(self) -> dict[str, tuple[float, float]]:
        """``{name: (final estimate, true value)}`` per parameter."""
        final = self._arrays["params"][-1] if self.samples else np.full(len(self.param_names), np.nan)
        return {n: (float(a), float(b)) for n, a, b in zip(self.param_names, final, self._arrays["true_params"])}

    def summary(self, out_path: str | os.PathLike[str] | None = None) -> str:
        """A few lines for a person: duration, wall time, x real time, final estimates vs true."""
        n, r = self.n_dof, self._arrays["control"].shape[1]
        engage = self.engage_index
        engaged = f"engaged at {self._arrays['t'][engage]:g} s" if engage is not None else "never engaged"
        lines = [
            f"scenario   {self.scenario_name}",
            f"simulated  {self.duration:g} s: {self.samples} samples at {self.sample_rate_hz:g} Hz, "
            f"{n} DOF, {r} actuator{'s' if r != 1 else ''}, {engaged}",
            f"wall time  {self.wall_time:.3f} s ({self.realtime_factor:.1f}x real time)",
        ]
        status = self._arrays.get("status")
        if status is not None and status.size and engage is not None:
            from ._core import StepStatus

            sat = float(np.mean(status[engage:] == int(StepStatus.SATURATED)))
            if sat > 0:
                lines.append(f"saturated  {100 * sat:.1f}% of the engaged samples")
        lines.append(f"estimates  {'param':>8} {'final':>13} {'true':>13} {'error':>8}")
        for name, (est, true) in self.final_estimates().items():
            err = (est - true) / abs(true) if true != 0 else float("nan")
            err_text = f"{100 * err:+7.1f}%" if np.isfinite(err) else "      -"
            lines.append(f"           {name:>8} {est:13.5g} {true:13.5g} {err_text}")
        if out_path is not None:
            lines.append(f"written    {out_path}")
        return "\n".join(lines)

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
        """Reads a run written by :meth:`save`. Raises a ``FileError`` (``ValueError``) naming the
        file and what is wrong with it: not a zip, truncated, a missing array, a wrong dtype or shape."""
        arrays = read_npz(path)
        _check_run(arrays, path)
        return cls(arrays)


def _as_scenario(scenario: ScenarioLike, overrides: Mapping[str, Any] | Iterable[str] | None) -> Scenario:
    from . import _core

    if isinstance(scenario, _core.SimulationConfig):
        scenario = Scenario.from_config(scenario)
    if isinstance(scenario, Scenario):
        return scenario.with_overrides(overrides) if overrides else scenario
    if scenario is None or isinstance(scenario, (str, os.PathLike, Mapping)):
        return load_scenario(scenario, overrides)
    raise TypeError(f"scenario: expected a Scenario, a SimulationConfig, a scenario name or path, or a mapping; got "
                    f"{type(scenario).__name__}")


_RUN_REQUIRED = ("t", "base_velocity", "platform_velocity", "target_velocity", "control", "engaged", "params",
                 "true_params", "param_names", "config")


def _check_run(arrays: Mapping[str, np.ndarray], path: str | os.PathLike[str]) -> None:
    """Checks that ``arrays`` are a run: the arrays plot() and summary() read, with consistent shapes."""
    for k in _RUN_REQUIRED:
        if k not in arrays:
            raise FileError(path, f"not a skyreach run (no {k!r} array)")
    for k in ("config", "scenario", "version"):
        if k in arrays and (arrays[k].dtype.kind != "U" or arrays[k].ndim != 0):
            raise FileError(path, f"array {k!r} has dtype {arrays[k].dtype} and shape {arrays[k].shape}; expected "
                                  "a 0-d string")
    try:
        json.loads(str(arrays["config"][()]))
    except (json.JSONDecodeError, RecursionError):
        raise FileError(path, "array 'config' is not valid JSON") from None
    names = arrays["param_names"]
    if names.dtype.kind != "U" or names.ndim != 1:
        raise FileError(path, f"array 'param_names' has dtype {names.dtype} and shape {names.shape}; expected "
                              "1-D strings")
    t = numeric_array(arrays, "t", path, None, ndims=(1,))
    N, p = t.shape[0], names.shape[0]
    if N < 1:
        raise FileError(path, "array 't' is empty: the run has no samples")
    numeric_array(arrays, "true_params", path, None, ndims=(1,), finite=False)
    if arrays["true_params"].shape != (p,):
        raise FileError(path, f"array 'true_params' has shape {arrays['true_params'].shape}; expected ({p},), one "
                              "per name in 'param_names'")
    n = None
    for k in (*RUN_ARRAYS, *MODEL_REFERENCE_ARRAYS):
        if k not in arrays or k in ("t", "param_names", "true_params"):
            continue
        a = arrays[k]
        if k in ("engaged", "status"):
            if a.dtype.kind not in "biu" or a.shape != (N,):
                raise FileError(path, f"array {k!r} has dtype {a.dtype} and shape {a.shape}; expected ({N},) "
                                      "booleans or integers, one per sample of 't'")
            continue
        numeric_array(arrays, k, path, None, ndims=(2,), finite=False)
        if a.shape[0] != N:
            raise FileError(path, f"array {k!r} has {a.shape[0]} rows; expected {N}, one per sample of 't'")
        if k == "params" and a.shape[1] != p:
            raise FileError(path, f"array 'params' has {a.shape[1]} columns; expected {p}, one per parameter")
        if k in ("base_velocity", "platform_velocity", "target_velocity"):
            if n is not None and a.shape[1] != n:
                raise FileError(path, f"array {k!r} has {a.shape[1]} columns, 'base_velocity' has {n}")
            n = a.shape[1]


_RECORDED_KEY = "excitation.recorded_file"


def _recorded_base_motion(sc: Scenario) -> tuple[np.ndarray, np.ndarray | None, str]:
    """Reads excitation.recorded_file: .npz (base_displacement [, base_velocity]) or a text table.
    Returns the displacement, the velocity (or None) and the SHA-256 of the file's content."""
    name = sc.get_key(_RECORDED_KEY)
    if name is None:
        raise ScenarioError(_RECORDED_KEY, "excitation.kind = 'recorded' needs a file of base motion "
                            "(or pass base_displacement to simulate())")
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
        want = "(samples >= 2, 1): one column" if n == 1 else \
            f"(samples >= 2, {n}) or (samples >= 2, 1): one column per DOF, or one for all"
        raise FileError(path, f"{what} has shape {disp.shape}; expected {want} (no time column: the samples are at "
                              "controller.sample_rate_hz)", _RECORDED_KEY)
    if vel is not None and vel.shape != disp.shape:
        raise FileError(path, f"'base_velocity' has shape {vel.shape}; expected {disp.shape}, as "
                              "'base_displacement'", _RECORDED_KEY)
    return disp, vel, digest


def _motion_argument(name: str, value: Any) -> np.ndarray:
    """A base motion passed to simulate(): (samples, n) or (samples,) real numbers, as float64."""
    scalar = TypeError(f"{name}: expected an array of samples, shape (samples, n) or (samples,), got "
                       f"{_describe(value)}")
    if isinstance(value, (str, bytes, Mapping)):
        raise scalar
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise TypeError(f"{name}: expected an array of real numbers, shape (samples, n) or (samples,): "
                        f"{' '.join(str(e).split())}") from None
    if a.ndim == 0:
        raise scalar
    if a.ndim not in (1, 2):
        raise ValueError(f"{name}: expected shape (samples, n) or (samples,), got {a.shape}")
    return np.ascontiguousarray(a.reshape(a.shape[0], -1))


_SIMULATION_FIELDS = tuple(k.name for k in keys("simulation"))


# A plant given by its SDOF keys reaches C++ as matrices: an error there about one of them is about
# the key it was made from (plant.sdof: k = m (2 pi f)^2, c = 2 zeta sqrt(k m)).
_SDOF_SOURCE = {"plant.K": ("plant.natural_frequency_hz", "k = m (2 pi f)^2"),
                "plant.C": ("plant.damping_ratio", "c = 2 zeta sqrt(k m)"),
                "plant.M": ("plant.mass", "m")}


def _scenario_error(e: ValueError, sc: Scenario) -> ValueError:
    """A C++ configuration error with its field spelled as the scenario key: the simulator names
    the top-level fields bare ("substeps: ..."), the scenario keeps them in [simulation]; and a
    plant described by its SDOF keys is named by those."""
    text = str(e)
    field, _, message = text.partition(": ")
    if field in _SIMULATION_FIELDS:
        return ValueError(f"simulation.{text}")
    if field in _SDOF_SOURCE and "M" not in sc["plant"]:
        key, formula = _SDOF_SOURCE[field]
        return ValueError(f"{key}: {message} ({field} is {formula} from the SDOF keys)")
    return ValueError(text)


def simulate(
    scenario: ScenarioLike = None,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
    *,
    base_displacement: np.ndarray | None = None,
    base_velocity: np.ndarray | None = None,
) -> Run:
    """Runs a scenario in C++ and returns the :class:`Run`.

    ``scenario`` is a :class:`Scenario`, a built-in name or scenario path (``None``: paper-10hz), a
    mapping of sections, or a bound ``SimulationConfig`` (recorded via :meth:`Scenario.from_config`);
    ``overrides`` as for :func:`load_scenario`. For ``excitation.kind =
    "recorded"``, ``base_displacement`` (samples x n, m, at the control rate) and optionally
    ``base_velocity`` give the base motion (else ``excitation.recorded_file`` is read).

    Raises ``ValueError`` naming the offending field if the configuration is refused.
    """
    from . import _core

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
                raise FileError(sc.get_key(_RECORDED_KEY),
                                f"the file's content has changed since the run was recorded (sha256 {want} "
                                f"recorded, {digest} now); restore the file, or set excitation.recorded_file "
                                "again to use its new content", _RECORDED_KEY)
            if want is None:
                sc = sc.with_overrides({"excitation.recorded_sha256": digest})
            kwargs["base_displacement"] = np.ascontiguousarray(disp)
            if base_velocity is None and rec_vel is not None:
                kwargs["base_velocity"] = np.ascontiguousarray(rec_vel)
    config = sc.to_config()
    start = time.perf_counter()
    try:
        result = _core.simulate(config, **kwargs)
    except ValueError as e:
        raise _scenario_error(e, sc) from None
    wall = time.perf_counter() - start

    arrays: dict[str, Any] = {}
    for name in RUN_ARRAYS + MODEL_REFERENCE_ARRAYS:
        if name not in result:
            continue
        value = result[name]
        if name == "param_names":
            arrays[name] = np.array([str(s) for s in value], dtype=str)
        elif name == "engaged":
            arrays[name] = np.asarray(value, dtype=bool)
        elif name == "status":
            arrays[name] = np.asarray(value, dtype=np.uint8)
        else:
            arrays[name] = np.asarray(value, dtype=float)
    for name, value in result.items():  # anything else the simulator adds, unchanged
        if name not in arrays:
            arrays[name] = np.asarray(value)
    if sc.get_key("excitation.kind") == "recorded":  # the motion given, so a re-run needs no file
        arrays["recorded_base_displacement"] = kwargs["base_displacement"]
        if "base_velocity" in kwargs:
            arrays["recorded_base_velocity"] = kwargs["base_velocity"]
    arrays["config"] = np.array(sc.to_json())
    arrays["scenario"] = np.array(sc.name)
    arrays["version"] = np.array(str(_core.__version__))
    arrays["wall_time"] = np.array(wall)
    return Run(arrays, scenario=sc)

