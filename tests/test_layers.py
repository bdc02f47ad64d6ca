"""The architecture's promises: dependencies point down, imports stay light."""

from __future__ import annotations

import ast
import pathlib
import subprocess
import sys

import petrikit

SRC = pathlib.Path(petrikit.__file__).parent


def _imports(path: pathlib.Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_core_imports_nothing_above_it():
    for path in (SRC / "core").rglob("*.py"):
        for module in _imports(path):
            if module.startswith("petrikit."):
                assert module.startswith(("petrikit.core", "petrikit.errors")), (path, module)
            assert not module.startswith(("pydantic", "click", "rich", "mido", "can")), (
                path, module)


def test_import_petrikit_loads_no_heavy_or_edge_libraries():
    code = ("import sys, petrikit; bad = [m for m in ('pydantic', 'mido', 'can', 'click', 'scipy', "
            "'rich', 'pluggy') if m in sys.modules]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_no_eval_or_exec_anywhere_in_the_package():
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id not in ("eval", "exec", "compile"), path
