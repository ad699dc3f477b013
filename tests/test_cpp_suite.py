"""Builds the C++ test suite in tests/cpp and runs it from pytest.

This is what makes the README's single command ``pip install ".[test]" && pytest``
cover the C++ side as well:

* a session fixture configures the repository with the pip-installed CMake and
  Ninja (``-DSKYREACH_BUILD_TESTS=ON -DSKYREACH_BUILD_PYTHON=OFF``, Release) into
  ``build/cpp-tests`` and builds all targets with ``-j2``, keeping going past
  errors (the build starts in the background, niced, as soon as the session's
  tests are collected: tests/conftest.py, start_build_in_background);
  ``test_cpp_build`` fails with the compiler output if anything did not
  compile, and so does each ``test_ctest[...]`` item whose own target did not;
  the simulator library skyreach_sim is not compiled a second time when the
  wheel build of ``pip install .`` (build/<wheel tag>) holds one whose stamp
  matches this tree and configuration (cmake/SkyreachSimStamp.cmake; the build
  log says which it did);
* ctest runs the suite once, two tests at a time, and every ctest test becomes
  one pytest item (``test_ctest[<name>]``) that reports its result, discovered
  by globbing the same folders as tests/cpp/CMakeLists.txt, with the same names:
  ``tests/cpp/test_<x>.cpp`` -> ``test_<x>``, ``tests/cpp/noexcept/<x>.cpp`` ->
  ``noexcept_<x>``, ``tests/cpp/alloc/<x>.cpp`` -> ``alloc_<x>`` and
  ``alloc_<x>_debug``;
* the sanitizer job, in the same build and ctest run (``-DSKYREACH_SANITIZE=ON``):
  ``san_<x>`` for each ``tests/cpp/test_<x>.cpp`` with a line that starts
  ``// skyreach-test: sanitize`` (ASan + UBSan), ``fuzz_<x>`` for ``tests/cpp/fuzz/<x>.cpp``
  (the fuzz harness under ASan + UBSan, 10^7 ``step()`` calls) and ``tsan_<x>`` for
  ``tests/cpp/tsan/<x>.cpp`` (ThreadSanitizer); their results and the fuzz counts are printed in
  a "C++ sanitizer job" section of the session's summary;
* the headers and CMake package are installed into a temporary prefix and
  cpp/examples/consumer is built against them with find_package(skyreach).

Eigen comes from the installed PyPI package ``cmeel-eigen`` (part of the
``test`` extra). Environment knobs:

``SKYREACH_USE_SYSTEM_EIGEN=1``  do not point CMake at cmeel-eigen (use e.g.
                                 Debian's libeigen3-dev)
``SKYREACH_EIGEN_PREFIX=<dir>``  use this Eigen prefix instead of cmeel-eigen
``SKYREACH_CPP_BUILD_DIR=<dir>`` build directory (default build/cpp-tests)
``SKYREACH_CPP_JOBS=<n>``        parallel build jobs (default 2)
``SKYREACH_CPP_BACKGROUND_BUILD=0`` build in the foreground, when the first C++
                                 test needs it
``SKYREACH_CPP_SANITIZE=0``      leave the sanitizer job out (a quicker local build;
                                 CI runs it)
``SKYREACH_CPP_REUSE_SIM=0``     compile skyreach_sim here even when the wheel build's
                                 (build/<wheel tag>) has a matching stamp
``CXX``                          C++ compiler, as usual for CMake

Nothing here is skipped: a missing CMake, Ninja, compiler or Eigen is a failure
with a message saying what to install.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.metadata
import json
import os
import re
import shlex
import shutil
import subprocess
from pathlib import Path
from xml.etree import ElementTree

import pytest

REPO = Path(__file__).resolve().parent.parent
CPP_TEST_DIR = REPO / "tests" / "cpp"
CONSUMER_DIR = REPO / "cpp" / "examples" / "consumer"
VERSION_HEADER = REPO / "cpp" / "include" / "skyreach" / "version.hpp"
BUILD_DIR = Path(os.environ.get("SKYREACH_CPP_BUILD_DIR", REPO / "build" / "cpp-tests")).resolve()
JOBS = os.environ.get("SKYREACH_CPP_JOBS", "2")
SANITIZE = os.environ.get("SKYREACH_CPP_SANITIZE", "1").strip().lower() not in {"0", "false", "no", "off"}
# The line that gives a tests/cpp/test_<x>.cpp its san_<x> variant (tests/cpp/CMakeLists.txt).
SANITIZE_MARKER = "// skyreach-test: sanitize"

# Built with the suite, in the same parallel build: the instruction-count gate's program
# (tests/test_instruction_gate.py), which links the suite's skyreach_sim instead of compiling its own.
EXTRA_TARGETS = ("skyreach_instructions",)

CONFIGURE_TIMEOUT = 600
BUILD_TIMEOUT = 3600
# The whole suite under ctest -j (each test also has its own 300 s ctest timeout, tests/cpp/CMakeLists.txt).
CTEST_TIMEOUT = 1800
OUTPUT_TAIL = 20000  # characters of tool output shown in a failure message

pytestmark = pytest.mark.cpp


# --------------------------------------------------------------------------- discovery
def _marked_for_sanitizers(path: Path) -> bool:
    """A line that starts with the marker, then a space or its end (as the CMake regex)."""
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    return any(re.match(re.escape(SANITIZE_MARKER) + r"(\s|$)", line) for line in lines)


def discover_sanitizer_names() -> list[str]:
    """The sanitizer job's ctest names (SKYREACH_SANITIZE), mirroring tests/cpp/CMakeLists.txt."""
    names = [f"fuzz_{p.stem}" for p in sorted((CPP_TEST_DIR / "fuzz").glob("*.cpp"))]
    names += [f"tsan_{p.stem}" for p in sorted((CPP_TEST_DIR / "tsan").glob("*.cpp"))]
    names += [f"san_{p.stem}" for p in sorted(CPP_TEST_DIR.glob("test_*.cpp")) if _marked_for_sanitizers(p)]
    return names


