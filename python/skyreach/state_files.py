"""Saved estimates and saved controller states: versioned files a restart loads.

Two files, one format (JSON, UTF-8), each written atomically (a temporary file renamed over the
target, so a crash never leaves half a file):

* **estimates** (``save_estimates`` / ``load_estimates``): the learned a-hat with its parameter
  names, readable and editable by a person, for a warm start (``Controller.set_estimates``, which
  checks the projection set). JSON floats are written as the shortest repr, so they read back bit
  for bit.
* **state** (``save_state`` / ``load_state``): the controller's whole state, the bytes of
  ``Controller.snapshot()`` in base64 with their SHA-256, plus the same readable header; loading
  continues bit for bit (``Controller.restore``). The snapshot bytes are those of the machine that
  wrote them (IEEE doubles, its byte order).

Both hold the configuration they were saved with: its values (for people) and its fingerprint, one
hash per field (what loading checks). Loading into a controller of another configuration raises
:class:`ConfigMismatchError` (a ``ValueError``) naming the first field that differs, e.g.
``"dead_zone: state.json was saved by a controller with dead_zone = 0.0001; this controller's
differs"``. A file that is missing, not JSON, not one of these, of another version or corrupt raises
:class:`~skyreach._files.FileError` (a ``ValueError``) naming the file and what is wrong.

JSON rather than ``.npz``: the estimates are meant to be read and checked by a person before a rig
is switched on, the configuration next to them is a dictionary of mixed types, and one format for
both files needs one reader. ``version`` is the file layout (``FILE_VERSION``), independent of the
snapshot's own format version inside the state file.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._files import FileError, atomic_write, check_output_path, read_text

__all__ = ["ConfigMismatchError", "FILE_VERSION", "save_estimates", "load_estimates", "save_state", "load_state"]

#: The layout version of both files; a file of another version is refused.
FILE_VERSION = 1
_ESTIMATES = "skyreach-estimates"
_STATE = "skyreach-state"

Controller = _core.Controller | _core.ModelReferenceController
Config = _core.ControllerConfig | _core.ModelReferenceConfig


class ConfigMismatchError(ValueError):
    """A saved file belongs to a controller of another configuration (or law, or size)."""

    def __init__(self, path: str | os.PathLike[str], field: str, detail: str) -> None:
        #: The file, as given.
        self.path = str(path)
        #: The configuration (or header) field that differs, as the bindings spell it.
        self.field = field
        ValueError.__init__(self, f"{field}: {detail}")


def _law(controller: Controller) -> str:
    if isinstance(controller, _core.ModelReferenceController):
        return "model_reference"
    if isinstance(controller, _core.Controller):
        return "model_reaching"
    raise TypeError(f"expected a skyreach Controller or ModelReferenceController, got {type(controller).__name__}")


def _plain(value: Any) -> Any:
    """A configuration value as JSON: arrays as (nested) lists, non-finite numbers as strings."""
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)  # "inf", "-inf": strict JSON has no infinities
    return value


def _config_values(config: Config, law: str) -> dict[str, Any]:
    names = _core.config_field_names()
    if law == "model_reference":
        assert isinstance(config, _core.ModelReferenceConfig)
        out = {f"law.{n}": _plain(getattr(config.law, n)) for n in names}
        out["tracking_bandwidth_hz"] = _plain(config.tracking_bandwidth_hz)
        return out
    return {n: _plain(getattr(config, n)) for n in names}


def _header(controller: Controller, config: Config, kind: str) -> dict[str, Any]:
    law = _law(controller)
    want = _core.ModelReferenceConfig if law == "model_reference" else _core.ControllerConfig
    if not isinstance(config, want):
        raise TypeError(f"config: a {type(controller).__name__} needs its {want.__name__}, got {type(config).__name__}")
    given, own = _core.config_fingerprint(config), controller.config_fingerprint()
    differ = [k for k in own if given.get(k) != own[k]]
    if differ:
        more = f" (and {len(differ) - 1} more)" if len(differ) > 1 else ""
        raise ValueError(f"config: not the configuration this controller was built with: {differ[0]} differs{more}")
    return {
        "format": kind,
        "version": FILE_VERSION,
        "skyreach_version": _core.__version__,
        "law": law,
        "precision": "double",
        "dofs": controller.dofs,
        "actuators": controller.actuators,
        "parameters": controller.parameters,
        "param_names": controller.param_names,
        "estimates": [float(a) for a in controller.estimates],
        "config": _config_values(config, law),
        "fingerprint": own,
    }


def _write(path: str | os.PathLike[str], data: dict[str, Any], what: str) -> Path:
    p = check_output_path(path, what)
    text = json.dumps(data, indent=1, allow_nan=False) + "\n"
    atomic_write(p, lambda f: f.write(text.encode("utf-8")))
    return p


def save_estimates(path: str | os.PathLike[str], controller: Controller, config: Config) -> Path:
    """Writes the controller's learned estimates a-hat, with ``config`` (the configuration it was
    built with: checked against the controller's fingerprint) and its fingerprint, to ``path``."""
    return _write(path, _header(controller, config, _ESTIMATES), "save_estimates")


