"""The type stubs python/skyreach/_core.pyi declare everything the compiled module binds: every
public function and class of ``skyreach._core`` and every public attribute of each class (a class
may inherit its base's, as FilterF32 does Filter's). A binding added without its stub fails here."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

from skyreach import _core

STUBS = Path(__file__).resolve().parents[2] / "python" / "skyreach" / "_core.pyi"


def _names(body: list[ast.stmt]) -> set[str]:
    out: set[str] = set()
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out.add(node.target.id)
        elif isinstance(node, ast.Assign):
            out |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    return out


def test_the_stubs_declare_every_binding() -> None:
    tree = ast.parse(STUBS.read_text(encoding="utf-8"))
    top = _names(tree.body)
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    missing = [n for n in dir(_core) if not n.startswith("_") and n not in top]
    assert not missing, f"not in _core.pyi: {missing}"

    def declared(name: str) -> set[str]:
        node = classes[name]
        out = _names(node.body)
        for base in node.bases:
            if isinstance(base, ast.Name) and base.id in classes:
                out |= declared(base.id)
        return out

    for name, cls in inspect.getmembers(_core, inspect.isclass):
        attrs = [a for a in vars(cls) if not a.startswith("_")]
        absent = [a for a in attrs if a not in declared(name)]
        assert not absent, f"{name}: not in _core.pyi: {absent}"
