"""Session hooks shared by the Python and C++ tests."""

from __future__ import annotations

from pathlib import Path

import pytest


def pytest_collection_modifyitems(session: pytest.Session, config: pytest.Config, items: list[pytest.Item]) -> None:
    # The tests that need the C++ suite's build (tests/test_cpp_suite.py's cpp_build) wait for it;
    # it runs in the background from the end of collection. Every other test runs first, in the time
    # the build takes, rather than after it on one core while the other idles (lint, headers, the
    # Cortex-M images: ~70 s of CI). A stable sort: each group keeps its order.
    items.sort(key=lambda item: "cpp_build" in getattr(item, "fixturenames", ()))


def pytest_collection_finish(session: pytest.Session) -> None:
    # When C++ tests were collected, their build starts now, in the background and at the lowest
    # priority, on the core that the Python tests (collected first, run first) leave idle.
    if session.config.option.collectonly:
        return
    if any("cpp_build" in getattr(item, "fixturenames", ()) for item in session.items):
        from test_cpp_suite import start_build_in_background

        start_build_in_background()


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    # The C++ sanitizer job's results and fuzz counts (tests/test_cpp_suite.py), when it ran.
    import sys

    suite = sys.modules.get("test_cpp_suite")
    if suite is not None:
        suite.terminal_summary(terminalreporter)


def pytest_unconfigure(config: pytest.Config) -> None:
    import sys

    suite = sys.modules.get("test_cpp_suite")
    if suite is not None:
        suite.stop_background_build()


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    # tests/docs checks the built documentation site in Chromium: it needs the site, which .ci/run
    # builds after the test suite, and the docs extra. It runs only when named (pytest tests/docs).
    docs = Path(__file__).resolve().parent / "docs"
    path = collection_path.resolve()
    if path != docs and docs not in path.parents:
        return None
    named = [Path(arg.split("::", 1)[0]).resolve() for arg in config.args]
    return not any(p == docs or docs in p.parents for p in named)
