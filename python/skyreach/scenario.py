"""Scenarios: every parameter of a simulation, as data.

A scenario is a nested dictionary of sections (``simulation``, ``plant``, ``sensors``,
``excitation``, ``controller``), written as a TOML file and resolved in three layers::

    built-in defaults (the paper-10hz scenario)  <-  scenario file  <-  overrides (--set)

Every key is checked: an unknown key is an error that names it and lists the valid keys of its
section, a value of the wrong type or size is an error that names the key. Range checks (a P that
is not positive definite, eq. (17) violated, ...) are left to the C++ core, which reports them as
``ValueError("<section>.<field>: <message>")``; only the SDOF convenience keys, which the core
never sees, are range-checked here.

:func:`load_scenario` returns a :class:`Scenario`; :meth:`Scenario.to_config` builds the bound
``skyreach._core.SimulationConfig`` from it.
"""

from __future__ import annotations

import copy
import difflib
import json
import math
import numbers
import os
import re
import sys
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from ._files import FileError, MissingFileError, read_npz, read_text

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

if TYPE_CHECKING:
    from . import _core

__all__ = [
    "DEFAULT_SCENARIO",
    "Key",
    "Scenario",
    "ScenarioError",
    "builtin_scenarios",
    "keys",
    "load_scenario",
    "parse_override",
]

#: The built-in scenario whose values are the defaults of every other scenario.
DEFAULT_SCENARIO = "paper-10hz"

SECTIONS = ("simulation", "plant", "sensors", "excitation", "controller")
TOP_LEVEL_KEYS = ("name", "description")

# The SDOF convenience description of the plant and the full-matrix one are exclusive.
_SDOF_KEYS = ("mass", "natural_frequency_hz", "damping_ratio")
_MATRIX_KEYS = ("M", "C", "K")


class ScenarioError(ValueError):
    """A scenario key or value is invalid. The message starts with the dotted key, as the C++
    core's errors do: ``"plant.mass: expected a number, got 'heavy' (str)"``."""

    def __init__(self, key: str, message: str, source: str | None = None) -> None:
        #: The dotted key ("plant.mass"), or "" when the error is not about one key.
        self.key = key
        #: What is wrong, without the key.
        self.detail = message
        #: Where the value came from: a file path, "--set", "overrides", or None.
        self.source = source
        text = f"{key}: {message}" if key else message
        if source:
            text += f" [in {source}]"
        super().__init__(text)


@dataclass(frozen=True)
class Key:
    """Schema of one scenario key.

    ``kind`` is one of ``float``, ``int``, ``seed``, ``bool``, ``choice``, ``path``, ``sha256`` (scalars) or
    ``dof``, ``act``, ``params`` (a number broadcast to every DOF / actuator / parameter, or a
    list), ``matrix`` (a number c meaning c*I, a 1-D list meaning a diagonal, or a 2-D list),
    ``plant_matrix`` (like ``matrix``; plant.M must be a list, to fix the DOF count) and ``gain``
    (controller.P: like ``matrix``, and a 1-D list may also hold one gain per block K, C, M, F).
    ``optional`` keys may be absent from a resolved scenario (their default is derived).
    """

    section: str
    name: str
    kind: str
    doc: str
    unit: str = ""
    choices: tuple[str, ...] = ()
    optional: bool = False

    @property
    def dotted(self) -> str:
        """``section.name``, as written in ``--set`` and in error messages."""
        return f"{self.section}.{self.name}"


def _k(section: str, name: str, kind: str, doc: str, unit: str = "", **kw: Any) -> Key:
    return Key(section, name, kind, doc, unit, **kw)


_FRICTION_MODELS = ("coulomb", "stribeck", "lugre")
_EXCITATION_KINDS = ("sine", "random", "none", "recorded")
_STRUCTURES = ("diagonal", "symmetric", "full")
_FAULT_OUTPUTS = ("zero", "hold_last")
_LAWS = ("model_reaching", "model_reference")
_PRECISIONS = ("double", "float")
_BASE_SENSORS = ("ideal", "band_limited")

