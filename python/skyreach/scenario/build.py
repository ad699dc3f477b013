"""The conversion of a resolved scenario to the bound ``skyreach._core.SimulationConfig`` and back,
through each key's mapping (:attr:`.schema.Key.field`), and the sizes its values broadcast to.

Only shapes are checked here (and the SDOF keys, which the core never sees); the values are
checked in C++ when the simulation is configured.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import ScenarioError, describe
from .kinds import Dims
from .schema import FAULT_KEYS, FAULT_SCHEMA, FAULT_VALUE, FAULTS, MODE_KEYS, SCHEMA, SDOF_PLANT, SECTIONS, SS_KEYS

if TYPE_CHECKING:
    from .. import _core


# --------------------------------------------------------------------------- sizes


def is_state_space(data: Mapping[str, Any]) -> bool:
    return "ss_A" in data["plant"]


def n_dof(data: Mapping[str, Any]) -> int:
    """n: 1 for the SDOF keys, the size of plant.M, or half the outputs of a state-space plant."""
    plant = data["plant"]
    if plant.get("ss_C"):
        return len(plant["ss_C"]) // 2
    M = plant.get("M")
    return 1 if M is None else len(M)


def n_actuators(data: Mapping[str, Any]) -> int:
    """r: columns of plant.B (n if B is absent or a number or a diagonal; for a state-space plant
    without B, its inputs less the 2n of the base)."""
    plant = data["plant"]
    B = plant.get("B")
    if isinstance(B, list) and isinstance(B[0], list):
        return len(B[0])
    if B is None and plant.get("ss_B"):
        return len(plant["ss_B"][0]) - 2 * n_dof(data)
    return n_dof(data)


def _block_size(n: int, structure: str) -> int:
    return n if structure == "diagonal" else n * (n + 1) // 2 if structure == "symmetric" else n * n


def param_blocks(data: Mapping[str, Any]) -> tuple[int, ...]:
    """Sizes of the parameter blocks K, C, M [, F] (eq. 18), from the structures and friction_term."""
    c, n = data["controller"], n_dof(data)
    return (
        _block_size(n, c["stiffness_structure"]),
        _block_size(n, c["damping_structure"]),
        _block_size(n, c["mass_structure"]),
    ) + ((n,) if c["friction_term"] else ())


def dims(data: Mapping[str, Any]) -> Dims:
    blocks = param_blocks(data)
    return Dims(n_dof(data), n_actuators(data), sum(blocks), blocks)


# --------------------------------------------------------------------------- broadcasting


def broadcast(data: Mapping[str, Any]) -> dict[str, Any]:
    """Every bound attribute's value, by dotted key: the scenario's values broadcast to the sizes
    (an error naming the key if one does not fit), and what the absent optional keys stand for.
    The SDOF keys' matrices are not made here (see :func:`to_config`)."""
    d = dims(data)
    out: dict[str, Any] = {}
    for key in SCHEMA:
        if key.field is None:
            continue
        table = data[key.section]
        if key.name in table:
            out[key.dotted] = key.type.to_bound(key.dotted, table[key.name], d)
        elif key.type.absent() is not None:
            out[key.dotted] = key.type.absent()
    # Derived: the identity actuator placement, the controller's from the plant's, the robust
    # adaptation's centre at the initial estimates.
    out.setdefault("plant.B", np.eye(d.n))
    out.setdefault("controller.B", out["plant.B"])
    out.setdefault("controller.nominal_estimates", out["controller.initial_estimates"])
    return out


def check_sizes(data: Mapping[str, Any]) -> None:
    """Checks every per-DOF / per-actuator / per-parameter size, and the SDOF keys (which only
    exist here: the C++ core sees the matrices they give)."""
    plant = data["plant"]
    if "mass" in plant:
        for key, strict in (("mass", True), ("natural_frequency_hz", False), ("damping_ratio", False)):
            v = plant[key]
            if not math.isfinite(v) or v < 0.0 or (strict and v == 0.0):
                raise ScenarioError(f"plant.{key}", f"must be a finite number {'>' if strict else '>='} 0, got {v!r}")
    if is_state_space(data):
        _check_state_space(data)
    else:
        _check_modes(data)
    broadcast(data)
    n, r = n_dof(data), n_actuators(data)
    for i, f in enumerate(data.get(FAULTS, [])):
        count, what = (r, "actuators") if f["channel"] == "actuator" else (n, "DOF")
        if f.get("index", 0) >= count:
            raise ScenarioError(
                f"{FAULTS}[{i}].index",
                f"{f.get('index', 0)} does not exist: the {f['channel']} channels are {what} 0..{count - 1}",
            )


