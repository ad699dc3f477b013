"""The controller and the rig as FMI 2.0 or 3.0 co-simulation FMUs:
``skyreach fmu --scenario S [--fmi 3] [--what rig] --out F.fmu``.

The FMUs' binary is built from ``skyreach::core`` by the project's CMake (``SKYREACH_BUILD_FMU``, into
the wheel on Linux x86-64: cpp/fmu/), one per FMI version for both FMUs, so exporting needs no
compiler: this module writes the zip around it, following the Modelica Association's conventions
(Reference-FMUs)::

    modelDescription.xml                 the variables, the scenario's values as start values
    binaries/linux64/skyreach_controller.so   (skyreach_rig.so; FMI 3.0: binaries/x86_64-linux/)
    resources/model.txt                  the same start values, for the binary (which model, sizes, values)

**The controller FMU** (cpp/fmu/controller_model.hpp numbers its variables the same way, from the
same list, ``_core.config_field_names()``):

- inputs ``gap[i]`` (m) and ``geophone[i]`` (m/s) per DOF, and ``engage`` (rising edge: engage(),
  falling: disengage());
- outputs ``u[j]`` (V) per actuator, ``sigma[i]`` (m/s, eq. 16) per DOF, ``status`` (the StepStatus
  code of the last sample) and ``a_hat[k]`` (eq. 18 order, named in the description);
- parameters: every controller key of the scenario, ``controller.<key>`` (vectors ``[i]``,
  matrices ``[i,j]``, 0-based; choices as strings), with the scenario's units.

**The rig FMU** (cpp/fmu/rig_model.hpp; its parameters are ``_core.rig_field_names()``, the plant,
sensors and excitation keys and what the rig takes from the rest of the scenario):

- inputs ``u[j]`` (V), the DAC command, and ``base_displacement_input[i]`` (m) and
  ``base_velocity_input[i]`` (m/s), read when the parameter ``base_input`` is true (else the base
  moves as the scenario's excitation);
- outputs ``gap[i]`` and ``geophone[i]`` as the ADCs deliver them (wire them to the controller
  FMU's inputs), ``measured_base_velocity[i]``, and the true ``platform_displacement``,
  ``platform_velocity``, ``relative_displacement``, ``base_displacement``, ``base_velocity``,
  ``target_displacement`` and ``target_velocity`` per DOF and ``applied_control[j]`` (the DAC output
  applied now), named as a run's record channels.

``doStep(h)`` runs round(h fs) samples with the inputs held, and refuses a step that is not a
multiple of 1/fs. A bad parameter fails ExitInitializationMode with the logger message naming the
field, as ``configure()`` does.
"""

from __future__ import annotations

import hashlib
import io
import os
import uuid
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

from . import _core
from .scenario import Scenario
from .scenario.schema import BY_SECTION
from .simulation import ScenarioLike, _as_scenario, validate_scenario

__all__ = [
    "FMI_VERSIONS",
    "FMU_KINDS",
    "FmuError",
    "binary_path",
    "controller_variables",
    "export_fmu",
    "rig_variables",
]

#: The FMI versions an FMU can be exported for.
FMI_VERSIONS = (2, 3)
#: The FMUs: the model-reaching controller, and the rig it runs on (``--what``).
FMU_KINDS = ("controller", "rig")
# Where each version puts the binary (FMI 2.0: 2.1.3 "linux64"; FMI 3.0: 2.5.1.1, the platform tuple).
_PLATFORM = {2: "linux64", 3: "x86_64-linux"}
# FMI 3.0's names of the FMI 2.0 types.
_FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
# The binary's name in the wheel; in an FMU it is named for the FMU's modelIdentifier.
_BINARY = "skyreach_fmu"
MODEL_IDENTIFIER = {"controller": "skyreach_controller", "rig": "skyreach_rig"}
# The resource file's first line: which model the binary builds (cpp/fmu/session.hpp).
_MAGIC = {"controller": "skyreach-controller-fmu 1", "rig": "skyreach-rig-fmu 1"}
_RESOURCE = "resources/model.txt"
# Value references: cpp/fmu/controller_model.hpp and rig_model.hpp, the one numbering, written there.
VR_TIME, VR_ENGAGE, VR_STATUS, VR_GAP, VR_GEOPHONE, VR_U, VR_SIGMA, VR_ESTIMATES = 0, 1, 2, 100, 200, 300, 400, 10000
VR_BASE_INPUT, VR_RIG_U, VR_BASE_X_IN, VR_BASE_V_IN = 1, 100, 200, 300
# The rig's per-DOF outputs from 400 in steps of 100, in this order, then applied_control (per actuator).
RIG_OUTPUTS = (
    ("gap", "m", "gap sensor reading d = x - x0 after the ADC"),
    ("geophone", "m/s", "raw geophone reading after the ADC"),
    ("measured_base_velocity", "m/s", "base-velocity sensor reading after the ADC"),
    ("platform_displacement", "m", "true platform displacement x"),
    ("platform_velocity", "m/s", "true platform velocity x'"),
    ("relative_displacement", "m", "true relative displacement x - x0"),
    ("base_displacement", "m", "base displacement x0 the rig moves with"),
    ("base_velocity", "m/s", "base velocity x0' the rig moves with"),
    ("target_displacement", "m", "ideal skyhook target's displacement (eq. 2)"),
    ("target_velocity", "m/s", "ideal skyhook target's velocity (eq. 2)"),
)
VR_RIG_OUTPUTS, VR_APPLIED = 400, 1400
VR_FIELDS, FIELD_STRIDE, MAX_DOFS = 1000000, 10000, 100
_INT32 = 2**31 - 1
_BINARIES = Path(__file__).with_name("fmu_binaries")
_DESCRIPTION = {
    "controller": "skyreach model-reaching adaptive controller (Zuo, Slotine and Nayfeh), scenario ",
    "rig": "skyreach rig (plant, friction, sensors, converters, delay, skyhook target), scenario ",
}


