"""What the lint and stub tests share: the developer tools they run, each pinned in pyproject.toml's
[test] extra. A missing tool, or one of another version than the pin (whose output may differ), skips
the test and says what to install; under CI=true it fails instead."""

from __future__ import annotations

import importlib.metadata
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest
from packaging.requirements import Requirement

if sys.version_info >= (3, 11):
    import tomllib
else:  # a dependency of skyreach below 3.11
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
# The Python sources that ruff checks and formats (its configuration: pyproject.toml [tool.ruff]).
PYTHON_PATHS = ("python", "tests", "bench", "tools", "docs")


def in_ci() -> bool:
    return os.environ.get("CI", "").lower() in {"1", "true", "yes"}


def pin(dist: str) -> Requirement:
    """The requirement on `dist` in the [test] extra (e.g. clang-format==23.1.5)."""
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["optional-dependencies"]
    for line in extra["test"]:
        req = Requirement(line)
        if req.name == dist:
            return req
    raise AssertionError(f"{dist} is not in pyproject.toml's [test] extra")


def require(dist: str) -> None:
    """Skips (fails under CI=true) unless `dist` is installed in the version its pin allows."""
    req = pin(dist)
    try:
        have = importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        problem = f"{dist} is not installed"
    else:
        if req.specifier.contains(have, prereleases=True):
            return
        problem = f"{dist} {have} is installed, the check needs {req}"
    message = f'{problem}: pip install "{req}" (or pip install ".[test]")'
    if in_ci():
        pytest.fail(f"CI=true: {message}", pytrace=False)
    pytest.skip(message)


def run(
    argv: Sequence[str | Path], timeout: float, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """Runs a tool from the repository root; its output is returned, not printed."""
    return subprocess.run(
        [str(a) for a in argv],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
        stdin=subprocess.DEVNULL,
        env=env,
    )


def python_tool(module: str) -> list[str]:
    """The command that runs a tool installed in this interpreter's environment."""
    return [sys.executable, "-m", module]


def tail(text: str, lines: int = 60) -> str:
    out = text.strip().splitlines()
    return "\n".join(out if len(out) <= lines else [f"... ({len(out) - lines} lines above)", *out[-lines:]])
