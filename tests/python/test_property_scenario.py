"""Property tests (hypothesis) of the scenario and ``--set`` layer (issue 10 item 5): whatever text is
given to ``--set``, and whatever several keys are set to at once, loading the scenario, building its
configuration and validating it (the C++ checks, without running) either works or raises a
``ValueError`` whose message starts with the key at fault; no other exception escapes.

What tests/python/test_property_hostile.py already does, and this file does not repeat: one key at
a time, each value from a fixed pool, through a whole (tiny) ``skyreach simulate`` run in a child
process. Here, in-process and without running (so hundreds of examples cost a few seconds):
  - ``--set`` as arbitrary text, and as ``key=value`` with mangled keys and TOML-ish value text;
  - several keys at once, values drawn from numbers of any size (NaN, Inf, subnormal), strings,
    booleans, nested lists and tables, near-default values (so combinations get past the Python
    checks into C++'s), including the fault table ``faults`` and its ``faults[i].field`` keys;
  - the same keys as a mapping and as ``--set`` texts must give the same scenario or the same key in
    the error.
The examples are derandomized (the same every run, like the rest of the suite);
SKYREACH_PROPERTY_EXAMPLES=<n> runs more.
"""

from __future__ import annotations

import functools
import math
import os
import re
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_property_hostile import COUPLED

from skyreach.scenario import (
    FAULT_SCHEMA,
    FAULTS,
    SCHEMA,
    SECTIONS,
    TOP_LEVEL_KEYS,
    Scenario,
    ScenarioError,
    load_scenario,
)
from skyreach.scenario import toml_value as toml_literal  # what --set parses back
from skyreach.simulation import _scenario_error

EXAMPLES = int(os.environ.get("SKYREACH_PROPERTY_EXAMPLES", "150"))
PROPERTY = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

DOTTED = [k.dotted for k in SCHEMA]
# --set takes the unquoted text of these as it is (a path), whatever it looks like.
RAW_TEXT_KEYS = {k.dotted for k in SCHEMA if k.kind in ("path", "sha256")}
FAULT_FIELDS = [k.name for k in FAULT_SCHEMA]
# Every name an error may start with: a key, a section, a top-level key, the fault table, an entry of
# it or a field of one.
NAME = re.compile(
    r"(?:{})\Z".format(
        "|".join(
            [re.escape(k) for k in DOTTED]
            + [re.escape(s) for s in (*SECTIONS, *TOP_LEVEL_KEYS, FAULTS)]
            + [rf"{FAULTS}\[\d+\](?:\..*)?"]
        )
    )
)
# Keys that every per-DOF, per-actuator or rate-dependent key is checked against: an error about any
# key may be caused by one of these.
GLOBAL = {
    "plant.M",
    "plant.C",
    "plant.K",
    "plant.B",
    "plant.ss_A",
    "plant.ss_B",
    "plant.ss_C",
    "plant.ss_D",
    "plant.mass",
    "plant.natural_frequency_hz",
    "plant.damping_ratio",
    "controller.sample_rate_hz",
    "controller.B",
    "controller.stiffness_structure",
    "controller.damping_structure",
    "controller.mass_structure",
    "controller.friction_term",
    "controller.law",
    "controller.precision",
    "controller.geophone_correction",
    "controller.initial_estimates",
    "controller.projection",
    "controller.leakage",
    "controller.disconnect_samples",
    "controller.clip_samples",
    "simulation.substeps",
    "sensors.sample_rate_hz",
    "sensors.adc_range",
    "excitation.kind",
}


def named_key(e: ValueError) -> str:
    return str(e).split(": ", 1)[0]


