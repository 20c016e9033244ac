"""The layers of ch6.diagram: each module imports only from the layers below it.

Two checks. The import graph, read from the sources (every ``import`` of a package
module, also those inside functions, so that a lazy import cannot hide a circle), has
no circle and no import upwards. And each module imports alone: in a fresh interpreter
whose ``ch6.diagram`` package is an empty shell (its ``__init__`` not run), importing the
module loads only modules of its own layer and below.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

import ch6.diagram

PACKAGE = Path(ch6.diagram.__file__).parent

#: The layers, lowest first. ``blocktypes`` stands for the package and its palettes.
LAYERS: list[set[str]] = [
    {"base", "glyphs"},                      # the error, wires, a model; icon text
    {"blocktypes"},                          # the block types, palette by palette
    {"compile", "geometry", "units"},        # the right-hand side and its units; the picture
    {"icons", "route", "labels"},            # the stages filling the geometry
    {"layout"},                              # placing, routing, labelling
    {"render", "lint"},                      # the picture drawn, checked
    {"description"},                         # Diagram
    {"xcos"},                                # the exporter
    {"__init__"},
]
LAYER = {m: i for i, layer in enumerate(LAYERS) for m in layer}


def _modules() -> dict[str, Path]:
    """Module name (``blocktypes.routing`` for a palette) -> its file."""
    out = {}
    for p in sorted(PACKAGE.rglob("*.py")):
        rel = p.relative_to(PACKAGE).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _imports(name: str, path: Path) -> set[str]:
    """The package modules ``name`` imports (anywhere in the file)."""
    here = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    if name == "__init__":
        here = []
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                mod = node.module or ""
                if not mod.startswith("ch6.diagram"):
                    continue
                base = mod.split(".")[2:]
            else:
                if node.level - 1 > len(here):        # ``..`` above the package: ch6
                    continue
                base = here[:len(here) - (node.level - 1)] + (
                    node.module.split(".") if node.module else [])
                if node.level - 1 == len(here) and node.module is None:
                    base = []
            if base:
                found.add(".".join(base))
            else:                                     # from . import a, b
                found |= {a.name for a in node.names}
            if base and ".".join(base) in ("blocktypes",):
                found |= {f"blocktypes.{a.name}" for a in node.names
                          if (PACKAGE / "blocktypes" / f"{a.name}.py").exists()}
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("ch6.diagram."):
                    found.add(".".join(a.name.split(".")[2:]))
    return {m for m in found if m in _modules()} - {name}


GRAPH = {name: _imports(name, path) for name, path in _modules().items()}


def _layer(name: str) -> int:
    return LAYER[name.split(".")[0]]


def test_every_module_has_a_layer():
    assert {n.split(".")[0] for n in GRAPH} == set(LAYER)


def test_the_import_graph_has_no_circle():
    state: dict[str, int] = {}

    def visit(n: str, path: list[str]) -> None:
        if state.get(n) == 1:
            pytest.fail("import circle: " + " -> ".join(path[path.index(n):] + [n]))
        if state.get(n) == 2:
            return
        state[n] = 1
        for m in sorted(GRAPH[n]):
            visit(m, path + [n])
        state[n] = 2
    for n in sorted(GRAPH):
        visit(n, [])


def test_no_module_imports_from_a_layer_above_or_beside_it():
    wrong = [f"{n} (layer {_layer(n)}) imports {m} (layer {_layer(m)})"
             for n, deps in GRAPH.items() for m in deps
             if _layer(m) > _layer(n)
             or (_layer(m) == _layer(n) and n.split(".")[0] != m.split(".")[0])]
    assert not wrong, "\n".join(wrong)


def test_the_graph_sees_lazy_imports(tmp_path):
    src = tmp_path / "m.py"
    src.write_text("def f():\n    from .description import Diagram\n")
    assert "description" in _imports("lint", src)


ALONE = """
import importlib, json, os, sys, traceback, types
import ch6
# The state of a fresh interpreter that imported ch6, once: each module is imported in a
# child forked from it, so each child is that fresh interpreter (the same check as one
# new interpreter per module, without starting Python and importing ch6 each time).
results = {{}}
for name in {names!r}:
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        try:
            pkg = types.ModuleType("ch6.diagram")
            pkg.__path__ = [{path!r}]
            sys.modules["ch6.diagram"] = pkg
            importlib.import_module("ch6.diagram." + name)
            out = {{"loaded": sorted(m[len("ch6.diagram."):] for m in sys.modules
                                    if m.startswith("ch6.diagram."))}}
        except BaseException:
            out = {{"error": traceback.format_exc()}}
        with os.fdopen(w, "w") as fh:
            json.dump(out, fh)
        os._exit(0)
    os.close(w)
    with os.fdopen(r) as fh:
        text = fh.read()
    _, status = os.waitpid(pid, 0)
    results[name] = json.loads(text) if text else {{
        "error": f"the interpreter importing it died (wait status {{status}})"}}
print(json.dumps(results))
"""

ALONE_NAMES = sorted(n for n in GRAPH if n != "__init__")


@pytest.fixture(scope="module")
def alone() -> dict[str, dict]:
    """{module: {"loaded": [ch6.diagram modules]} or {"error": traceback}}."""
    out = subprocess.run([sys.executable, "-c", ALONE.format(path=str(PACKAGE),
                                                              names=ALONE_NAMES)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.splitlines()[-1])


@pytest.mark.parametrize("name", ALONE_NAMES)
def test_each_module_imports_alone(name, alone):
    assert "error" not in alone[name], alone[name].get("error")
    loaded = set(alone[name]["loaded"])
    above = sorted(m for m in loaded if _layer(m) > _layer(name))
    assert not above, f"importing {name} loads {above}"