class FmuError(ValueError):
    """An FMU cannot be exported: the message names the key or the option and the fix."""


def binary_path(fmi: int = 2) -> Path:
    """The FMU binary the wheel carries for FMI version ``fmi``, both FMUs' (built by CMake's
    SKYREACH_BUILD_FMU)."""
    path = _BINARIES / f"fmi{fmi}" / f"{_BINARY}.so"
    if not path.exists():
        raise FmuError(
            f"--fmi {fmi}: this installation has no FMU binary ({path}); it is built into the Linux x86-64 wheel "
            "(CMake option SKYREACH_BUILD_FMU, with the fmpy package's FMI headers)"
        )
    return path


def _unit(key: str) -> str:
    section, _, name = key.partition(".")
    k = BY_SECTION.get(section, {}).get(name)
    unit = k.unit if k is not None else ""
    # Units FMI can carry: a name without alternatives; "SI" (per parameter) and "a | b" are not.
    return "" if unit in ("", "SI") or "|" in unit else unit


def _sizes(sc: Scenario) -> tuple[int, int]:
    """The scenario's DOF and actuators, within what the FMUs' value references number (MAX_DOFS)."""
    n, r = sc.n_dof, sc.n_actuators
    if max(n, r) > MAX_DOFS:
        raise FmuError(f"plant: the FMU takes at most {MAX_DOFS} DOF and actuators, this scenario has {n} and {r}")
    return n, r


def controller_variables(sc: Scenario) -> list[dict[str, Any]]:
    """Every variable of the controller FMU of scenario ``sc``: name, value reference, FMI type
    (Real, Integer, Boolean, String), causality, variability, start value, unit, description."""
    cfg = sc.to_config()
    n, r = _sizes(sc)
    names = [str(x) for x in cfg.param_names()]
    out: list[dict[str, Any]] = [
        _var("engage", VR_ENGAGE, "Boolean", "input", "discrete", False, "", "engage the controller (rising edge)")
    ]
    for i in range(n):
        out.append(
            _var(f"gap[{i}]", VR_GAP + i, "Real", "input", "continuous", 0.0, "m", f"gap sensor d = x - x0, DOF {i}")
        )
    for i in range(n):
        out.append(
            _var(f"geophone[{i}]", VR_GEOPHONE + i, "Real", "input", "continuous", 0.0, "m/s", f"raw geophone, DOF {i}")
        )
    for j in range(r):
        out.append(
            _var(f"u[{j}]", VR_U + j, "Real", "output", "discrete", None, "V", f"actuator command, actuator {j}")
        )
    for i in range(n):
        out.append(
            _var(f"sigma[{i}]", VR_SIGMA + i, "Real", "output", "discrete", None, "m/s", f"sigma-hat (eq. 16), DOF {i}")
        )
    out.append(
        _var("status", VR_STATUS, "Integer", "output", "discrete", None, "", "StepStatus of the last sample (0: OK)")
    )
    for k, name in enumerate(names):
        out.append(_var(f"a_hat[{k}]", VR_ESTIMATES + k, "Real", "output", "discrete", None, "", f"a-hat: {name}"))
    return out + _parameters(_fields("controller", cfg))