def discover_ctest_names() -> list[str]:
    """ctest test names, mirroring the globs in tests/cpp/CMakeLists.txt."""
    # With the sanitizer job, a marked test_<x> is built once, as san_<x>, and fuzz_step carries the
    # noexcept/ and alloc _debug proofs (tests/cpp/CMakeLists.txt).
    units = sorted(CPP_TEST_DIR.glob("test_*.cpp"))
    names = [p.stem for p in units if not (SANITIZE and _marked_for_sanitizers(p))]
    if not SANITIZE:
        names += [f"noexcept_{p.stem}" for p in sorted((CPP_TEST_DIR / "noexcept").glob("*.cpp"))]
    for p in sorted((CPP_TEST_DIR / "alloc").glob("*.cpp")):
        names += [f"alloc_{p.stem}"] + ([] if SANITIZE else [f"alloc_{p.stem}_debug"])
    if SANITIZE:
        names += discover_sanitizer_names()
    return names


CTEST_NAMES = discover_ctest_names()
SANITIZER_NAMES = discover_sanitizer_names() if SANITIZE else []


def header_version() -> str:
    text = VERSION_HEADER.read_text(encoding="utf-8")
    m = re.search(r'#define\s+SKYREACH_VERSION_STRING\s+"(?P<value>[0-9][^"]*)"', text)
    assert m, f"SKYREACH_VERSION_STRING not found in {VERSION_HEADER}"
    return m.group("value")


# --------------------------------------------------------------------------- tools
def _tail(text: str) -> str:
    if len(text) <= OUTPUT_TAIL:
        return text
    return f"[... {len(text) - OUTPUT_TAIL} characters cut ...]\n" + text[-OUTPUT_TAIL:]


def _run(cmd: list[object], *, cwd: Path | None = None, timeout: float) -> subprocess.CompletedProcess[str]:
    argv = [str(c) for c in cmd]
    try:
        return subprocess.run(
            argv,
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            encoding="utf-8",
            errors="replace",
            timeout=timeout,
            check=False,
        )
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode(errors="replace") if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        pytest.fail(f"timed out after {timeout} s: {shlex.join(argv)}\n{_tail(out)}", pytrace=False)


def _require_ok(proc: subprocess.CompletedProcess[str], what: str, log: Path | None = None) -> None:
    if proc.returncode == 0:
        return
    where = f"\n(full log: {log})" if log else ""
    pytest.fail(
        f"{what} failed with exit code {proc.returncode}:\n  $ {shlex.join(proc.args)}\n\n{_tail(proc.stdout)}{where}",
        pytrace=False,
    )


