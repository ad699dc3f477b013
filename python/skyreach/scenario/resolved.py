"""The resolved scenario (:class:`Scenario`) and :func:`load_scenario`, which resolves one from a
built-in name, a file or a mapping, and overrides."""

from __future__ import annotations

import copy
import json
import os
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._files import MissingFileError
from . import build
from .errors import ScenarioError, describe
from .io import absolute_paths, builtin_scenarios, dumps_toml, json_safe, parse_json, read_builtin, read_file
from .kinds import is_bool, is_number
from .resolve import overrides_layer, resolve
from .schema import BY_SECTION, DEFAULT_SCENARIO, FAULTS, MATRIX_KEYS, MODE_KEYS, SDOF_KEYS, SS_KEYS

if TYPE_CHECKING:
    from .. import _core


def load_scenario(
    name_or_path: str | os.PathLike[str] | Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
) -> Scenario:
    """Resolves a scenario: built-in defaults <- scenario <- overrides.

    ``name_or_path`` is a built-in name (see :func:`builtin_scenarios`; default ``paper-10hz``), a
    path to a ``.toml`` scenario file, a ``.json`` configuration or a ``.npz`` run recorded by
    :meth:`Run.save` (its configuration is re-used), or a nested mapping of sections.
    ``overrides`` is a mapping ``{"plant.mass": 2.0, ...}`` or an iterable of ``"section.key=value"``
    strings as given to ``--set`` (values parsed as TOML literals).

    Raises :class:`ScenarioError` (a ``ValueError``) naming the offending key, a ``FileError``
    (a ``ValueError``; also a ``FileNotFoundError`` for a missing file) naming the file that cannot
    be read, ``TypeError`` for arguments of the wrong type.
    """
    layers: list[tuple[str, Mapping[str, Any]]] = []
    motion: dict[str, np.ndarray] = {}
    run_layer: Mapping[str, Any] = {}
    if name_or_path is None:
        name_or_path = DEFAULT_SCENARIO
    if not isinstance(name_or_path, (str, os.PathLike, Mapping)):
        raise TypeError(
            f"name_or_path: expected a built-in scenario name, a path or a mapping of sections, got "
            f"{describe(name_or_path)}"
        )
    if overrides is not None and not isinstance(overrides, (str, Mapping, Iterable)):
        raise TypeError(
            f"overrides: expected a mapping {{'section.key': value}} or 'section.key=value' strings, "
            f"got {describe(overrides)}"
        )
    if isinstance(name_or_path, Mapping):
        name = str(name_or_path.get("name", "custom"))
        layers.append(("<mapping>", absolute_paths(name_or_path, Path.cwd())))
    else:
        text = os.fspath(name_or_path)
        if not isinstance(text, str):
            raise TypeError(f"name_or_path: expected a str path, got {describe(text)}")
        builtins = builtin_scenarios()
        looks_like_path = (
            isinstance(name_or_path, Path)
            or "/" in text
            or "\\" in text
            or Path(text).suffix.lower() in (".toml", ".json", ".npz")
        )
        if not looks_like_path and text in builtins:
            name = text
            layers.append((f"built-in {text}", read_builtin(text)))
        else:
            path = Path(text)
            if not path.exists():
                if looks_like_path:
                    raise MissingFileError(path, "scenario file not found")
                raise ScenarioError(
                    "",
                    f"unknown scenario {text!r}; built-in scenarios are "
                    f"{', '.join(builtins)} (or give a path to a .toml file)",
                )
            data, run_name, motion = read_file(path)
            name = run_name or path.stem
            run_layer = absolute_paths(data, path.parent)
            layers.append((str(path), run_layer))
    if overrides is not None:
        source = "overrides" if isinstance(overrides, Mapping) else "--set"
        layers.append((source, absolute_paths(overrides_layer(overrides, source), Path.cwd())))
    top, sections = resolve(layers)
    scenario = Scenario(sections, name=top.get("name", name), description=top.get("description", ""))
    build.check_sizes(scenario._data)
    if motion:
        exc = run_layer.get("excitation", {}) if isinstance(run_layer, Mapping) else {}
        scenario._attach_motion(motion, exc.get("recorded_file"), exc.get("recorded_sha256"))
    return scenario


