"""The architecture's promises: dependencies point down, imports stay light.

The layers, bottom up.  ``errors`` holds the exception tree and imports nothing;
``extras`` (importing an optional package, or naming the extra that brings it) imports
only ``errors``.  ``core`` is the formal engine (nets, markings, firing, the runner) and
imports only those two.  ``symbols`` is the vocabulary segmenters, executors and the TPN profile
share (symbols, execution symbols, completions), so that plugins and profiles need not
import each other for it; ``primitives`` (movement primitives: a move's learned shape)
likewise.  ``dsl`` reads and prints the text language on top of core.
``schema`` holds the models of what users hand in at the edges (events, JSON).  ``io``
is every file (PNML and symmetric nets, the contest's property files, DOT, GraphML,
demonstration files, MIDI, atomic writes, the one hardened XML reader and the format
registries); the DSL is one of the formats it loads, so it may use ``dsl``.  ``analysis`` works on a ``Net`` alone: it
imports core, never io, so that every analysis runs on nets that never touched a file.
``plugins`` (segmenters, executors, policies) sit on core, io, schema and symbols;
``profiles`` (the TPN) sit on plugins, never the other way round.  ``worlds`` and
``view`` sit beside them (the view reads traces users hand in through ``schema``'s
hardened JSON reader).  At the top are the applications: ``demos``, ``mcc`` (the
contest's directory conventions over analysis and io), ``cli`` (everything), and the
package root, which exports the core API only.

:data:`ALLOWED` writes that down; the test checks every import of every module,
function-local ones included, against it.
"""

from __future__ import annotations

import ast
import pathlib
import subprocess
import sys

import petrikit

SRC = pathlib.Path(petrikit.__file__).parent

BASE = {"errors", "extras"}
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "extras": {"errors"},
    "core": BASE,
    "symbols": BASE,
    "primitives": BASE,
    "dsl": BASE | {"core"},
    "schema": BASE | {"core"},
    "io": BASE | {"core", "dsl", "schema"},
    "analysis": BASE | {"core"},
    "plugins": BASE | {"core", "io", "schema", "symbols", "primitives"},
    "profiles": BASE | {"core", "io", "schema", "symbols", "primitives", "plugins"},
    "worlds": BASE | {"core", "io", "schema", "symbols", "primitives", "plugins"},
    "view": BASE | {"core", "dsl", "io", "schema", "analysis", "symbols"},
    "demos": BASE | {"core", "dsl", "io", "schema", "symbols", "primitives", "plugins",
                     "profiles", "worlds"},
    "mcc": BASE | {"core", "io", "analysis"},
    "cli": BASE | {"core", "dsl", "io", "schema", "symbols", "primitives", "analysis", "plugins",
                   "profiles", "worlds", "view", "demos", "mcc"},
    "__init__": BASE | {"core"},
    "__main__": {"cli"},
}


def _display_hooks(tree: ast.AST) -> set[int]:
    """The nodes inside ``_repr_*`` methods: Jupyter looks the display hooks up on the
    object's class, so a net or a report shows itself by importing ``petrikit.view``
    there, and only there, when a notebook asks (the one upward import allowed)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef) and node.name.startswith("_repr_"):
            out.update(id(n) for n in ast.walk(node))
    return out


def _imports(path: pathlib.Path) -> set[str]:
    tree = ast.parse(path.read_text())
    hooks = _display_hooks(tree)
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in hooks and isinstance(node, ast.ImportFrom) and (
                node.module or "").startswith("petrikit.view"):
            continue
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
            if node.module == "petrikit":       # from petrikit import mcc
                out.update(f"petrikit.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def _layer(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "petrikit" or len(parts) < 2:
        return None
    return parts[1]


def test_the_layers_form_no_cycle():
    seen: set[str] = set()

    def visit(layer: str, path: tuple[str, ...]) -> None:
        assert layer not in path, f"cycle: {' -> '.join((*path, layer))}"
        for below in ALLOWED[layer]:
            visit(below, (*path, layer))
        seen.add(layer)

    for layer in ALLOWED:
        visit(layer, ())


def test_every_package_imports_only_the_layers_below_it():
    packages = {p.name for p in SRC.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    modules = {p.stem for p in SRC.glob("*.py")}
    assert packages | modules <= set(ALLOWED), "a new package needs its place in ALLOWED"
    for path in SRC.rglob("*.py"):
        me = path.relative_to(SRC).parts[0].removesuffix(".py")
        for module in _imports(path):
            other = _layer(module)
            if other is None or other == me or other not in ALLOWED:
                continue
            assert other in ALLOWED[me] or (other == "petrikit" and me != "core"), (
                f"{path.relative_to(SRC)} imports {module}: {me} may import only "
                f"{sorted(ALLOWED[me])}")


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