def _find_tool(name: str, bin_dir_attr: str) -> Path:
    """The pip-installed tool (package ``name``, e.g. cmake or ninja) if present, else one on PATH."""
    found = None
    try:
        module = importlib.import_module(name)
        found = shutil.which(name, path=str(getattr(module, bin_dir_attr)))
    except (ImportError, AttributeError):
        pass
    found = found or shutil.which(name)
    if not found:
        pytest.fail(
            f'{name} not found. Install the test requirements: pip install ".[test]" (they include {name}).',
            pytrace=False,
        )
    return Path(found)


def _find_cmake() -> Path:
    return _find_tool("cmake", "CMAKE_BIN_DIR")


def _find_ninja() -> Path:
    return _find_tool("ninja", "BIN_DIR")


def _check_compiler() -> None:
    cxx = os.environ.get("CXX")
    if cxx:
        exe = shlex.split(cxx)[0] if cxx.strip() else ""
        if not exe or not shutil.which(exe):
            pytest.fail(f"CXX={cxx!r} is set but is not an executable on PATH.", pytrace=False)
        return
    if not any(shutil.which(c) for c in ("c++", "g++", "clang++")):
        pytest.fail(
            "No C++17 compiler found (c++, g++ or clang++ on PATH, or CXX). On Debian/Ubuntu: apt-get install g++",
            pytrace=False,
        )


def cmeel_eigen_prefix() -> Path:
    """<site-packages>/cmeel.prefix of the installed PyPI package cmeel-eigen."""
    try:
        dist = importlib.metadata.distribution("cmeel-eigen")
    except importlib.metadata.PackageNotFoundError:
        pytest.fail(
            'The PyPI package cmeel-eigen (Eigen for the C++ tests) is not installed: pip install ".[test]"\n'
            "(or set SKYREACH_USE_SYSTEM_EIGEN=1 to use a system Eigen, or SKYREACH_EIGEN_PREFIX=<prefix>)",
            pytrace=False,
        )
    for f in dist.files or []:
        if f.name == "Eigen3Config.cmake":
            config = Path(str(dist.locate_file(f))).resolve()
            for parent in config.parents:
                if parent.name == "cmeel.prefix":
                    return parent
            return config.parents[3]  # <prefix>/share/eigen3/cmake/Eigen3Config.cmake
    pytest.fail(f"cmeel-eigen {dist.version} is installed but has no Eigen3Config.cmake", pytrace=False)


def eigen_prefixes() -> list[Path]:
    if os.environ.get("SKYREACH_USE_SYSTEM_EIGEN", "").lower() in {"1", "true", "yes", "on"}:
        return []
    explicit = os.environ.get("SKYREACH_EIGEN_PREFIX")
    if explicit:
        return [Path(explicit)]
    return [cmeel_eigen_prefix()]


# --------------------------------------------------------------------------- build fixture
@dataclasses.dataclass(frozen=True)
class CppBuild:
    cmake: Path
    ctest: Path
    ninja: Path
    build_dir: Path
    eigen_prefixes: tuple[Path, ...]
    build: subprocess.CompletedProcess[str]  # the keep-going build of all targets
    log: Path


def _read_cache(build_dir: Path) -> dict[str, str]:
    cache = build_dir / "CMakeCache.txt"
    entries: dict[str, str] = {}
    if cache.is_file():
        for line in cache.read_text(encoding="utf-8", errors="replace").splitlines():
            m = re.match(r"^([A-Za-z_][A-Za-z0-9_\-.]*):[A-Z_]+=(.*)$", line)
            if m:
                entries[m.group(1)] = m.group(2)
    return entries


def _discard_stale_build_dir(build_dir: Path) -> None:
    """Removes a build dir that cannot be reconfigured in place (moved repo,
    other generator, or tools from a deleted venv)."""
    cache = _read_cache(build_dir)
    if not cache:
        return

    def missing(key: str) -> bool:
        value = cache.get(key, "")
        return not value or not Path(value).exists()

    stale = (
        missing("CMAKE_HOME_DIRECTORY")
        or Path(cache["CMAKE_HOME_DIRECTORY"]).resolve() != REPO
        or cache.get("CMAKE_GENERATOR") != "Ninja"
        or missing("CMAKE_COMMAND")
        or missing("CMAKE_MAKE_PROGRAM")
        or missing("CMAKE_CXX_COMPILER")
    )
    if stale:
        shutil.rmtree(build_dir)


@dataclasses.dataclass
class _Prepared:
    """The tools, the configured build directory and the build command."""

    cmake: Path
    ctest: Path
    ninja: Path
    prefixes: tuple[Path, ...]
    log: Path
    configure: subprocess.CompletedProcess[str]
    build_cmd: list[str]


