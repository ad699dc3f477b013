"""Resolution: the layers of a scenario (the defaults, a scenario file or mapping, overrides), each
checked key by key, merged in order.

The defaults are read from C++'s ``SimulationConfig::paper_10hz()`` through the keys' own mapping
to the bound configuration (:meth:`.schema.Key.read`, and the SDOF keys from its plant), so they
are written in one place.
"""

from __future__ import annotations

import copy
import re
import sys
from collections.abc import Iterable, Mapping
from typing import Any

from .errors import ScenarioError, describe, unknown
from .kinds import Value, to_plain
from .schema import (
    BY_SECTION,
    DEFAULT_PLANT_FORM,
    FAULT_KEYS,
    FAULT_VALUE,
    FAULTS,
    FORM_NAMES,
    MATRIX_KEYS,
    MODE_KEYS,
    PLANT_FORMS,
    SCHEMA,
    SDOF_PLANT,
    SECTIONS,
    SS_KEYS,
    TOP_LEVEL_KEYS,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

# One field of one entry, as --set faults[2].start=9.5 names it.
FAULT_FIELD = re.compile(r"faults\[(\d+)\]\.([A-Za-z_][A-Za-z0-9_]*)\Z")


# --------------------------------------------------------------------------- checking a layer


def check_fault_field(index: int, name: str, value: object) -> Value:
    """One key of entry ``index`` of the fault table, named ``faults[index].name`` in errors."""
    key = f"{FAULTS}[{index}].{name}"
    if name not in FAULT_KEYS:
        raise ScenarioError(
            key, unknown(name, list(FAULT_KEYS), "keys of a [[faults]] entry", prefix=f"{FAULTS}[{index}].")
        )
    return FAULT_KEYS[name].type.check(key, to_plain(value))


def _check_faults(value: object) -> list[dict[str, Value]]:
    """The fault table: a list of tables (``[[faults]]``), each checked key by key."""
    value = to_plain(value)
    if not isinstance(value, list):
        raise ScenarioError(
            FAULTS,
            "expected an array of tables ([[faults]] in TOML, a list of tables in --set: "
            f'faults=[{{kind="spike", channel="gap", start=8.0, value=5e-5}}]), got '
            f"{describe(value)}",
        )
    out: list[dict[str, Value]] = []
    for i, entry in enumerate(value):
        if not isinstance(entry, Mapping):
            raise ScenarioError(
                f"{FAULTS}[{i}]", f"expected a table of keys (kind, channel, start, ...), got {describe(entry)}"
            )
        out.append({name: check_fault_field(i, str(name), v) for name, v in entry.items()})
    return out


def check_layer(layer: Mapping[str, Any], source: str) -> dict[str, Any]:
    """Validates the keys and types of one layer; returns it with canonical values."""
    if not isinstance(layer, Mapping):
        raise ScenarioError("", f"a scenario must be a table of sections, got {describe(layer)}", source)
    out: dict[str, Any] = {}
    for section, table in layer.items():
        if section == FAULTS or (isinstance(section, str) and FAULT_FIELD.match(section)):
            try:
                if section == FAULTS:
                    out[section] = _check_faults(table)
                else:  # one field of an entry, from an override: applied when the layers are merged
                    m = FAULT_FIELD.match(section)
                    assert m is not None
                    out[section] = check_fault_field(int(m.group(1)), m.group(2), table)
            except ScenarioError as e:
                raise ScenarioError(e.key, e.detail, source) from None
            continue
        if section in TOP_LEVEL_KEYS:
            if not isinstance(table, str):
                raise ScenarioError(section, f"expected a string, got {describe(table)}", source)
            out[section] = table
            continue
        if section not in BY_SECTION:
            raise ScenarioError(
                section,
                unknown(
                    section, list(SECTIONS) + list(TOP_LEVEL_KEYS) + [FAULTS], "sections and top-level keys", "section"
                ),
                source,
            )
        if not isinstance(table, Mapping):
            raise ScenarioError(section, f"expected a table of keys ([{section}]), got {describe(table)}", source)
        specs = BY_SECTION[section]
        checked: dict[str, Value] = {}
        for name, value in table.items():
            if name not in specs:
                raise ScenarioError(
                    f"{section}.{name}",
                    unknown(name, list(specs), f"keys of [{section}]", prefix=f"{section}."),
                    source,
                )
            try:
                checked[name] = specs[name].check(value)
            except ScenarioError as e:
                raise ScenarioError(e.key, e.detail, source) from None
        out[section] = checked
    return out


# --------------------------------------------------------------------------- overrides

_BARE_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*\Z")


def parse_override(text: str) -> tuple[str, Value]:
    """Parses one ``--set`` override ``section.key=value``.

    The value is a TOML literal (``2.0``, ``true``, ``[1e13, 1e9, 3e7, 1e2]``, ``"random"``,
    ``[[1, 0], [0, 1]]``); a bare word that is not one (``random``) is taken as a string, and so is
    the whole unquoted value of a file-path key (``excitation.recorded_file=data/rec.txt``).
    """
    if not isinstance(text, str):
        raise TypeError(f"overrides: expected 'section.key=value' strings, got {describe(text)}")
    key, sep, raw = text.partition("=")
    key = key.strip()
    raw = raw.strip()
    if not sep or not key:
        raise ScenarioError("", f"override {text!r} must look like section.key=value", "--set")
    if not raw and (key == FAULTS or FAULT_FIELD.match(key)):
        raise ScenarioError(key, "missing value after '='", "--set")
    if key == FAULTS or FAULT_FIELD.match(key):  # the whole fault table, or one field of an entry
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except RecursionError:
            raise ScenarioError(key, "value nested too deeply", "--set") from None
        except tomllib.TOMLDecodeError:
            if key == FAULTS or not _BARE_WORD.match(raw):
                raise ScenarioError(
                    key,
                    f'cannot parse {raw!r} as a TOML value (faults=[{{kind="spike", '
                    'channel="gap", start=8.0, value=5e-5}, ...] for the table, '
                    "faults[0].start=9.5 for one field)",
                    "--set",
                ) from None
            value = raw
        return key, value
    if key.count(".") != 1 or not all(key.split(".")):
        raise ScenarioError(
            key, f"expected section.key (e.g. plant.mass), with one of the sections {', '.join(SECTIONS)}", "--set"
        )
    if not raw:
        raise ScenarioError(key, "missing value after '='", "--set")
    section, _, name = key.partition(".")
    spec = BY_SECTION.get(section, {}).get(name)
    if spec is not None and spec.type.raw_text and raw[0] not in "\"'":
        return key, raw  # a path as typed: dots, slashes and spaces need no quotes
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except RecursionError:
        raise ScenarioError(key, "value nested too deeply", "--set") from None
    except tomllib.TOMLDecodeError:
        if not _BARE_WORD.match(raw):
            raise ScenarioError(
                key,
                f"cannot parse {raw!r} as a TOML value (a number, true/false, "
                "[list], or a string: quote text that is not one word, e.g. "
                f"{key}='\"...\"')",
                "--set",
            ) from None
        value = raw
    return key, value


def overrides_layer(overrides: Mapping[str, Any] | Iterable[str] | None, source: str = "overrides") -> dict[str, Any]:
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
                raise TypeError(
                    f"overrides: expected a mapping {{'section.key': value}} or 'section.key=value' "
                    f"strings, got an item {describe(t)}"
                )
            items.append(parse_override(t))
    else:
        raise TypeError(
            f"overrides: expected a mapping {{'section.key': value}} or 'section.key=value' strings, "
            f"got {describe(overrides)}"
        )
    for key, value in items:
        if not isinstance(key, str):
            raise ScenarioError(str(key), "override keys must be strings like 'plant.mass'", source)
        if key == FAULTS or FAULT_FIELD.match(key):
            layer[key] = value
            continue
        if "." not in key:
            if key in TOP_LEVEL_KEYS:
                layer[key] = value
                continue
            if isinstance(value, Mapping) and key in BY_SECTION:
                layer.setdefault(key, {}).update(value)
                continue
            raise ScenarioError(key, "expected section.key (e.g. plant.mass)", source)
        section, _, name = key.partition(".")
        if section not in BY_SECTION:
            raise ScenarioError(key, unknown(section, list(SECTIONS), "sections", "section"), source)
        layer.setdefault(section, {})[name] = value
    return layer


# --------------------------------------------------------------------------- the defaults


def defaults_of(config: Any, source: str) -> dict[str, Any]:
    """The defaults a bound configuration stands for: every key a resolved scenario must hold, read
    through its mapping to the bound configuration (:meth:`Key.read`), and the SDOF keys of its
    plant. The optional keys are left out: their absence derives what the configuration holds."""
    layer: dict[str, dict[str, Any]] = {s: {} for s in SECTIONS}
    sdof = SDOF_PLANT.from_bound(config.plant)
    if sdof is None:
        raise AssertionError(f"{source}: the default plant must be one the SDOF keys make")  # pragma: no cover
    layer["plant"].update(sdof)
    for key in SCHEMA:
        if key.optional:
            continue
        value = key.read(config)
        if value is None:
            raise AssertionError(f"{source}: {key.dotted} is empty")  # pragma: no cover
        layer[key.section][key.name] = value
    return check_layer(layer, source)


_defaults_cache: dict[str, Any] | None = None


def defaults() -> dict[str, Any]:
    """The built-in defaults, read from C++'s ``SimulationConfig::paper_10hz()``."""
    global _defaults_cache
    if _defaults_cache is None:
        from .. import _core

        _defaults_cache = defaults_of(_core.SimulationConfig.paper_10hz(), "SimulationConfig.paper_10hz()")
    return copy.deepcopy(_defaults_cache)


# --------------------------------------------------------------------------- merging


def resolve(layers: list[tuple[str, Mapping[str, Any]]]) -> tuple[dict[str, str], dict[str, Any]]:
    """Applies the layers over the defaults. Returns the top-level keys (name, description) and
    the sections, each with its keys in schema order."""
    merged = defaults()
    top: dict[str, str] = {}
    plant_form = DEFAULT_PLANT_FORM
    form_source: str | None = None  # the layer that chose the plant form explicitly
    friction_given = False  # plant.friction set by a layer, not the defaults' (the paper rig's)
    for source, raw in layers:
        layer = check_layer(raw, source)
        for key in TOP_LEVEL_KEYS:
            if key in layer:
                top[key] = layer.pop(key)
        plant = layer.get("plant", {})
        given = {form: [k for k in ks if k in plant] for form, ks in PLANT_FORMS.items()}
        forms = [f for f in PLANT_FORMS if given[f]]
        if len(forms) > 1:
            a, b = forms[-1], forms[0]
            raise ScenarioError(
                f"plant.{given[a][0]}",
                f"conflicts with plant.{given[b][0]}: describe the plant "
                f"by one of {FORM_NAMES['sdof']}, {FORM_NAMES['matrix']} or "
                f"{FORM_NAMES['state_space']}",
                source,
            )
        if forms and forms[0] != plant_form:
            form = forms[0]
            if form_source is not None:
                raise ScenarioError(
                    f"plant.{given[form][0]}",
                    f"{form_source} describes the plant by "
                    f"{FORM_NAMES[plant_form]}; override those, or describe the plant in one place",
                    source,
                )
            for ks in PLANT_FORMS.values():  # the defaults' plant (the paper's SDOF rig) is replaced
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
        for k in MATRIX_KEYS:
            if k not in merged["plant"]:
                raise ScenarioError(f"plant.{k}", "missing: a plant given by matrices needs M, C and K", form_source)
        if not isinstance(merged["plant"]["M"], list):
            raise ScenarioError(
                "plant.M", "must be a list (the diagonal) or a list of lists, to fix the DOF count", form_source
            )
    if plant_form == "state_space":
        for k in SS_KEYS[:3]:
            if not merged["plant"].get(k):
                raise ScenarioError(
                    f"plant.{k}",
                    "missing: a state-space plant needs plant.ss_A, plant.ss_B and plant.ss_C (plant.ss_D optional)",
                    form_source,
                )
    for k in (*MODE_KEYS, "ss_D"):  # [] is the same as absent: one spelling, so a round trip is exact
        if merged["plant"].get(k) == []:
            del merged["plant"][k]
    # Key order of the schema, so written configurations read the same every time.
    sections: dict[str, Any] = {s: {k: merged[s][k] for k in BY_SECTION[s] if k in merged[s]} for s in SECTIONS}
    if merged.get(FAULTS):
        _check_fault_entries(merged[FAULTS])
        sections[FAULTS] = [{k: entry[k] for k in FAULT_KEYS if k in entry} for entry in merged[FAULTS]]
    return top, sections


def _merge_faults(merged: dict[str, Any], layer: dict[str, Any], source: str) -> None:
    """A layer's fault table replaces the table so far; its ``faults[i].field`` overrides then edit
    entries of the result (taken out of the layer)."""
    if FAULTS in layer:
        merged[FAULTS] = copy.deepcopy(layer.pop(FAULTS))
    for key in [k for k in layer if FAULT_FIELD.match(k)]:
        m = FAULT_FIELD.match(key)
        assert m is not None
        table, i = merged.get(FAULTS, []), int(m.group(1))
        if i >= len(table):
            have = f"faults[0] .. faults[{len(table) - 1}]" if table else "no faults"
            raise ScenarioError(
                key, f"the scenario has {have}; give the whole table (faults=[{{...}}, ...]) to add one", source
            )
        table[i][m.group(2)] = layer.pop(key)
        merged[FAULTS] = table


def _check_fault_entries(table: list[dict[str, Any]]) -> None:
    """Each entry has what its kind needs: kind, channel, start; a duration (but a spike, one
    sample); a value for spike, bias, gain, saturation and none for dropout and stuck. (The values
    are checked in C++: cpp/include/skyreach/sim/faults.hpp.)"""
    for i, entry in enumerate(table):
        for name in ("kind", "channel", "start"):
            if name not in entry:
                raise ScenarioError(
                    f"{FAULTS}[{i}].{name}",
                    "missing: each fault needs kind, channel and start (and "
                    "duration, and value where its kind takes one)",
                )
        kind = entry["kind"]
        if "duration" not in entry and kind != "spike":
            raise ScenarioError(f"{FAULTS}[{i}].duration", f"missing: how long the {kind} lasts (s)")
        if kind in FAULT_VALUE and "value" not in entry:
            unit = {"gap": "m", "geophone": "m/s", "actuator": "V"}[entry["channel"]]
            what = FAULT_VALUE[kind] + (f" in {unit}" if kind in ("spike", "bias") else "")
            raise ScenarioError(f"{FAULTS}[{i}].value", f"missing: a {kind} fault needs {what}")
        if kind not in FAULT_VALUE and "value" in entry:
            raise ScenarioError(
                f"{FAULTS}[{i}].value",
                f"a {kind} fault takes no value (it "
                f"{'reads 0' if kind == 'dropout' else 'holds its value at start'}); leave it out",
            )
