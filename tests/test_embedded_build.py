"""The core cross-compiled for bare-metal Cortex-M (bench/embedded/build.sh).

Builds the SDOF controller image for a Cortex-M7 (double, fpv5-d16) and a Cortex-M4F (float,
fpv4-sp-d16) with -O2 -fno-exceptions -fno-rtti, and checks from the linked images that

* both link and their text/data/bss are reported;
* step() of the float controller on the single-precision FPU calls no soft-float double helper
  (``__aeabi_d*``, ``__aeabi_f2d``, ...) and reaches no allocator (malloc, operator new, _sbrk,
  ...), and neither does the double one on the M7;
* the call graph from step() has no indirect call, so "reaches nothing" is a complete answer;
* the analysis does detect soft-double calls and allocation when they are there (configure() on
  the M4F designs in double; a small probe image allocates and computes in double in its step).

Needs the arm-none-eabi toolchain (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi
libstdc++-arm-none-eabi-newlib). Without it the module is skipped, except under CI=true, where a
missing toolchain is a failure.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from test_cpp_suite import eigen_prefixes  # the same Eigen as the C++ suite (cmeel-eigen or the knobs)

REPO = Path(__file__).resolve().parent.parent
EMBEDDED = REPO / "bench" / "embedded"
BUILD_TIMEOUT = 600
TOOLCHAIN_MISSING = 3  # build.sh's exit status for a missing toolchain


def _load_builder():
    spec = importlib.util.spec_from_file_location("skyreach_embedded_build", EMBEDDED / "embedded_build.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve annotations through sys.modules
    spec.loader.exec_module(module)
    return module


builder = _load_builder()


def _eigen_include() -> str | None:
    prefixes = eigen_prefixes()  # [] means: a system Eigen (the builder then looks in /usr/include/eigen3)
    return str(prefixes[0] / "include" / "eigen3") if prefixes else None


def _toolchain_missing(message: str) -> None:
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"CI=true and the Cortex-M toolchain is missing:\n{message}", pytrace=False)
    pytest.skip(f"arm-none-eabi toolchain not installed ({builder.TOOLCHAIN_HINT})")


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> dict:
    out = tmp_path_factory.mktemp("embedded")
    json_file = out / "embedded.json"
    eigen = _eigen_include()
    proc = subprocess.run(
        [
            "bash",
            str(EMBEDDED / "build.sh"),
            "--json",
            str(json_file),
            "--build-dir",
            str(out / "build"),
            *(["--eigen", eigen] if eigen else []),
        ],
        cwd=REPO,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT,
        check=False,
        env={**os.environ, "PYTHON": sys.executable},
    )
    if proc.returncode == TOOLCHAIN_MISSING:
        _toolchain_missing(proc.stderr)
    assert proc.returncode == 0, f"bench/embedded/build.sh failed:\n{proc.stdout}\n{proc.stderr}"
    print(proc.stdout)
    return {t["name"]: t for t in json.loads(json_file.read_text(encoding="utf-8"))["targets"]}


def test_both_images_link_and_report_sizes(report: dict) -> None:
    assert set(report) == {"cortex-m7-double", "cortex-m4f-float"}
    for name, t in report.items():
        assert Path(t["elf"]).is_file(), name
        # The controller object lives in .bss (fixed sizes, no heap); step() and configure() are
        # both in the image and account for less than all of it.
        assert t["text"] > 0 and t["data"] >= 0 and t["bss"] > 0, t
        assert 0 < t["step_bytes"] < t["text"], t
        assert 0 < t["configure_bytes"] < t["text"], t


@pytest.mark.parametrize("name", ["cortex-m4f-float", "cortex-m7-double"])
def test_step_call_graph_is_complete(report: dict, name: str) -> None:
    """No call through a register below step(): the reachable set is every function it can run."""
    assert report[name]["indirect_calls_in_step"] == []


@pytest.mark.parametrize("name", ["cortex-m4f-float", "cortex-m7-double"])
def test_step_has_no_soft_double(report: dict, name: str) -> None:
    t = report[name]
    assert t["soft_double_calls_in_step"] == 0, (
        f"{name}: step() calls soft-float double helpers {t['soft_double_helpers_in_step']}; "
        f"reached: {t['step_reaches']}"
    )


@pytest.mark.parametrize("name", ["cortex-m4f-float", "cortex-m7-double"])
def test_step_does_not_allocate(report: dict, name: str) -> None:
    t = report[name]
    assert t["allocators_reachable_from_step"] == [], f"{name}: step() reaches {t['allocators_reachable_from_step']}"


def test_soft_double_detector_sees_configure_on_m4f(report: dict) -> None:
    """configure() designs in double; on a single-precision FPU that is soft-float, and the same
    analysis that finds none in step() must find it there."""
    t = report["cortex-m4f-float"]
    assert t["soft_double_calls_in_configure"] > 0


PROBE = r"""
// step() that does what the real one must not: double arithmetic on a float FPU, and new[].
#include <cstdint>
namespace {
volatile float input;
volatile float output;
float* volatile kept;
[[gnu::noinline]] float target_step() {
  kept = new float[static_cast<std::uint32_t>(input) + 1u];
  const double x = input;
  return static_cast<float>(x * 1.000000001);
}
[[gnu::noinline]] std::uint32_t target_configure() { return static_cast<std::uint32_t>(input); }
}  // namespace
int main() {
  const std::uint32_t n = target_configure();
  for (;;) output = target_step() + static_cast<float>(n);
}
"""


def test_analysis_detects_soft_double_and_allocation_in_a_probe(report: dict, tmp_path: Path) -> None:
    """A probe image whose step() allocates and computes in double: both are found."""
    source = tmp_path / "probe.cpp"
    source.write_text(PROBE, encoding="utf-8")
    m4f = next(t for t in builder.TARGETS if t.scalar == "float")
    elf, map_file, log = builder.build(m4f, builder.find_eigen(_eigen_include()), tmp_path, source)
    result = builder.analyse(m4f, elf, map_file, log)
    assert result["soft_double_calls_in_step"] >= 1, result["step_reaches"]
    assert any(h.startswith("__aeabi_d") or h == "__aeabi_f2d" for h in result["soft_double_helpers_in_step"])
    assert result["allocators_reachable_from_step"], result["step_reaches"]