def _wheel_build_dir() -> Path | None:
    """The newest build directory of `pip install .` (pyproject.toml: build-dir = "build/{wheel_tag}")
    with a stamped skyreach_sim (cmake/SkyreachSimStamp.cmake), or None. SKYREACH_CPP_REUSE_SIM=0:
    None, always."""
    if os.environ.get("SKYREACH_CPP_REUSE_SIM", "1").strip().lower() in {"0", "false", "no", "off"}:
        return None
    stamps = [p for p in (REPO / "build").glob("*/skyreach_sim.stamp") if p.parent != BUILD_DIR]
    return max(stamps, key=lambda p: p.stat().st_mtime).parent if stamps else None


def _prepare() -> _Prepared:
    """Finds the tools and configures BUILD_DIR (pytest.fail with the reason if it cannot)."""
    cmake = _find_cmake()
    ctest_found = shutil.which("ctest", path=str(cmake.parent))
    if not ctest_found:
        pytest.fail(f"ctest not found next to {cmake}", pytrace=False)
    ninja = _find_ninja()
    _check_compiler()
    prefixes = tuple(eigen_prefixes())

    BUILD_DIR.parent.mkdir(parents=True, exist_ok=True)
    _discard_stale_build_dir(BUILD_DIR)
    BUILD_DIR.mkdir(parents=True, exist_ok=True)
    log = BUILD_DIR / "skyreach-build.log"

    configure = _run(
        [
            cmake,
            "-S",
            REPO,
            "-B",
            BUILD_DIR,
            "-G",
            "Ninja",
            f"-DCMAKE_MAKE_PROGRAM={ninja}",
            "-DCMAKE_BUILD_TYPE=Release",
            "-DSKYREACH_BUILD_TESTS=ON",
            "-DSKYREACH_BUILD_PYTHON=OFF",
            # The benchmarks as targets outside "all": only the instruction-count program of
            # tests/test_instruction_gate.py is built (below), on this build's skyreach_sim.
            "-DSKYREACH_BUILD_BENCH=ON",
            "-DSKYREACH_BENCH_IN_ALL=OFF",
            f"-DSKYREACH_SANITIZE={'ON' if SANITIZE else 'OFF'}",
            # The wheel build's skyreach_sim, if its stamp matches this tree and configuration
            # (CMake decides, and says which in the log); "" compiles it here.
            f"-DSKYREACH_PREBUILT_SIM_DIR={_wheel_build_dir() or ''}",
            # Re-find Eigen every time: the cmeel prefix moves with the venv.
            "-UEigen3_DIR",
            "-DCMAKE_PREFIX_PATH=" + ";".join(str(p) for p in prefixes),
        ],
        timeout=CONFIGURE_TIMEOUT,
    )
    log.write_text(configure.stdout, encoding="utf-8")
    _require_ok(configure, "CMake configure of the C++ test suite", log)

    # Keep going past errors (ninja -k 0): one broken test file must not hide
    # the results of the others. test_cpp_build reports the failure as a whole,
    # and each test_ctest[...] re-requests its own target, so a target that
    # failed to build fails with its own compiler output (and a stale
    # executable from an earlier build is never run).
    build_cmd = [
        str(c) for c in (cmake, "--build", BUILD_DIR, "-j", JOBS, "--target", "all", *EXTRA_TARGETS, "--", "-k", "0")
    ]
    return _Prepared(cmake, Path(ctest_found), ninja, prefixes, log, configure, build_cmd)


# The build started early by tests/conftest.py (start_build_in_background), if it was.
_background: dict[str, object] = {}


def _lowest_priority() -> None:
    os.nice(19)


def start_build_in_background() -> None:
    """Configures the suite and starts its build, at the lowest CPU priority, as soon as pytest has
    collected the session's tests (tests/conftest.py), when C++ tests are among them.

    The Python tests run first and use one core of a 2-core machine; the build takes the idle one
    (niced, so that it does not slow a Python test that times two threads), and the cpp_build
    fixture then waits for it. Whatever fails here is left to the fixture, which redoes it in the
    foreground and reports it. SKYREACH_CPP_BACKGROUND_BUILD=0 switches this off.
    """
    if _background or os.environ.get("SKYREACH_CPP_BACKGROUND_BUILD", "1").lower() in {"0", "false", "no", "off"}:
        return
    try:
        prepared = _prepare()
    except (Exception, pytest.fail.Exception):  # reported by the fixture, in the foreground
        return
    out = prepared.log.open("a", encoding="utf-8")
    out.write("\n")
    out.flush()
    proc = subprocess.Popen(
        prepared.build_cmd,
        stdin=subprocess.DEVNULL,
        stdout=out,
        stderr=subprocess.STDOUT,
        preexec_fn=_lowest_priority if hasattr(os, "nice") else None,
    )
    _background.update(prepared=prepared, proc=proc, out=out)


