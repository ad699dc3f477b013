"""The schema: every key a scenario may set, what kind of value it holds, and where it goes in the
bound ``skyreach._core.SimulationConfig``.

That mapping (:attr:`Key.field`) is used both ways: :mod:`.build` converts a scenario to the bound
configuration through it, and :mod:`.resolve` reads the defaults back through it from C++'s
``SimulationConfig::paper_10hz()``, the one place the default values are written.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ScenarioError
from .kinds import (
    BoolKind,
    ChannelsKind,
    ChoiceKind,
    CountKind,
    FloatKind,
    GainKind,
    IndexKind,
    IndicesKind,
    IntKind,
    Kind,
    MatrixKind,
    ModeListKind,
    PathKind,
    PlantMatrixKind,
    SeedKind,
    Sha256Kind,
    SsMatrixKind,
    Value,
    VectorKind,
    to_plain,
)

#: The built-in scenario whose values are the defaults (read from C++: see :mod:`.resolve`).
DEFAULT_SCENARIO = "paper-10hz"

SECTIONS = ("simulation", "plant", "sensors", "excitation", "controller")
TOP_LEVEL_KEYS = ("name", "description")

# The plant's three exclusive descriptions: the SDOF convenience keys, the matrices M, C, K, or an
# identified continuous state-space model (ss_D, the feedthrough, may be left out).
SDOF_KEYS = ("mass", "natural_frequency_hz", "damping_ratio")
MATRIX_KEYS = ("M", "C", "K")
SS_KEYS = ("ss_A", "ss_B", "ss_C", "ss_D")
PLANT_FORMS = {"sdof": SDOF_KEYS, "matrix": MATRIX_KEYS, "state_space": SS_KEYS}
FORM_NAMES = {
    "sdof": f"the SDOF keys ({', '.join(SDOF_KEYS)})",
    "matrix": "the matrices M, C, K",
    "state_space": "a state-space model (ss_A, ss_B, ss_C, ss_D)",
}
# The defaults' plant is given by the SDOF keys (SimulationConfig::paper_10hz() builds it by
# PlantConfig::sdof).
DEFAULT_PLANT_FORM = "sdof"
# Flexible modes on an M, C, K (or SDOF) plant; absent or [] means none.
MODE_KEYS = ("mode_frequency_hz", "mode_damping", "mode_mass", "mode_dof")

#: The injected faults: a TOML array of tables ``[[faults]]`` (docs/guides/fault-injection.md;
#: cpp/include/skyreach/sim/faults.hpp says where each kind acts). Errors name the entry,
#: ``faults[2].duration``. A scenario without faults has no ``faults``.
FAULTS = "faults"
FAULT_KINDS = ("dropout", "stuck", "spike", "bias", "gain", "saturation")
FAULT_CHANNELS = ("gap", "geophone", "actuator")
# The kinds that need a value, and what it is.
FAULT_VALUE = {"spike": "its offset", "bias": "its offset", "gain": "its factor", "saturation": "its rail (+1 or -1)"}


@dataclass(frozen=True)
class Field:
    """Where a key's value goes in the bound configuration: ``config.<part>.<attr>``, or
    ``config.<attr>`` when ``part`` is "" (for a [[faults]] key: the attribute of a FaultConfig)."""

    part: str
    attr: str

    def get(self, config: Any) -> Any:
        return getattr(getattr(config, self.part) if self.part else config, self.attr)


@dataclass(frozen=True)
class Key:
    """Schema of one scenario key: its section and name, the kind of value it holds (a
    :class:`~.kinds.Kind`), its documentation and unit, and where it goes in the bound configuration.
    ``optional`` keys may be absent from a resolved scenario (their value is then derived)."""

    section: str
    name: str
    type: Kind
    doc: str
    unit: str = ""
    optional: bool = False
    #: The bound attribute this key sets; None for the keys only Python reads (the SDOF keys,
    #: converted by :data:`SDOF_PLANT`; the recorded file, whose arrays the core gets).
    field: Field | None = None
    #: The value an empty bound attribute stands for; None: the key is left out.
    empty: Value | None = None

    @property
    def dotted(self) -> str:
        """``section.name``, as written in ``--set`` and in error messages."""
        return f"{self.section}.{self.name}"

    @property
    def kind(self) -> str:
        """The name of the kind of value: ``float``, ``int``, ``choice``, ``dof``, ``matrix``, ..."""
        return self.type.name

    @property
    def choices(self) -> tuple[str, ...]:
        """The valid values of a choice key (else ())."""
        return self.type.choices

    def check(self, value: object) -> Value:
        """The value (plain, or numpy arrays and scalars) checked and in canonical form."""
        return self.type.check(self.dotted, to_plain(value))

    def read(self, config: Any) -> Value | None:
        """This key's value in a bound configuration, as the most compact value that converts to it
        exactly; None if the bound value is empty and stands for the key's absence."""
        assert self.field is not None, f"{self.dotted} has no bound attribute"
        value = self.type.from_bound(self.field.get(config))
        return self.empty if value is None else value


