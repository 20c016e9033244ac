"""book/_ext/ch6_stored.py: the stored diagrams rebuilt with the layout hints of the
notebooks' own ``.add(...)`` calls, at every level (top level and each subsystem)."""

from __future__ import annotations

from pathlib import Path

import pytest

import ch6_stored as stored          # book/_ext, on sys.path (pyproject's pythonpath)
from ch6_notebooks import DIAGRAM_KEY, load, output_metadata

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "book" / "problems").glob("p6_*.ipynb"))


def _levels(desc: dict, prefix: str = ""):
    """(prefix, description) of a diagram and of each subsystem in it, nested ones too."""
    yield prefix, desc
    for name, sub in (desc.get("subsystems") or {}).items():
        yield from _levels(sub, prefix + name + "/")


def _stored():
    for path in NOTEBOOKS:
        nb = load(path)
        groups = stored._hints(nb["cells"])
        for i, desc in output_metadata(nb, DIAGRAM_KEY):
            yield pytest.param(groups, desc, id=f"{path.stem[:5]}-cell{i}")


@pytest.mark.parametrize("groups, desc", list(_stored()))
def test_every_stored_diagram_gets_its_hints_at_every_level(groups, desc):
    hints: dict = {}
    stored._apply(desc, groups, "", hints)
    for prefix, level in _levels(desc):
        names = [prefix + b["name"] for b in level["blocks"]]
        missing = [n for n in names if n not in hints or hints[n][0] is None]
        assert not missing, (f"{level['title'] or 'top level'!r}: no at= hint read for "
                             f"{missing}")


def _cell(code: str) -> dict:
    return {"cell_type": "code", "source": code, "metadata": {}, "outputs": []}


NESTED = '''
def part(k):
    d = Diagram("part")
    d.add("a", "Inport", port=1, at=(0, 5))
    d.add("b", "Outport", port=1, at=(1, 5), flip=True)
    return d

d = Diagram("model")
d.add("a", "Constant", value=1.0, at=(0, 0))
d.add("p", "Subsystem", diagram=part(1), at=(1, 0))
d.add("q", "Subsystem", diagram=part(2), at=(1, 1))
d.add("s", "Scope", inputs=2, at=(2, 0))
'''


def test_a_function_in_the_cell_is_a_group_of_its_own():
    groups = stored._hints([_cell(NESTED)])
    top = [g for key, g in groups.items() if key[1] is None]
    assert top == [{"a": ((0, 0), False), "p": ((1, 0), False), "q": ((1, 1), False),
                    "s": ((2, 0), False)}]
    inner = [g for key, g in groups.items() if key[1] is not None]
    assert inner == [{"a": ((0, 5), False), "b": ((1, 5), True)}]


def test_the_27_main_model_gets_the_books_layout():
    """6.27 builds its chambers in a function ``chamber()`` inside the cell of the main
    model: the main model's hints are its own ``d.add`` calls."""
    s = next(s for s in stored.read_notebook(
        ROOT / "book" / "problems" / "p6_27_hydraulic_damper_compressible.ipynb")
        if "Mechanics" in s.diagram._blocks)
    blocks = s.diagram._blocks
    assert blocks["Mechanics"].at is not None and blocks["Flow"].flip
    lay = s.diagram.layout()
    # the chambers in two rows, the Flow rate subsystem between them (so Q crosses no wire)
    assert lay.blocks["Chamber2"].y < lay.blocks["Flow"].y < lay.blocks["Chamber1"].y
