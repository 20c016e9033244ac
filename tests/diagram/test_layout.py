"""ch6.diagram.layout (and geometry): plain data an exporter can read; sizes."""

from __future__ import annotations

from pathlib import Path


from ch6.diagram import Diagram
from ch6.diagram import lint as L

ROOT = Path(__file__).resolve().parents[2]


def test_layout_is_plain_data_an_exporter_can_read(good):
    b = good.blocks["sum"]
    assert (b.shape, b.type) == ("circle", "Sum")
    assert [p.side for p in b.inputs] == ["W", "S"]
    w = next(w for w in good.wires if w.dst == "fb")
    out = good.blocks["int"].outputs[0]
    assert w.points[0] == (out.x, out.y)
    assert all(a[0] == c[0] or a[1] == c[1] for a, c in zip(w.points, w.points[1:]))


def test_a_long_gain_value_is_drawn_as_K_with_the_value_under_the_block():
    d = Diagram("gains")
    d.add("c", "Constant", value=1.0, at=(0, 0))
    d.add("short", "Gain", gain=-0.25, at=(1, 0))
    d.add("long", "Gain", gain=1.4262e10, at=(2, 0))
    d.add("s", "Scope", at=(3, 0))
    d.connect("c", "short").connect("short", "long").connect("long", "s")
    lay = d.layout()
    short, long_ = lay.blocks["short"], lay.blocks["long"]
    assert [t.text for t in short.texts] == ["$-0.25$"] and short.w <= 2.5
    assert [t.text for t in long_.texts] == ["-K-"] and long_.w <= short.w
    assert [t.text for t in long_.captions] == ["long", "K = 1.426e10"]
    assert L.lint(lay).ok
    assert "gain=1.4262e+10" in str(d)                 # the listing keeps it in full
