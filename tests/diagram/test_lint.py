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
    report = d.lint()
    assert report.crossings == 1 and report.ok, report.problems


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