def save_state(path: str | os.PathLike[str], controller: Controller, config: Config) -> Path:
    """Writes the controller's whole state (``Controller.snapshot()``) with the readable header of
    :func:`save_estimates` to ``path``."""
    data = _header(controller, config, _STATE)
    blob = controller.snapshot()
    data["snapshot_format_version"] = _core.snapshot_format_version
    data["snapshot_sha256"] = hashlib.sha256(blob).hexdigest()
    data["snapshot"] = base64.b64encode(blob).decode("ascii")
    return _write(path, data, "save_state")


def _read(path: str | os.PathLike[str], kind: str) -> dict[str, Any]:
    text = read_text(path, what="a skyreach estimates or state file (JSON)")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise FileError(
            path,
            f"not valid JSON ({e.msg} at line {e.lineno}, column {e.colno}); expected a skyreach "
            f"{kind[len('skyreach-') :]} file",
        ) from None
    if not isinstance(data, dict) or not isinstance(data.get("format"), str):
        raise FileError(path, f'not a skyreach {kind[len("skyreach-") :]} file (no "format" key)')
    if data["format"] != kind:
        other = {_ESTIMATES: "load_estimates", _STATE: "load_state"}.get(data["format"])
        hint = f": read it with {other}()" if other else ""
        raise FileError(path, f"is a {data['format']!r} file, not {kind!r}{hint}")
    version = data.get("version")
    if not isinstance(version, int) or isinstance(version, bool):
        raise FileError(path, f'"version" must be an integer, got {version!r}')
    if version != FILE_VERSION:
        newer = " (written by a newer skyreach?)" if version > FILE_VERSION else ""
        raise FileError(path, f"file version {version}, this skyreach reads version {FILE_VERSION}{newer}")
    expect: dict[str, type | tuple[type, ...]] = {
        "law": str,
        "precision": str,
        "dofs": int,
        "actuators": int,
        "parameters": int,
        "param_names": list,
        "estimates": list,
        "config": dict,
        "fingerprint": dict,
    }
    if kind == _STATE:
        expect.update(snapshot=str, snapshot_sha256=str, snapshot_format_version=int)
    for key, typ in expect.items():
        if key not in data:
            raise FileError(path, f"has no {key!r} entry (truncated or edited?)")
        if not isinstance(data[key], typ) or isinstance(data[key], bool):
            raise FileError(path, f"{key!r} must be of type {getattr(typ, '__name__', typ)}, got {data[key]!r:.60}")
    fp = data["fingerprint"]
    if not all(isinstance(k, str) and isinstance(v, int) and not isinstance(v, bool) for k, v in fp.items()):
        raise FileError(path, "'fingerprint' must map field names to integers")
    return data