def _check_state_space(data: Mapping[str, Any]) -> None:
    """The shapes of a state-space plant: they fix n and r, so they are checked before the
    per-DOF keys (the values are checked in C++)."""
    plant = data["plant"]
    A, Bq, Cq, D = (plant.get(k, []) for k in SS_KEYS)
    nq = len(A)
    if len(A[0]) != nq:
        raise ScenarioError("plant.ss_A", f"the state matrix must be square (nq x nq), got {nq} x {len(A[0])}")
    if len(Cq) % 2 or len(Cq[0]) != nq:
        raise ScenarioError(
            "plant.ss_C",
            f"expected 2n x {nq}: the outputs must be [gap (n); absolute velocity "
            f"(n)], an even number, by the {nq} states; got {len(Cq)} x {len(Cq[0])}",
        )
    n = len(Cq) // 2
    m = len(Bq[0])
    B = plant.get("B")
    r = len(B[0]) if isinstance(B, list) and isinstance(B[0], list) else (m - 2 * n if B is None else n)
    if len(Bq) != nq or m != r + 2 * n or r < 1:
        want = f"{nq} x {r + 2 * n}" if r >= 1 else f"{nq} x (r + {2 * n}), r >= 1"
        raise ScenarioError(
            "plant.ss_B",
            f"expected {want}: the states by the inputs [u (r = {r}); x0 (n = {n}); "
            f"x0' (n = {n})], n from the {2 * n} outputs of plant.ss_C, r from plant.B; got "
            f"{len(Bq)} x {m}"
            if r >= 1
            else f"expected {want}: the states by the inputs [u (r); x0 (n = {n}); x0' (n = {n})], n "
            f"from the {2 * n} outputs of plant.ss_C; got {len(Bq)} x {m}, no input left for u",
        )
    if D and (len(D) != 2 * n or len(D[0]) != m):
        raise ScenarioError(
            "plant.ss_D",
            f"expected {2 * n} x {m} (the outputs [gap; velocity] by the inputs "
            f"[u; x0; x0']) or [] for no feedthrough; got {len(D)} x {len(D[0])}",
        )
    if B is None and r != n:
        raise ScenarioError(
            "plant.B",
            f"a state-space plant with r = {r} actuator inputs on n = {n} DOF needs "
            f"plant.B ({n} x {r}), the actuator placement the controller assumes",
        )
    friction = plant["friction"]
    if any(f != 0.0 for f in (friction if isinstance(friction, list) else [friction])):
        raise ScenarioError(
            "plant.friction",
            "a state-space plant has no friction coordinates; set it to 0 (or describe the plant by M, C, K)",
        )
    for k in MODE_KEYS:
        if k in plant:
            raise ScenarioError(
                f"plant.{k}",
                "a state-space plant carries its flexible modes in its own matrices; leave the mode keys out",
            )


def _check_modes(data: Mapping[str, Any]) -> None:
    """The flexible-mode lists: one entry each per mode, each DOF index in range."""
    plant, n = data["plant"], n_dof(data)
    sizes = {k: len(plant.get(k, [])) for k in MODE_KEYS}
    modes = sizes["mode_frequency_hz"]
    for k in MODE_KEYS:
        if sizes[k] != modes:
            raise ScenarioError(
                f"plant.{k}",
                "the flexible modes need one entry per mode in each of "
                f"{', '.join('plant.' + m for m in MODE_KEYS)}; got "
                f"{', '.join(str(sizes[m]) for m in MODE_KEYS)}",
            )
    for i, dof in enumerate(plant.get("mode_dof", [])):
        if dof >= n:
            raise ScenarioError("plant.mode_dof", f"mode {i} is on DOF {dof}, but the plant's DOF are 0..{n - 1}")


# --------------------------------------------------------------------------- to and from the bound config


def _put(obj: Any, name: str, value: Any, dotted: str) -> None:
    # Every value passes through here, so no pybind11 TypeError ("incompatible function
    # arguments ... <object at 0x...>") reaches the user: the error names the key.
    try:
        setattr(obj, name, value)
    except TypeError:
        raise ScenarioError(dotted, f"cannot be given to the simulator as {describe(value)}") from None
    except ValueError as e:
        raise ScenarioError(dotted, str(e).split(": ", 1)[-1]) from None


def to_config(data: Mapping[str, Any]) -> _core.SimulationConfig:
    """The bound configuration of a resolved scenario: each key's value, broadcast, set on the
    attribute its key maps to."""
    from .. import _core

    values = broadcast(data)
    if "mass" in data["plant"]:  # the SDOF keys' M, C, K, by C++'s PlantConfig::sdof
        values.update(SDOF_PLANT.to_bound(data["plant"], float(values["plant.friction"][0])))
    cfg = _core.SimulationConfig()
    parts = {
        "": cfg,
        "plant": _core.PlantConfig(),
        "sensors": _core.SensorConfig(),
        "excitation": _core.ExcitationConfig(),
        "controller": _core.ControllerConfig(),
    }
    for key in SCHEMA:
        if key.field is not None and key.dotted in values:
            _put(parts[key.field.part], key.field.attr, values[key.dotted], key.dotted)
    for part in ("plant", "sensors", "excitation", "controller"):
        setattr(cfg, part, parts[part])
    faults = []
    for i, entry in enumerate(data.get(FAULTS, [])):
        f = _core.FaultConfig()
        # A spike lasts one sample: 1/fs unless given (so a changed control rate keeps it one).
        given = {"index": 0, "duration": 1.0 / float(data["controller"]["sample_rate_hz"]), "value": 0.0, **entry}
        for key in FAULT_SCHEMA:
            assert key.field is not None
            _put(f, key.field.attr, given[key.name], f"{FAULTS}[{i}].{key.name}")
        faults.append(f)
    cfg.faults = faults
    return cfg


def from_config(config: _core.SimulationConfig) -> dict[str, Any]:
    """A scenario layer of a bound configuration, each key read through its mapping (the plant as
    matrices M, C, K or as its state-space model: whichever the configuration holds)."""
    data: dict[str, Any] = {s: {} for s in SECTIONS}
    for key in SCHEMA:
        if key.field is not None:
            value = key.read(config)
            if value is not None:
                data[key.section][key.name] = value
    faults = [{k: getattr(f, k) for k in FAULT_KEYS if k != "value" or f.kind in FAULT_VALUE} for f in config.faults]
    if faults:
        data[FAULTS] = faults
    return data
