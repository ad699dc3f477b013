"""Instruction-count gate: the SDOF step() must not grow by more than 10% over the recorded baseline.

Timing a 100-ns function on a shared machine is noise; the number of instructions it executes is
not. This test

* takes ``skyreach_instructions`` from the C++ suite's build (tests/test_cpp_suite.py: Release,
  ``build/cpp-tests``, the benchmarks configured outside "all" and only this program built, in the
  same parallel build as the tests and on the same skyreach_sim);
* runs each gated SDOF case of ``bench/instruction_baseline.json`` under callgrind
  (bench/callgrind_counts.py: 20000 engaged, adapting step() calls on the paper-10hz closed-loop
  record) and fails when instructions per step exceed ``tolerance`` (1.10) x the baseline.

A missing valgrind is a failure in CI (``CI=true``) with the install command, and a visible skip
elsewhere. The baseline records the compiler and flags it was measured with; a build with another
compiler (or flags) skips the gate and says so, since its counts are not comparable. After an
intended change in cost, or for a new compiler, re-record with ``bash bench/run.sh --record-baseline``.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import pytest

# The C++ suite's build (session fixture, shared rather than copied) and its runner.
from test_cpp_suite import (  # noqa: F401 (cpp_build is a fixture)
    BUILD_TIMEOUT,
    EXTRA_TARGETS,
    REPO,
    CppBuild,
    _require_ok,
    _run,
    cpp_build,
)

pytestmark = pytest.mark.cpp

TARGET = "skyreach_instructions"
assert TARGET in EXTRA_TARGETS, "the C++ suite's build must include the gate's program"


def _load_counts_module():
    spec = importlib.util.spec_from_file_location("skyreach_callgrind_counts", REPO / "bench" / "callgrind_counts.py")
    assert spec and spec.loader, "bench/callgrind_counts.py not found"
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


counts = _load_counts_module()
BASELINE = counts.load_baseline()
GATED = BASELINE["gated_cases"]


def _in_ci() -> bool:
    return os.environ.get("CI", "").lower() in {"1", "true", "yes"}


@pytest.fixture(scope="module")
def valgrind() -> str:
    found = counts.find_valgrind()
    if not found:
        if _in_ci():
            pytest.fail(f"{counts.VALGRIND_HINT}. The instruction-count gate needs it in CI.", pytrace=False)
        pytest.skip(counts.VALGRIND_HINT)
    return found


@pytest.fixture(scope="module")
def instructions_exe(cpp_build: CppBuild) -> Path:  # noqa: F811 (the fixture imported above)
    # Up to date after the suite's build; built here if that build failed elsewhere, so that this
    # program's own compiler output is what a failure shows.
    build = _run([cpp_build.cmake, "--build", cpp_build.build_dir, "--target", TARGET], timeout=BUILD_TIMEOUT)
    _require_ok(build, f"Build of {TARGET} (compiler output below)")
    exe = cpp_build.build_dir / "bench" / TARGET
    assert exe.is_file(), f"{exe} was not built"
    return exe


def test_baseline_covers_the_sdof_cases(instructions_exe: Path) -> None:
    """Every case the program offers has a baseline, and the SDOF ones are gated."""
    offered = counts.program_cases(instructions_exe)
    assert offered, f"{instructions_exe} --list printed no case"
    missing = [c for c in offered if c not in BASELINE["instructions_per_step"]]
    assert not missing, f"no baseline for {missing}: re-record with bash bench/run.sh --record-baseline"
    assert "sdof_double_fixed" in GATED and set(GATED) <= set(offered), GATED


@pytest.fixture(scope="module")
def same_compiler(instructions_exe: Path) -> None:
    """The baseline holds for the compiler and flags it was recorded with: another compiler (an
    upgrade with no code change) generates other code, so the gate skips and says why."""
    recorded = BASELINE["recorded_with"]
    try:
        info = counts.program_info(instructions_exe)
    except counts.CountError as exc:
        pytest.fail(str(exc), pytrace=False)
    if (info.get("compiler"), info.get("flags")) != (recorded["compiler"], recorded["flags"]):
        pytest.skip(
            f"bench/instruction_baseline.json was recorded with {recorded['compiler']} {recorded['flags']}; "
            f"this build is {info.get('compiler')} {info.get('flags')}, whose instruction counts are not "
            f"comparable. Record a baseline for it with: bash bench/run.sh --record-baseline"
        )


@pytest.fixture(scope="module")
def gated_counts(instructions_exe: Path, valgrind: str, same_compiler: None) -> dict[str, dict]:
    """Every gated case under callgrind, two valgrind processes at a time."""
    try:
        results = counts.count_all(
            [instructions_exe], valgrind, steps=BASELINE["recorded_with"]["steps"], only=GATED, jobs=2
        )
    except counts.CountError as exc:
        pytest.fail(str(exc), pytrace=False)
    return {r["case"]: r for r in results}


@pytest.mark.parametrize("case", GATED, ids=GATED)
def test_sdof_step_instructions(gated_counts: dict[str, dict], case: str) -> None:
    assert case in gated_counts, f"{case} was not measured (is it in {TARGET} --list?)"
    result = gated_counts[case]
    statuses = result["statuses"]
    # The measured steps must be the realistic path: engaged, adapting, no fault.
    assert statuses["ok"] == result["steps"], f"{case}: not every measured step was engaged and adapting: {statuses}"

    measured = result["instructions_per_step"]
    base = BASELINE["instructions_per_step"][case]
    limit = BASELINE["tolerance"] * base
    print(
        f"\n{case}: {measured:.1f} instructions/step (baseline {base:.1f}, limit {limit:.1f}, "
        f"ratio {measured / base:.3f})"
    )
    assert measured <= limit, (
        f"{case}: step() executes {measured:.1f} instructions per call, {measured / base:.3f} x the baseline "
        f"{base:.1f} in bench/instruction_baseline.json (limit {BASELINE['tolerance']:.2f} x = {limit:.1f}). "
        f"Find what made the engaged SDOF step() costlier, or, if the growth is intended, re-record the baseline "
        f"with: bash bench/run.sh --record-baseline"
    )
