"""The benchmark package imports one way: no module imports one that imports it back."""

from __future__ import annotations

import ast
from pathlib import Path

import slim_fg.benchmark

PACKAGE = Path(slim_fg.benchmark.__file__).parent

#: Each module with the benchmark modules it may import (at any depth of the file).
ALLOWED: dict[str, set[str]] = {
    "config": set(),
    "store": {"config"},
    "plan": {"config"},
    "intervals": set(),
    "metrics": {"config", "intervals"},
    "executors": {"config"},
    "synthetic": {"config"},
    "identity": {"config"},
    "kb_eval": set(),
    "kb_homes": set(),
    "kb_homes_plot": {"kb_homes"},
    "spl_reference": set(),
    "tables": {"config", "intervals", "metrics"},
    "homesets": {"config", "intervals", "metrics", "tables"},
    "figures": {"config", "homesets", "metrics", "plan", "store", "tables"},
    "report": {"figures", "homesets", "metrics", "tables"},
    "resume": {"config", "identity", "store"},
    "harness": {
        "config", "executors", "identity", "metrics", "plan", "report", "resume", "store"
    },
}


def benchmark_imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            if node.module.startswith("slim_fg.benchmark."):
                names.add(node.module.split(".")[2])
            elif node.module == "slim_fg.benchmark":
                names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.Import):
            names.update(
                a.name.split(".")[2] for a in node.names if a.name.startswith("slim_fg.benchmark.")
            )
    return names


def test_imports_go_one_way_and_modules_stay_small():
    modules = sorted(p for p in PACKAGE.glob("*.py") if p.stem != "__init__")
    unplaced = {p.stem for p in modules} - set(ALLOWED)
    assert not unplaced, f"a new module needs its place in ALLOWED: {sorted(unplaced)}"
    for path in modules:
        extra = benchmark_imports(path) - ALLOWED[path.stem]
        assert not extra, f"{path.name} imports {sorted(extra)}"
        assert len(path.read_text(encoding="utf-8").splitlines()) <= 500, path.name
