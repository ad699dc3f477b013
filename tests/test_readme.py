"""The README is the landing page (docs/development/docs.md): short, its links resolve in the tree,
and it keeps the test command that .ci/run and the tests refer to."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_LINES = 120  # readable in two minutes; everything else is in docs/


def test_readme_is_a_short_landing_page() -> None:
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= MAX_LINES, f"README.md has {len(lines)} lines; move the detail into docs/"


def test_readme_links_and_picture_exist() -> None:
    text = README.read_text(encoding="utf-8")
    targets = re.findall(r"\]\(([^)\s]+)\)", text)
    local = [t.split("#", 1)[0] for t in targets if not re.match(r"[a-z]+:", t)]
    assert local, "the README links into the docs"
    missing = [t for t in local if t and not (ROOT / t).exists()]
    assert not missing, f"README.md links to missing files: {missing}"
    assert any(t.endswith(".png") for t in local), "the README shows one picture"


def test_readme_keeps_the_commands() -> None:
    text = README.read_text(encoding="utf-8")
    assert 'pip install ".[test]" && pytest' in text  # the README's test command (.ci/run)
    assert "skyreach simulate --scenario paper-10hz" in text
    assert "python -m sphinx -W --keep-going -n -b html docs docs/_build/html" in text