# The section of the bound configuration each scenario section goes to ("": SimulationConfig).
_PARTS = {
    "simulation": "",
    "plant": "plant",
    "sensors": "sensors",
    "excitation": "excitation",
    "controller": "controller",
    FAULTS: "",
}


def _k(
    section: str,
    name: str,
    kind: Kind,
    doc: str,
    unit: str = "",
    *,
    optional: bool = False,
    bound: bool = True,
    part: str | None = None,
    empty: Value | None = None,
) -> Key:
    field = Field(_PARTS[section] if part is None else part, name) if bound else None
    return Key(section, name, kind, doc, unit, optional, field, empty)


FLOAT, INT, INDEX, COUNT, SEED, BOOL = FloatKind(), IntKind(), IndexKind(), CountKind(), SeedKind(), BoolKind()
PATH, SHA256, CHANNELS = PathKind(), Sha256Kind(), ChannelsKind()
DOF, ACT, PARAMS = VectorKind("n"), VectorKind("r"), VectorKind("p")
KD = MatrixKind("n", "n", "n = {n} DOF")
PLACEMENT = MatrixKind("n", "r", "n = {n} DOF x r = {r} actuators")
PLANT_MATRIX = PlantMatrixKind("n", "n", "n = {n} DOF, from plant.M")
GAIN, MODES, INDICES, SS_MATRIX = GainKind(), ModeListKind(), IndicesKind(), SsMatrixKind()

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
    _k("simulation", "duration", FLOAT, "simulated time", "s"),
    _k("simulation", "engage_at", FLOAT, "time the adaptive controller is engaged (< 0 or > duration: never)", "s"),
    _k("simulation", "substeps", INT, "plant RK4 steps per control sample"),
    _k("simulation", "seed", SEED, "seed of the noise generators (std::mt19937_64)"),
    _k(
        "simulation",
        "integrator",
        ChoiceKind(("exact", "rk4")),
        "exact (matrix exponentials once per control sample; the default) or rk4 (the reference: substeps RK4 "
        "steps per sample)",
    ),
    _k(
        "simulation",
        "memory_limit_gb",
        FLOAT,
        "memory the records of one run may take in RAM; larger records go to disk as the run goes "
        "(0: half of this machine's physical memory)",
        "GB",
    ),
    _k("simulation", "record_every", COUNT, "record every m-th control sample (rows k = 0, m, 2m, ...)", "samples"),
    _k("simulation", "record", CHANNELS, "channels to record ([]: all; t is always recorded)"),
    _k(
        "simulation",
        "record_dtype",
        ChoiceKind(("float64", "float32")),
        "storage of the recorded real channels (t stays float64)",
    ),
    # [plant]  eq. (1): M x'' + C (x' - x0') + K (x - x0) + F phi(x' - x0') = B u
    _k("plant", "mass", FLOAT, "SDOF mass (with B normalised: kg per N/V)", "kg", optional=True, bound=False),
    _k(
        "plant",
        "natural_frequency_hz",
        FLOAT,
        "SDOF passive natural frequency sqrt(k/m)/(2 pi)",
        "Hz",
        optional=True,
        bound=False,
    ),
    _k("plant", "damping_ratio", FLOAT, "SDOF passive damping ratio c/(2 sqrt(k m))", "", optional=True, bound=False),
    _k("plant", "M", PLANT_MATRIX, "mass matrix, n x n SPD (instead of the SDOF keys)", "kg", optional=True),
    _k("plant", "C", PLANT_MATRIX, "damping matrix, n x n symmetric PSD", "N s/m", optional=True),
    _k("plant", "K", PLANT_MATRIX, "stiffness matrix, n x n symmetric PSD", "N/m", optional=True),
    _k("plant", "friction", DOF, "Coulomb friction level F_i per DOF", "N", empty=0.0),
    _k("plant", "friction_model", ChoiceKind(_FRICTION_MODELS), "friction law phi"),
    _k("plant", "static_friction_ratio", FLOAT, "F_s / F_c (stribeck, lugre)"),
    _k("plant", "stribeck_velocity", FLOAT, "Stribeck velocity v_s (stribeck, lugre)", "m/s"),
    _k("plant", "smoothing_velocity", FLOAT, "tanh regularisation velocity (stribeck)", "m/s"),
    _k("plant", "bristle_stiffness", FLOAT, "LuGre sigma0 per N of F", "1/m"),
    _k("plant", "bristle_damping", FLOAT, "LuGre sigma1 per N of F", "s/m"),
    _k(
        "plant",
        "stiffness_drift",
        FLOAT,
        "relative change of K over the run, linear in time: K(t) = K (1 + d t / duration), in (-1, 100] (-0.1: 10 % "
        "softer at the end; 0: constant; M, C, K plants only)",
    ),
    _k(
        "plant",
        "B",
        PLACEMENT,
        "actuator placement, n x r (default identity); for a state-space plant, the one the controller assumes",
        "N/V",
        optional=True,
    ),
    # Flexible modes the sensors see (M, C, K or SDOF plant): mode m adds eta_m to DOF mode_dof[m]'s gap
    # reading and eta_m' to its geophone, eta'' + 2 zeta w eta' + w^2 eta = (B u)_dof / mode_mass.
    _k(
        "plant",
        "mode_frequency_hz",
        MODES,
        "flexible modes: natural frequency w / (2 pi) per mode ([]: none)",
        "Hz",
        optional=True,
    ),
    _k("plant", "mode_damping", MODES, "flexible modes: damping ratio per mode", "", optional=True),
    _k(
        "plant",
        "mode_mass",
        MODES,
        "flexible modes: modal mass per mode (with B normalised: kg per N/V)",
        "kg",
        optional=True,
    ),
    _k("plant", "mode_dof", INDICES, "flexible modes: the DOF (0..n-1) each mode is seen on", "", optional=True),
    # Or the whole plant as an identified continuous model q' = ss_A q + ss_B w, y = ss_C q + ss_D w, with
    # inputs w = [u (r); x0 (n); x0' (n)] and outputs y = [gap x - x0 (n); absolute velocity x' (n)].
    _k(
        "plant",
        "ss_A",
        SS_MATRIX,
        "state-space plant: state matrix, nq x nq (instead of M, C, K or the SDOF keys; friction must be 0)",
        "SI",
        optional=True,
    ),
    _k(
        "plant",
        "ss_B",
        SS_MATRIX,
        "state-space plant: input matrix, nq x (r + 2n), inputs [u (V); x0 (m); x0' (m/s)]",
        "SI",
        optional=True,
    ),
    _k(
        "plant",
        "ss_C",
        SS_MATRIX,
        "state-space plant: output matrix, 2n x nq, outputs [gap (m); absolute velocity (m/s)]",
        "SI",
        optional=True,
    ),
    _k("plant", "ss_D", SS_MATRIX, "state-space plant: feedthrough, 2n x (r + 2n) ([]: none)", "SI", optional=True),
    # [sensors]
    _k("sensors", "geophone_frequency_hz", FLOAT, "natural frequency of the real geophone (eq. 15)", "Hz"),
    _k("sensors", "geophone_damping", FLOAT, "damping ratio of the real geophone"),
    _k("sensors", "geophone_gain", FLOAT, "geophone sensitivity before the ADC", "V/(m/s)"),
    _k("sensors", "gap_gain", FLOAT, "gap sensor sensitivity before the ADC", "V/m"),
    _k("sensors", "geophone_noise_density", FLOAT, "white geophone noise density", "(m/s)/sqrt(Hz)"),
    _k("sensors", "gap_noise_density", FLOAT, "white gap sensor noise density", "m/sqrt(Hz)"),
    _k("sensors", "anti_aliasing", BOOL, "2nd-order anti-aliasing filters on both sensors"),
    _k("sensors", "anti_aliasing_hz", FLOAT, "anti-aliasing corner", "Hz"),
    _k("sensors", "anti_aliasing_damping", FLOAT, "anti-aliasing damping ratio"),
    _k("sensors", "quantise", BOOL, "quantise at the ADC and DAC"),
    _k("sensors", "adc_bits", INT, "ADC resolution", "bit"),
    _k("sensors", "adc_range", FLOAT, "ADC range (+/-)", "V"),
    _k("sensors", "dac_bits", INT, "DAC resolution", "bit"),
    _k("sensors", "dac_range", FLOAT, "DAC range (+/-)", "V"),
    _k("sensors", "delay_samples", INT, "control samples between measuring and applying u", "samples"),
    _k(
        "sensors",
        "base_sensor",
        ChoiceKind(_BASE_SENSORS),
        "base velocity sensor, read by the model-reference law only: ideal, or valid only below its bandwidth",
    ),
    _k("sensors", "base_sensor_bandwidth_hz", FLOAT, "band_limited base sensor: low-pass corner", "Hz"),
    _k("sensors", "base_sensor_damping", FLOAT, "band_limited base sensor: low-pass damping ratio"),
    _k("sensors", "base_sensor_gain", FLOAT, "band_limited base sensor sensitivity before the ADC", "V/(m/s)"),
    _k("sensors", "base_sensor_noise_density", FLOAT, "band_limited base sensor white noise density", "(m/s)/sqrt(Hz)"),
    # [excitation]  base motion x0(t)
    _k("excitation", "kind", ChoiceKind(_EXCITATION_KINDS), "base motion"),
    _k("excitation", "frequency_hz", FLOAT, "sine frequency", "Hz"),
    _k("excitation", "amplitude", FLOAT, "sine displacement amplitude", "m"),
    _k("excitation", "phase", FLOAT, "sine phase", "rad"),
    _k("excitation", "random_rms", FLOAT, "band-limited random displacement RMS", "m"),
    _k("excitation", "band_low_hz", FLOAT, "random band, lower edge", "Hz"),
    _k("excitation", "band_high_hz", FLOAT, "random band, upper edge", "Hz"),
    _k("excitation", "ambient_rms", FLOAT, "broadband ambient displacement RMS, added to any kind", "m"),
    _k("excitation", "ambient_low_hz", FLOAT, "ambient band, lower edge", "Hz"),
    _k("excitation", "ambient_high_hz", FLOAT, "ambient band, upper edge", "Hz"),
    _k("excitation", "direction", DOF, "weight of the base motion per DOF", empty=1.0),
    _k(
        "excitation",
        "recorded_file",
        PATH,
        "kind = recorded: .npz with base_displacement (samples x n) [and base_velocity], or a text table "
        "(one column per DOF); relative paths are relative to the scenario file",
        optional=True,
        bound=False,
    ),
    _k(
        "excitation",
        "recorded_sha256",
        SHA256,
        "SHA-256 of recorded_file's content, recorded by a run; a re-run refuses a file whose content differs "
        "(setting recorded_file again clears it)",
        optional=True,
        bound=False,
    ),
    # [controller]  the model-reaching adaptive controller (or the model-reference baseline)
    _k(
        "controller",
        "law",
        ChoiceKind(_LAWS),
        "model_reaching (the paper's) or model_reference (refs [14]-[16]: tracks a reference model driven by "
        "the base sensor)",
        part="",
    ),
    _k("controller", "precision", ChoiceKind(_PRECISIONS), "the controller's arithmetic", part=""),
    _k("controller", "sample_rate_hz", FLOAT, "control rate", "Hz"),
    _k("controller", "target_frequency_hz", DOF, "skyhook target natural frequency (eq. 2)", "Hz"),
    _k("controller", "target_damping", DOF, "skyhook target damping ratio"),
    _k(
        "controller",
        "tracking_bandwidth_hz",
        DOF,
        "model_reference law: Lambda / (2 pi) of its error s = e' + Lambda e",
        "Hz",
        part="",
    ),
    _k("controller", "kd", KD, "k_d of eq. (10), n x n SPD", "V s/m"),
    _k(
        "controller",
        "P",
        GAIN,
        "adaptation gain of eq. (12): a number (c I), a diagonal (p entries, or one gain per block K, C, M, F), "
        "or p x p",
    ),
    _k("controller", "initial_estimates", PARAMS, "a-hat(0), in the order of eq. (18)"),
    _k(
        "controller",
        "adaptation",
        BOOL,
        "adapt a-hat by eq. (12); false: a-hat stays at initial_estimates (a fixed-gain controller)",
    ),
    _k("controller", "geophone_correction", BOOL, "correct the geophone to corrected_frequency_hz (section III)"),
    _k("controller", "geophone_frequency_hz", DOF, "raw geophone corner the correction network assumes", "Hz"),
    _k("controller", "geophone_damping", DOF, "raw geophone damping the correction network assumes"),
    _k("controller", "corrected_frequency_hz", DOF, "corner after the correction network", "Hz"),
    _k("controller", "corrected_damping", DOF, "damping after the correction network"),
    _k("controller", "allow_unstable_geophone", BOOL, "accept a geophone/target pair violating eq. (17)"),
    _k("controller", "relative_velocity_pole_hz", FLOAT, "pole of the s/(1 + tau s) relative-velocity estimator", "Hz"),
    _k("controller", "stiffness_structure", ChoiceKind(_STRUCTURES), "parameterisation of K-hat"),
    _k("controller", "damping_structure", ChoiceKind(_STRUCTURES), "parameterisation of C-hat"),
    _k("controller", "mass_structure", ChoiceKind(_STRUCTURES), "parameterisation of M-hat"),
    _k("controller", "friction_term", BOOL, "carry the friction term F sgn(d') (Fig. 5 vs Fig. 6)"),
    _k(
        "controller",
        "B",
        PLACEMENT,
        "actuator placement the controller assumes (default: plant.B)",
        "N/V",
        optional=True,
    ),
    _k("controller", "output_min", ACT, "actuator range, lower end, <= 0 (-inf: no clamp)", "V"),
    _k("controller", "output_max", ACT, "actuator range, upper end, >= 0 (inf: no clamp)", "V"),
    _k("controller", "fault_output", ChoiceKind(_FAULT_OUTPUTS), "output while a sample is faulted"),
    _k("controller", "freeze_adaptation_when_saturated", BOOL, "hold a-hat while the output is clamped"),
    _k("controller", "reseat_after_fault", BOOL, "re-seat the manifold (sigma = 0) after a faulted sample"),
    # Robust adaptation (docs/guides/robust-adaptation.md; all off in paper-10hz: the paper's law exactly)
    _k(
        "controller",
        "projection",
        ChoiceKind(_PROJECTIONS),
        "robust: keep a-hat in a box (projection_min/max) or an ellipsoid (projection_radius around "
        "nominal_estimates) by the Lavretsky-Wise projection; none: the paper's law",
    ),
    _k(
        "controller",
        "projection_min",
        PARAMS,
        "robust, projection = box: lower bound per parameter",
        "SI",
        optional=True,
    ),
    _k(
        "controller",
        "projection_max",
        PARAMS,
        "robust, projection = box: upper bound per parameter",
        "SI",
        optional=True,
    ),
    _k(
        "controller",
        "projection_radius",
        PARAMS,
        "robust, projection = ellipsoid: semi-axis per parameter around nominal_estimates (equal: a ball)",
        "SI",
        optional=True,
    ),
    _k(
        "controller",
        "projection_tolerance",
        FLOAT,
        "robust: boundary layer eps of the projection (the step's outward part fades over the outer 1/(1 + eps) "
        "of the set)",
    ),
    _k(
        "controller",
        "nominal_estimates",
        PARAMS,
        "robust: a0, the ellipsoid's centre and the leakage target (default: initial_estimates)",
        "SI",
        optional=True,
    ),
    _k("controller", "dead_zone", FLOAT, "robust: dead-zone on sigma-hat in the update of eq. (12) (0: off)", "m/s"),
    _k(
        "controller",
        "leakage",
        ChoiceKind(_LEAKAGES),
        "robust: leakage toward nominal_estimates: sigma (-rate (a-hat - a0)), e (-rate |sigma-hat| (a-hat - a0)) "
        "or none",
    ),
    _k("controller", "leakage_rate", FLOAT, "robust: leakage rate, 1/s (sigma) or 1/m (e)", "1/s | 1/m"),
    _k(
        "controller",
        "friction_boundary_layer",
        FLOAT,
        "robust: phi of the friction signal sat(d'/phi) instead of sgn(d') (0: sgn, the paper's)",
        "m/s",
    ),
    _k(
        "controller",
        "max_relative_displacement",
        DOF,
        "plausible gap-sensor range: a larger |sample| is an input fault, like NaN (default 1 m)",
        "m",
        optional=True,
    ),
    _k(
        "controller",
        "max_geophone_velocity",
        DOF,
        "plausible geophone range: a larger |sample| is an input fault, like NaN (default 10 m/s)",
        "m/s",
        optional=True,
    ),
    _k(
        "controller",
        "max_base_velocity",
        DOF,
        "model_reference law: plausible base-sensor range, beyond it an input fault (default 10 m/s)",
        "m/s",
        optional=True,
    ),
    # Sensor faults beyond NaN and range (docs/guides/sensor-faults.md; all off by default)
    _k(
        "controller",
        "clip_samples",
        INT,
        "sensor faults: a reading at clip_fraction of full scale (max_relative_displacement, max_geophone_velocity) "
        "for this many samples in a row is clipped (0: off)",
        "samples",
    ),
    _k("controller", "clip_fraction", FLOAT, "sensor faults: the fraction of full scale that counts as clipped"),
    _k(
        "controller",
        "frozen_samples",
        INT,
        "sensor faults: a reading bit-identical for this many samples in a row is frozen (0: off)",
        "samples",
    ),
    _k(
        "controller",
        "max_displacement_slew",
        DOF,
        "sensor faults: the gap reading's slew limit; faster is a spike (absent or 0: off)",
        "m/s",
        optional=True,
    ),
    _k(
        "controller",
        "max_geophone_slew",
        DOF,
        "sensor faults: the geophone reading's slew limit; faster is a spike (absent or 0: off)",
        "m/s^2",
        optional=True,
    ),
    _k(
        "controller",
        "disconnect_samples",
        INT,
        "sensor faults: window in which a flat geophone with a moving gap is a disconnected geophone (0: off)",
        "samples",
    ),
    _k(
        "controller",
        "disconnect_geophone_range",
        FLOAT,
        "sensor faults: the geophone is flat when its range over the window is below this",
        "m/s",
    ),
    _k(
        "controller",
        "disconnect_gap_range",
        FLOAT,
        "sensor faults: the gap moves when its range over the window exceeds this",
        "m",
    ),
    _k(
        "controller",
        "disengage_after_faults",
        INT,
        "sensor faults: disengage after this many faulted samples in a row (0: never)",
        "samples",
    ),
    _k(
        "controller",
        "recovery_samples",
        INT,
        "sensor faults: good samples at the safe output, a-hat held, while the front end settles after a fault "
        "(0: resume at once)",
        "samples",
    ),
)