def _state_space_matrices(system: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A, B, C, D of a continuous state-space model: a scipy.signal.StateSpace, a python-control
    StateSpace, or a tuple (A, B, C, D). A discrete-time system is refused: the simulator
    discretises the continuous model itself (exactly, at the control rate)."""
    if isinstance(system, tuple) and len(system) == 4:
        mats = system
    elif all(hasattr(system, k) for k in ("A", "B", "C", "D")):
        dt = getattr(system, "dt", None)
        # scipy: dt is None when continuous; python-control: 0 continuous, None unspecified, True or
        # > 0 discrete.
        if dt is not None and not (is_number(dt) and not is_bool(dt) and dt == 0):
            raise ScenarioError(
                "plant.ss_A",
                f"the system is discrete-time (dt = {dt!r}); give the continuous-time "
                "model (skyreach discretises it exactly at the control rate)",
            )
        mats = (system.A, system.B, system.C, system.D)
    else:
        raise TypeError(
            f"system: expected a continuous scipy.signal.StateSpace, a python-control StateSpace or a "
            f"tuple (A, B, C, D), got {describe(system)}"
        )
    out = []
    for k, m in zip("ABCD", mats, strict=True):
        try:
            a = np.asarray(m, dtype=float)
        except (TypeError, ValueError) as e:
            raise ScenarioError(
                f"plant.ss_{k}", f"expected a matrix of real numbers: {' '.join(str(e).split())}"
            ) from None
        if a.ndim != 2 and not (k == "D" and a.size == 0):
            raise ScenarioError(f"plant.ss_{k}", f"expected a 2-D matrix, got shape {a.shape}")
        if k != "D" and a.size == 0:
            raise ScenarioError(
                f"plant.ss_{k}",
                f"the system's {k} is empty (shape {a.shape}); a plant needs at "
                "least one state, one output pair and its inputs",
            )
        out.append(a if a.size else np.zeros((0, 0)))
    return out[0], out[1], out[2], out[3]


class Scenario(Mapping[str, Any]):
    """A resolved scenario: a nested mapping ``section -> key -> value`` holding every key.

    Read it like a dict (``scenario["plant"]["mass"]``, or ``scenario.get_key("plant.mass")``);
    derive a variant with :meth:`with_overrides`; build the bound configuration with
    :meth:`to_config`; record it with :meth:`to_json` (what a run stores) or :meth:`to_toml`.
    """

    def __init__(self, data: Mapping[str, Any], name: str = "custom", description: str = "") -> None:
        self._data: dict[str, Any] = copy.deepcopy(dict(data))
        #: Scenario name (built-in name, file stem, or the recorded name).
        self.name = name
        #: One-paragraph description from the scenario file ("" if none).
        self.description = description
        # The recorded base motion stored in the run this scenario was loaded from, and the
        # (recorded_file, recorded_sha256) it belongs to; see recorded_motion().
        self._motion: dict[str, np.ndarray] = {}
        self._motion_of: tuple[Any, Any] = (None, None)

    def _attach_motion(self, motion: Mapping[str, np.ndarray], recorded_file: Any, sha: Any) -> None:
        self._motion = dict(motion)
        self._motion_of = (recorded_file, sha.lower() if isinstance(sha, str) else sha)

    def _derived(self, layers: list[tuple[str, Mapping[str, Any]]]) -> Scenario:
        """A new scenario: these layers resolved, with this one's name, description and motion."""
        _, data = resolve(layers)
        out = Scenario(data, name=self.name, description=self.description)
        build.check_sizes(out._data)
        out._attach_motion(self._motion, *self._motion_of)
        return out

    def recorded_motion(self) -> dict[str, np.ndarray]:
        """The recorded base motion stored in the run this scenario was loaded from
        (``recorded_base_displacement`` [, ``recorded_base_velocity``]), if excitation.kind is
        "recorded" and neither recorded_file nor recorded_sha256 was changed since; else {}.
        A re-run uses it, so it reproduces the run even if the file has changed or is gone."""
        exc = self._data["excitation"]
        if (
            not self._motion
            or exc.get("kind") != "recorded"
            or (exc.get("recorded_file"), exc.get("recorded_sha256")) != self._motion_of
        ):
            return {}
        return dict(self._motion)

    # ---- mapping protocol ----
    def __getitem__(self, section: str) -> Any:
        return copy.deepcopy(self._data[section])

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"Scenario(name={self.name!r}, n_dof={self.n_dof}, n_actuators={self.n_actuators})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        return self._data == other._data

    __hash__ = None  # type: ignore[assignment]

    def get_key(self, dotted: str, default: Any = None) -> Any:
        """Value of ``section.key`` (``default`` if the key is absent)."""
        section, _, name = dotted.partition(".")
        return copy.deepcopy(self._data.get(section, {}).get(name, default))

    def to_dict(self) -> dict[str, Any]:
        """A deep copy of the resolved data (plain dicts, lists, numbers, strings)."""
        return copy.deepcopy(self._data)

    def with_overrides(self, overrides: Mapping[str, Any] | Iterable[str]) -> Scenario:
        """A new scenario: this one with ``overrides`` (as for :func:`load_scenario`) applied."""
        layer = absolute_paths(overrides_layer(overrides), Path.cwd())
        return self._derived([(f"scenario {self.name}", self._data), ("overrides", layer)])

    def with_plant(self, system: Any, B: Any = None) -> Scenario:
        """A new scenario: this one with its plant replaced by a continuous linear state-space
        model (``plant.ss_A`` ... ``plant.ss_D``), e.g. an identified model of your rig.

        ``system`` is a ``scipy.signal.StateSpace`` (continuous), a python-control ``StateSpace``
        (continuous), or a tuple ``(A, B, C, D)``. Its inputs are ``[u (r); x0 (n); x0' (n)]``:
        the actuator commands (V), the base displacement (m) and velocity (m/s); its outputs are
        ``[gap (n); velocity (n)]``: the relative displacement x - x0 the gap sensors see (m) and
        the absolute velocity the geophones see (m/s). Its state starts at 0, so the base should
        start at rest. ``B`` (n x r) is ``plant.B``, the actuator placement the controller assumes;
        ``None`` keeps this scenario's (default identity). M, C, K (or the SDOF keys) and the flexible
        modes are dropped and ``plant.friction`` is set to 0; the controller and every other key are
        kept. Raises :class:`ScenarioError` naming the key (``plant.ss_B`` for wrong input counts,
        ``plant.ss_C`` for wrong output counts, ``plant.ss_A`` for a discrete-time system)."""
        mats = _state_space_matrices(system)
        spec = BY_SECTION["plant"]
        plant = {
            k: v for k, v in self._data["plant"].items() if k not in (*SDOF_KEYS, *MATRIX_KEYS, *SS_KEYS, *MODE_KEYS)
        }
        plant.update({f"ss_{k}": spec[f"ss_{k}"].check(m) for k, m in zip("ABCD", mats, strict=True)})
        plant["friction"] = 0.0
        if B is not None:
            plant["B"] = spec["B"].check(B)
        return self._derived([(f"scenario {self.name}", {**self._data, "plant": plant})])

    # ---- sizes ----
    @property
    def n_dof(self) -> int:
        """Degrees of freedom n (1 for the SDOF keys, the size of plant.M, or half the outputs of
        a state-space plant: plant.ss_C has 2n rows)."""
        return build.n_dof(self._data)

    @property
    def n_actuators(self) -> int:
        """Actuators r: columns of plant.B (n if B is absent or a number or a diagonal; for a
        state-space plant without B, its inputs less the 2n of the base)."""
        return build.n_actuators(self._data)

    @property
    def n_params(self) -> int:
        """Parameters p the controller estimates (eq. 5), from the structures and friction_term."""
        return sum(build.param_blocks(self._data))

    @property
    def faults(self) -> list[dict[str, Any]]:
        """The injected faults (``[[faults]]``), a list of tables with the keys of
        :data:`FAULT_SCHEMA`, as given (a spike's duration and an entry's index may be absent: one
        sample, 0); [] for none."""
        faults: list[dict[str, Any]] = copy.deepcopy(self._data.get(FAULTS, []))
        return faults

    @property
    def is_state_space(self) -> bool:
        """True when the plant is an identified state-space model (plant.ss_A ... plant.ss_D)."""
        return build.is_state_space(self._data)

    # ---- the bound configuration ----
    def to_config(self) -> _core.SimulationConfig:
        """Builds the bound ``skyreach._core.SimulationConfig`` (scalars broadcast to every DOF,
        actuator or parameter). Value checks happen in C++ when the simulation is configured; call
        ``config.validate()`` to run them now."""
        return build.to_config(self._data)

    @classmethod
    def from_config(cls, config: _core.SimulationConfig, name: str = "custom") -> Scenario:
        """The scenario of a bound ``SimulationConfig``, with the plant as matrices (M, C, K) and
        its flexible modes, or as its state-space model (ss_A ... ss_D); ``from_config(c).to_config()``
        reproduces ``c`` field by field (an empty excitation direction, meaning all ones, is written
        as 1.0; so is an empty friction of a state-space plant, as 0.0)."""
        return load_scenario({"name": name, **build.from_config(config)})

    # ---- recording ----
    def to_json(self, indent: int | None = None) -> str:
        """The resolved scenario as JSON (what a run records as ``config``); ``load_scenario`` of a
        .json file, or :meth:`from_json`, gives it back exactly. Strict JSON: ±inf and nan, which
        JSON lacks, are written as the strings "inf", "-inf", "nan" (as in TOML)."""
        data: dict[str, Any] = {"name": self.name}
        if self.description:
            data["description"] = self.description
        data.update(self._data)
        return json.dumps(json_safe(data), indent=indent, allow_nan=False)

    @classmethod
    def from_json(cls, text: str, name: str | None = None) -> Scenario:
        """The scenario recorded by :meth:`to_json`, resolved again (so it is checked)."""
        scenario = load_scenario(parse_json(text, "<json>"))
        if name is not None:
            scenario.name = name
        return scenario

    def to_toml(self) -> str:
        """The resolved scenario as a TOML scenario file, every key written out."""
        return dumps_toml(self._data, self.name, self.description)
