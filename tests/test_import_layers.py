"""The package's layers import downward only: ``io`` never imports the music side; no import cycles in ``music``."""

from __future__ import annotations

import ast
from pathlib import Path

import ictus

ROOT = Path(ictus.__file__).resolve().parent


def _imports(path: Path) -> set[str]:
    """Every ``ictus.*`` module a file imports, at the top or inside functions."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("ictus"):
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("ictus"))
    return found


def _module(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_io_does_not_import_higher_layers():
    higher = ("ictus.music", "ictus.conduct", "ictus.render", "ictus.robot", "ictus.cli", "ictus.learn")
    bad = {
        _module(p): sorted(m for m in _imports(p) if m.startswith(higher)) for p in (ROOT / "io").glob("*.py")
    }
    assert {k: v for k, v in bad.items() if v} == {}


def test_music_modules_have_no_import_cycle():
    files = {_module(p): p for p in (ROOT / "music").glob("*.py")}
    graph = {m: {d for d in _imports(p) if d in files and d != m} for m, p in files.items()}

    def reaches(a: str, b: str, seen: set[str]) -> bool:
        return any(n == b or (n not in seen and reaches(n, b, seen | {n})) for n in graph[a])

    cycles = sorted(m for m in graph if reaches(m, m, {m}))
    assert cycles == []