#: The keys of each ``[[faults]]`` entry (attributes of a bound FaultConfig).
FAULT_SCHEMA: tuple[Key, ...] = (
    _k(
        FAULTS,
        "kind",
        ChoiceKind(FAULT_KINDS),
        "dropout (reads 0), stuck (holds its value at start), spike (value added on one sample), bias (value "
        "added), gain (multiplied by value) or saturation (at the converter's rail)",
    ),
    _k(
        FAULTS,
        "channel",
        ChoiceKind(FAULT_CHANNELS),
        "gap sensor or geophone reading (at the ADC's input: the ADC then clamps), or actuator drive (at the DAC)",
    ),
    _k(FAULTS, "index", INDEX, "the DOF (gap, geophone) or the actuator, from 0 (default 0)", optional=True),
    _k(FAULTS, "start", FLOAT, "first time the fault acts: the samples start <= t_k < start + duration", "s"),
    _k(FAULTS, "duration", FLOAT, "how long it acts (spike: one sample, the default)", "s", optional=True),
    _k(
        FAULTS,
        "value",
        FLOAT,
        "bias, spike: offset in the channel's unit (gap m, geophone m/s, actuator V); gain: factor (0 dead, -1 "
        "reversed); saturation: +1 upper rail, -1 lower; dropout, stuck: none",
        "SI",
        optional=True,
    ),
)
FAULT_KEYS = {k.name: k for k in FAULT_SCHEMA}

