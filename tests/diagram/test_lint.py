"""ch6.diagram.lint: each rule fails on a small layout made to break it, passes on a
good one; every stored diagram of the book passed it."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from ch6.diagram import Diagram, DiagramError
from ch6.diagram import lint as L
from ch6.diagram.geometry import Text
from ch6_notebooks import DIAGRAM_KEY, load, output_metadata

ROOT = Path(__file__).resolve().parents[2]


def rules(lay) -> set[str]:
    return {p.split(":")[0] for p in L.lint(lay).problems}


def test_a_good_layout_passes(good):
    report = L.lint(good)
    assert report.ok, report.problems
    assert report.crossings == 0 and report.min_text_px >= 9
    assert good.dots, "the Integrator's output branches: one dot"
    assert {t.text for t in good.labels} == {"$u$", "$e$", r"$\dot x$", "$x$"}


def test_shared_segment_of_two_signals_fails(good):
    lay = copy.deepcopy(good)
    w = next(w for w in lay.wires if w.dst == "scope")
    v = next(w for w in lay.wires if w.dst == "int")
    w.points[1:1] = [v.points[0], v.points[-1]]      # w now runs along v's line
    assert "shared" in rules(lay)


def test_wire_through_a_block_fails(good):
    lay = copy.deepcopy(good)
    w = next(w for w in lay.wires if w.dst == "fb")
    k = lay.blocks["k"]
    w.points[1:-1] = [(w.points[0][0], k.y), (w.points[-1][0], k.y)]
    assert "block" in rules(lay)


def test_label_on_a_wire_or_a_block_or_a_label_fails(good):
    for target in ("wire", "block", "label", "far"):
        lay = copy.deepcopy(good)
        t = lay.labels[0]
        if target == "wire":
            t.x, t.y = lay.wires[-1].points[1]
        elif target == "block":
            t.x, t.y = lay.blocks["k"].x, lay.blocks["k"].y
        elif target == "label":
            t.x, t.y = lay.labels[1].x, lay.labels[1].y
        else:
            t.y += 3.0
        assert "label" in rules(lay), target


def test_label_by_another_signals_wire_fails(good):
    lay = copy.deepcopy(good)
    x = next(t for t in lay.labels if t.text == "$x$")
    e = next(t for t in lay.labels if t.text == "$e$")
    x.x, x.y = e.x, e.y
    lay.labels.remove(e)
    assert any("not by its wire" in p for p in L.lint(lay).problems)


def test_missing_dot_and_dot_on_an_arrowhead_fail(good):
    lay = copy.deepcopy(good)
    lay.dots.clear()
    assert "dot" in rules(lay)
    lay = copy.deepcopy(good)
    lay.dots.append(lay.wires[0].points[-1])
    assert any("arrowhead" in p for p in L.lint(lay).problems)


def test_wire_reversed_or_without_a_stub_fails(good):
    lay = copy.deepcopy(good)
    lay.wires[0].points.reverse()
    assert "ends" in rules(lay)
    lay = copy.deepcopy(good)
    w = next(w for w in lay.wires if w.dst == "sum" and w.dst_port == 2)
    end = w.points[-1]
    w.points[-2] = (end[0], end[1] - 0.1)               # a stub too short for the head
    assert "ends" in rules(lay)


def test_icon_text_that_overflows_its_triangle_fails(good):
    lay = copy.deepcopy(good)
    k = lay.blocks["k"]
    t = k.texts[0]
    k.texts[0] = Text(t.x, t.y, "$123456789$", t.size, 1.5 * k.w, t.h)
    assert "icon" in rules(lay)


def test_small_text_at_book_width_fails(good):
    lay = copy.deepcopy(good)
    x0, y0, x1, y1 = lay.bounds
    lay.bounds = (x0, y0, x0 + 4 * (x1 - x0), y1)       # four times as wide: shrunk
    assert "text" in rules(lay)


def test_crossings_are_counted():
    d = Diagram("cross")
    d.add("a", "Constant", value=1.0, at=(0, 0))
    d.add("b", "Constant", value=2.0, at=(0, 1))
    d.add("m", "Mux", inputs=2, at=(1, 0.5))
    d.add("s", "Scope", inputs=1, at=(2, 0.5))
    d.connect("a", "m:2").connect("b", "m:1").connect("m", "s")
    from ch6.diagram.layout import _layout           # as placed, before any swap
    report = L.lint(_layout(d))
    assert report.crossings == 1 and report.ok, report.problems
    assert report.grade == "B"


def test_strict_lint_raises_on_display(monkeypatch, good):
    d = Diagram("too wide")
    for i in range(14):
        d.add(f"g{i}", "Gain", gain=1.0 + i, at=(i, 0))
        if i:
            d.connect(f"g{i - 1}", f"g{i}")
    d.add("c", "Constant", value=1.0, at=(-1, 0)).connect("c", "g0")
    d.add("s", "Scope", at=(14, 0)).connect("g13", "s")
    assert L.STRICT, "the lint is strict by default"
    monkeypatch.setattr(L, "STRICT", False)              # CH6_DIAGRAM_LINT=off
    data, meta = d._repr_mimebundle_()                  # stored, not raised
    assert not meta["ch6.diagram"]["lint"]["ok"]
    monkeypatch.setattr(L, "STRICT", True)
    with pytest.raises(DiagramError, match="(?s)fails the layout lint.*smallest text"):
        d._repr_mimebundle_()


def _stored_diagrams():
    for path in sorted((ROOT / "book" / "problems").glob("*.ipynb")):
        for i, meta in output_metadata(load(path), DIAGRAM_KEY):
            yield pytest.param(meta, id=f"{path.stem[:5]}-cell{i}")


@pytest.mark.parametrize("meta", list(_stored_diagrams()))
def test_every_stored_diagram_passed_the_lint(meta):
    report = meta.get("lint")
    assert report is not None, "re-execute the notebook: its diagram has no lint report"
    assert report["ok"] and report["min_text_px"] >= L.MIN_TEXT_PX, report["problems"]


def test_text_is_measured_at_the_books_672_px_column(good):
    assert L.BOOK_PX == 672.0
    lay = copy.deepcopy(good)
    x0, y0, x1, y1 = lay.bounds
    unit_px = (x1 - x0) and lay.width_in * 96 / (x1 - x0)
    lay.bounds = (x0, y0, x0 + 2 * 672.0 / unit_px, y1)     # 1344 px: shown at half
    px, width = L.min_text_px(lay)
    assert round(width) == 1344 and abs(px - 9.0 * 96 / 72 / 2) < 1e-9


def test_notes_and_grades(good):
    report = L.lint(good)
    assert report.grade == "A" and report.notes == []
    assert report.summary()["grade"] == "A"
    lay = copy.deepcopy(good)
    d = lay.dots[0]
    lay.dots.append((d[0] + 0.125, d[1]))                  # two dots 5 px apart
    notes = L.lint(lay).notes
    assert any(n.startswith("dots:") for n in notes) and L.lint(lay).grade == "B"
    lay = copy.deepcopy(good)
    lay.blocks["k"].shape = "box"
    lay.labels[0].x += 30.0                                # a problem: grade C
    assert L.lint(lay).grade == "C"


def test_collinear_and_close_wires_are_noted():
    d = Diagram("side by side")
    d.add("a", "Constant", value=1.0, at=(0, 0))
    d.add("b", "Constant", value=2.0, at=(0, 1))
    d.add("s", "Scope", inputs=2, at=(1, 0.5))
    d.connect("a", "s:1").connect("b", "s:2")
    lay = d.layout()
    assert L.lint(lay).notes == []
    a = next(w for w in lay.wires if w.src == "a")
    b = next(w for w in lay.wires if w.src == "b")
    # b's last run moved onto a's line, a little after a's run ends: one wire to the eye
    y = a.points[-1][1]
    a.points = [a.points[0], (a.points[0][0] + 0.5, a.points[0][1]),
                (a.points[0][0] + 0.5, y), (a.points[0][0] + 1.0, y)]
    b.points = [(a.points[-1][0] + 0.2, y), (a.points[-1][0] + 1.0, y)]
    assert any(n.startswith("collinear:") for n in L._notes(lay))
    # and two verticals 0.05 units (2 px) apart
    a.points = [(0.0, 0.0), (0.0, -2.0)]
    b.points = [(0.05, 0.5), (0.05, -1.5)]
    assert any(n.startswith("close:") for n in L._notes(lay))


def test_a_crossing_by_a_branch_dot_is_noted(good):
    lay = copy.deepcopy(good)
    d = lay.dots[0]
    lay.wires.append(type(lay.wires[0])("u", 1, "x", 1, [(d[0] - 1, d[1] + 0.1),
                                                          (d[0] + 1, d[1] + 0.1)]))
    lay.wires.append(type(lay.wires[0])("u", 2, "x", 1, [(d[0] + 0.1, d[1] - 1),
                                                          (d[0] + 0.1, d[1] + 1)]))
    assert any(n.startswith("crossing:") for n in L._notes(lay))