def check_error(e: ValueError, given_keys: set[str], raw_texts: list[str] = ()) -> None:
    """The error starts with a name; that name is a key given, related to one given, or (an
    override that is not section.key=value, or an unknown key) the text given."""
    text = str(e)
    # One line, but for a newline in a name as given (echoed as typed).
    assert "\n" not in functools.reduce(lambda t, k: t.replace(k, ""), [k for k in given_keys if k], text), text
    assert "Traceback" not in text, text
    assert "incompatible function arguments" not in text and " at 0x" not in text, text
    name = named_key(e)
    if isinstance(e, ScenarioError) and e.key == "":
        # Not about one key: the override itself is malformed (quoted in the message), or the name
        # given was empty (a section "").
        assert "" in given_keys or any(repr(t) in text for t in raw_texts), (raw_texts, text)
        return
    if NAME.match(name):
        related = set(given_keys)
        for k in given_keys:
            related.update(COUPLED.get(k, ()))
            m = re.match(rf"{FAULTS}\[(\d+)\]", k)
            if m or k == FAULTS:
                related.add(m.group(0) if m else FAULTS)
        if given_keys & GLOBAL or any(k.startswith(FAULTS) for k in given_keys):
            return  # a DOF count, a rate or a fault table can make any key wrong: a valid name is enough
        assert (
            name in related
            or any(name.startswith(k + "[") or k.startswith(name + "[") for k in related)
            or (name.split(".")[0] == "plant" and any(k.split(".")[0] == "plant" for k in given_keys))
        ), (sorted(given_keys), text)
        return
    # Not a key of the schema (unknown, or not section.key): named as given.
    assert name in given_keys, (sorted(given_keys), text)


# The defaults, which are paper-10hz (test_scenario.py): given as a mapping, load_scenario skips
# reading the built-in scenario files, ~15x faster.
BASE: dict[str, Any] = {}
DEFAULTS = load_scenario(BASE)


def validate(sc: Scenario) -> None:
    """The C++ checks of a run, without the run, with the errors named as simulate() names them
    (its simulator-level fields as simulation.<key>, an SDOF plant's matrices by its SDOF keys)."""
    try:
        sc.to_config().validate()
    except ValueError as e:
        raise _scenario_error(e, sc) from None


def load_and_validate(overrides: Any) -> Scenario:
    sc = load_scenario(BASE, overrides)
    validate(sc)
    return sc


# --------------------------------------------------------------------------- strategies
# Numbers of every size and class, including the edges that have broken parsers before.
FLOATS = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)
INTS = st.integers(min_value=-(2**70), max_value=2**70) | st.sampled_from([0, 1, -1, 2**31 - 1, 2**31, 2**63 - 1])
TEXT = st.text(max_size=12) | st.sampled_from(
    [
        "box",
        "ellipsoid",
        "sigma",
        "e",
        "none",
        "zero",
        "hold_last",
        "random",
        "sine",
        "diagonal",
        "full",
        "float",
        "model_reference",
        "spike",
        "gap",
        "geophone",
        "actuator",
        "stuck",
        "saturation",
    ]
)
SCALARS = FLOATS | INTS | st.booleans() | TEXT
VALUES = st.recursive(
    SCALARS, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(TEXT, inner, max_size=3), max_leaves=8
)


def near(x: float) -> st.SearchStrategy[float]:
    return st.sampled_from([0.0, -1.0, 0.5, 1.0, 2.0, 10.0, 1e-3, 1e3, 1e-300, 1e300]).map(lambda f: x * f)


@st.composite
def key_value(draw: st.DrawFn) -> tuple[str, Any]:
    """A dotted key (or a fault-table key) and a value for it: hostile, or near its default."""
    pick = draw(st.integers(0, 9))
    if pick == 0:
        return FAULTS, draw(
            st.lists(st.dictionaries(st.sampled_from(FAULT_FIELDS) | TEXT, VALUES, max_size=6), max_size=3)
        )
    if pick == 1:
        return f"{FAULTS}[{draw(st.integers(0, 3))}].{draw(st.sampled_from(FAULT_FIELDS) | TEXT)}", draw(VALUES)
    key = draw(st.sampled_from(DOTTED))
    default = DEFAULTS.get_key(key)
    if pick < 5 and isinstance(default, (int, float)) and not isinstance(default, bool):
        return key, draw(near(float(default)))
    if pick < 5 and isinstance(default, list) and default and all(isinstance(x, (int, float)) for x in default):
        factor = draw(near(1.0))
        return key, [x * factor for x in default][: draw(st.integers(0, len(default) + 1))] or default
    return key, draw(VALUES)


def mangled(key: str) -> st.SearchStrategy[str]:
    return st.sampled_from(
        [
            key,
            key.upper(),
            f" {key} ",
            key + ".x",
            key.replace(".", ".."),
            key.split(".")[-1],
            key.replace(".", "/"),
            "." + key,
            key + "[0]",
            key.replace("_", "-"),
        ]
    )


