"""The tools a contributor runs, run here so that CI holds the tree to them (README "Tests"):

- ruff: lint (pyproject.toml [tool.ruff.lint]) and format, over python/, tests/, bench/, tools/ and docs/;
- mypy --strict over the package python/skyreach (pyproject.toml [tool.mypy]), with the generated
  stubs of skyreach._core;
- clang-format (.clang-format) over the C++ of cpp/, python/src/, tests/cpp/ and bench/
  (tools/format_cpp.py --check; without --check it formats them).

Each tool is the version pinned in pyproject.toml's [test] extra (tests/tooling.py); a failure
prints what is wrong and the command that fixes it.
"""

from __future__ import annotations

import sys

import pytest

from tooling import PYTHON_PATHS, ROOT, python_tool, require, run, tail

TIMEOUT_S = 300.0


def test_ruff_check() -> None:
    require("ruff")
    r = run([*python_tool("ruff"), "check", "--no-cache", *PYTHON_PATHS], TIMEOUT_S)
    if r.returncode != 0:
        pytest.fail(
            f"ruff check found problems; `ruff check --fix {' '.join(PYTHON_PATHS)}` fixes some, the rest are "
            f"by hand:\n{tail(r.stdout + r.stderr)}",
            pytrace=False,
        )


def test_ruff_format() -> None:
    require("ruff")
    r = run([*python_tool("ruff"), "format", "--no-cache", "--check", "--diff", *PYTHON_PATHS], TIMEOUT_S)
    if r.returncode != 0:
        pytest.fail(
            f"files not formatted as ruff formats them; run `ruff format {' '.join(PYTHON_PATHS)}`:\n"
            f"{tail(r.stdout + r.stderr)}",
            pytrace=False,
        )


def test_mypy_strict() -> None:
    require("mypy")
    require("scipy-stubs")
    r = run([*python_tool("mypy")], TIMEOUT_S)  # files, strict and the per-module settings: pyproject.toml
    if r.returncode != 0:
        pytest.fail(
            f"mypy --strict (pyproject.toml [tool.mypy]) reports errors:\n{tail(r.stdout + r.stderr)}", pytrace=False
        )


def test_clang_format() -> None:
    require("clang-format")
    r = run([sys.executable, ROOT / "tools" / "format_cpp.py", "--check"], TIMEOUT_S)
    if r.returncode != 0:
        # The summary (files and the command that formats them) first, then the first differences.
        pytest.fail(f"{r.stdout.strip()}\n{tail(r.stderr, 40)}", pytrace=False)
    assert int(r.stdout.split()[0]) > 50, f"too few C++ files checked: {r.stdout}"
