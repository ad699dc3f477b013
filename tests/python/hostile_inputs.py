"""Throws random extreme values, sizes and strings at every scenario key (through the command line,
in-process) and at every bound constructor, and reports each outcome. Run by
tests/python/test_property_hostile.py in a child process, so that a signal (a segfault, an abort)
or a hang is seen as such instead of taking pytest down with it.

Usage: python hostile_inputs.py SEED EXAMPLES_PER_TARGET
Prints, before each example, one line "try <target> <value>" on stderr (the last one names the input
of a crash), and at the end one JSON line on stdout: {"outcomes": [...]} with, per example, the
target, the input, and either "ok" or the error's type and text.

A valid run may be long (a hostile duration of 1e3 s is 1e7 samples): each is stopped after
DEADLINE_S of wall time (``_core.stop_all_runs()``, as Ctrl-C would; the CLI exits 130), and
records too big for the small memory bound, which go to disk, go to a temporary folder of this
process that is emptied after every example.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import random
import shutil
import sys
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from skyreach import _core
from skyreach.cli import main
from skyreach.scenario import keys
from skyreach.scenario import toml_value as toml_literal  # what --set parses back

FLOATS = [
    0.0,
    -0.0,
    1e-320,
    -1e-320,
    1e-308,
    1e-300,
    1e-12,
    1e-6,
    0.5,
    1.0,
    2.0,
    3.5,
    1e3,
    1e6,
    1e15,
    1e38,
    3.5e38,
    1e39,
    1e100,
    1e300,
    1.7976931348623157e308,
    math.inf,
    -math.inf,
    math.nan,
    -1.0,
    -1e308,
]
INTS = [0, 1, -1, 2, 3, 7, 100, 2**31 - 1, 2**31, -(2**31) - 1, 2**53 + 1, 2**63, 10**20]
STRINGS = [
    "",
    " ",
    "x",
    "random",
    "inf",
    "nan",
    "[1, 2",
    "{",
    "\\x00",
    "é",
    "a" * 5000,
    "none",
    "true",
    "/nonexistent/file.npz",
    ".",
]


def random_value(rng: random.Random, depth: int = 0) -> Any:
    kind = rng.randrange(8 if depth == 0 else 5)
    if kind == 0:
        return rng.choice(FLOATS)
    if kind == 1:
        return rng.choice(INTS)
    if kind == 2:
        return rng.choice(STRINGS)
    if kind == 3:
        return rng.choice([True, False])
    if kind == 4:
        return rng.uniform(-10.0, 10.0) * 10.0 ** rng.randrange(-12, 13)
    size = rng.choice([0, 1, 2, 3, 4, 6, 7, 65, 1000])
    if kind == 5:
        return [rng.choice(FLOATS) for _ in range(size)]
    if kind == 6:
        return [[rng.choice(FLOATS) for _ in range(size)] for _ in range(rng.choice([0, 1, 2, 3, 4]))]
    return [random_value(rng, depth + 1) for _ in range(rng.choice([1, 2, 3]))]


# Every run stays small whatever one key is set to: a short record and a small memory bound.
BOUNDS = {"simulation.duration": "0.01", "simulation.memory_limit_gb": "0.05"}
DEADLINE_S = 2.0


def try_key(key: str, value: Any) -> dict[str, Any]:
    sets = [f"{k}={v}" for k, v in BOUNDS.items() if k != key] + [f"{key}={toml_literal(value)}"]
    argv = ["simulate"] + [a for s in sets for a in ("--set", s)]
    err = io.StringIO()
    watchdog = threading.Timer(DEADLINE_S, _core.stop_all_runs)
    watchdog.start()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as e:  # argparse
            status = e.code if isinstance(e.code, int) else 2
        finally:
            watchdog.cancel()
            watchdog.join()
    for spilled in Path(tempfile.gettempdir()).iterdir():  # records that went to disk
        shutil.rmtree(spilled, ignore_errors=True)
    return {"target": key, "input": toml_literal(value)[:200], "status": status, "stderr": err.getvalue()}


def controller_config(rng: random.Random) -> _core.ControllerConfig:
    cfg = _core.ControllerConfig.paper(rng.choice([1, 1, 2, 3]))
    fields = [
        "sample_rate_hz",
        "target_frequency_hz",
        "target_damping",
        "geophone_frequency_hz",
        "geophone_damping",
        "corrected_frequency_hz",
        "corrected_damping",
        "relative_velocity_pole_hz",
        "kd",
        "B",
        "P",
        "initial_estimates",
        "output_min",
        "output_max",
    ]
    for name in rng.sample(fields, rng.choice([1, 2])):
        value = random_value(rng)
        with contextlib.suppress(TypeError, ValueError):  # a setter may refuse the type: that is a result
            setattr(cfg, name, np.asarray(value, dtype=float) if isinstance(value, list) else value)
    return cfg


def exercise_controller(ctl: Any, rng: random.Random, reads_base: bool) -> None:
    n = ctl.dofs
    ctl.engage()
    for _ in range(50):
        sample = [np.full(n, rng.choice(FLOATS)) for _ in range(3 if reads_base else 2)]
        status = ctl.step(*sample)
        out = np.asarray(ctl.output)
        if not np.all(np.isfinite(out)):
            raise AssertionError(f"non-finite output {out} after status {status}")


def constructors(rng: random.Random) -> dict[str, Callable[[], Any]]:
    def controller() -> None:
        exercise_controller(_core.Controller(controller_config(rng)), rng, reads_base=False)

    def model_reference() -> None:
        cfg = _core.ModelReferenceConfig(controller_config(rng))
        if rng.random() < 0.5:
            with contextlib.suppress(TypeError, ValueError):
                cfg.tracking_bandwidth_hz = random_value(rng)
        exercise_controller(_core.ModelReferenceController(cfg), rng, reads_base=True)

    def section_filter() -> None:
        design = _core.SectionDesign(rng.choice([1, 2, 0, 3, -1]), *(rng.choice(FLOATS) for _ in range(5)))
        for cls in (_core.Filter, _core.FilterF32):
            f = cls(design, rng.choice(FLOATS + [10000.0]))
            f.filter(np.array([rng.choice(FLOATS) for _ in range(20)]))

    return {
        "Controller": controller,
        "ModelReferenceController": model_reference,
        "Filter": section_filter,
        "SkyhookTarget": lambda: _core.SkyhookTarget(rng.choice(FLOATS), rng.choice(FLOATS)).transmissibility(
            np.array([rng.choice(FLOATS)])
        ),
        "StepStatus": lambda: _core.StepStatus(rng.choice(INTS)),
        "SimulationConfig": lambda: setattr(_core.SimulationConfig(), "substeps", rng.choice(INTS)),
    }


def try_constructor(name: str, make: Callable[[], Any]) -> dict[str, Any]:
    try:
        make()
        return {"target": name, "outcome": "ok"}
    except (TypeError, ValueError) as e:
        return {"target": name, "outcome": type(e).__name__, "message": str(e)}


def run(seed: int, examples: int) -> list[dict[str, Any]]:
    rng = random.Random(seed)
    outcomes = []
    for key in [k.dotted for k in keys()]:
        for _ in range(examples):
            value = random_value(rng)
            print(f"try {key} {toml_literal(value)[:200]}", file=sys.stderr, flush=True)
            outcomes.append(try_key(key, value))
    for name, make in constructors(rng).items():
        for i in range(examples):
            print(f"try {name} #{i}", file=sys.stderr, flush=True)
            outcomes.append(try_constructor(name, make))
    return outcomes


if __name__ == "__main__":
    tempfile.tempdir = tempfile.mkdtemp(prefix="skyreach-hostile-")  # where spilled records go
    try:
        outcomes = run(int(sys.argv[1]), int(sys.argv[2]))
    finally:
        shutil.rmtree(tempfile.tempdir, ignore_errors=True)
    print(json.dumps({"outcomes": outcomes}))