def stop_background_build() -> None:
    """Ends a background build that nobody waited for (an interrupted or deselected session)."""
    proc = _background.get("proc")
    if isinstance(proc, subprocess.Popen) and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _finish_background_build() -> tuple[_Prepared, subprocess.CompletedProcess[str]] | None:
    proc = _background.get("proc")
    if not isinstance(proc, subprocess.Popen):
        return None
    prepared = _background["prepared"]
    assert isinstance(prepared, _Prepared)
    try:
        proc.wait(timeout=BUILD_TIMEOUT)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        pytest.fail(f"timed out after {BUILD_TIMEOUT} s: {shlex.join(prepared.build_cmd)}", pytrace=False)
    finally:
        out = _background["out"]
        if hasattr(out, "close"):
            out.close()
    # The log holds the configure output, then the build's.
    text = prepared.log.read_text(encoding="utf-8", errors="replace")
    build_out = text[len(prepared.configure.stdout) + 1 :]
    return prepared, subprocess.CompletedProcess(prepared.build_cmd, proc.returncode, build_out)


@pytest.fixture(scope="session")
def cpp_build() -> CppBuild:
    finished = _finish_background_build()
    if finished is None:
        prepared = _prepare()
        build = _run(prepared.build_cmd, timeout=BUILD_TIMEOUT)
        prepared.log.write_text(prepared.configure.stdout + "\n" + build.stdout, encoding="utf-8")
    else:
        prepared, build = finished
    return CppBuild(prepared.cmake, prepared.ctest, prepared.ninja, BUILD_DIR, prepared.prefixes, build, prepared.log)


# --------------------------------------------------------------------------- tests
def test_cpp_build(cpp_build: CppBuild) -> None:
    """The whole C++ test suite compiles (-Wall -Wextra -Wpedantic -Werror)."""
    _require_ok(cpp_build.build, "Build of the C++ test suite (compiler output below)", cpp_build.log)


@pytest.fixture(scope="session")
def ctest_results(cpp_build: CppBuild) -> dict[str, tuple[str, str, str]]:
    """Every C++ test, run once by ctest, JOBS at a time: name -> (ctest status, output, seconds).

    On a 2-core machine two tests at once take about half the serial time; each test_ctest item
    then reports its own test's result (JUnit file of ctest >= 3.21).
    """
    junit = cpp_build.build_dir / "ctest-results.xml"
    junit.unlink(missing_ok=True)
    proc = _run(
        [cpp_build.ctest, "-j", JOBS, "--no-tests=error", "--output-junit", junit],
        cwd=cpp_build.build_dir,
        timeout=CTEST_TIMEOUT,
    )
    if not junit.is_file():
        pytest.fail(f"ctest wrote no results (exit code {proc.returncode}):\n{_tail(proc.stdout)}", pytrace=False)
    results = {}
    for case in ElementTree.parse(junit).getroot().iter("testcase"):
        out = case.findtext("system-out") or ""
        results[case.get("name", "")] = (case.get("status", ""), out, case.get("time", "?"))
    return results


# What the sanitizer job's items found, for the session summary (tests/conftest.py).
_sanitizer_report: dict[str, list[str]] = {}
# Lines of a sanitizer test's output that the summary repeats: the fuzz counts, the checks line.
_REPORTED_LINE = re.compile(r"^(fuzz_\w+: |\w+: \d+ checks, \d+ failed)")


def _report_sanitizer_test(name: str, status: str, out: str, seconds: str) -> None:
    verdict = "passed" if status == "run" else f"FAILED (ctest status {status!r})"
    lines = [f"{name}: {verdict} in {seconds} s"]
    lines += [f"    {line}" for line in out.splitlines() if _REPORTED_LINE.match(line)]
    _sanitizer_report[name] = lines


def terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """The sanitizer job's tests, their results and the fuzz counts (called by tests/conftest.py)."""
    if not _sanitizer_report:
        return
    terminalreporter.write_sep("=", "C++ sanitizer job (san_*, fuzz_*: ASan + UBSan; tsan_*: TSan)")
    for name in SANITIZER_NAMES:
        for line in _sanitizer_report.get(name, [f"{name}: not run"]):
            terminalreporter.write_line(line)


