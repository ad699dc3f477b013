"""Scenarios: every parameter of a simulation, as data.

A scenario is a nested dictionary of sections (``simulation``, ``plant``, ``sensors``,
``excitation``, ``controller``), written as a TOML file and resolved in three layers::

    built-in defaults (paper-10hz)  <-  scenario file  <-  overrides (--set)

The defaults are C++'s ``SimulationConfig::paper_10hz()``, read through the schema's mapping of
each key to the bound configuration (the built-in paper-10hz.toml holds only its name and
description). Every key is checked: an unknown key is an error that names it and lists the valid
keys of its section, a value of the wrong type or size is an error that names the key. Range
checks (a P that is not positive definite, eq. (17) violated, ...) are left to the C++ core, which
reports them as ``ValueError("<section>.<field>: <message>")``; only the SDOF convenience keys,
which the core never sees, are range-checked here (and the shapes of a state-space plant and the
flexible modes' DOF, which fix the sizes of the other keys).

:func:`load_scenario` returns a :class:`Scenario`; :meth:`Scenario.to_config` builds the bound
``skyreach._core.SimulationConfig`` from it.

The modules, each importing only those before it: :mod:`.errors`, :mod:`.kinds` (the kinds of
value), :mod:`.schema` (the keys), :mod:`.resolve` (layers, ``--set``, defaults, merging),
:mod:`.io` (files, JSON, TOML), :mod:`.build` (to and from the bound configuration, broadcasting),
:mod:`.resolved` (:class:`Scenario`, :func:`load_scenario`).
"""

from __future__ import annotations

from .._files import FileError, MissingFileError, read_npz, read_text
from .errors import ScenarioError, describe
from .io import RECORDED_ARRAYS, ScenarioFileError, builtin_scenarios, read_builtin, toml_value
from .kinds import Value
from .resolve import parse_override
from .resolved import Scenario, load_scenario
from .schema import (
    DEFAULT_SCENARIO,
    FAULT_CHANNELS,
    FAULT_KINDS,
    FAULT_SCHEMA,
    FAULTS,
    SCHEMA,
    SECTIONS,
    TOP_LEVEL_KEYS,
    Field,
    Key,
    keys,
)

__all__ = [
    "DEFAULT_SCENARIO",
    "FAULTS",
    "FAULT_CHANNELS",
    "FAULT_KINDS",
    "FAULT_SCHEMA",
    "RECORDED_ARRAYS",
    "SCHEMA",
    "SECTIONS",
    "TOP_LEVEL_KEYS",
    "Field",
    "FileError",
    "Key",
    "MissingFileError",
    "Scenario",
    "ScenarioError",
    "ScenarioFileError",
    "Value",
    "builtin_scenarios",
    "describe",
    "keys",
    "load_scenario",
    "parse_override",
    "read_builtin",
    "read_npz",
    "read_text",
    "toml_value",
]