def rig_variables(sc: Scenario) -> list[dict[str, Any]]:
    """Every variable of the rig FMU of scenario ``sc``, as :func:`controller_variables` lists the
    controller's: the command and base inputs, the sensor readings and true motion, and the
    parameters ``_core.rig_field_names()`` with ``base_input``."""
    cfg = sc.to_config()
    n, r = _sizes(sc)
    recorded = sc.get_key("excitation.kind") == "recorded"
    out: list[dict[str, Any]] = [
        _var(
            "base_input",
            VR_BASE_INPUT,
            "Boolean",
            "parameter",
            "fixed",
            recorded,
            "",
            "true: the base moves as the inputs base_displacement_input and base_velocity_input; false: as the "
            "scenario's excitation",
        )
    ]
    for j in range(r):
        out.append(_var(f"u[{j}]", VR_RIG_U + j, "Real", "input", "continuous", 0.0, "V", f"DAC command, actuator {j}"))
    for i in range(n):
        out.append(
            _var(
                f"base_displacement_input[{i}]",
                VR_BASE_X_IN + i,
                "Real",
                "input",
                "continuous",
                0.0,
                "m",
                f"base displacement x0 (read when base_input), DOF {i}",
            )
        )
    for i in range(n):
        out.append(
            _var(
                f"base_velocity_input[{i}]",
                VR_BASE_V_IN + i,
                "Real",
                "input",
                "continuous",
                0.0,
                "m/s",
                f"base velocity x0' (read when base_input), DOF {i}",
            )
        )
    for o, (name, unit, what) in enumerate(RIG_OUTPUTS):
        for i in range(n):
            vr = VR_RIG_OUTPUTS + 100 * o + i
            out.append(_var(f"{name}[{i}]", vr, "Real", "output", "discrete", None, unit, f"{what}, DOF {i}"))
    for j in range(r):
        out.append(
            _var(
                f"applied_control[{j}]",
                VR_APPLIED + j,
                "Real",
                "output",
                "discrete",
                None,
                "V",
                f"DAC output applied now (the command of sensors.delay_samples ago), actuator {j}",
            )
        )
    return out + _parameters(_fields("rig", cfg))


def _fields(what: str, cfg: Any) -> list[tuple[str, Any]]:
    """A model's configuration fields [(key, value)] in the binary's order, from a SimulationConfig:
    the controller's ``controller.<field>``, the rig's keys (plant.M is cfg.plant.M, simulation.seed
    is cfg.seed)."""
    if what == "controller":
        return [(f"controller.{field}", getattr(cfg.controller, field)) for field in _core.config_field_names()]
    out = []
    for key in _core.rig_field_names():
        section, _, name = key.partition(".")
        out.append((key, getattr(cfg if section == "simulation" else getattr(cfg, section), name)))
    return out


def _parameters(fields: list[tuple[str, Any]]) -> list[dict[str, Any]]:
    """The parameters of a model's field list [(key, value)]: field f's element e (row-major) has the
    value reference VR_FIELDS + FIELD_STRIDE f + e, as cpp/fmu/fmu_model.hpp reads it."""
    out: list[dict[str, Any]] = []
    for f, (key, value) in enumerate(fields):
        unit = _unit(key)
        base = VR_FIELDS + f * FIELD_STRIDE
        if isinstance(value, bool):
            out.append(_var(key, base, "Boolean", "parameter", "fixed", value, "", key))
        elif isinstance(value, int):
            if not -_INT32 - 1 <= value <= _INT32:
                raise FmuError(f"{key}: {value} does not fit the FMU's 32-bit Integer; use a value below 2**31")
            out.append(_var(key, base, "Integer", "parameter", "fixed", value, "", key))
        elif isinstance(value, float):
            out.append(_var(key, base, "Real", "parameter", "fixed", value, unit, key))
        elif isinstance(value, str):
            out.append(_var(key, base, "String", "parameter", "fixed", value, "", key))
        elif isinstance(value, list):  # a list of integers (plant.mode_dof)
            if len(value) > FIELD_STRIDE:
                raise FmuError(f"{key}: {len(value)} elements; the FMU takes at most {FIELD_STRIDE} per key")
            for e, v in enumerate(value):
                out.append(_var(f"{key}[{e}]", base + e, "Integer", "parameter", "fixed", int(v), "", key))
        else:
            a = np.asarray(value, dtype=float)
            if a.size > FIELD_STRIDE:
                raise FmuError(f"{key}: {a.size} elements; the FMU takes at most {FIELD_STRIDE} per key")
            for e, v in enumerate(a.reshape(-1)):  # row-major, as fmu_model.hpp reads it
                index = f"[{e}]" if a.ndim == 1 else f"[{e // a.shape[1]},{e % a.shape[1]}]"
                out.append(_var(key + index, base + e, "Real", "parameter", "fixed", float(v), unit, key))
    return out