SET_TEXTS = st.one_of(
    st.text(max_size=40),
    st.builds(
        lambda k, v: f"{k}={v}",
        st.sampled_from(DOTTED + [FAULTS, f"{FAULTS}[0].start"]).flatmap(mangled),
        st.text(max_size=30)
        | st.sampled_from(
            [
                "[",
                "[[1, 2], [3]",
                "{",
                "inf",
                "-nan",
                "1e999",
                "0x10",
                "1979-05-27",
                "'''a'''",
                '"\\u0000"',
                "[" * 300,
                "1_0",
                "[1,]",
                '{kind="spike"}',
                "true false",
            ]
        ),
    ),
    key_value().map(lambda kv: f"{kv[0]}={toml_text(kv[1])}"),
)


def toml_text(v: Any) -> str:
    """v as a --set value: a TOML literal (inline tables for mappings)."""
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_literal(str(k))} = {toml_text(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(toml_text(x) for x in v) + "]"
    return toml_literal(v)


# --------------------------------------------------------------------------- properties
@PROPERTY
@given(text=SET_TEXTS)
def test_any_set_text_works_or_names_its_key(text: str) -> None:
    try:
        load_and_validate([text])
    except ValueError as e:
        given_key = text.partition("=")[0].strip()
        check_error(e, {given_key}, [text])


@PROPERTY
@given(items=st.lists(key_value(), min_size=1, max_size=5))
def test_several_keys_at_once_work_or_name_a_key(items: list[tuple[str, Any]]) -> None:
    mapping = dict(items)
    outcome: dict[str, Any] = {}
    try:
        outcome["mapping"] = load_and_validate(mapping)
    except ValueError as e:
        check_error(e, set(mapping))
        outcome["mapping"] = named_key(e)
    # The same keys as --set texts: the same scenario, or an error naming the same key. (Only where
    # TOML can write the value: no tables except in the fault table, which --set takes as TOML.)
    texts = [f"{k}={toml_text(v)}" for k, v in mapping.items()]
    try:
        outcome["set"] = load_and_validate(texts)
    except ValueError as e:
        check_error(e, set(mapping), texts)
        outcome["set"] = named_key(e)
    if all(writable_as_toml(v) and (k not in RAW_TEXT_KEYS or isinstance(v, str)) for k, v in mapping.items()):
        assert outcome["mapping"] == outcome["set"], (mapping, outcome)


def writable_as_toml(v: Any) -> bool:
    """True if --set receives exactly v: no float that TOML spells otherwise (-nan), no control
    character TOML cannot hold in a string, no integer beyond TOML's 64 bits."""
    if isinstance(v, dict):
        return all(writable_as_toml(x) for x in v.values()) and all(writable_as_toml(k) for k in v)
    if isinstance(v, list):
        return all(writable_as_toml(x) for x in v)
    if isinstance(v, float):
        return not math.isnan(v) or math.copysign(1.0, v) > 0
    if isinstance(v, bool):
        return True
    if isinstance(v, int):
        return -(2**63) <= v < 2**63
    if isinstance(v, str):
        return "\x7f" not in v
    return True


# A whole scenario as a mapping (what a parsed file is): sections, keys and values, valid or not.
LAYERS = st.dictionaries(
    st.sampled_from([*SECTIONS, *TOP_LEVEL_KEYS, FAULTS]) | TEXT,
    st.dictionaries(st.sampled_from(sorted({k.name for k in SCHEMA})) | TEXT, VALUES, max_size=4) | VALUES,
    max_size=4,
)


@PROPERTY
@given(layer=LAYERS)
def test_any_scenario_mapping_works_or_names_its_key(layer: dict[Any, Any]) -> None:
    try:
        load_and_validate_layer(layer)
    except ValueError as e:
        keys = {str(s) for s in layer}
        keys |= {f"{s}.{k}" for s, table in layer.items() if isinstance(table, dict) for k in table}
        check_error(e, keys)


def load_and_validate_layer(layer: dict[Any, Any]) -> None:
    validate(load_scenario(layer))


def test_the_base_is_the_default_scenario() -> None:
    assert DEFAULTS == load_scenario(None) == load_scenario("paper-10hz")