#: The schema: every key a scenario may set, in the order they are documented and written.
SCHEMA: tuple[Key, ...] = (
    # [simulation]
    _k("simulation", "duration", "float", "simulated time", "s"),
    _k("simulation", "engage_at", "float", "time the adaptive controller is engaged (< 0 or > duration: never)", "s"),
    _k("simulation", "substeps", "int", "plant RK4 steps per control sample"),
    _k("simulation", "seed", "seed", "seed of the noise generators (std::mt19937_64)"),
    _k("simulation", "memory_limit_gb", "float",
       "memory the records of one run may take (0: half of this machine's physical memory)", "GB"),
    # [plant]  eq. (1): M x'' + C (x' - x0') + K (x - x0) + F phi(x' - x0') = B u
    _k("plant", "mass", "float", "SDOF mass (with B normalised: kg per N/V)", "kg", optional=True),
    _k("plant", "natural_frequency_hz", "float", "SDOF passive natural frequency sqrt(k/m)/(2 pi)", "Hz",
       optional=True),
    _k("plant", "damping_ratio", "float", "SDOF passive damping ratio c/(2 sqrt(k m))", "", optional=True),
    _k("plant", "M", "plant_matrix", "mass matrix, n x n SPD (instead of the SDOF keys)", "kg", optional=True),
    _k("plant", "C", "plant_matrix", "damping matrix, n x n symmetric PSD", "N s/m", optional=True),
    _k("plant", "K", "plant_matrix", "stiffness matrix, n x n symmetric PSD", "N/m", optional=True),
    _k("plant", "friction", "dof", "Coulomb friction level F_i per DOF", "N"),
    _k("plant", "friction_model", "choice", "friction law phi", choices=_FRICTION_MODELS),
    _k("plant", "static_friction_ratio", "float", "F_s / F_c (stribeck, lugre)"),
    _k("plant", "stribeck_velocity", "float", "Stribeck velocity v_s (stribeck, lugre)", "m/s"),
    _k("plant", "smoothing_velocity", "float", "tanh regularisation velocity (stribeck)", "m/s"),
    _k("plant", "bristle_stiffness", "float", "LuGre sigma0 per N of F", "1/m"),
    _k("plant", "bristle_damping", "float", "LuGre sigma1 per N of F", "s/m"),
    _k("plant", "B", "matrix", "actuator placement, n x r (default identity)", "N/V", optional=True),
    # [sensors]
    _k("sensors", "geophone_frequency_hz", "float", "natural frequency of the real geophone (eq. 15)", "Hz"),
    _k("sensors", "geophone_damping", "float", "damping ratio of the real geophone"),
    _k("sensors", "geophone_gain", "float", "geophone sensitivity before the ADC", "V/(m/s)"),
    _k("sensors", "gap_gain", "float", "gap sensor sensitivity before the ADC", "V/m"),
    _k("sensors", "geophone_noise_density", "float", "white geophone noise density", "(m/s)/sqrt(Hz)"),
    _k("sensors", "gap_noise_density", "float", "white gap sensor noise density", "m/sqrt(Hz)"),
    _k("sensors", "anti_aliasing", "bool", "2nd-order anti-aliasing filters on both sensors"),
    _k("sensors", "anti_aliasing_hz", "float", "anti-aliasing corner", "Hz"),
    _k("sensors", "anti_aliasing_damping", "float", "anti-aliasing damping ratio"),
    _k("sensors", "quantise", "bool", "quantise at the ADC and DAC"),
    _k("sensors", "adc_bits", "int", "ADC resolution", "bit"),
    _k("sensors", "adc_range", "float", "ADC range (+/-)", "V"),
    _k("sensors", "dac_bits", "int", "DAC resolution", "bit"),
    _k("sensors", "dac_range", "float", "DAC range (+/-)", "V"),
    _k("sensors", "delay_samples", "int", "control samples between measuring and applying u", "samples"),
    _k("sensors", "base_sensor", "choice",
       "base velocity sensor, read by the model-reference law only: ideal, or valid only below its bandwidth",
       choices=_BASE_SENSORS),
    _k("sensors", "base_sensor_bandwidth_hz", "float", "band_limited base sensor: low-pass corner", "Hz"),
    _k("sensors", "base_sensor_damping", "float", "band_limited base sensor: low-pass damping ratio"),
    _k("sensors", "base_sensor_gain", "float", "band_limited base sensor sensitivity before the ADC", "V/(m/s)"),
    _k("sensors", "base_sensor_noise_density", "float", "band_limited base sensor white noise density",
       "(m/s)/sqrt(Hz)"),
    # [excitation]  base motion x0(t)
    _k("excitation", "kind", "choice", "base motion", choices=_EXCITATION_KINDS),
    _k("excitation", "frequency_hz", "float", "sine frequency", "Hz"),
    _k("excitation", "amplitude", "float", "sine displacement amplitude", "m"),
    _k("excitation", "phase", "float", "sine phase", "rad"),
    _k("excitation", "random_rms", "float", "band-limited random displacement RMS", "m"),
    _k("excitation", "band_low_hz", "float", "random band, lower edge", "Hz"),
    _k("excitation", "band_high_hz", "float", "random band, upper edge", "Hz"),
    _k("excitation", "ambient_rms", "float", "broadband ambient displacement RMS, added to any kind", "m"),
    _k("excitation", "ambient_low_hz", "float", "ambient band, lower edge", "Hz"),
    _k("excitation", "ambient_high_hz", "float", "ambient band, upper edge", "Hz"),
    _k("excitation", "direction", "dof", "weight of the base motion per DOF"),
    _k("excitation", "recorded_file", "path",
       "kind = recorded: .npz with base_displacement (samples x n) [and base_velocity], or a text table "
       "(one column per DOF); relative paths are relative to the scenario file", optional=True),
    _k("excitation", "recorded_sha256", "sha256",
       "SHA-256 of recorded_file's content, recorded by a run; a re-run refuses a file whose content differs "
       "(setting recorded_file again clears it)", optional=True),
    # [controller]  the model-reaching adaptive controller (or the model-reference baseline)
    _k("controller", "law", "choice",
       "model_reaching (the paper's) or model_reference (refs [14]-[16]: tracks a reference model driven by "
       "the base sensor)", choices=_LAWS),
    _k("controller", "precision", "choice", "the controller's arithmetic", choices=_PRECISIONS),
    _k("controller", "sample_rate_hz", "float", "control rate", "Hz"),
    _k("controller", "target_frequency_hz", "dof", "skyhook target natural frequency (eq. 2)", "Hz"),
    _k("controller", "target_damping", "dof", "skyhook target damping ratio"),
    _k("controller", "tracking_bandwidth_hz", "dof",
       "model_reference law: Lambda / (2 pi) of its error s = e' + Lambda e", "Hz"),
    _k("controller", "kd", "matrix", "k_d of eq. (10), n x n SPD", "V s/m"),
    _k("controller", "P", "gain",
       "adaptation gain of eq. (12): a number (c I), a diagonal (p entries, or one gain per block K, C, M, F), "
       "or p x p"),
    _k("controller", "initial_estimates", "params", "a-hat(0), in the order of eq. (18)"),
    _k("controller", "adaptation", "bool",
       "adapt a-hat by eq. (12); false: a-hat stays at initial_estimates (a fixed-gain controller)"),
    _k("controller", "geophone_correction", "bool", "correct the geophone to corrected_frequency_hz (section III)"),
    _k("controller", "geophone_frequency_hz", "dof", "raw geophone corner the correction network assumes", "Hz"),
    _k("controller", "geophone_damping", "dof", "raw geophone damping the correction network assumes"),
    _k("controller", "corrected_frequency_hz", "dof", "corner after the correction network", "Hz"),
    _k("controller", "corrected_damping", "dof", "damping after the correction network"),
    _k("controller", "allow_unstable_geophone", "bool", "accept a geophone/target pair violating eq. (17)"),
    _k("controller", "relative_velocity_pole_hz", "float", "pole of the s/(1 + tau s) relative-velocity estimator",
       "Hz"),
    _k("controller", "stiffness_structure", "choice", "parameterisation of K-hat", choices=_STRUCTURES),
    _k("controller", "damping_structure", "choice", "parameterisation of C-hat", choices=_STRUCTURES),
    _k("controller", "mass_structure", "choice", "parameterisation of M-hat", choices=_STRUCTURES),
    _k("controller", "friction_term", "bool", "carry the friction term F sgn(d') (Fig. 5 vs Fig. 6)"),
    _k("controller", "B", "matrix", "actuator placement the controller assumes (default: plant.B)", "N/V",
       optional=True),
    _k("controller", "output_min", "act", "actuator range, lower end (-inf: no clamp)", "V"),
    _k("controller", "output_max", "act", "actuator range, upper end (inf: no clamp)", "V"),
    _k("controller", "fault_output", "choice", "output while a sample is faulted", choices=_FAULT_OUTPUTS),
    _k("controller", "freeze_adaptation_when_saturated", "bool", "hold a-hat while the output is clamped"),
    _k("controller", "reseat_after_fault", "bool", "re-seat the manifold (sigma = 0) after a faulted sample"),
    _k("controller", "max_relative_displacement", "dof",
       "plausible gap-sensor range: a larger |sample| is an input fault, like NaN (default 1 m)", "m", optional=True),
    _k("controller", "max_geophone_velocity", "dof",
       "plausible geophone range: a larger |sample| is an input fault, like NaN (default 10 m/s)", "m/s",
       optional=True),
    _k("controller", "max_base_velocity", "dof",
       "model_reference law: plausible base-sensor range, beyond it an input fault (default 10 m/s)", "m/s",
       optional=True),
)

