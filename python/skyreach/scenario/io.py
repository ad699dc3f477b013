"""Reading and writing scenarios: the built-in TOML files, a scenario file (.toml), a recorded
configuration (.json), a run (.npz, or a record directory) with the recorded base motion it
stores; JSON and TOML text of a resolved scenario."""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from .._files import FileError, read_npz, read_text
from .errors import ScenarioError
from .schema import BY_SECTION, FAULT_KEYS, FAULTS, SECTIONS

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

#: Arrays of a run holding the recorded base motion it was given (excitation.kind = "recorded"),
#: so that re-running the run needs neither the file nor its old content.
RECORDED_ARRAYS = ("recorded_base_displacement", "recorded_base_velocity")


class ScenarioFileError(FileError, ScenarioError):  # type: ignore[misc]  # key: str | None and str
    """A scenario file that is not valid TOML/JSON, or a run whose recorded configuration is not."""

    def __init__(self, path: str | os.PathLike[str], detail: str) -> None:
        FileError.__init__(self, path, detail)
        self.source = str(path)


# --------------------------------------------------------------------------- built-in scenarios


def _builtin_dir() -> Any:
    return resources.files("skyreach").joinpath("scenarios")


def builtin_scenarios() -> dict[str, str]:
    """Built-in scenario names and their one-line descriptions."""
    out: dict[str, str] = {}
    for entry in sorted(_builtin_dir().iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            name = entry.name[: -len(".toml")]
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            out[name] = str(data.get("description", "")).strip().splitlines()[0] if data.get("description") else ""
    return out


def read_builtin(name: str) -> dict[str, Any]:
    """The keys a built-in scenario file sets (over the defaults)."""
    entry = _builtin_dir().joinpath(f"{name}.toml")
    return tomllib.loads(entry.read_text(encoding="utf-8"))


# --------------------------------------------------------------------------- JSON

_NONFINITE = {"inf": math.inf, "+inf": math.inf, "-inf": -math.inf, "nan": math.nan}


def json_safe(v: Any) -> Any:
    """±inf and nan as the strings "inf", "-inf", "nan" (the TOML literals), so the JSON is valid."""
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else "inf" if v > 0 else "-inf"
    if isinstance(v, list):
        return [json_safe(x) for x in v]
    if isinstance(v, dict):
        return {k: json_safe(x) for k, x in v.items()}
    return v


def _from_json_numbers(data: Any) -> Any:
    """Undoes :func:`json_safe` for the keys whose values are numbers (and only those: a string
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
        out[FAULTS] = [
            {k: back(v) if k in FAULT_KEYS and FAULT_KEYS[k].type.numeric else v for k, v in entry.items()}
            if isinstance(entry, Mapping)
            else entry
            for entry in data[FAULTS]
        ]
    for section, table in data.items():
        specs = BY_SECTION.get(section)
        if specs is None or not isinstance(table, Mapping):
            continue
        out[section] = {k: back(v) if k in specs and specs[k].type.numeric else v for k, v in table.items()}
    return out


def parse_json(text: str, path: str | os.PathLike[str], what: str = "invalid JSON") -> Any:
    try:
        return _from_json_numbers(json.loads(text))
    except json.JSONDecodeError as e:
        raise ScenarioFileError(path, f"{what}: {e}") from None
    except RecursionError:
        raise ScenarioFileError(path, f"{what}: nested too deeply") from None


# --------------------------------------------------------------------------- TOML


def toml_value(v: Any) -> str:
    """A value as a one-line TOML literal (as ``--set`` takes it and ``skyreach keys`` shows it)."""
    return _one_line(tomli_w.dumps({"v": v}, indent=0))[len("v = ") :].rstrip("\n")


def _one_line(text: str) -> str:
    """tomli_w's text with each array on one line. It writes every array one item a line, and its
    strings escape every newline, so each newline within a key's value is one of those breaks."""
    return text.replace("[\n", "[").replace(",\n]", "]").replace(",\n", ", ")


def dumps_toml(data: Mapping[str, Any], name: str, description: str) -> str:
    """A resolved scenario as a TOML scenario file, every key written out, each on one line."""
    top = {"name": name, **({"description": description} if description else {})}
    chunks = [f"# skyreach scenario {name!r}, fully resolved\n" + tomli_w.dumps(top)]
    chunks += [tomli_w.dumps({section: data[section]}, indent=0) for section in SECTIONS]
    # [[faults]] tables, as a scenario file writes them (tomli_w would inline short entries)
    chunks += [f"[[{FAULTS}]]\n" + tomli_w.dumps(entry, indent=0) for entry in data.get(FAULTS, [])]
    return "\n".join(_one_line(c) for c in chunks)


# --------------------------------------------------------------------------- files


def _string_array(arrays: Mapping[str, np.ndarray], name: str, path: Path) -> str:
    a = arrays[name]
    if a.dtype.kind != "U" or a.ndim != 0:
        raise FileError(
            path,
            f"array {name!r} has dtype {a.dtype} and shape {a.shape}; expected a 0-d string (is it a skyreach run?)",
        )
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


def read_file(path: Path) -> tuple[dict[str, Any], str | None, dict[str, np.ndarray]]:
    """Reads a scenario file: .toml, .json (a recorded configuration) or .npz (a run: its ``config``).
    Returns the data, for a run its scenario name, and the recorded base motion it stores."""
    suffix = path.suffix.lower()
    if suffix == ".npz":
        arrays = read_npz(path)
        if "config" not in arrays:
            raise FileError(
                path,
                "has no 'config' array: not a skyreach run (a .npz scenario is a run written "
                "by 'skyreach simulate --out')",
            )
        data = parse_json(_string_array(arrays, "config", path), path, "array 'config' is not valid JSON")
        name = _string_array(arrays, "scenario", path) if "scenario" in arrays else None
        motion = {k: arrays[k] for k in RECORDED_ARRAYS if k in arrays}
        return _recorded_integrator(data), name, motion
    if path.is_dir() and (path / "run.json").exists():  # a record directory (Run.open)
        from ..simulation import Run

        run = Run.open(path)
        data = parse_json(run.config_json, path / "run.json", "its 'config' is not valid JSON")
        return data, run.scenario_name, {k: np.asarray(run[k]) for k in RECORDED_ARRAYS if k in run}
    if suffix == ".json":
        return _recorded_integrator(parse_json(read_text(path, what="a JSON configuration"), path)), None, {}
    text = read_text(path, what="a TOML scenario file")
    try:
        return tomllib.loads(text), None, {}
    except tomllib.TOMLDecodeError as e:
        raise ScenarioFileError(path, f"invalid TOML: {e}") from None
    except RecursionError:
        raise ScenarioFileError(path, "invalid TOML: nested too deeply") from None


def absolute_paths(layer: Mapping[str, Any], base: Path) -> Mapping[str, Any]:
    """The layer with excitation.recorded_file made absolute (relative to ``base``: the scenario
    file's folder, or the working directory for overrides), so a recorded configuration still
    finds it from elsewhere."""
    exc = layer.get("excitation") if isinstance(layer, Mapping) else None
    if (
        not isinstance(exc, Mapping)
        or not isinstance(exc.get("recorded_file"), str)
        or not exc["recorded_file"].strip()
    ):  # an empty path is refused by the key check, not made "."
        return layer
    out = dict(layer)
    out["excitation"] = {**exc, "recorded_file": str((base / exc["recorded_file"]).resolve())}
    return out
