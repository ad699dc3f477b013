"""The include test: the real-time headers (cpp/include/skyreach/*.hpp) include only what step() and
configure() need.

A real-time consumer (an embedded target, a 10 kHz loop) includes these headers; what they pull in
is compiled into it. So, for every header of that directory, the preprocessor's dependency list
(``c++ -M``) beyond Eigen/Core's own may hold only:

- the Eigen modules that configure() uses for its design (LU, Cholesky, SVD and what those need),
- the C library headers named in ``ALLOWED_STD`` (printf-style status messages, atomics for telemetry),
- other real-time skyreach headers: never the simulator (``sim/``), the design-time oracles
  (``design/``, which pull in Eigen/Eigenvalues) or the offline analysis (``analysis/``).

Each header's own ``#include`` lines are checked too, because Eigen/Core already pulls in some
standard headers (a direct ``#include <vector>`` would hide behind them), and every header is
preprocessed on its own, so each is self-contained as far as its includes go. The umbrella
skyreach.hpp includes every real-time header and nothing else.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
INCLUDE = REPO / "cpp" / "include"
HEADERS = sorted((INCLUDE / "skyreach").glob("*.hpp"))

# Eigen modules that configure()'s design code uses (B+ by SVD, the SPD checks by LLT, the filters'
# and reference model's discretisation by LU) and the modules those include.
ALLOWED_EIGEN = {"Cholesky", "Householder", "Jacobi", "LU", "QR", "SVD", "misc", "plugins"}
# Standard headers a real-time header may add beyond Eigen/Core's closure.
ALLOWED_STD = {"cstdarg", "stdarg.h", "atomic"}
# Never named in a real-time header's own #include lines: heap containers, streams, threads, clocks,
# and the Eigen modules with allocating solvers.
FORBIDDEN_DIRECT = {
    "string",
    "vector",
    "map",
    "unordered_map",
    "memory",
    "functional",
    "iostream",
    "sstream",
    "fstream",
    "thread",
    "mutex",
    "condition_variable",
    "chrono",
    "random",
    "exception",
    "stdexcept",
    "Eigen/Dense",
    "Eigen/Eigenvalues",
    "Eigen/Geometry",
    "Eigen/Sparse",
}


def _eigen_include() -> Path:
    for root in {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"], *sys.path}:
        candidate = Path(root) / "cmeel.prefix" / "include" / "eigen3"
        if (candidate / "Eigen" / "Core").is_file():
            return candidate
    for candidate in (Path("/usr/include/eigen3"), Path("/usr/local/include/eigen3")):
        if (candidate / "Eigen" / "Core").is_file():
            return candidate
    pytest.fail("Eigen headers not found: pip install cmeel-eigen (it is in the [test] extra)")


def _compiler() -> str:
    for name in ("c++", "g++", "clang++"):
        if shutil.which(name):
            return name
    pytest.fail("no C++ compiler on PATH (c++, g++ or clang++)")


def _dependencies(source: str) -> set[str]:
    out = subprocess.run(
        [_compiler(), "-std=c++17", f"-I{INCLUDE}", "-isystem", str(_eigen_include()), "-x", "c++", "-M", "-"],
        input=source,
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0, f"{source.strip()}: does not preprocess on its own:\n{out.stderr}"
    return set(out.stdout.replace("\\\n", " ").split()[1:])


def _describe(path: str) -> str:
    """An Eigen module, a skyreach header or a standard header name, from a dependency path."""
    if m := re.search(r"/Eigen/src/(\w+)/", path):
        return f"Eigen/{m.group(1)}"
    if m := re.search(r"/eigen3/(Eigen/\w+)$", path):
        return m.group(1)
    if m := re.search(r"/cpp/include/(skyreach/.+)$", path):
        return m.group(1)
    return re.sub(r"^.*/include/(c\+\+/[0-9]+/|x86_64-linux-gnu/)?", "", path)


@pytest.fixture(scope="module")
def eigen_core() -> set[str]:
    return _dependencies("#include <Eigen/Core>\n")


@pytest.mark.parametrize("header", HEADERS, ids=[h.name for h in HEADERS])
def test_real_time_header_includes_only_what_step_and_configure_need(header: Path, eigen_core: set[str]) -> None:
    added = {_describe(p) for p in _dependencies(f"#include <skyreach/{header.name}>\n") - eigen_core}
    bad = set()
    for name in added:
        if name.startswith("skyreach/"):
            if "/" in name[len("skyreach/") :]:
                bad.add(name)  # sim/, design/, analysis/
        elif name.startswith("Eigen/"):
            if name.split("/")[1] not in ALLOWED_EIGEN:
                bad.add(name)
        elif not (name.startswith("bits/") or name.startswith("asm") or name in ALLOWED_STD):
            bad.add(name)
    assert not bad, f"{header.name} pulls in {sorted(bad)}: keep it out of the real-time headers"
    direct = re.findall(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', header.read_text(encoding="utf-8"), flags=re.M)
    forbidden = sorted(set(direct) & FORBIDDEN_DIRECT)
    assert not forbidden, f"{header.name} includes {forbidden} itself"


def test_the_design_oracles_are_outside_the_real_time_headers(eigen_core: set[str]) -> None:
    # The check above must be able to fail: the design header does pull in Eigen/Eigenvalues.
    added = {_describe(p) for p in _dependencies("#include <skyreach/design/stability.hpp>\n") - eigen_core}
    assert "Eigen/Eigenvalues" in added


def test_the_umbrella_includes_every_real_time_header() -> None:
    umbrella = INCLUDE / "skyreach" / "skyreach.hpp"
    direct = re.findall(r'^#include "([^"]+)"', umbrella.read_text(encoding="utf-8"), flags=re.M)
    assert direct == sorted(h.name for h in HEADERS if h.name != "skyreach.hpp")