# [excitation] keys only Python reads (the C++ core gets the arrays of the file).
_RECORDED_FILE_KEYS = ("recorded_file", "recorded_sha256")

# Optional per-DOF input ranges; absent, the bound stays empty: the core's default on every DOF.
_RANGE_KEYS = ("max_relative_displacement", "max_geophone_velocity", "max_base_velocity")

# [controller] keys that the C++ core keeps in SimulationConfig rather than ControllerConfig.
_SIMULATION_LEVEL_CONTROLLER_KEYS = ("law", "precision")

_BY_SECTION: dict[str, dict[str, Key]] = {s: {} for s in SECTIONS}
for _key in SCHEMA:
    _BY_SECTION[_key.section][_key.name] = _key
del _key


def keys(section: str | None = None) -> list[Key]:
    """The schema: every key a scenario may set (of one section, if given)."""
    if section is None:
        return list(SCHEMA)
    if section not in _BY_SECTION:
        raise ScenarioError(section, f"unknown section; valid sections are {', '.join(SECTIONS)}")
    return list(_BY_SECTION[section].values())


# --------------------------------------------------------------------------- value checking

Value = Union[bool, int, float, str, list[Any]]


def _describe(v: object) -> str:
    text = repr(v)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({type(v).__name__})"


def _is_number(v: object) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and not _is_bool(v)


def _is_bool(v: object) -> bool:
    return isinstance(v, bool) or type(v).__name__ == "bool_"  # numpy.bool_


def _to_plain(v: object) -> object:
    """numpy arrays and scalars (from the Python API) to plain lists and numbers."""
    if hasattr(v, "tolist") and hasattr(v, "dtype"):
        return v.tolist()
    if isinstance(v, tuple):
        return [_to_plain(x) for x in v]
    if isinstance(v, list):
        return [_to_plain(x) for x in v]
    return v


def _number(key: str, v: object, what: str = "a number") -> float:
    if not _is_number(v):
        raise ScenarioError(key, f"expected {what}, got {_describe(v)}")
    return float(v)  # type: ignore[arg-type]


def _array(key: str, v: object, max_dim: int) -> float | list[Any]:
    """A number, a list of numbers or (max_dim 2) a rectangular list of lists, as floats."""
    what = "a number or a list of numbers" if max_dim == 1 else "a number, a list or a list of lists of numbers"
    if _is_number(v):
        return float(v)  # type: ignore[arg-type]
    if not isinstance(v, list) or not v:
        raise ScenarioError(key, f"expected {what}, got {_describe(v)}")
    if all(_is_number(x) for x in v):
        return [float(x) for x in v]
    if max_dim >= 2 and all(isinstance(row, list) for row in v):
        width = len(v[0])
        out: list[list[float]] = []
        for i, row in enumerate(v):
            if len(row) != width or not row:
                raise ScenarioError(key, f"rows must have equal, non-zero length; row 0 has {width} entries, "
                                         f"row {i} has {len(row)}")
            if not all(_is_number(x) for x in row):
                raise ScenarioError(key, f"row {i}: expected numbers, got {_describe(row)}")
            out.append([float(x) for x in row])
        return out
    raise ScenarioError(key, f"expected {what}, got {_describe(v)}")


_INT_MIN, _INT_MAX = -(2**31), 2**31 - 1
_SHA256 = re.compile(r"[0-9a-fA-F]{64}\Z")


def _check_value(spec: Key, v: object) -> Value:
    key = spec.dotted
    v = _to_plain(v)
    kind = spec.kind
    if kind == "float":
        return _number(key, v)
    if kind in ("int", "seed"):
        if _is_bool(v) or not isinstance(v, numbers.Integral):
            raise ScenarioError(key, f"expected an integer, got {_describe(v)}")
        iv = int(v)
        if kind == "seed" and not 0 <= iv < 2**64:
            raise ScenarioError(key, f"expected an integer in [0, 2^64), got {iv}")
        if kind == "int" and not _INT_MIN <= iv <= _INT_MAX:  # the C++ field is an int
            raise ScenarioError(key, f"expected an integer in [{_INT_MIN}, {_INT_MAX}], got {iv}")
        return iv
    if kind == "bool":
        if not _is_bool(v):
            raise ScenarioError(key, f"expected true or false, got {_describe(v)}")
        return bool(v)
    if kind == "choice":
        if not isinstance(v, str) or v.lower() not in spec.choices:
            raise ScenarioError(key, f"expected one of {', '.join(repr(c) for c in spec.choices)}, got {_describe(v)}")
        return v.lower()
    if kind == "path":
        if not isinstance(v, str):
            raise ScenarioError(key, f"expected a file path (string), got {_describe(v)}")
        if not v.strip():
            raise ScenarioError(key, "empty file path; give the path of a file")
        return v
    if kind == "sha256":
        if not isinstance(v, str) or not _SHA256.match(v):
            raise ScenarioError(key, f"expected 64 hexadecimal digits (a SHA-256), got {_describe(v)}")
        return v.lower()
    if kind in ("dof", "act", "params"):
        return _array(key, v, 1)
    if kind in ("matrix", "plant_matrix", "gain"):
        return _array(key, v, 2)
    raise AssertionError(f"unknown kind {kind}")  # pragma: no cover


