"""Every problem page checks the units of its model (and of its diagram's wires), and a
wrong unit in a page's table makes that check fail with the equation, term and units.

The stored notebooks are read (the pages are executed by ``make execute``); the mutation
tests run a page's own cells, from the top to its units check, with one unit of its
parameter table changed.
"""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import matplotlib
import nbformat
import pytest

from ch6.units import UnitError

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = sorted((ROOT / "book" / "problems").glob("p6_*.ipynb"))

#: Pages whose diagrams are not (yet) checked, and why.
UNCHECKED_DIAGRAMS: dict[str, str] = {}


def _sections(nb) -> list[tuple[str, object]]:
    """(section heading, cell) for every cell."""
    out, sec = [], ""
    for c in nb.cells:
        if c.cell_type == "markdown":
            m = re.search(r"^## (.*)$", c.source, re.M)
            if m:
                sec = m.group(1).strip()
        out.append((sec, c))
    return out


def _meta(cell, key: str) -> list[dict]:
    return [o["metadata"][key] for o in cell.get("outputs", [])
            if key in o.get("metadata", {})]


def test_there_are_28_pages():
    assert len(PROBLEMS) == 28


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.name[:5])
def test_every_page_checks_its_model_units_in_its_model_section(path):
    nb = nbformat.read(path, as_version=4)
    found = [(sec, m) for sec, c in _sections(nb) for m in _meta(c, "ch6.units")]
    assert found, (f"{path.name}: the model's units are not checked (no output of "
                   f"StateModel.check_units; add it to the Model section)")
    assert all(sec == "Model" for sec, _ in found), \
        f"{path.name}: a units check outside the Model section: {[s for s, _ in found]}"
    assert all(m["equations"] >= 1 and m["terms"] >= m["equations"] for _, m in found)


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.name[:5])
def test_every_diagram_has_units_on_its_wires(path):
    nb = nbformat.read(path, as_version=4)
    cells = [c for _, c in _sections(nb)]
    has_diagram = any(_meta(c, "ch6.diagram") for c in cells)
    checked = [m for c in cells for m in _meta(c, "ch6.wire_units")]
    if not has_diagram or path.name[:5] in UNCHECKED_DIAGRAMS:
        return
    assert checked, f"{path.name}: the diagram's wires have no units (Diagram.check_units)"
    for m in checked:
        assert m["wires"] and all(w["unit"] for w in m["wires"])


def _run_to_units_check(path: Path, cell_id: str, old: str, new: str) -> None:
    """Run the page's code cells up to its model's units check, with ``old`` replaced
    by ``new`` (once) in the cell ``cell_id``."""
    nb = nbformat.read(path, as_version=4)
    ids = [c.get("id") for c in nb.cells]
    last = max(i for i, (sec, c) in enumerate(_sections(nb))
               if sec == "Model" and c.cell_type == "code" and c.id.endswith("u"))
    env: dict = {"__name__": "__main__"}
    for c in nb.cells[: last + 1]:
        if c.cell_type != "code":
            continue
        src = c.source
        if c.id == cell_id:
            assert src.count(old) >= 1, (path.name, cell_id, old)
            src = src.replace(old, new, 1)
        with contextlib.redirect_stdout(io.StringIO()):
            exec(compile(src, f"{path.name}:{c.id}", "exec"), env)
    assert cell_id in ids


@pytest.mark.parametrize("page, cell, old, new, equation", [
    ("p6_01", "cell-03", '"N·m·s/rad"', '"N·s/m"', r"domega/dt"),
    ("p6_22", "cell-03", '"N/m"', '"N·m"', r"dv_\d/dt"),
    ("p6_25", "cell-03", '"°C·s/J"', '"°C/J"', r"dT/dt"),
])
def test_a_wrong_unit_in_a_table_fails_the_model_check(page, cell, old, new, equation):
    path = next(p for p in PROBLEMS if p.name.startswith(page))
    _run_to_units_check(path, cell, old, old)              # unchanged: it passes
    with pytest.raises(UnitError, match=rf"units: equation {equation} = .*: the term .* "
                                        rf"has unit .*, but its state over time has "
                                        rf"unit "):
        _run_to_units_check(path, cell, old, new)
