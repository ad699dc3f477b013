"""Running a scenario: one call into the C++ simulator, and the result as a small object.

The simulation itself (plant, sensors, delay, controller, ideal skyhook) runs in C++
(``skyreach._core.simulate``), in one call; this module only builds the configuration, times the
call, and wraps the arrays it returns in a :class:`Run`.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from .scenario import Scenario, ScenarioError, load_scenario

if TYPE_CHECKING:
    from . import _core

__all__ = ["Run", "simulate", "RUN_ARRAYS", "MODEL_REFERENCE_ARRAYS"]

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
        """The resolved scenario the run used (parsed back from ``config`` for a loaded run)."""
        if self._scenario is None:
            self._scenario = Scenario.from_json(self.config_json, name=self.scenario_name)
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
    def save(self, path: str | os.PathLike[str], compress: bool = False) -> Path:
        """Writes every array to a .npz (``np.savez``; ``compress`` for ``np.savez_compressed``).
        The file loads with ``np.load(path)`` (no pickle needed) or :meth:`Run.load`."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        arrays: dict[str, Any] = dict(self._arrays)  # no object arrays: the file needs no pickle
        if compress:
            np.savez_compressed(path, **arrays)
        else:
            np.savez(path, **arrays)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Run:
        """Reads a run written by :meth:`save`."""
        with np.load(Path(path), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        for k in ("t", "platform_velocity", "engaged", "params", "true_params", "param_names", "config"):
            if k not in arrays:
                raise ValueError(f"{path}: not a skyreach run (no {k!r} array)")
        return cls(arrays)


def _as_scenario(scenario: ScenarioLike, overrides: Mapping[str, Any] | Iterable[str] | None) -> Scenario:
    from . import _core

    if isinstance(scenario, _core.SimulationConfig):
        scenario = Scenario.from_config(scenario)
    if isinstance(scenario, Scenario):
        return scenario.with_overrides(overrides) if overrides else scenario
    if scenario is None or isinstance(scenario, (str, os.PathLike, Mapping)):
        return load_scenario(scenario, overrides)
    raise TypeError(f"expected a Scenario, a SimulationConfig, a scenario name or path, or a mapping; got "
                    f"{type(scenario).__name__}")


def _recorded_base_motion(sc: Scenario) -> tuple[np.ndarray, np.ndarray | None]:
    """Reads excitation.recorded_file: .npz (base_displacement [, base_velocity]) or a text table."""
    name = sc.get_key("excitation.recorded_file")
    if name is None:
        raise ScenarioError("excitation.recorded_file", "excitation.kind = 'recorded' needs a file of base motion "
                            "(or pass base_displacement to simulate())")
    path = Path(name)  # absolute: load_scenario resolved it against the scenario file's folder
    if not path.is_file():
        raise FileNotFoundError(f"excitation.recorded_file: {path} not found")
    if path.suffix.lower() == ".npz":
        with np.load(path, allow_pickle=False) as z:
            if "base_displacement" not in z.files:
                raise ScenarioError("excitation.recorded_file", f"{path} has no 'base_displacement' array")
            disp = np.asarray(z["base_displacement"], dtype=float)
            vel = np.asarray(z["base_velocity"], dtype=float) if "base_velocity" in z.files else None
    else:
        disp, vel = np.loadtxt(path, dtype=float, ndmin=2), None
    if disp.ndim == 1:
        disp = disp[:, None]
    if vel is not None and vel.ndim == 1:
        vel = vel[:, None]
    return disp, vel


_SIMULATION_FIELDS = ("duration", "engage_at", "substeps", "seed")


def _scenario_error(e: ValueError) -> ValueError:
    """A C++ configuration error with its field spelled as the scenario key: the simulator names
    the top-level fields bare ("substeps: ..."), the scenario keeps them in [simulation]."""
    text = str(e)
    field = text.split(":", 1)[0]
    if field in _SIMULATION_FIELDS:
        return ValueError(f"simulation.{text}")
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
    config = sc.to_config()
    kwargs: dict[str, Any] = {}
    if sc.get_key("excitation.kind") == "recorded" and base_displacement is None:
        base_displacement, rec_vel = _recorded_base_motion(sc)
        if base_velocity is None:
            base_velocity = rec_vel
    if base_displacement is not None:
        kwargs["base_displacement"] = np.ascontiguousarray(np.asarray(base_displacement, dtype=float).reshape(
            len(base_displacement), -1))
    if base_velocity is not None:
        kwargs["base_velocity"] = np.ascontiguousarray(np.asarray(base_velocity, dtype=float).reshape(
            len(base_velocity), -1))
    start = time.perf_counter()
    try:
        result = _core.simulate(config, **kwargs)
    except ValueError as e:
        raise _scenario_error(e) from None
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
    arrays["config"] = np.array(sc.to_json())
    arrays["scenario"] = np.array(sc.name)
    arrays["version"] = np.array(str(_core.__version__))
    arrays["wall_time"] = np.array(wall)
    return Run(arrays, scenario=sc)