def _check_layer(layer: Mapping[str, Any], source: str) -> dict[str, Any]:
    """Validates the keys and types of one layer; returns it with canonical values."""
    if not isinstance(layer, Mapping):
        raise ScenarioError("", f"a scenario must be a table of sections, got {_describe(layer)}", source)
    out: dict[str, Any] = {}
    for section, table in layer.items():
        if section in TOP_LEVEL_KEYS:
            if not isinstance(table, str):
                raise ScenarioError(section, f"expected a string, got {_describe(table)}", source)
            out[section] = table
            continue
        if section not in _BY_SECTION:
            raise ScenarioError(section, _unknown(section, list(SECTIONS) + list(TOP_LEVEL_KEYS),
                                                  "sections and top-level keys", "section"), source)
        if not isinstance(table, Mapping):
            raise ScenarioError(section, f"expected a table of keys ([{section}]), got {_describe(table)}", source)
        specs = _BY_SECTION[section]
        checked: dict[str, Value] = {}
        for name, value in table.items():
            if name not in specs:
                raise ScenarioError(f"{section}.{name}", _unknown(name, list(specs), f"keys of [{section}]",
                                                                  prefix=f"{section}."), source)
            try:
                checked[name] = _check_value(specs[name], value)
            except ScenarioError as e:
                raise ScenarioError(e.key, e.detail, source) from None
        out[section] = checked
    return out


def _unknown(name: str, valid: list[str], what: str, noun: str = "key", prefix: str = "") -> str:
    close = difflib.get_close_matches(name, valid, n=1, cutoff=0.6)
    hint = f" (did you mean '{prefix}{close[0]}'?)" if close else ""
    return f"unknown {noun}{hint}; valid {what} are: {', '.join(valid)}"


# --------------------------------------------------------------------------- overrides

_BARE_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*\Z")


def parse_override(text: str) -> tuple[str, Value]:
    """Parses one ``--set`` override ``section.key=value``.

    The value is a TOML literal (``2.0``, ``true``, ``[1e13, 1e9, 3e7, 1e2]``, ``"random"``,
    ``[[1, 0], [0, 1]]``); a bare word that is not one (``random``) is taken as a string, and so is
    the whole unquoted value of a file-path key (``excitation.recorded_file=data/rec.txt``).
    """
    if not isinstance(text, str):
        raise TypeError(f"overrides: expected 'section.key=value' strings, got {_describe(text)}")
    key, sep, raw = text.partition("=")
    key = key.strip()
    raw = raw.strip()
    if not sep or not key:
        raise ScenarioError("", f"override {text!r} must look like section.key=value", "--set")
    if key.count(".") != 1 or not all(key.split(".")):
        raise ScenarioError(key, "expected section.key (e.g. plant.mass), with one of the sections "
                                 f"{', '.join(SECTIONS)}", "--set")
    if not raw:
        raise ScenarioError(key, "missing value after '='", "--set")
    section, _, name = key.partition(".")
    spec = _BY_SECTION.get(section, {}).get(name)
    if spec is not None and spec.kind in ("path", "sha256") and raw[0] not in "\"'":
        return key, raw  # a path as typed: dots, slashes and spaces need no quotes
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except RecursionError:
        raise ScenarioError(key, "value nested too deeply", "--set") from None
    except tomllib.TOMLDecodeError:
        if not _BARE_WORD.match(raw):
            raise ScenarioError(key, f"cannot parse {raw!r} as a TOML value (a number, true/false, "
                                     "[list], or a string: quote text that is not one word, e.g. "
                                     f"{key}='\"...\"')", "--set") from None
        value = raw
    return key, value


def _overrides_layer(overrides: Mapping[str, Any] | Iterable[str] | None, source: str = "overrides") -> dict[str, Any]:
    """Overrides as a nested layer. A mapping maps dotted keys (or section names) to values; an
    iterable of strings holds ``section.key=value`` texts as given to ``--set``."""
    layer: dict[str, Any] = {}
    if overrides is None:
        return layer
    if isinstance(overrides, str):
        overrides = [overrides]
    if isinstance(overrides, Mapping):
        items = list(overrides.items())
    elif isinstance(overrides, Iterable):
        items = []
        for t in overrides:
            if not isinstance(t, str):
                raise TypeError(f"overrides: expected a mapping {{'section.key': value}} or 'section.key=value' "
                                f"strings, got an item {_describe(t)}")
            items.append(parse_override(t))
    else:
        raise TypeError(f"overrides: expected a mapping {{'section.key': value}} or 'section.key=value' strings, "
                        f"got {_describe(overrides)}")
    for key, value in items:
        if not isinstance(key, str):
            raise ScenarioError(str(key), "override keys must be strings like 'plant.mass'", source)
        if "." not in key:
            if key in TOP_LEVEL_KEYS:
                layer[key] = value
                continue
            if isinstance(value, Mapping) and key in _BY_SECTION:
                layer.setdefault(key, {}).update(value)
                continue
            raise ScenarioError(key, "expected section.key (e.g. plant.mass)", source)
        section, _, name = key.partition(".")
        if section not in _BY_SECTION:
            raise ScenarioError(key, _unknown(section, list(SECTIONS), "sections", "section"), source)
        layer.setdefault(section, {})[name] = value
    return layer


# --------------------------------------------------------------------------- sources

def _builtin_dir() -> Any:
    return resources.files(__package__ or "skyreach").joinpath("scenarios")


