"""Doxygen INPUT_FILTER: the headers' plain ``//`` comments, read as documentation.

The headers of cpp/include/skyreach document each declaration with ordinary ``//`` line comments
directly above it. Doxygen reads only ``///``, so this filter turns a block of ``//`` lines into
``///`` when the next line is code (a declaration), and leaves every other comment alone: the
file's header block (followed by a blank line or ``#pragma``), comments before a preprocessor line
or a closing brace, and trailing comments. The headers themselves are not changed.
"""

from __future__ import annotations

import re
import sys

_COMMENT = re.compile(r"^(\s*)//(?!/)(.*)$")


def convert(text: str) -> str:
    lines = text.splitlines()
    out = list(lines)
    i = 0
    while i < len(lines):
        if not _COMMENT.match(lines[i]):
            i += 1
            continue
        j = i
        while j < len(lines) and _COMMENT.match(lines[j]):
            j += 1
        nxt = lines[j].strip() if j < len(lines) else ""
        if nxt and not nxt.startswith(("#", "}", "//")) and not nxt.startswith("namespace"):
            for k in range(i, j):
                m = _COMMENT.match(lines[k])
                assert m is not None
                out[k] = f"{m.group(1)}///{m.group(2)}"
        i = j
    return "\n".join(out) + "\n"


def main() -> None:
    with open(sys.argv[1], encoding="utf-8") as f:
        sys.stdout.write(convert(f.read()))


if __name__ == "__main__":
    main()