BY_SECTION: dict[str, dict[str, Key]] = {s: {} for s in SECTIONS}
for _key in SCHEMA:
    BY_SECTION[_key.section][_key.name] = _key
del _key
# Every key a resolved scenario must hold has a bound attribute to read its default from.
assert all(k.optional or k.field is not None for k in SCHEMA)


def keys(section: str | None = None) -> list[Key]:
    """The schema: every key a scenario may set (of one section, if given)."""
    if section is None:
        return list(SCHEMA)
    if section == FAULTS:  # the keys of each [[faults]] entry
        return list(FAULT_SCHEMA)
    if section not in BY_SECTION:
        raise ScenarioError(section, f"unknown section; valid sections are {', '.join(SECTIONS)}")
    return list(BY_SECTION[section].values())


def _shortest(x: float, exact: Callable[[float], bool]) -> float | None:
    """The shortest decimal near ``x`` (1 to 17 significant digits, 17 being ``x`` itself) that
    ``exact`` accepts, or None."""
    for digits in range(1, 18):
        candidate = float(f"{x:.{digits}g}")
        if exact(candidate):
            return candidate
    return None


class SdofPlant:
    """The SDOF keys: with plant.friction, C++'s ``PlantConfig.sdof(m, f, zeta, F)`` makes the
    1-DOF plant k = m (2 pi f)^2, c = 2 zeta sqrt(k m) from them. They have no bound attribute of
    their own: :meth:`to_bound` gives the matrices, :meth:`from_bound` reads the keys back."""

    def to_bound(self, plant: Mapping[str, Any], friction: float) -> dict[str, np.ndarray]:
        """plant.M, C, K of the SDOF keys in ``plant``; C++ range-checks them, naming the key."""
        from .. import _core

        try:
            p = _core.PlantConfig.sdof(
                float(plant["mass"]), float(plant["natural_frequency_hz"]), float(plant["damping_ratio"]), friction
            )
        except ValueError as e:  # "plant.<key>: ...": C++ names the SDOF key at fault
            key, _, message = " ".join(str(e).split()).partition(": ")
            raise ScenarioError(key, message) from None
        except TypeError as e:
            raise ScenarioError("plant.mass", " ".join(str(e).split())) from None
        return {f"plant.{k}": np.asarray(getattr(p, k)) for k in MATRIX_KEYS}

    def from_bound(self, plant: Any) -> dict[str, float] | None:
        """The SDOF keys that make exactly the bound plant's M, C, K (each the shortest decimal that
        does), or None if it is not a 1-DOF plant they can make."""
        from .. import _core

        M, C, K = (np.asarray(getattr(plant, k), dtype=float) for k in MATRIX_KEYS)
        if plant.state_space or not M.shape == C.shape == K.shape == (1, 1):
            return None
        m, c, k = float(M[0, 0]), float(C[0, 0]), float(K[0, 0])
        if not (math.isfinite(m) and m > 0 and math.isfinite(k) and k > 0 and math.isfinite(c)):
            return None

        def built(f: float, zeta: float) -> tuple[float, float]:
            try:
                q = _core.PlantConfig.sdof(m, f, zeta, 0.0)
            except ValueError:
                return math.nan, math.nan
            return float(q.K[0, 0]), float(q.C[0, 0])

        f = _shortest(math.sqrt(k / m) / (2 * math.pi), lambda f: built(f, 0.0)[0] == k)
        zeta = None if f is None else _shortest(c / (2 * math.sqrt(k * m)), lambda z: built(f, z)[1] == c)
        if f is None or zeta is None:
            return None
        return {"mass": m, "natural_frequency_hz": f, "damping_ratio": zeta}


#: The converter of the SDOF keys.
SDOF_PLANT = SdofPlant()
