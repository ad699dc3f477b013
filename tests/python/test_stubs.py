"""The type stubs of skyreach._core (python/skyreach/_core/*.pyi) are generated, and checked twice:

- they are what `python tools/gen_stubs.py` generates from the compiled module now (a binding added,
  removed or re-documented without regenerating fails here);
- mypy's stubtest finds them true to the module: every name, signature, property and class.

The module checked is the one this session imports (the installed wheel's, or the tree's with
PYTHONPATH=python). tools/gen_stubs.py says what it corrects in pybind11-stubgen's output and why.
"""

from __future__ import annotations

import difflib
import os
import sys
from pathlib import Path

import pytest

from skyreach import _core
from tooling import ROOT, python_tool, require, run, tail

STUBS = ROOT / "python" / "skyreach" / "_core"
GENERATOR = ROOT / "tools" / "gen_stubs.py"
TIMEOUT_S = 180.0


def _env() -> dict[str, str]:
    """The environment of a child that imports the same skyreach._core as this process."""
    site = str(Path(_core.__file__).resolve().parents[1])
    return {**os.environ, "PYTHONPATH": os.pathsep.join([site, *filter(None, [os.environ.get("PYTHONPATH")])])}


def test_the_committed_stubs_are_the_generated_ones(tmp_path: Path) -> None:
    require("pybind11-stubgen")
    require("ruff")  # formats the generated files
    r = run([sys.executable, GENERATOR, "--out", tmp_path], TIMEOUT_S, _env())
    if r.returncode != 0:
        pytest.fail(f"tools/gen_stubs.py failed:\n{tail(r.stdout + r.stderr)}", pytrace=False)
    fresh = {p.name: p.read_text(encoding="utf-8") for p in sorted((tmp_path / "_core").glob("*.pyi"))}
    committed = {p.name: p.read_text(encoding="utf-8") for p in sorted(STUBS.glob("*.pyi"))}
    assert fresh, "tools/gen_stubs.py wrote no stubs"
    fix = (
        f"the stubs in python/skyreach/_core/ are not those of the module {_core.__file__}; regenerate them "
        "with `python tools/gen_stubs.py` (after building the module) and commit the result"
    )
    assert sorted(committed) == sorted(fresh), f"{fix}: files {sorted(committed)} vs generated {sorted(fresh)}"
    for name, text in fresh.items():
        if committed[name] != text:
            diff = difflib.unified_diff(
                committed[name].splitlines(), text.splitlines(), f"committed/{name}", f"generated/{name}", lineterm=""
            )
            lines = list(diff)
            more = f"\n... ({len(lines) - 60} more lines)" if len(lines) > 60 else ""
            pytest.fail(f"{fix}:\n" + "\n".join(lines[:60]) + more, pytrace=False)


def test_stubtest_finds_the_stubs_true_to_the_module() -> None:
    require("mypy")
    # MYPYPATH: the committed stubs, whichever copy of the package is imported at run time.
    env = {**_env(), "MYPYPATH": str(ROOT / "python")}
    r = run(
        [*python_tool("mypy.stubtest"), "skyreach._core", "--mypy-config-file", ROOT / "pyproject.toml"],
        TIMEOUT_S,
        env,
    )
    if r.returncode != 0:
        pytest.fail(f"python -m mypy.stubtest skyreach._core:\n{tail(r.stdout + r.stderr)}", pytrace=False)