def _var(
    name: str, vr: int, kind: str, causality: str, variability: str, start: Any, unit: str, description: str
) -> dict[str, Any]:
    return {
        "name": name,
        "vr": vr,
        "type": kind,
        "causality": causality,
        "variability": variability,
        "start": start,
        "unit": unit,
        "description": description,
    }


def _text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)  # shortest exact round trip
    return str(v)


def _attributes(v: Mapping[str, Any]) -> str:
    """A variable's XML attributes, the same in FMI 2.0 and 3.0: name, value reference, description,
    causality, variability, and initial (exact for a parameter, calculated for an output)."""
    attrs = f'name={quoteattr(v["name"])} valueReference="{v["vr"]}" description={quoteattr(v["description"])} '
    attrs += f'causality="{v["causality"]}" variability="{v["variability"]}"'
    if v["causality"] == "parameter":
        attrs += ' initial="exact"'
    elif v["causality"] == "output":
        attrs += ' initial="calculated"'
    return attrs


def _resources(what: str, sc: Scenario, cfg: Any, variables: list[dict[str, Any]]) -> str:
    """resources/model.txt: what the binary starts from (the same values as the start values): the
    model, its sizes, each array field's shape (from ``cfg``, the scenario's SimulationConfig), then every
    parameter's value."""
    lines = [_MAGIC[what], f"dofs {sc.n_dof}", f"actuators {sc.n_actuators}"]
    for f, (_, value) in enumerate(_fields(what, cfg)):
        if isinstance(value, list):
            lines.append(f"shape {f} {len(value)} 1")
        elif isinstance(value, np.ndarray):
            rows = value.shape[0]
            cols = value.shape[1] if value.ndim == 2 else 1
            lines.append(f"shape {f} {rows} {cols}")
    for v in variables:
        if v["causality"] == "parameter":
            value = ("1" if v["start"] else "0") if v["type"] == "Boolean" else _text(v["start"])
            lines.append(f"{v['type'].lower()} {v['vr']} {value}")
    return "\n".join(lines) + "\n"


def _model_description_2(what: str, sc: Scenario, variables: list[dict[str, Any]], guid: str) -> str:
    fs = float(sc.get_key("controller.sample_rate_hz"))
    units = sorted({v["unit"] for v in variables if v["unit"]})
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<fmiModelDescription",
        '  fmiVersion="2.0"',
        f'  modelName="{MODEL_IDENTIFIER[what]}"',
        f'  guid="{guid}"',
        f"  description={quoteattr(_DESCRIPTION[what] + sc.name)}",
        f'  generationTool="skyreach {_core.__version__}"',
        '  variableNamingConvention="flat"',
        '  numberOfEventIndicators="0">',
        f'  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER[what]}" canHandleVariableCommunicationStepSize="true" '
        'canGetAndSetFMUstate="true" canSerializeFMUstate="false" canNotUseMemoryManagementFunctions="true" '
        'canInterpolateInputs="false"/>',
        "  <UnitDefinitions>",
        *(f"    <Unit name={quoteattr(u)}/>" for u in units),
        "  </UnitDefinitions>",
        f'  <DefaultExperiment startTime="0" stepSize="{repr(1.0 / fs)}"/>',
        "  <ModelVariables>",
    ]
    outputs = []
    for index, v in enumerate(variables, start=1):
        attrs = _attributes(v)
        if v["causality"] == "output":
            outputs.append(index)
        inner = ""
        if v["start"] is not None:
            inner += f" start={quoteattr(_text(v['start']))}"
        if v["unit"]:
            inner += f" unit={quoteattr(v['unit'])}"
        lines.append(f"    <ScalarVariable {attrs}>")
        lines.append(f"      <{v['type']}{inner}/>")
        lines.append("    </ScalarVariable>")
    lines += [
        "  </ModelVariables>",
        "  <ModelStructure>",
        "    <Outputs>",
        *(f'      <Unknown index="{i}"/>' for i in outputs),
        "    </Outputs>",
        "    <InitialUnknowns>",
        *(f'      <Unknown index="{i}"/>' for i in outputs),
        "    </InitialUnknowns>",
        "  </ModelStructure>",
        "</fmiModelDescription>",
    ]
    return "\n".join(lines) + "\n"