def builtin_scenarios() -> dict[str, str]:
    """Built-in scenario names and their one-line descriptions."""
    out: dict[str, str] = {}
    for entry in sorted(_builtin_dir().iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            name = entry.name[: -len(".toml")]
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            out[name] = str(data.get("description", "")).strip().splitlines()[0] if data.get("description") else ""
    return out


def _read_builtin(name: str) -> dict[str, Any]:
    entry = _builtin_dir().joinpath(f"{name}.toml")
    return tomllib.loads(entry.read_text(encoding="utf-8"))


class ScenarioFileError(FileError, ScenarioError):
    """A scenario file that is not valid TOML/JSON, or a run whose recorded configuration is not."""

    def __init__(self, path: str | os.PathLike[str], detail: str) -> None:
        FileError.__init__(self, path, detail)
        self.source = str(path)


#: Arrays of a run holding the recorded base motion it was given (excitation.kind = "recorded"),
#: so that re-running the run needs neither the file nor its old content.
RECORDED_ARRAYS = ("recorded_base_displacement", "recorded_base_velocity")

# Scenario kinds whose values are numbers (JSON has no inf/nan: they are written as strings).
_NUMERIC_KINDS = ("float", "dof", "act", "params", "matrix", "plant_matrix", "gain")
_NONFINITE = {"inf": math.inf, "+inf": math.inf, "-inf": -math.inf, "nan": math.nan}


def _json_safe(v: Any) -> Any:
    """±inf and nan as the strings "inf", "-inf", "nan" (the TOML literals), so the JSON is valid."""
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else "inf" if v > 0 else "-inf"
    if isinstance(v, list):
        return [_json_safe(x) for x in v]
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    return v


def _from_json_numbers(data: Any) -> Any:
    """Undoes :func:`_json_safe` for the keys whose values are numbers (and only those: a string
    key such as a path may be "inf")."""
    if not isinstance(data, Mapping):
        return data

    def back(v: Any) -> Any:
        if isinstance(v, str) and v.strip().lower() in _NONFINITE:
            return _NONFINITE[v.strip().lower()]
        if isinstance(v, list):
            return [back(x) for x in v]
        return v

    out = dict(data)
    for section, table in data.items():
        specs = _BY_SECTION.get(section)
        if specs is None or not isinstance(table, Mapping):
            continue
        out[section] = {k: back(v) if k in specs and specs[k].kind in _NUMERIC_KINDS else v
                        for k, v in table.items()}
    return out


def _parse_json(text: str, path: str | os.PathLike[str], what: str = "invalid JSON") -> Any:
    try:
        return _from_json_numbers(json.loads(text))
    except json.JSONDecodeError as e:
        raise ScenarioFileError(path, f"{what}: {e}") from None
    except RecursionError:
        raise ScenarioFileError(path, f"{what}: nested too deeply") from None


def _string_array(arrays: Mapping[str, np.ndarray], name: str, path: Path) -> str:
    a = arrays[name]
    if a.dtype.kind != "U" or a.ndim != 0:
        raise FileError(path, f"array {name!r} has dtype {a.dtype} and shape {a.shape}; expected a 0-d string "
                              "(is it a skyreach run?)")
    return str(a[()])


def _read_file(path: Path) -> tuple[dict[str, Any], str | None, dict[str, np.ndarray]]:
    """Reads a scenario file: .toml, .json (a recorded configuration) or .npz (a run: its ``config``).
    Returns the data, for a run its scenario name, and the recorded base motion it stores."""
    suffix = path.suffix.lower()
    if suffix == ".npz":
        arrays = read_npz(path)
        if "config" not in arrays:
            raise FileError(path, "has no 'config' array: not a skyreach run (a .npz scenario is a run written "
                                  "by 'skyreach simulate --out')")
        data = _parse_json(_string_array(arrays, "config", path), path, "array 'config' is not valid JSON")
        name = _string_array(arrays, "scenario", path) if "scenario" in arrays else None
        motion = {k: arrays[k] for k in RECORDED_ARRAYS if k in arrays}
        return data, name, motion
    if suffix == ".json":
        return _parse_json(read_text(path, what="a JSON configuration"), path), None, {}
    text = read_text(path, what="a TOML scenario file")
    try:
        return tomllib.loads(text), None, {}
    except tomllib.TOMLDecodeError as e:
        raise ScenarioFileError(path, f"invalid TOML: {e}") from None
    except RecursionError:
        raise ScenarioFileError(path, "invalid TOML: nested too deeply") from None


# --------------------------------------------------------------------------- resolution

_defaults_cache: dict[str, Any] | None = None


def _defaults() -> dict[str, Any]:
    """The built-in defaults: the paper-10hz scenario, which must set every non-optional key."""
    global _defaults_cache
    if _defaults_cache is None:
        layer = _check_layer(_read_builtin(DEFAULT_SCENARIO), f"built-in {DEFAULT_SCENARIO}")
        for spec in SCHEMA:
            if not spec.optional and spec.name not in layer.get(spec.section, {}):
                raise AssertionError(f"built-in {DEFAULT_SCENARIO} must set {spec.dotted}")  # pragma: no cover
        layer.pop("name", None)
        layer.pop("description", None)
        _defaults_cache = layer
    return copy.deepcopy(_defaults_cache)


def _resolve(layers: list[tuple[str, Mapping[str, Any]]]) -> tuple[dict[str, str], dict[str, Any]]:
    """Applies the layers over the defaults. Returns the top-level keys (name, description) and
    the sections, each with its keys in schema order."""
    merged = _defaults()
    top: dict[str, str] = {}
    plant_form = "sdof"
    form_source: str | None = None  # the layer that chose the plant form explicitly
    for source, raw in layers:
        layer = _check_layer(raw, source)
        for key in TOP_LEVEL_KEYS:
            if key in layer:
                top[key] = layer.pop(key)
        plant = layer.get("plant", {})
        sdof = [k for k in _SDOF_KEYS if k in plant]
        mats = [k for k in _MATRIX_KEYS if k in plant]
        if sdof and mats:
            raise ScenarioError(f"plant.{mats[0]}", f"conflicts with plant.{sdof[0]}: describe the plant either by "
                                f"the SDOF keys ({', '.join(_SDOF_KEYS)}) or by the matrices M, C, K", source)
        if mats and plant_form == "sdof":
            if form_source is not None:
                raise ScenarioError(f"plant.{mats[0]}", f"{form_source} describes the plant by the SDOF keys "
                                    f"({', '.join(_SDOF_KEYS)}); override those, or give M, C, K in one place",
                                    source)
            for k in _SDOF_KEYS:
                merged["plant"].pop(k, None)
            plant_form, form_source = "matrix", source
        elif sdof:
            if plant_form == "matrix":
                raise ScenarioError(f"plant.{sdof[0]}", f"{form_source} describes the plant by the matrices "
                                    "M, C, K; override those instead of the SDOF keys", source)
            form_source = source
        exc = layer.get("excitation", {})
        if "recorded_file" in exc and "recorded_sha256" not in exc:
            merged["excitation"].pop("recorded_sha256", None)  # a file named anew: its content is taken as it is
        for section, table in layer.items():
            merged.setdefault(section, {}).update(table)
    if plant_form == "matrix":
        for k in _MATRIX_KEYS:
            if k not in merged["plant"]:
                raise ScenarioError(f"plant.{k}", "missing: a plant given by matrices needs M, C and K",
                                    form_source)
        if not isinstance(merged["plant"]["M"], list):
            raise ScenarioError("plant.M", "must be a list (the diagonal) or a list of lists, to fix the DOF count",
                                form_source)
    # Key order of the schema, so written configurations read the same every time.
    sections = {s: {k: merged[s][k] for k in _BY_SECTION[s] if k in merged[s]} for s in SECTIONS}
    return top, sections


def _absolute_paths(layer: Mapping[str, Any], base: Path) -> Mapping[str, Any]:
    """The layer with excitation.recorded_file made absolute (relative to ``base``: the scenario
    file's folder, or the working directory for overrides), so a recorded configuration still
    finds it from elsewhere."""
    exc = layer.get("excitation") if isinstance(layer, Mapping) else None
    if not isinstance(exc, Mapping) or not isinstance(exc.get("recorded_file"), str) or \
            not exc["recorded_file"].strip():  # an empty path is refused by the key check, not made "."
        return layer
    out = dict(layer)
    out["excitation"] = {**exc, "recorded_file": str((base / exc["recorded_file"]).resolve())}
    return out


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
    path: Path | None = None
    motion: dict[str, np.ndarray] = {}
    run_layer: Mapping[str, Any] = {}
    if name_or_path is None:
        name_or_path = DEFAULT_SCENARIO
    if not isinstance(name_or_path, (str, os.PathLike, Mapping)):
        raise TypeError(f"name_or_path: expected a built-in scenario name, a path or a mapping of sections, got "
                        f"{_describe(name_or_path)}")
    if overrides is not None and not isinstance(overrides, (str, Mapping, Iterable)):
        raise TypeError(f"overrides: expected a mapping {{'section.key': value}} or 'section.key=value' strings, "
                        f"got {_describe(overrides)}")
    if isinstance(name_or_path, Mapping):
        name = str(name_or_path.get("name", "custom"))
        layers.append(("<mapping>", _absolute_paths(name_or_path, Path.cwd())))
    else:
        text = os.fspath(name_or_path)
        if not isinstance(text, str):
            raise TypeError(f"name_or_path: expected a str path, got {_describe(text)}")
        builtins = builtin_scenarios()
        looks_like_path = isinstance(name_or_path, Path) or "/" in text or "\\" in text or \
            Path(text).suffix.lower() in (".toml", ".json", ".npz")
        if not looks_like_path and text in builtins:
            name = text
            builtin = _read_builtin(text)
            if text == DEFAULT_SCENARIO:  # the defaults already are paper-10hz
                builtin = {k: v for k, v in builtin.items() if k in TOP_LEVEL_KEYS}
            layers.append((f"built-in {text}", builtin))
        else:
            path = Path(text)
            if not path.exists():
                if looks_like_path:
                    raise MissingFileError(path, "scenario file not found")
                raise ScenarioError("", f"unknown scenario {text!r}; built-in scenarios are "
                                        f"{', '.join(builtins)} (or give a path to a .toml file)")
            data, run_name, motion = _read_file(path)
            name = run_name or path.stem
            run_layer = _absolute_paths(data, path.parent)
            layers.append((str(path), run_layer))
    if overrides is not None:
        source = "overrides" if isinstance(overrides, Mapping) else "--set"
        layers.append((source, _absolute_paths(_overrides_layer(overrides, source), Path.cwd())))
    top, sections = _resolve(layers)
    scenario = Scenario(sections, name=top.get("name", name), description=top.get("description", ""))
    scenario._check_sizes()
    if motion:
        exc = run_layer.get("excitation", {}) if isinstance(run_layer, Mapping) else {}
        scenario._attach_motion(motion, exc.get("recorded_file"), exc.get("recorded_sha256"))
    return scenario


# --------------------------------------------------------------------------- the scenario

def _block_size(n: int, structure: str) -> int:
    return n if structure == "diagonal" else n * (n + 1) // 2 if structure == "symmetric" else n * n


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

    def recorded_motion(self) -> dict[str, np.ndarray]:
        """The recorded base motion stored in the run this scenario was loaded from
        (``recorded_base_displacement`` [, ``recorded_base_velocity``]), if excitation.kind is
        "recorded" and neither recorded_file nor recorded_sha256 was changed since; else {}.
        A re-run uses it, so it reproduces the run even if the file has changed or is gone."""
        exc = self._data["excitation"]
        if not self._motion or exc.get("kind") != "recorded" or \
                (exc.get("recorded_file"), exc.get("recorded_sha256")) != self._motion_of:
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
        layer = _absolute_paths(_overrides_layer(overrides), Path.cwd())
        _, data = _resolve([(f"scenario {self.name}", self._data), ("overrides", layer)])
        out = Scenario(data, name=self.name, description=self.description)
        out._check_sizes()
        out._attach_motion(self._motion, *self._motion_of)
        return out

    # ---- sizes ----
    @property
    def n_dof(self) -> int:
        """Degrees of freedom n (1 for the SDOF keys, else the size of plant.M)."""
        M = self._data["plant"].get("M")
        return 1 if M is None else len(M)

    @property
    def n_actuators(self) -> int:
        """Actuators r: columns of plant.B (n if B is absent or a number or a diagonal)."""
        B = self._data["plant"].get("B")
        return len(B[0]) if isinstance(B, list) and isinstance(B[0], list) else self.n_dof

    @property
    def n_params(self) -> int:
        """Parameters p the controller estimates (eq. 5), from the structures and friction_term."""
        c, n = self._data["controller"], self.n_dof
        return (_block_size(n, c["stiffness_structure"]) + _block_size(n, c["damping_structure"]) +
                _block_size(n, c["mass_structure"]) + (n if c["friction_term"] else 0))

    # ---- broadcasting (shapes only; the values are checked in C++) ----
    def _vector(self, dotted: str, size: int, what: str) -> list[float]:
        v = self.get_key(dotted)
        if isinstance(v, float):
            return [v] * size
        if len(v) != size:
            raise ScenarioError(dotted, f"expected a number or a list of {size} ({what}), got a list of {len(v)}")
        return list(v)

    def _matrix(self, dotted: str, rows: int, cols: int, what: str) -> list[list[float]]:
        v = self.get_key(dotted)
        if isinstance(v, float) or (isinstance(v, list) and not isinstance(v[0], list)):
            if rows != cols:
                raise ScenarioError(dotted, f"expected a {rows} x {cols} list of lists ({what})")
            diag = [v] * rows if isinstance(v, float) else v
            if len(diag) != rows:
                raise ScenarioError(dotted, f"expected a number, a diagonal of {rows} or a {rows} x {cols} list of "
                                            f"lists ({what}); got a list of {len(diag)}")
            return [[diag[i] if i == j else 0.0 for j in range(cols)] for i in range(rows)]
        if len(v) != rows or len(v[0]) != cols:
            raise ScenarioError(dotted, f"expected {rows} x {cols} ({what}), got {len(v)} x {len(v[0])}")
        return [list(row) for row in v]

    def _gain(self) -> list[float] | list[list[float]]:
        """controller.P as a p-vector (diagonal) or p x p."""
        c, n, p = self._data["controller"], self.n_dof, self.n_params
        P = c["P"]
        if isinstance(P, float):
            return [P] * p
        if isinstance(P[0], list):
            return self._matrix("controller.P", p, p, f"p = {p} parameters")
        if len(P) == p:
            return list(P)
        blocks = [_block_size(n, c["stiffness_structure"]), _block_size(n, c["damping_structure"]),
                  _block_size(n, c["mass_structure"])] + ([n] if c["friction_term"] else [])
        if len(P) == 4 or len(P) == len(blocks):  # one gain per block K, C, M, F (F ignored without friction)
            out: list[float] = []
            for gain, size in zip(P, blocks):
                out += [gain] * size
            return out
        raise ScenarioError("controller.P", f"expected a number, {p} diagonal entries, one gain per block "
                            f"K, C, M, F ({len(blocks)}), or a {p} x {p} list of lists; got a list of {len(P)}")

    def _check_sizes(self) -> None:
        """Checks every per-DOF / per-actuator / per-parameter size, and the SDOF keys (which only
        exist here: the C++ core sees the matrices they give)."""
        plant = self._data["plant"]
        if "mass" in plant:
            for key, low, strict in (("mass", 0.0, True), ("natural_frequency_hz", 0.0, False),
                                     ("damping_ratio", 0.0, False)):
                v = plant[key]
                if not math.isfinite(v) or v < low or (strict and v == low):
                    raise ScenarioError(f"plant.{key}", f"must be a finite number {'>' if strict else '>='} 0, "
                                                        f"got {v!r}")
        self._arrays()

    def _arrays(self) -> dict[str, Any]:
        d, n, r, p = self._data, self.n_dof, self.n_actuators, self.n_params
        plant = d["plant"]
        out: dict[str, Any] = {}
        if "M" in plant:
            for k in _MATRIX_KEYS:
                out[f"plant.{k}"] = self._matrix(f"plant.{k}", n, n, f"n = {n} DOF, from plant.M")
        B = plant.get("B")
        out["plant.B"] = self._matrix("plant.B", n, r, f"n = {n} DOF x r = {r} actuators") if B is not None else \
            [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
        out["plant.friction"] = self._vector("plant.friction", n, "one per DOF")
        out["excitation.direction"] = self._vector("excitation.direction", n, "one per DOF")
        for k in ("target_frequency_hz", "target_damping", "tracking_bandwidth_hz", "geophone_frequency_hz",
                  "geophone_damping", "corrected_frequency_hz", "corrected_damping"):
            out[f"controller.{k}"] = self._vector(f"controller.{k}", n, "one per DOF")
        out["controller.kd"] = self._matrix("controller.kd", n, n, f"n = {n} DOF")
        cB = d["controller"].get("B")
        out["controller.B"] = out["plant.B"] if cB is None else \
            self._matrix("controller.B", n, r, f"n = {n} DOF x r = {r} actuators")
        out["controller.P"] = self._gain()
        out["controller.initial_estimates"] = self._vector("controller.initial_estimates", p,
                                                           f"one per parameter, p = {p}")
        out["controller.output_min"] = self._vector("controller.output_min", r, f"one per actuator, r = {r}")
        out["controller.output_max"] = self._vector("controller.output_max", r, f"one per actuator, r = {r}")
        return out

    # ---- the bound configuration ----
    def to_config(self) -> _core.SimulationConfig:
        """Builds the bound ``skyreach._core.SimulationConfig`` (scalars broadcast to every DOF,
        actuator or parameter). Value checks happen in C++ when the simulation is configured; call
        ``config.validate()`` to run them now."""
        from . import _core

        d = self._data
        a = self._arrays()
        plant_d, sens_d, exc_d, ctl_d, sim_d = d["plant"], d["sensors"], d["excitation"], d["controller"], \
            d["simulation"]

        def put(obj: Any, name: str, value: Any, dotted: str) -> None:
            # Every value passes through here, so no pybind11 TypeError ("incompatible function
            # arguments ... <object at 0x...>") reaches the user: the error names the key.
            try:
                setattr(obj, name, value)
            except TypeError:
                raise ScenarioError(dotted, f"cannot be given to the simulator as {_describe(value)}") from None
            except ValueError as e:
                raise ScenarioError(dotted, str(e).split(": ", 1)[-1]) from None

        def setattrs(obj: Any, section: str, values: Mapping[str, Any], names: Iterable[str]) -> None:
            for name in names:
                put(obj, name, values[name], f"{section}.{name}")

        def arrays(obj: Any, section: str, names: Iterable[str]) -> None:
            for name in names:
                put(obj, name, np.array(a[f"{section}.{name}"], dtype=float), f"{section}.{name}")

        cfg = _core.SimulationConfig()
        if "M" in plant_d:
            plant = _core.PlantConfig()
            arrays(plant, "plant", ("M", "C", "K"))
        else:
            try:
                plant = _core.PlantConfig.sdof(float(plant_d["mass"]), float(plant_d["natural_frequency_hz"]),
                                               float(plant_d["damping_ratio"]), float(a["plant.friction"][0]))
            except ValueError as e:  # "plant.<key>: ...": C++ names the SDOF key at fault
                key, _, message = " ".join(str(e).split()).partition(": ")
                raise ScenarioError(key, message) from None
            except TypeError as e:
                raise ScenarioError("plant.mass", " ".join(str(e).split())) from None
        arrays(plant, "plant", ("friction", "B"))
        setattrs(plant, "plant", plant_d, ("friction_model", "static_friction_ratio", "stribeck_velocity",
                                           "smoothing_velocity", "bristle_stiffness", "bristle_damping"))
        cfg.plant = plant

        sensors = _core.SensorConfig()
        setattrs(sensors, "sensors", sens_d, [k.name for k in keys("sensors")])
        cfg.sensors = sensors

        exc = _core.ExcitationConfig()
        setattrs(exc, "excitation", exc_d, [k.name for k in keys("excitation")
                                            if k.name not in ("direction", *_RECORDED_FILE_KEYS)])
        arrays(exc, "excitation", ("direction",))
        cfg.excitation = exc

        ctl = _core.ControllerConfig()
        setattrs(ctl, "controller", ctl_d, (
            "sample_rate_hz", "geophone_correction", "allow_unstable_geophone", "relative_velocity_pole_hz",
            "stiffness_structure", "damping_structure", "mass_structure", "friction_term", "fault_output",
            "adaptation", "freeze_adaptation_when_saturated", "reseat_after_fault"))
        arrays(ctl, "controller", ("target_frequency_hz", "target_damping", "geophone_frequency_hz",
                                   "geophone_damping", "corrected_frequency_hz", "corrected_damping",
                                   "initial_estimates", "output_min", "output_max", "kd", "B", "P"))
        for k in _RANGE_KEYS:
            if k in ctl_d:
                put(ctl, k, np.array(self._vector(f"controller.{k}", self.n_dof, "one per DOF"), dtype=float),
                    f"controller.{k}")
        cfg.controller = ctl

        setattrs(cfg, "controller", ctl_d, _SIMULATION_LEVEL_CONTROLLER_KEYS)
        arrays(cfg, "controller", ("tracking_bandwidth_hz",))
        setattrs(cfg, "simulation", sim_d, [k.name for k in keys("simulation")])
        return cfg

    @classmethod
    def from_config(cls, config: _core.SimulationConfig, name: str = "custom") -> Scenario:
        """The scenario of a bound ``SimulationConfig``, with the plant as matrices (M, C, K);
        ``from_config(c).to_config()`` reproduces ``c`` field by field (an empty excitation
        direction, meaning all ones, is written as 1.0)."""
        p, s, e, c = config.plant, config.sensors, config.excitation, config.controller

        def names(section: str, skip: Iterable[str] = ()) -> list[str]:
            return [k.name for k in keys(section) if k.name not in skip]

        def plain(v: Any) -> Any:
            return v.tolist() if hasattr(v, "tolist") else v

        P = np.asarray(c.P, dtype=float)
        is_diag = bool(np.array_equal(P, np.diag(np.diag(P))))
        direction = np.asarray(e.direction, dtype=float)
        data: dict[str, Any] = {
            "simulation": {k: getattr(config, k) for k in names("simulation")},
            "plant": {k: plain(getattr(p, k)) for k in names("plant", _SDOF_KEYS)},
            "sensors": {k: getattr(s, k) for k in names("sensors")},
            "excitation": {**{k: getattr(e, k) for k in names("excitation", ("direction", *_RECORDED_FILE_KEYS))},
                           "direction": direction.tolist() if direction.size else 1.0},
            "controller": {**{k: plain(getattr(c, k)) for k in names("controller", ("P", "tracking_bandwidth_hz",
                                                                                  *_SIMULATION_LEVEL_CONTROLLER_KEYS,
                                                                                  *_RANGE_KEYS))},
                           **{k: plain(getattr(c, k)) for k in _RANGE_KEYS if len(getattr(c, k))},
                           **{k: getattr(config, k) for k in _SIMULATION_LEVEL_CONTROLLER_KEYS},
                           "tracking_bandwidth_hz": plain(config.tracking_bandwidth_hz),
                           "P": np.diag(P).tolist() if is_diag else P.tolist()},
        }
        return load_scenario({"name": name, **data})

    # ---- recording ----
    def to_json(self, indent: int | None = None) -> str:
        """The resolved scenario as JSON (what a run records as ``config``); ``load_scenario`` of a
        .json file, or :meth:`from_json`, gives it back exactly. Strict JSON: ±inf and nan, which
        JSON lacks, are written as the strings "inf", "-inf", "nan" (as in TOML)."""
        data: dict[str, Any] = {"name": self.name}
        if self.description:
            data["description"] = self.description
        data.update(self._data)
        return json.dumps(_json_safe(data), indent=indent, allow_nan=False)

    @classmethod
    def from_json(cls, text: str, name: str | None = None) -> Scenario:
        """The scenario recorded by :meth:`to_json`, resolved again (so it is checked)."""
        data = _parse_json(text, "<json>")
        scenario = load_scenario(data)
        if name is not None:
            scenario.name = name
        return scenario

    def to_toml(self) -> str:
        """The resolved scenario as a TOML scenario file, every key written out."""
        lines = [f"# skyreach scenario {self.name!r}, fully resolved", f"name = {_toml_value(self.name)}"]
        if self.description:
            lines.append(f"description = {_toml_value(self.description)}")
        for section in SECTIONS:
            lines.append("")
            lines.append(f"[{section}]")
            for key, value in self._data[section].items():
                lines.append(f"{key} = {_toml_value(value)}")
        return "\n".join(lines) + "\n"


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")  # pragma: no cover
