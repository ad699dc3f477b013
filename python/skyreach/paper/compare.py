"""Every number of two report.json files side by side (``skyreach paper --compare OLD/report.json``):
to re-measure the paper after a change and show each difference."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["Difference", "compare_results", "comparison_markdown", "numbers"]

#: Parts of report.json that hold no measured number: the report's quoted texts and file names.
_NOT_NUMBERS = ("quoted", "figures", "runs")
#: Numbers that depend on the machine, not on the analysis: wall times.
_MACHINE = "wall_time"


def numbers(results: Mapping[str, Any], prefix: str = "") -> dict[str, float | bool | None]:
    """Every number (and flag, and null) of a report.json by its dotted path, in file order."""
    out: dict[str, float | bool | None] = {}

    def walk(node: Any, path: str) -> None:
        if isinstance(node, Mapping):
            for k, v in node.items():
                if not path and k in _NOT_NUMBERS:
                    continue
                walk(v, f"{path}.{k}" if path else str(k))
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, f"{path}.{i}")
        elif node is None or isinstance(node, (bool, int, float)):
            out[path] = node if node is None or isinstance(node, bool) else float(node)

    walk(results, prefix)
    return out


@dataclass(frozen=True)
class Difference:
    path: str
    old: float | bool | None  # None: null, or absent from that file (see ``in_old`` / ``in_new``)
    new: float | bool | None
    in_old: bool
    in_new: bool

    @property
    def relative(self) -> float | None:
        """|new - old| / |old| (0 when equal, inf for a change from 0 or of a flag or null); None when
        the number is in one file only."""
        if not (self.in_old and self.in_new):
            return None
        if self.old == self.new and type(self.old) is type(self.new):
            return 0.0
        if isinstance(self.old, float) and isinstance(self.new, float):
            return abs(self.new - self.old) / abs(self.old) if self.old != 0.0 else math.inf
        return math.inf

    @property
    def machine_dependent(self) -> bool:
        return _MACHINE in self.path


def compare_results(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[Difference]:
    """Every number of either file, in the new file's order, then those only in the old one."""
    a, b = numbers(old), numbers(new)
    paths = list(b) + [p for p in a if p not in b]
    return [Difference(p, a.get(p), b.get(p), p in a, p in b) for p in paths]


def _text(v: float | bool | None, present: bool) -> str:
    if not present:
        return "(absent)"
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v)  # the shortest text that reads back as the same float


def _listed(diffs: list[Difference]) -> str:
    return f"{len(diffs)}" + (": " + ", ".join(d.path for d in diffs) if diffs else "") + "."


def comparison_markdown(diffs: list[Difference], old_name: str, new_name: str, threshold: float = 1e-9) -> str:
    """A summary and the table of every number: old, new, relative difference."""
    measured = [d for d in diffs if not d.machine_dependent and d.relative is not None]
    worst = max(measured, key=lambda d: d.relative or 0.0, default=None)
    beyond = [d for d in measured if (d.relative or 0.0) > threshold]
    one_side = [d for d in diffs if d.relative is None]
    lines = [
        f"# skyreach paper: {new_name} against {old_name}",
        "",
        f"- {len(diffs)} numbers; {len(measured)} measured in both (wall times aside).",
        f"- Worst relative difference: {worst.relative:.3g} ({worst.path})."
        if worst is not None
        else "- No number in common.",
        f"- Beyond {threshold:g} relative: {_listed(beyond)}",
        f"- In one file only: {_listed(one_side)}",
        "",
        "| number | old | new | relative difference |",
        "|---|---|---|---|",
    ]
    for d in diffs:
        rel = d.relative
        rel_text = "—" if rel is None else "0" if rel == 0.0 else f"{rel:.3g}"
        if d.machine_dependent and rel:
            rel_text += " (wall time)"
        lines.append(f"| {d.path} | {_text(d.old, d.in_old)} | {_text(d.new, d.in_new)} | {rel_text} |")
    return "\n".join(lines) + "\n"