def _check_fits(path: str | os.PathLike[str], data: dict[str, Any], controller: Controller) -> None:
    """Law, precision, sizes, then every configuration field: the first that differs is named."""
    name = str(path)
    law = _law(controller)
    if data["law"] != law:
        raise ConfigMismatchError(path, "law", f"{name} was saved by the {data['law']} controller; this is a {law} one")
    if data["precision"] != "double":
        raise ConfigMismatchError(
            path, "precision", f"{name} was saved by a {data['precision']} controller; this one computes in double"
        )
    for key in ("dofs", "actuators", "parameters"):
        if data[key] != getattr(controller, key):
            raise ConfigMismatchError(
                path,
                key,
                f"{name} was saved by a controller with {data[key]} {key}; this one has {getattr(controller, key)}",
            )
    own, saved = controller.config_fingerprint(), data["fingerprint"]
    if set(own) != set(saved):
        extra = sorted(set(saved) ^ set(own))
        raise FileError(
            path,
            f"its fingerprint has other configuration fields than this skyreach's ({', '.join(extra)}): "
            "written by another skyreach version",
        )
    differ = [k for k in own if own[k] != saved[k]]
    if differ:
        values = data["config"]
        value = f" = {values[differ[0]]!r}" if differ[0] in values else ""
        more = (
            f" (and {len(differ) - 1} more: {', '.join(differ[1:4])}{', ...' if len(differ) > 4 else ''})"
            if len(differ) > 1
            else ""
        )
        raise ConfigMismatchError(
            path,
            differ[0],
            f"{name} was saved by a controller with {differ[0]}{value}; this controller's differs{more}",
        )


def _estimates_of(path: str | os.PathLike[str], data: dict[str, Any]) -> np.ndarray:
    values = data["estimates"]
    if len(values) != data["parameters"] or len(data["param_names"]) != data["parameters"]:
        raise FileError(
            path,
            f"'estimates' and 'param_names' need {data['parameters']} entries (its 'parameters'), "
            f"got {len(values)} and {len(data['param_names'])}",
        )
    for j, v in enumerate(values):
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            raise FileError(path, f"estimates[{j}] ({data['param_names'][j]}) must be a finite number, got {v!r}")
    return np.array(values, dtype=float)


def load_estimates(path: str | os.PathLike[str], controller: Controller) -> np.ndarray:
    """Warm-starts ``controller`` from a file of :func:`save_estimates`: checks that it was saved
    with this controller's configuration, then ``controller.set_estimates`` (which keeps a-hat in
    the projection set). Returns the estimates. Engage afterwards for a bumpless start."""
    data = _read(path, _ESTIMATES)
    _check_fits(path, data, controller)
    a = _estimates_of(path, data)
    try:
        controller.set_estimates(a)
    except ValueError as e:
        raise FileError(path, str(e)) from None
    return a


def load_state(path: str | os.PathLike[str], controller: Controller) -> None:
    """Restores ``controller`` from a file of :func:`save_state`: checks the configuration as
    :func:`load_estimates`, then ``controller.restore`` of the snapshot. The controller goes on bit
    for bit where the saved one stopped; on any error it is unchanged."""
    data = _read(path, _STATE)
    _check_fits(path, data, controller)
    a = _estimates_of(path, data)
    if data["snapshot_format_version"] != _core.snapshot_format_version:
        raise FileError(
            path,
            f"its snapshot has format version {data['snapshot_format_version']}, this skyreach "
            f"reads version {_core.snapshot_format_version}",
        )
    try:
        blob = base64.b64decode(data["snapshot"].encode("ascii"), validate=True)
    except (binascii.Error, UnicodeEncodeError, ValueError):
        raise FileError(path, "'snapshot' is not valid base64 (corrupt or edited)") from None
    if hashlib.sha256(blob).hexdigest() != data["snapshot_sha256"]:
        raise FileError(path, "the snapshot's SHA-256 does not match 'snapshot_sha256': corrupt or edited")
    before = controller.snapshot()
    try:
        controller.restore(blob)
    except ValueError as e:
        raise FileError(path, str(e)) from None
    if not np.array_equal(controller.estimates, a):  # the readable copy must be the snapshot's
        controller.restore(before)
        raise FileError(path, "'estimates' do not match the snapshot's a-hat (edited?); the controller is unchanged")