def _model_description_3(what: str, sc: Scenario, variables: list[dict[str, Any]], token: str) -> str:
    fs = float(sc.get_key("controller.sample_rate_hz"))
    units = sorted({v["unit"] for v in variables if v["unit"]} | {"s"})
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<fmiModelDescription",
        '  fmiVersion="3.0"',
        f'  modelName="{MODEL_IDENTIFIER[what]}"',
        f'  instantiationToken="{token}"',
        f"  description={quoteattr(_DESCRIPTION[what] + sc.name)}",
        f'  generationTool="skyreach {_core.__version__}"',
        '  variableNamingConvention="flat">',
        f'  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER[what]}" canHandleVariableCommunicationStepSize="true" '
        'canGetAndSetFMUState="true" canSerializeFMUState="false" hasEventMode="false" '
        'canReturnEarlyAfterIntermediateUpdate="false"/>',
        "  <UnitDefinitions>",
        *(f"    <Unit name={quoteattr(u)}/>" for u in units),
        "  </UnitDefinitions>",
        f'  <DefaultExperiment startTime="0" stepSize="{repr(1.0 / fs)}"/>',
        "  <ModelVariables>",
        f'    <Float64 name="time" valueReference="{VR_TIME}" causality="independent" variability="continuous" '
        'description="simulation time" unit="s"/>',
    ]
    outputs = []
    for v in variables:
        kind = _FMI3_TYPE[v["type"]]
        attrs = _attributes(v)
        if v["causality"] == "output":
            outputs.append(v["vr"])
        if v["unit"]:
            attrs += f" unit={quoteattr(v['unit'])}"
        if v["start"] is None:
            lines.append(f"    <{kind} {attrs}/>")
        elif kind == "String":  # FMI 3.0: a string's start is an element
            lines.append(f"    <{kind} {attrs}><Start value={quoteattr(_text(v['start']))}/></{kind}>")
        else:
            lines.append(f"    <{kind} {attrs} start={quoteattr(_text(v['start']))}/>")
    lines += [
        "  </ModelVariables>",
        "  <ModelStructure>",
        *(f'    <Output valueReference="{vr}"/>' for vr in outputs),
        *(f'    <InitialUnknown valueReference="{vr}"/>' for vr in outputs),
        "  </ModelStructure>",
        "</fmiModelDescription>",
    ]
    return "\n".join(lines) + "\n"


def export_fmu(scenario: ScenarioLike, out: str | os.PathLike[str], *, fmi: int = 2, what: str = "controller") -> Path:
    """Writes the ``what`` FMU ("controller" or "rig") of ``scenario`` to ``out`` (a .fmu zip) and
    returns its path. The scenario's keys are the parameters' start values, validated by the C++ core
    first (an error names the key). The controller FMU is the model-reaching law in double precision;
    the rig FMU carries no injected faults."""
    if what not in FMU_KINDS:
        raise FmuError(f"--what: the FMUs are {', '.join(FMU_KINDS)}; got {what!r}")
    if fmi not in FMI_VERSIONS:
        raise FmuError(f"--fmi: FMI {fmi} is not built yet; available: {', '.join(map(str, FMI_VERSIONS))}")
    sc = _as_scenario(scenario, None)
    if what == "controller" and sc.get_key("controller.law") != "model_reaching":
        raise FmuError(
            "controller.law: the controller FMU is the model-reaching law; set controller.law = 'model_reaching'"
        )
    if what == "controller" and sc.get_key("controller.precision") != "double":
        raise FmuError(
            "controller.precision: the controller FMU computes in double; set controller.precision = 'double'"
        )
    cfg = sc.to_config()
    if what == "rig" and cfg.faults:
        raise FmuError(
            "faults: the rig FMU does not inject faults (its parameters are the plant, sensors and excitation); "
            "remove the [[faults]] entries, or inject them in the importing tool"
        )
    validate_scenario(sc)
    variables = controller_variables(sc) if what == "controller" else rig_variables(sc)
    resources = _resources(what, sc, cfg, variables)
    guid = "{" + str(uuid.UUID(bytes=hashlib.sha256(resources.encode()).digest()[:16])) + "}"
    describe = _model_description_2 if fmi == 2 else _model_description_3
    description = describe(what, sc, variables, guid)
    binary = binary_path(fmi).read_bytes()
    path = Path(out)
    if not path.parent.is_dir():
        raise FmuError(f"--out: {path.parent} is not a directory; create it, or write the FMU elsewhere")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", description)
        z.writestr(f"binaries/{_PLATFORM[fmi]}/{MODEL_IDENTIFIER[what]}.so", binary)
        z.writestr(_RESOURCE, resources)
    from ._files import atomic_write

    data = buf.getvalue()
    atomic_write(path, lambda f: f.write(data))
    return path