@pytest.mark.parametrize("name", CTEST_NAMES, ids=CTEST_NAMES)
def test_ctest(cpp_build: CppBuild, ctest_results: dict[str, tuple[str, str, str]], name: str) -> None:
    # The test's own target first: one that does not compile fails with its compiler output (and
    # the result of a stale executable from an earlier build is never reported).
    target = _run([cpp_build.cmake, "--build", cpp_build.build_dir, "--target", name], timeout=BUILD_TIMEOUT)
    _require_ok(target, f"Build of C++ test {name} (compiler output below)")
    if name not in ctest_results:
        pytest.fail(f"ctest did not run {name}; it ran {sorted(ctest_results)}", pytrace=False)
    status, out, seconds = ctest_results[name]
    if name in SANITIZER_NAMES:
        _report_sanitizer_test(name, status, out, seconds)
    if status != "run":  # ctest's JUnit status of a passed test
        pytest.fail(f"C++ test {name} failed (ctest status {status!r}):\n{_tail(out)}", pytrace=False)


def test_ctest_inventory_matches_sources(cpp_build: CppBuild) -> None:
    """Every ctest test has a pytest item above, and vice versa."""
    assert CTEST_NAMES, "no C++ tests were discovered in tests/cpp"
    proc = _run([cpp_build.ctest, "--show-only=json-v1"], cwd=cpp_build.build_dir, timeout=120)
    _require_ok(proc, "ctest --show-only")
    registered = {t["name"] for t in json.loads(proc.stdout).get("tests", [])}
    expected = set(CTEST_NAMES)
    assert registered == expected, (
        f"ctest tests not run by pytest: {sorted(registered - expected)}; "
        f"pytest items without a ctest test: {sorted(expected - registered)}"
    )


def test_version_single_source() -> None:
    """The header version is the installed distribution's and the extension's version."""
    version = header_version()
    try:
        dist_version = importlib.metadata.version("skyreach")
    except importlib.metadata.PackageNotFoundError:
        pytest.fail('skyreach is not installed; run pip install ".[test]" first', pytrace=False)
    assert dist_version == version
    core = importlib.import_module("skyreach._core")
    assert core.__version__ == version


def test_install_and_consume(cpp_build: CppBuild, tmp_path: Path) -> None:
    """cmake --install, then build cpp/examples/consumer with find_package(skyreach)."""
    prefix = tmp_path / "prefix"
    proc = _run([cpp_build.cmake, "--install", cpp_build.build_dir, "--prefix", prefix], timeout=300)
    _require_ok(proc, "cmake --install")
    for rel in (
        "include/skyreach/version.hpp",
        "lib/cmake/skyreach/skyreachConfig.cmake",
        "lib/cmake/skyreach/skyreachConfigVersion.cmake",
        "lib/cmake/skyreach/skyreachTargets.cmake",
    ):
        assert (prefix / rel).is_file(), f"{rel} missing from the install tree"

    build = tmp_path / "consumer-build"
    prefix_path = ";".join(str(p) for p in (prefix, *cpp_build.eigen_prefixes))
    proc = _run(
        [
            cpp_build.cmake,
            "-S",
            CONSUMER_DIR,
            "-B",
            build,
            "-G",
            "Ninja",
            f"-DCMAKE_MAKE_PROGRAM={cpp_build.ninja}",
            "-DCMAKE_BUILD_TYPE=Release",
            f"-DCMAKE_PREFIX_PATH={prefix_path}",
        ],
        timeout=CONFIGURE_TIMEOUT,
    )
    _require_ok(proc, "CMake configure of cpp/examples/consumer")
    found_dir = _read_cache(build).get("skyreach_DIR", "")
    assert Path(found_dir).resolve() == (prefix / "lib" / "cmake" / "skyreach").resolve(), (
        f"consumer found skyreach in {found_dir!r}, not in the install prefix"
    )

    proc = _run([cpp_build.cmake, "--build", build, "-j", JOBS], timeout=BUILD_TIMEOUT)
    _require_ok(proc, "Build of cpp/examples/consumer")

    exe = build / "skyreach_consumer"
    proc = _run([exe], cwd=build, timeout=300)
    _require_ok(proc, "Running the consumer example")
    assert header_version() in proc.stdout, proc.stdout
