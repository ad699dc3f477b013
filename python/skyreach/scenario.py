"""Scenarios: every parameter of a simulation, as data.

A scenario is a nested dictionary of sections (``simulation``, ``plant``, ``sensors``,
``excitation``, ``controller``), written as a TOML file and resolved in three layers::

    built-in defaults (the paper-10hz scenario)  <-  scenario file  <-  overrides (--set)

Every key is checked: an unknown key is an error that names it and lists the valid keys of its
section, a value of the wrong type or size is an error that names the key. Range checks (a P that
is not positive definite, eq. (17) violated, ...) are left to the C++ core, which reports them as
``ValueError("<section>.<field>: <message>")``; only the SDOF convenience keys, which the core
never sees, are range-checked here (and the shapes of a state-space plant and the flexible modes'
DOF, which fix the sizes of the other keys).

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

# The plant's three exclusive descriptions: the SDOF convenience keys, the matrices M, C, K, or an
# identified continuous state-space model (ss_D, the feedthrough, may be left out).
_SDOF_KEYS = ("mass", "natural_frequency_hz", "damping_ratio")
_MATRIX_KEYS = ("M", "C", "K")
_SS_KEYS = ("ss_A", "ss_B", "ss_C", "ss_D")
_PLANT_FORMS = {"sdof": _SDOF_KEYS, "matrix": _MATRIX_KEYS, "state_space": _SS_KEYS}
_FORM_NAMES = {"sdof": f"the SDOF keys ({', '.join(_SDOF_KEYS)})", "matrix": "the matrices M, C, K",
               "state_space": "a state-space model (ss_A, ss_B, ss_C, ss_D)"}
# Flexible modes on an M, C, K (or SDOF) plant; absent or [] means none.
_MODE_KEYS = ("mode_frequency_hz", "mode_damping", "mode_mass", "mode_dof")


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

    ``kind`` is one of ``float``, ``int``, ``count`` (an integer >= 1), ``seed``, ``bool``, ``choice``,
    ``path``, ``sha256`` (scalars), ``channels`` (a list of record channel names) or
    ``dof``, ``act``, ``params`` (a number broadcast to every DOF / actuator / parameter, or a
    list), ``matrix`` (a number c meaning c*I, a 1-D list meaning a diagonal, or a 2-D list),
    ``plant_matrix`` (like ``matrix``; plant.M must be a list, to fix the DOF count), ``gain``
    (controller.P: like ``matrix``, and a 1-D list may also hold one gain per block K, C, M, F),
    ``list`` (a list of numbers, possibly empty), ``indices`` (a list of integers >= 0, possibly
    empty) and ``ss_matrix`` (a 2-D list, or [] for none).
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
_PROJECTIONS = ("none", "box", "ellipsoid")
_LEAKAGES = ("none", "sigma", "e")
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
    _k("simulation", "integrator", "choice",
       "exact (matrix exponentials once per control sample; the default) or rk4 (the reference: substeps RK4 "
       "steps per sample)", choices=("exact", "rk4")),
    _k("simulation", "memory_limit_gb", "float",
       "memory the records of one run may take in RAM; larger records go to disk as the run goes "
       "(0: half of this machine's physical memory)", "GB"),
    _k("simulation", "record_every", "count", "record every m-th control sample (rows k = 0, m, 2m, ...)",
       "samples"),
    _k("simulation", "record", "channels", "channels to record ([]: all; t is always recorded)"),
    _k("simulation", "record_dtype", "choice", "storage of the recorded real channels (t stays float64)",
       choices=("float64", "float32")),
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
    _k("plant", "stiffness_drift", "float",
       "relative change of K over the run, linear in time: K(t) = K (1 + d t / duration), in (-1, 100] (-0.1: 10 % "
       "softer at the end; 0: constant; M, C, K plants only)"),
    _k("plant", "B", "matrix", "actuator placement, n x r (default identity); for a state-space plant, the one "
       "the controller assumes", "N/V", optional=True),
    # Flexible modes the sensors see (M, C, K or SDOF plant): mode m adds eta_m to DOF mode_dof[m]'s gap
    # reading and eta_m' to its geophone, eta'' + 2 zeta w eta' + w^2 eta = (B u)_dof / mode_mass.
    _k("plant", "mode_frequency_hz", "list", "flexible modes: natural frequency w / (2 pi) per mode ([]: none)",
       "Hz", optional=True),
    _k("plant", "mode_damping", "list", "flexible modes: damping ratio per mode", "", optional=True),
    _k("plant", "mode_mass", "list", "flexible modes: modal mass per mode (with B normalised: kg per N/V)", "kg",
       optional=True),
    _k("plant", "mode_dof", "indices", "flexible modes: the DOF (0..n-1) each mode is seen on", "", optional=True),
    # Or the whole plant as an identified continuous model q' = ss_A q + ss_B w, y = ss_C q + ss_D w, with
    # inputs w = [u (r); x0 (n); x0' (n)] and outputs y = [gap x - x0 (n); absolute velocity x' (n)].
    _k("plant", "ss_A", "ss_matrix", "state-space plant: state matrix, nq x nq (instead of M, C, K or the SDOF keys; "
       "friction must be 0)", "SI", optional=True),
    _k("plant", "ss_B", "ss_matrix", "state-space plant: input matrix, nq x (r + 2n), inputs [u (V); x0 (m); "
       "x0' (m/s)]", "SI", optional=True),
    _k("plant", "ss_C", "ss_matrix", "state-space plant: output matrix, 2n x nq, outputs [gap (m); absolute "
       "velocity (m/s)]", "SI", optional=True),
    _k("plant", "ss_D", "ss_matrix", "state-space plant: feedthrough, 2n x (r + 2n) ([]: none)", "SI",
       optional=True),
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
    _k("controller", "output_min", "act", "actuator range, lower end, <= 0 (-inf: no clamp)", "V"),
    _k("controller", "output_max", "act", "actuator range, upper end, >= 0 (inf: no clamp)", "V"),
    _k("controller", "fault_output", "choice", "output while a sample is faulted", choices=_FAULT_OUTPUTS),
    _k("controller", "freeze_adaptation_when_saturated", "bool", "hold a-hat while the output is clamped"),
    _k("controller", "reseat_after_fault", "bool", "re-seat the manifold (sigma = 0) after a faulted sample"),
    # Robust adaptation (README "Robust adaptation"; all off in paper-10hz: the paper's law exactly)
    _k("controller", "projection", "choice",
       "robust: keep a-hat in a box (projection_min/max) or an ellipsoid (projection_radius around "
       "nominal_estimates) by the Lavretsky-Wise projection; none: the paper's law", choices=_PROJECTIONS),
    _k("controller", "projection_min", "params", "robust, projection = box: lower bound per parameter", "SI",
       optional=True),
    _k("controller", "projection_max", "params", "robust, projection = box: upper bound per parameter", "SI",
       optional=True),
    _k("controller", "projection_radius", "params",
       "robust, projection = ellipsoid: semi-axis per parameter around nominal_estimates (equal: a ball)", "SI",
       optional=True),
    _k("controller", "projection_tolerance", "float",
       "robust: boundary layer eps of the projection (the step's outward part fades over the outer 1/(1 + eps) "
       "of the set)"),
    _k("controller", "nominal_estimates", "params",
       "robust: a0, the ellipsoid's centre and the leakage target (default: initial_estimates)", "SI",
       optional=True),
    _k("controller", "dead_zone", "float", "robust: dead-zone on sigma-hat in the update of eq. (12) (0: off)",
       "m/s"),
    _k("controller", "leakage", "choice",
       "robust: leakage toward nominal_estimates: sigma (-rate (a-hat - a0)), e (-rate |sigma-hat| (a-hat - a0)) "
       "or none", choices=_LEAKAGES),
    _k("controller", "leakage_rate", "float", "robust: leakage rate, 1/s (sigma) or 1/m (e)", "1/s | 1/m"),
    _k("controller", "friction_boundary_layer", "float",
       "robust: phi of the friction signal sat(d'/phi) instead of sgn(d') (0: sgn, the paper's)", "m/s"),
    _k("controller", "max_relative_displacement", "dof",
       "plausible gap-sensor range: a larger |sample| is an input fault, like NaN (default 1 m)", "m", optional=True),
    _k("controller", "max_geophone_velocity", "dof",
       "plausible geophone range: a larger |sample| is an input fault, like NaN (default 10 m/s)", "m/s",
       optional=True),
    _k("controller", "max_base_velocity", "dof",
       "model_reference law: plausible base-sensor range, beyond it an input fault (default 10 m/s)", "m/s",
       optional=True),
    # Sensor faults beyond NaN and range (README "Sensor faults"; all off by default)
    _k("controller", "clip_samples", "int",
       "sensor faults: a reading at clip_fraction of full scale (max_relative_displacement, max_geophone_velocity) "
       "for this many samples in a row is clipped (0: off)", "samples"),
    _k("controller", "clip_fraction", "float", "sensor faults: the fraction of full scale that counts as clipped"),
    _k("controller", "frozen_samples", "int",
       "sensor faults: a reading bit-identical for this many samples in a row is frozen (0: off)", "samples"),
    _k("controller", "max_displacement_slew", "dof",
       "sensor faults: the gap reading's slew limit; faster is a spike (absent or 0: off)", "m/s", optional=True),
    _k("controller", "max_geophone_slew", "dof",
       "sensor faults: the geophone reading's slew limit; faster is a spike (absent or 0: off)", "m/s^2",
       optional=True),
    _k("controller", "disconnect_samples", "int",
       "sensor faults: window in which a flat geophone with a moving gap is a disconnected geophone (0: off)",
       "samples"),
    _k("controller", "disconnect_geophone_range", "float",
       "sensor faults: the geophone is flat when its range over the window is below this", "m/s"),
    _k("controller", "disconnect_gap_range", "float",
       "sensor faults: the gap moves when its range over the window exceeds this", "m"),
    _k("controller", "disengage_after_faults", "int",
       "sensor faults: disengage after this many faulted samples in a row (0: never)", "samples"),
    _k("controller", "recovery_samples", "int",
       "sensor faults: good samples at the safe output, a-hat held, while the front end settles after a fault "
       "(0: resume at once)", "samples"),
)

# [excitation] keys only Python reads (the C++ core gets the arrays of the file).
_RECORDED_FILE_KEYS = ("recorded_file", "recorded_sha256")

# Optional per-DOF vectors; absent, they stay empty: the core's default on every DOF (the input
# ranges) or off (the slew limits).
_RANGE_KEYS = ("max_relative_displacement", "max_geophone_velocity", "max_base_velocity", "max_displacement_slew",
               "max_geophone_slew")

# Optional per-parameter robust-adaptation vectors; absent, they stay empty (nominal_estimates:
# initial_estimates).
_ROBUST_PARAM_KEYS = ("projection_min", "projection_max", "projection_radius", "nominal_estimates")

# [controller] keys that the C++ core keeps in SimulationConfig rather than ControllerConfig.
_SIMULATION_LEVEL_CONTROLLER_KEYS = ("law", "precision")

#: The injected faults: a TOML array of tables ``[[faults]]`` (README "Fault injection";
#: cpp/include/skyreach/sim/faults.hpp says where each kind acts). Each entry's keys; errors name
#: the entry, ``faults[2].duration``. A scenario without faults has no ``faults``.
FAULTS = "faults"
FAULT_KINDS = ("dropout", "stuck", "spike", "bias", "gain", "saturation")
FAULT_CHANNELS = ("gap", "geophone", "actuator")
FAULT_SCHEMA: tuple[Key, ...] = (
    _k(FAULTS, "kind", "choice",
       "dropout (reads 0), stuck (holds its value at start), spike (value added on one sample), bias (value "
       "added), gain (multiplied by value) or saturation (at the converter's rail)", choices=FAULT_KINDS),
    _k(FAULTS, "channel", "choice", "gap sensor or geophone reading (at the ADC's input: the ADC then clamps), or "
       "actuator drive (at the DAC)", choices=FAULT_CHANNELS),
    _k(FAULTS, "index", "int", "the DOF (gap, geophone) or the actuator, from 0 (default 0)", optional=True),
    _k(FAULTS, "start", "float", "first time the fault acts: the samples start <= t_k < start + duration", "s"),
    _k(FAULTS, "duration", "float", "how long it acts (spike: one sample, the default)", "s", optional=True),
    _k(FAULTS, "value", "float",
       "bias, spike: offset in the channel's unit (gap m, geophone m/s, actuator V); gain: factor (0 dead, -1 "
       "reversed); saturation: +1 upper rail, -1 lower; dropout, stuck: none", "SI", optional=True),
)
_FAULT_KEYS = {k.name: k for k in FAULT_SCHEMA}
# The kinds that need a value, and what it is.
_FAULT_VALUE = {"spike": "its offset", "bias": "its offset", "gain": "its factor", "saturation": "its rail (+1 or -1)"}
# One field of one entry, as --set faults[2].start=9.5 names it.
_FAULT_FIELD = re.compile(r"faults\[(\d+)\]\.([A-Za-z_][A-Za-z0-9_]*)\Z")

_BY_SECTION: dict[str, dict[str, Key]] = {s: {} for s in SECTIONS}
for _key in SCHEMA:
    _BY_SECTION[_key.section][_key.name] = _key
del _key


def keys(section: str | None = None) -> list[Key]:
    """The schema: every key a scenario may set (of one section, if given)."""
    if section is None:
        return list(SCHEMA)
    if section == FAULTS:  # the keys of each [[faults]] entry
        return list(FAULT_SCHEMA)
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


def _channels(key: str, v: object) -> list[str]:
    """A list of record channel names (``_core.record_channels()``), ``t`` first: every run
    records its time base. [] means every channel."""
    from . import _core

    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise ScenarioError(key, f"expected a list of channel names (e.g. [\"t\", \"platform_velocity\"]), got "
                                 f"{_describe(v)}")
    known = [c.name for c in _core.record_channels()]
    for name in v:
        if name not in known:
            raise ScenarioError(key, f"unknown channel {name!r}" + _unknown(name, known, "channels", "channel")
                                .removeprefix("unknown channel"))
        if v.count(name) > 1:
            raise ScenarioError(key, f"channel {name!r} is listed twice")
    return ["t", *(x for x in v if x != "t")] if v else []


_INT_MIN, _INT_MAX = -(2**31), 2**31 - 1
_SHA256 = re.compile(r"[0-9a-fA-F]{64}\Z")


def _check_value(spec: Key, v: object) -> Value:
    key = spec.dotted
    v = _to_plain(v)
    kind = spec.kind
    if kind == "float":
        return _number(key, v)
    if kind == "count":
        if _is_bool(v) or not isinstance(v, numbers.Integral) or not 1 <= int(v) < 2**63:
            raise ScenarioError(key, f"expected a whole number of samples >= 1 (1: every sample), got {_describe(v)}")
        return int(v)
    if kind == "channels":
        return _channels(key, v)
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
    if kind == "list":
        if not isinstance(v, list) or not all(_is_number(x) for x in v):
            raise ScenarioError(key, f"expected a list of numbers, one per flexible mode ([] for none), got "
                                     f"{_describe(v)}")
        return [float(x) for x in v]
    if kind == "indices":
        if not isinstance(v, list) or not all(isinstance(x, numbers.Integral) and not _is_bool(x) for x in v):
            raise ScenarioError(key, f"expected a list of DOF indices (integers), one per flexible mode, got "
                                     f"{_describe(v)}")
        for i, x in enumerate(v):
            if not 0 <= int(x) <= _INT_MAX:
                raise ScenarioError(key, f"entry {i} is {int(x)}; a DOF index is an integer >= 0")
        return [int(x) for x in v]
    if kind == "ss_matrix":
        if isinstance(v, list) and not v:
            return []
        if not isinstance(v, list) or not all(isinstance(row, list) for row in v):
            raise ScenarioError(key, f"expected a matrix as a list of rows (lists of numbers), or [] for none, got "
                                     f"{_describe(v)}")
        return _array(key, v, 2)
    raise AssertionError(f"unknown kind {kind}")  # pragma: no cover


def _check_fault_field(index: int, name: str, value: object) -> Value:
    """One key of entry ``index`` of the fault table, named ``faults[index].name`` in errors."""
    key = f"{FAULTS}[{index}].{name}"
    if name not in _FAULT_KEYS:
        raise ScenarioError(key, _unknown(name, list(_FAULT_KEYS), "keys of a [[faults]] entry",
                                          prefix=f"{FAULTS}[{index}]."))
    try:
        v = _check_value(_FAULT_KEYS[name], value)
    except ScenarioError as e:
        raise ScenarioError(key, e.detail) from None
    if name == "index" and not 0 <= int(v) <= _INT_MAX:  # type: ignore[arg-type]
        raise ScenarioError(key, f"expected a DOF or actuator index >= 0 (from 0), got {v}")
    return v


def _check_faults(value: object) -> list[dict[str, Value]]:
    """The fault table: a list of tables (``[[faults]]``), each checked key by key."""
    value = _to_plain(value)
    if not isinstance(value, list):
        raise ScenarioError(FAULTS, "expected an array of tables ([[faults]] in TOML, a list of tables in --set: "
                                    f"faults=[{{kind=\"spike\", channel=\"gap\", start=8.0, value=5e-5}}]), got "
                                    f"{_describe(value)}")
    out: list[dict[str, Value]] = []
    for i, entry in enumerate(value):
        if not isinstance(entry, Mapping):
            raise ScenarioError(f"{FAULTS}[{i}]", f"expected a table of keys (kind, channel, start, ...), got "
                                                  f"{_describe(entry)}")
        out.append({name: _check_fault_field(i, str(name), v) for name, v in entry.items()})
    return out


def _check_layer(layer: Mapping[str, Any], source: str) -> dict[str, Any]:
    """Validates the keys and types of one layer; returns it with canonical values."""
    if not isinstance(layer, Mapping):
        raise ScenarioError("", f"a scenario must be a table of sections, got {_describe(layer)}", source)
    out: dict[str, Any] = {}
    for section, table in layer.items():
        if section == FAULTS or (isinstance(section, str) and _FAULT_FIELD.match(section)):
            try:
                if section == FAULTS:
                    out[section] = _check_faults(table)
                else:  # one field of an entry, from an override: applied when the layers are merged
                    m = _FAULT_FIELD.match(section)
                    assert m is not None
                    out[section] = _check_fault_field(int(m.group(1)), m.group(2), table)
            except ScenarioError as e:
                raise ScenarioError(e.key, e.detail, source) from None
            continue
        if section in TOP_LEVEL_KEYS:
            if not isinstance(table, str):
                raise ScenarioError(section, f"expected a string, got {_describe(table)}", source)
            out[section] = table
            continue
        if section not in _BY_SECTION:
            raise ScenarioError(section, _unknown(section, list(SECTIONS) + list(TOP_LEVEL_KEYS) + [FAULTS],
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
    if not raw and (key == FAULTS or _FAULT_FIELD.match(key)):
        raise ScenarioError(key, "missing value after '='", "--set")
    if key == FAULTS or _FAULT_FIELD.match(key):  # the whole fault table, or one field of an entry
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except RecursionError:
            raise ScenarioError(key, "value nested too deeply", "--set") from None
        except tomllib.TOMLDecodeError:
            if key == FAULTS or not _BARE_WORD.match(raw):
                raise ScenarioError(key, f"cannot parse {raw!r} as a TOML value (faults=[{{kind=\"spike\", "
                                         "channel=\"gap\", start=8.0, value=5e-5}, ...] for the table, "
                                         "faults[0].start=9.5 for one field)", "--set") from None
            value = raw
        return key, value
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
        if key == FAULTS or _FAULT_FIELD.match(key):
            layer[key] = value
            continue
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
    if isinstance(data.get(FAULTS), list):
        out[FAULTS] = [{k: back(v) if k in _FAULT_KEYS and _FAULT_KEYS[k].kind == "float" else v
                        for k, v in entry.items()} if isinstance(entry, Mapping) else entry
                       for entry in data[FAULTS]]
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


# The [simulation] keys every recorded configuration has carried (issue 8 on). One that lacks
# simulation.integrator was recorded before the key existed, when RK4 was the only integrator.
_RECORDED_SIMULATION_KEYS = ("duration", "engage_at", "substeps", "seed")


def _recorded_integrator(data: Any) -> Any:
    """A recorded configuration (a run's, or a .json) as it was run: without simulation.integrator,
    the rk4 integrator of its time, not today's default."""
    sim = data.get("simulation") if isinstance(data, Mapping) else None
    if isinstance(sim, Mapping) and "integrator" not in sim and all(k in sim for k in _RECORDED_SIMULATION_KEYS):
        return {**data, "simulation": {**sim, "integrator": "rk4"}}
    return data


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
        return _recorded_integrator(data), name, motion
    if path.is_dir() and (path / "run.json").exists():  # a record directory (Run.open)
        from .simulation import Run

        run = Run.open(path)
        data = _parse_json(run.config_json, path / "run.json", "its 'config' is not valid JSON")
        return data, run.scenario_name, {k: np.asarray(run[k]) for k in RECORDED_ARRAYS if k in run}
    if suffix == ".json":
        return _recorded_integrator(_parse_json(read_text(path, what="a JSON configuration"), path)), None, {}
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
    friction_given = False  # plant.friction set by a layer, not the defaults' (the paper rig's)
    for source, raw in layers:
        layer = _check_layer(raw, source)
        for key in TOP_LEVEL_KEYS:
            if key in layer:
                top[key] = layer.pop(key)
        plant = layer.get("plant", {})
        given = {form: [k for k in ks if k in plant] for form, ks in _PLANT_FORMS.items()}
        forms = [f for f in _PLANT_FORMS if given[f]]
        if len(forms) > 1:
            a, b = forms[-1], forms[0]
            raise ScenarioError(f"plant.{given[a][0]}", f"conflicts with plant.{given[b][0]}: describe the plant "
                                f"by one of {_FORM_NAMES['sdof']}, {_FORM_NAMES['matrix']} or "
                                f"{_FORM_NAMES['state_space']}", source)
        if forms and forms[0] != plant_form:
            form = forms[0]
            if form_source is not None:
                raise ScenarioError(f"plant.{given[form][0]}", f"{form_source} describes the plant by "
                                    f"{_FORM_NAMES[plant_form]}; override those, or describe the plant in one place",
                                    source)
            for ks in _PLANT_FORMS.values():  # the defaults' plant (the paper's SDOF rig) is replaced
                for k in ks:
                    merged["plant"].pop(k, None)
            if form == "state_space" and not friction_given and "friction" not in plant:
                merged["plant"]["friction"] = 0.0  # an identified linear model has no friction coordinates
            plant_form, form_source = form, source
        elif forms:
            form_source = source
        friction_given = friction_given or "friction" in plant
        _merge_faults(merged, layer, source)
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
    if plant_form == "state_space":
        for k in _SS_KEYS[:3]:
            if not merged["plant"].get(k):
                raise ScenarioError(f"plant.{k}", "missing: a state-space plant needs plant.ss_A, plant.ss_B and "
                                    "plant.ss_C (plant.ss_D optional)", form_source)
    for k in (*_MODE_KEYS, "ss_D"):  # [] is the same as absent: one spelling, so a round trip is exact
        if merged["plant"].get(k) == []:
            del merged["plant"][k]
    # Key order of the schema, so written configurations read the same every time.
    sections = {s: {k: merged[s][k] for k in _BY_SECTION[s] if k in merged[s]} for s in SECTIONS}
    if merged.get(FAULTS):
        _check_fault_entries(merged[FAULTS])
        sections[FAULTS] = [{k: entry[k] for k in _FAULT_KEYS if k in entry} for entry in merged[FAULTS]]
    return top, sections


def _merge_faults(merged: dict[str, Any], layer: dict[str, Any], source: str) -> None:
    """A layer's fault table replaces the table so far; its ``faults[i].field`` overrides then edit
    entries of the result (taken out of the layer)."""
    if FAULTS in layer:
        merged[FAULTS] = copy.deepcopy(layer.pop(FAULTS))
    for key in [k for k in layer if _FAULT_FIELD.match(k)]:
        m = _FAULT_FIELD.match(key)
        assert m is not None
        table, i = merged.get(FAULTS, []), int(m.group(1))
        if i >= len(table):
            have = f"faults[0] .. faults[{len(table) - 1}]" if table else "no faults"
            raise ScenarioError(key, f"the scenario has {have}; give the whole table (faults=[{{...}}, ...]) to add "
                                     "one", source)
        table[i][m.group(2)] = layer.pop(key)
        merged[FAULTS] = table


def _check_fault_entries(table: list[dict[str, Any]]) -> None:
    """Each entry has what its kind needs: kind, channel, start; a duration (but a spike, one
    sample); a value for spike, bias, gain, saturation and none for dropout and stuck. (The values
    are checked in C++: cpp/include/skyreach/sim/faults.hpp.)"""
    for i, entry in enumerate(table):
        for name in ("kind", "channel", "start"):
            if name not in entry:
                raise ScenarioError(f"{FAULTS}[{i}].{name}", "missing: each fault needs kind, channel and start (and "
                                                            "duration, and value where its kind takes one)")
        kind = entry["kind"]
        if "duration" not in entry and kind != "spike":
            raise ScenarioError(f"{FAULTS}[{i}].duration", f"missing: how long the {kind} lasts (s)")
        if kind in _FAULT_VALUE and "value" not in entry:
            unit = {"gap": "m", "geophone": "m/s", "actuator": "V"}[entry["channel"]]
            what = _FAULT_VALUE[kind] + (f" in {unit}" if kind in ("spike", "bias") else "")
            raise ScenarioError(f"{FAULTS}[{i}].value", f"missing: a {kind} fault needs {what}")
        if kind not in _FAULT_VALUE and "value" in entry:
            raise ScenarioError(f"{FAULTS}[{i}].value", f"a {kind} fault takes no value (it "
                                f"{'reads 0' if kind == 'dropout' else 'holds its value at start'}); leave it out")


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
        if dt is not None and not (_is_number(dt) and not _is_bool(dt) and dt == 0):
            raise ScenarioError("plant.ss_A", f"the system is discrete-time (dt = {dt!r}); give the continuous-time "
                                "model (skyreach discretises it exactly at the control rate)")
        mats = (system.A, system.B, system.C, system.D)
    else:
        raise TypeError(f"system: expected a continuous scipy.signal.StateSpace, a python-control StateSpace or a "
                        f"tuple (A, B, C, D), got {_describe(system)}")
    out = []
    for k, m in zip("ABCD", mats):
        try:
            a = np.asarray(m, dtype=float)
        except (TypeError, ValueError) as e:
            raise ScenarioError(f"plant.ss_{k}", f"expected a matrix of real numbers: {' '.join(str(e).split())}") \
                from None
        if a.ndim != 2 and not (k == "D" and a.size == 0):
            raise ScenarioError(f"plant.ss_{k}", f"expected a 2-D matrix, got shape {a.shape}")
        if k != "D" and a.size == 0:
            raise ScenarioError(f"plant.ss_{k}", f"the system's {k} is empty (shape {a.shape}); a plant needs at "
                                "least one state, one output pair and its inputs")
        out.append(a if a.size else np.zeros((0, 0)))
    return out[0], out[1], out[2], out[3]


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
        """Degrees of freedom n (1 for the SDOF keys, the size of plant.M, or half the outputs of
        a state-space plant: plant.ss_C has 2n rows)."""
        plant = self._data["plant"]
        if plant.get("ss_C"):
            return len(plant["ss_C"]) // 2
        M = plant.get("M")
        return 1 if M is None else len(M)

    @property
    def n_actuators(self) -> int:
        """Actuators r: columns of plant.B (n if B is absent or a number or a diagonal; for a
        state-space plant without B, its inputs less the 2n of the base)."""
        plant = self._data["plant"]
        B = plant.get("B")
        if isinstance(B, list) and isinstance(B[0], list):
            return len(B[0])
        if B is None and plant.get("ss_B"):
            return len(plant["ss_B"][0]) - 2 * self.n_dof
        return self.n_dof

    @property
    def faults(self) -> list[dict[str, Any]]:
        """The injected faults (``[[faults]]``), a list of tables with the keys of
        :data:`FAULT_SCHEMA`, as given (a spike's duration and an entry's index may be absent: one
        sample, 0); [] for none."""
        return copy.deepcopy(self._data.get(FAULTS, []))

    @property
    def is_state_space(self) -> bool:
        """True when the plant is an identified state-space model (plant.ss_A ... plant.ss_D)."""
        return "ss_A" in self._data["plant"]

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
        plant = {k: v for k, v in self._data["plant"].items()
                 if k not in (*_SDOF_KEYS, *_MATRIX_KEYS, *_SS_KEYS, *_MODE_KEYS)}
        plant.update({f"ss_{k}": _check_value(_BY_SECTION["plant"][f"ss_{k}"], m) for k, m in zip("ABCD", mats)})
        plant["friction"] = 0.0
        if B is not None:
            plant["B"] = _check_value(_BY_SECTION["plant"]["B"], B)
        _, data = _resolve([(f"scenario {self.name}", {**self._data, "plant": plant})])
        out = Scenario(data, name=self.name, description=self.description)
        out._check_sizes()
        out._attach_motion(self._motion, *self._motion_of)
        return out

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
        if self.is_state_space:
            self._check_state_space()
        else:
            self._check_modes()
        self._arrays()
        for i, f in enumerate(self._data.get(FAULTS, [])):
            count, what = (self.n_actuators, "actuators") if f["channel"] == "actuator" else (self.n_dof, "DOF")
            if f.get("index", 0) >= count:
                raise ScenarioError(f"{FAULTS}[{i}].index", f"{f.get('index', 0)} does not exist: the {f['channel']} "
                                    f"channels are {what} 0..{count - 1}")

    def _check_state_space(self) -> None:
        """The shapes of a state-space plant: they fix n and r, so they are checked before the
        per-DOF keys (the values are checked in C++)."""
        plant = self._data["plant"]
        A, Bq, Cq, D = (plant.get(k, []) for k in _SS_KEYS)
        nq = len(A)
        if len(A[0]) != nq:
            raise ScenarioError("plant.ss_A", f"the state matrix must be square (nq x nq), got {nq} x {len(A[0])}")
        if len(Cq) % 2 or len(Cq[0]) != nq:
            raise ScenarioError("plant.ss_C", f"expected 2n x {nq}: the outputs must be [gap (n); absolute velocity "
                                f"(n)], an even number, by the {nq} states; got {len(Cq)} x {len(Cq[0])}")
        n = len(Cq) // 2
        m = len(Bq[0])
        B = plant.get("B")
        r = len(B[0]) if isinstance(B, list) and isinstance(B[0], list) else (m - 2 * n if B is None else n)
        if len(Bq) != nq or m != r + 2 * n or r < 1:
            want = f"{nq} x {r + 2 * n}" if r >= 1 else f"{nq} x (r + {2 * n}), r >= 1"
            raise ScenarioError("plant.ss_B", f"expected {want}: the states by the inputs [u (r = {r}); x0 (n = {n}); "
                                f"x0' (n = {n})], n from the {2 * n} outputs of plant.ss_C, r from plant.B; got "
                                f"{len(Bq)} x {m}" if r >= 1 else
                                f"expected {want}: the states by the inputs [u (r); x0 (n = {n}); x0' (n = {n})], n "
                                f"from the {2 * n} outputs of plant.ss_C; got {len(Bq)} x {m}, no input left for u")
        if D and (len(D) != 2 * n or len(D[0]) != m):
            raise ScenarioError("plant.ss_D", f"expected {2 * n} x {m} (the outputs [gap; velocity] by the inputs "
                                f"[u; x0; x0']) or [] for no feedthrough; got {len(D)} x {len(D[0])}")
        if B is None and r != n:
            raise ScenarioError("plant.B", f"a state-space plant with r = {r} actuator inputs on n = {n} DOF needs "
                                f"plant.B ({n} x {r}), the actuator placement the controller assumes")
        friction = plant["friction"]
        if any(f != 0.0 for f in (friction if isinstance(friction, list) else [friction])):
            raise ScenarioError("plant.friction", "a state-space plant has no friction coordinates; set it to 0 (or "
                                "describe the plant by M, C, K)")
        for k in _MODE_KEYS:
            if k in plant:
                raise ScenarioError(f"plant.{k}", "a state-space plant carries its flexible modes in its own "
                                    "matrices; leave the mode keys out")

    def _check_modes(self) -> None:
        """The flexible-mode lists: one entry each per mode, each DOF index in range."""
        plant, n = self._data["plant"], self.n_dof
        sizes = {k: len(plant.get(k, [])) for k in _MODE_KEYS}
        modes = sizes["mode_frequency_hz"]
        for k in _MODE_KEYS:
            if sizes[k] != modes:
                raise ScenarioError(f"plant.{k}", "the flexible modes need one entry per mode in each of "
                                    f"{', '.join('plant.' + m for m in _MODE_KEYS)}; got "
                                    f"{', '.join(str(sizes[m]) for m in _MODE_KEYS)}")
        for i, dof in enumerate(plant.get("mode_dof", [])):
            if dof >= n:
                raise ScenarioError("plant.mode_dof", f"mode {i} is on DOF {dof}, but the plant's DOF are "
                                    f"0..{n - 1}")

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
        for k in _ROBUST_PARAM_KEYS:
            if k in d["controller"]:
                out[f"controller.{k}"] = self._vector(f"controller.{k}", p, f"one per parameter, p = {p}")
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
        if self.is_state_space:
            plant = _core.PlantConfig()
            for k in _MATRIX_KEYS:  # unused by a state-space plant: left empty, not the default rig's
                put(plant, k, np.zeros((0, 0)), f"plant.{k}")
            for k in _SS_KEYS:
                put(plant, k, np.array(plant_d[k], dtype=float) if k in plant_d else np.zeros((0, 0)), f"plant.{k}")
        elif "M" in plant_d:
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
        for k in _MODE_KEYS[:3]:
            put(plant, k, np.array(plant_d.get(k, []), dtype=float), f"plant.{k}")
        put(plant, "mode_dof", list(plant_d.get("mode_dof", [])), "plant.mode_dof")
        setattrs(plant, "plant", plant_d, ("friction_model", "static_friction_ratio", "stribeck_velocity",
                                           "smoothing_velocity", "bristle_stiffness", "bristle_damping",
                                           "stiffness_drift"))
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
            "adaptation", "freeze_adaptation_when_saturated", "reseat_after_fault", "projection",
            "projection_tolerance", "dead_zone", "leakage", "leakage_rate", "friction_boundary_layer",
            "clip_samples", "clip_fraction", "frozen_samples", "disconnect_samples", "disconnect_geophone_range",
            "disconnect_gap_range", "disengage_after_faults", "recovery_samples"))
        arrays(ctl, "controller", ("target_frequency_hz", "target_damping", "geophone_frequency_hz",
                                   "geophone_damping", "corrected_frequency_hz", "corrected_damping",
                                   "initial_estimates", "output_min", "output_max", "kd", "B", "P"))
        for k in _ROBUST_PARAM_KEYS:
            source = k if k in ctl_d or k != "nominal_estimates" else "initial_estimates"
            if f"controller.{source}" in a:
                put(ctl, k, np.array(a[f"controller.{source}"], dtype=float), f"controller.{k}")
        for k in _RANGE_KEYS:
            if k in ctl_d:
                put(ctl, k, np.array(self._vector(f"controller.{k}", self.n_dof, "one per DOF"), dtype=float),
                    f"controller.{k}")
        cfg.controller = ctl

        setattrs(cfg, "controller", ctl_d, _SIMULATION_LEVEL_CONTROLLER_KEYS)
        arrays(cfg, "controller", ("tracking_bandwidth_hz",))
        setattrs(cfg, "simulation", sim_d, [k.name for k in keys("simulation")])
        faults = []
        for i, entry in enumerate(d.get(FAULTS, [])):
            f = _core.FaultConfig()
            # A spike lasts one sample: 1/fs unless given (so a changed control rate keeps it one).
            given = {"index": 0, "duration": 1.0 / float(ctl_d["sample_rate_hz"]), "value": 0.0, **entry}
            for name in _FAULT_KEYS:
                put(f, name, given[name], f"{FAULTS}[{i}].{name}")
            faults.append(f)
        cfg.faults = faults
        return cfg

    @classmethod
    def from_config(cls, config: _core.SimulationConfig, name: str = "custom") -> Scenario:
        """The scenario of a bound ``SimulationConfig``, with the plant as matrices (M, C, K) and
        its flexible modes, or as its state-space model (ss_A ... ss_D); ``from_config(c).to_config()``
        reproduces ``c`` field by field (an empty excitation direction, meaning all ones, is written
        as 1.0; so is an empty friction of a state-space plant, as 0.0)."""
        p, s, e, c = config.plant, config.sensors, config.excitation, config.controller

        def names(section: str, skip: Iterable[str] = ()) -> list[str]:
            return [k.name for k in keys(section) if k.name not in skip]

        def plain(v: Any) -> Any:
            return v.tolist() if hasattr(v, "tolist") else v

        P = np.asarray(c.P, dtype=float)
        is_diag = bool(np.array_equal(P, np.diag(np.diag(P))))
        direction = np.asarray(e.direction, dtype=float)
        plant = {k: plain(getattr(p, k)) for k in names("plant", (*_SDOF_KEYS, *_SS_KEYS, *_MODE_KEYS))}
        if p.state_space:  # the identified model instead of M, C, K (which it leaves unused)
            for k in _MATRIX_KEYS:
                del plant[k]
            plant.update({k: plain(getattr(p, k)) for k in _SS_KEYS if np.asarray(getattr(p, k)).size})
            if not plant["friction"]:
                plant["friction"] = 0.0
        if p.flexible_modes or len(p.mode_damping) or len(p.mode_mass) or len(p.mode_dof):
            plant.update({k: plain(getattr(p, k)) for k in _MODE_KEYS})
        data: dict[str, Any] = {
            "simulation": {k: getattr(config, k) for k in names("simulation")},
            "plant": plant,
            "sensors": {k: getattr(s, k) for k in names("sensors")},
            "excitation": {**{k: getattr(e, k) for k in names("excitation", ("direction", *_RECORDED_FILE_KEYS))},
                           "direction": direction.tolist() if direction.size else 1.0},
            "controller": {**{k: plain(getattr(c, k)) for k in names("controller", ("P", "tracking_bandwidth_hz",
                                                                                  *_SIMULATION_LEVEL_CONTROLLER_KEYS,
                                                                                  *_RANGE_KEYS,
                                                                                  *_ROBUST_PARAM_KEYS))},
                           **{k: plain(getattr(c, k)) for k in (*_RANGE_KEYS, *_ROBUST_PARAM_KEYS)
                              if len(getattr(c, k))},
                           **{k: getattr(config, k) for k in _SIMULATION_LEVEL_CONTROLLER_KEYS},
                           "tracking_bandwidth_hz": plain(config.tracking_bandwidth_hz),
                           "P": np.diag(P).tolist() if is_diag else P.tolist()},
        }
        faults = [{k: getattr(f, k) for k in _FAULT_KEYS if k != "value" or f.kind in _FAULT_VALUE}
                  for f in config.faults]
        if faults:
            data[FAULTS] = faults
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
        for entry in self._data.get(FAULTS, []):
            lines += ["", f"[[{FAULTS}]]", *(f"{key} = {_toml_value(value)}" for key, value in entry.items())]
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
