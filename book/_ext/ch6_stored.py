"""The diagrams of the stored problem notebooks, rebuilt without running them.

A problem notebook's ``display(diagram)`` stores the diagram's description in the output
metadata (``ch6.diagram``); :func:`ch6.diagram.description.from_description` rebuilds
the :class:`~ch6.diagram.Diagram` from it. The description holds no layout hints, so
the ``at=`` and ``flip=`` of the notebook's own ``.add(...)`` calls are read from its
code cells (parsed, never run) and matched to each diagram and subsystem by their block
names. The run settings (final time ``t_end`` and ODE4 step ``h``) come from the
notebook's stored parameters (``ch6.parameters``), or from :data:`SETUPS` for the pages
whose parameters do not hold them.

This is book code (it knows the layout of ``book/problems`` and the pages' setups), so
it lives beside the book: the Xcos export of the book (``ch6_book``) and its Scilab test
(``tests/diagram/test_xcos.py``) read it.
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass
from pathlib import Path

from ch6.diagram import Diagram
from ch6.diagram.description import from_description
from ch6_notebooks import DIAGRAM_KEY, PARAMETERS_KEY, load, output_metadata, source

#: Run settings (t_end, h) of the pages whose stored parameters do not name them
#: ``t_end`` and ``h`` (the stored parameters win where they do).
SETUPS: dict[str, dict] = {
    # one run of Prob6_6.mdl: tstop = 10 input cycles, dt = tstop / 1000 (run()); the
    # stored diagram is the one at w_in = 20 rad/s (its Sine Wave's frequency)
    "p6_07_amplitude_ratio_sweep": {"t_end": 20 * math.pi / 20.0,
                                    "h": 20 * math.pi / 20.0 / 1000},
}


@dataclass
class StoredDiagram:
    notebook: str            # file stem, e.g. "p6_01_disk_viscous_friction"
    index: int               # 1-based, in the order the notebook displays them
    diagram: Diagram
    t_end: float
    h: float

    @property
    def name(self) -> str:
        """The file name of its Xcos model, without extension."""
        return f"{self.notebook[:5]}_{self.index}" if self.index else self.notebook[:5]


def _hints(cells: list[dict]) -> dict[tuple, dict[str, tuple]]:
    """(cell, function, receiver) -> {block name: (at, flip)} from ``x.add(...)``: the
    calls of each function body (and of the cell outside its functions) are one
    group."""
    groups: dict[tuple, dict[str, tuple]] = {}
    for ci, cell in enumerate(cells):
        if cell.get("cell_type") != "code":
            continue
        src = source(cell)
        if ".add(" not in src:
            continue
        try:
            tree = ast.parse("\n".join(line for line in src.splitlines()
                                       if not line.lstrip().startswith(("%", "!"))))
        except SyntaxError:
            continue
        scopes = [(None, tree)] + [((getattr(n, "name", "lambda"), n.lineno), n)
                                   for n in ast.walk(tree) if isinstance(n, _SCOPES)]
        for fname, scope in scopes:
            for node in _own_nodes(scope):
                if not _is_add(node):
                    continue
                kw = {k.arg: k.value for k in node.keywords}
                try:
                    at = ast.literal_eval(kw["at"]) if "at" in kw else None
                    flip = ast.literal_eval(kw["flip"]) if "flip" in kw else False
                except ValueError:
                    continue
                key = (ci, fname, ast.unparse(node.func.value))
                groups.setdefault(key, {})[node.args[0].value] = (at, flip)
    return groups


_SCOPES = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)


def _own_nodes(scope: ast.AST):
    """The nodes of ``scope`` outside the functions (and classes) defined in it: a
    function's ``add`` calls build its own diagram, not the one of the code around it
    (6.27's ``chamber()`` builds a subsystem inside the cell that builds the model)."""
    for node in ast.iter_child_nodes(scope):
        if not isinstance(node, _SCOPES):
            yield node
            yield from _own_nodes(node)


def _is_add(node: ast.AST) -> bool:
    """Whether ``node`` is a call ``x.add("name", "Type", ...)``."""
    return (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
            and node.func.attr == "add" and len(node.args) >= 2
            and all(isinstance(a, ast.Constant) and isinstance(a.value, str)
                    for a in node.args[:2]))


def _apply(desc: dict, groups: dict, prefix: str, out: dict) -> None:
    names = {b["name"] for b in desc["blocks"]}
    match = [g for g in groups.values() if set(g) == names]
    if match:
        for n, hint in match[-1].items():
            out[prefix + n] = hint
    for sub, sdesc in (desc.get("subsystems") or {}).items():
        _apply(sdesc, groups, prefix + sub + "/", out)


def _parameters(nb: dict) -> dict[str, float]:
    vals = {}
    for _, meta in output_metadata(nb, PARAMETERS_KEY):
        if meta:
            vals.update({p["name"]: p["value"] for p in meta["parameters"]})
    return vals


def read_notebook(path: Path) -> list[StoredDiagram]:
    """Every diagram a stored problem notebook displays, with its run settings."""
    path = Path(path)
    nb = load(path)
    descs = [meta for _, meta in output_metadata(nb, DIAGRAM_KEY)]
    if not descs:
        return []
    groups = _hints(nb["cells"])
    params = _parameters(nb)
    setup = {**SETUPS.get(path.stem, {}),
             **{k: params[k] for k in ("t_end", "h") if k in params}}
    out = []
    for i, desc in enumerate(descs, start=1):
        hints: dict[str, tuple] = {}
        _apply(desc, groups, "", hints)
        d = from_description(desc, hints)
        s = setup
        if "t_end" not in s or "h" not in s:
            raise KeyError(f"{path.name}: no run settings (t_end, h) for diagram {i}; "
                           f"add them to SETUPS in book/_ext/ch6_stored.py")
        out.append(StoredDiagram(path.stem, i if len(descs) > 1 else 0, d,
                                 float(s["t_end"]), float(s["h"])))
    return out


def read_all(problems: Path = Path("book/problems")) -> list[StoredDiagram]:
    """The diagrams of every stored problem notebook, in file order."""
    out = []
    for p in sorted(Path(problems).glob("p6_*.ipynb")):
        out.extend(read_notebook(p))
    return out
