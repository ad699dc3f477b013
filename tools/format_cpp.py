"""Formats the C++ sources with clang-format (.clang-format at the repository root).

    python tools/format_cpp.py           # rewrites the files that differ
    python tools/format_cpp.py --check   # changes nothing; exit 1 and the differences if any differ

The files: every .hpp, .cpp, .h and .c under cpp/, python/src/, tests/cpp/ and bench/. The
clang-format is the PyPI wheel's, of the version pinned in pyproject.toml's [test] extra (another
version formats some constructs otherwise), not one on PATH. tests/test_lint.py runs --check.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DIRS = ("cpp", "python/src", "tests/cpp", "bench")
SUFFIXES = {".hpp", ".cpp", ".h", ".c"}


def files() -> list[Path]:
    return sorted(
        p.relative_to(ROOT) for d in DIRS for p in (ROOT / d).rglob("*") if p.suffix in SUFFIXES and p.is_file()
    )


def executable() -> str:
    try:
        import clang_format
    except ImportError:
        raise SystemExit('format_cpp: the clang-format wheel is not installed: pip install ".[test]"') from None
    return str(clang_format.get_executable("clang-format"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--check", action="store_true", help="report the differences, change nothing")
    args = ap.parse_args(argv)
    mode = ["--dry-run", "--Werror"] if args.check else ["-i"]
    todo = files()
    r = subprocess.run([executable(), *mode, *map(str, todo)], cwd=ROOT, capture_output=True, text=True, check=False)
    if not args.check:
        sys.stderr.write(r.stderr)
        print(f"formatted {len(todo)} files" if r.returncode == 0 else "clang-format failed")
        return r.returncode
    differ = sorted({line.split(":", 1)[0] for line in r.stderr.splitlines() if ": error: " in line})
    if r.returncode != 0:
        sys.stderr.write(r.stderr)
        print(f"{len(differ)} of {len(todo)} files differ from .clang-format's style: {' '.join(differ)}")
        print("format them with: python tools/format_cpp.py")
    else:
        print(f"{len(todo)} files formatted as .clang-format says")
    return r.returncode


if __name__ == "__main__":
    sys.exit(main())
