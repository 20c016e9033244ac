"""ch6.diagram.layout (and geometry): plain data an exporter can read; sizes."""

from __future__ import annotations

from pathlib import Path

import numpy as np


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


def _rhs(d, x):
    c = d.compile()
    return c.rhs(0.3, c.x0 + x)


def test_sum_inputs_are_swapped_with_their_signs_where_that_uncrosses_wires(
        mass_spring_damper):
    """The m-b-k loop as first written feeds k x to the Sum's lower middle port past
    b x': the layout swaps inputs 2 and 3 (signs with them), the crossing goes, and
    the equations stay the same."""
    from dataclasses import replace

    from ch6.diagram.geometry import crossing_points
    from ch6.diagram.layout import _layout

    d = mass_spring_damper()
    s = d._blocks["sum"]
    d._blocks["sum"] = replace(s, params={**s.params, "signs": "+-+"})  # signs differ
    assert len(crossing_points(_layout(d))) == 1
    compiled = d.compile()
    x = np.array([0.3, -0.2])
    want = compiled.rhs(0.3, compiled.x0 + x)
    lay = d.layout()
    assert len(crossing_points(lay)) == 0
    ports = {w.src: w.dst_port for w in d._wires if w.dst == "sum"}
    assert ports == {"k_in": 1, "k_m": 2, "b_m": 3}
    assert d._blocks["sum"].params["signs"] == "++-"
    assert np.allclose(_rhs(d, x), want, rtol=1e-14, atol=0)     # added in another order
    assert d.svg() == d.svg() and d._blocks["sum"].params["signs"] == "++-"   # settled
    assert compiled._blocks["sum"].params["signs"] == "+-+", "compiled before: its own"
    assert (compiled.rhs(0.3, compiled.x0 + x) == want).all()


def test_a_swap_that_only_lengthens_the_wires_is_not_made():
    d = Diagram("no gain")
    d.add("a", "Constant", value=1.0, at=(0, 0))
    d.add("b", "Constant", value=2.0, at=(0, 1))
    d.add("s", "Sum", signs="+-", at=(1, 0.5))
    d.add("o", "Scope", at=(2, 0.5))
    d.connect("a", "s:1").connect("b", "s:2").connect("s", "o")
    d.layout()
    assert [w.dst_port for w in d._wires[:2]] == [1, 2]
    assert d._blocks["s"].params["signs"] == "+-"


def _crossed_mux(sink: str) -> Diagram:
    d = Diagram("mux")
    d.add("a", "Constant", value=1.0, at=(0, 0))
    d.add("b", "Constant", value=2.0, at=(0, 1))
    d.add("m", "Mux", inputs=2, at=(1, 0.5))
    if sink == "Scope":
        d.add("s", "Scope", inputs=1, at=(2, 0.5))
    else:
        d.add("s", "Demux", outputs=2, at=(2, 0.5))
        d.add("o", "Scope", inputs=2, at=(3, 0.5))
        d.connect("s:1", "o:1").connect("s:2", "o:2")
    return d.connect("a", "m:2").connect("b", "m:1").connect("m", "s")


def test_a_mux_into_a_scope_is_swapped_one_into_other_blocks_is_not():
    from ch6.diagram.geometry import crossing_points

    d = _crossed_mux("Scope")
    assert len(crossing_points(d.layout())) == 0
    assert {w.src: w.dst_port for w in d._wires if w.dst == "m"} == {"a": 1, "b": 2}
    d = _crossed_mux("Demux")                  # the Demux reads the vector by position
    d.layout()
    assert {w.src: w.dst_port for w in d._wires if w.dst == "m"} == {"a": 2, "b": 1}


def _geometry(lay) -> tuple:
    return ([w.points for w in lay.wires], lay.dots, [(t.text, t.x, t.y) for t in lay.labels],
            {n: (b.x, b.y, b.w, b.h, [(p.x, p.y) for p in b.inputs],
                 [(t.text, t.x, t.y) for t in b.texts + b.captions])
             for n, b in lay.blocks.items()}, lay.bounds)


def test_a_layout_is_computed_once_per_content_and_an_edit_gives_the_new_one(
        mass_spring_damper, monkeypatch):
    """layout() keeps the layout of each content (blocks, parameters, hints, wires,
    labels): the same diagram, or another with the same content, gets a copy without
    laying it out again; any edit (a parameter in place, a hint, a label, a block, a
    subsystem's block) is a new content, laid out anew."""
    from ch6.diagram import layout as LY

    calls = []
    real = LY._layout
    monkeypatch.setattr(LY, "_layout", lambda d: calls.append(1) or real(d))
    LY._CACHE.clear()
    d = mass_spring_damper()
    first = d.layout()
    n = len(calls)
    assert n >= 1
    again = mass_spring_damper().layout()                     # the same content
    assert len(calls) == n and _geometry(again) == _geometry(first)
    again.wires[0].points.append((99.0, 99.0))                # a copy: the cache keeps its own
    assert _geometry(d.layout()) == _geometry(first) and len(calls) == n

    d._blocks["k_m"].params["gain"] = 1e12                    # an edit in place: -K-, wider
    wide = d.layout()
    assert len(calls) > n and _geometry(wide) != _geometry(first)
    assert _geometry(wide) == _geometry(real(d))               # the new layout
    m = len(calls)
    d._wires[-1] = LY.replace(d._wires[-1], label="$y$")      # a wire's label
    assert _geometry(d.layout()) == _geometry(real(d)) and len(calls) > m
    m = len(calls)
    d._blocks["scope"] = LY.replace(d._blocks["scope"], at=(5, 1))     # a hint
    moved = d.layout()
    assert len(calls) > m and moved.blocks["scope"].y != wide.blocks["scope"].y

    inner = Diagram("sub").add("i", "Inport", port=1).add("g", "Gain", gain=2.0)
    inner.add("o", "Outport", port=1).connect("i", "g").connect("g", "o")
    top = Diagram("top").add("c", "Constant", value=1.0).add("s", "Subsystem", diagram=inner)
    top.add("y", "Scope").connect("c", "s").connect("s", "y")
    before = top.layout()
    inner.add("i2", "Inport", port=2)             # inside: the subsystem gets a 2nd input
    after = top.layout()
    assert _geometry(after) == _geometry(real(top)) != _geometry(before)


#: The largest diagrams of the book (most blocks and wires, subsystems, Sum swaps).
BIG = ("p6_02_disk_dry_friction", "p6_28_electro_pneumatic_actuator")


def _big():
    import ch6_stored as stored
    return [s for nb in BIG
            for s in stored.read_notebook(ROOT / "book" / "problems" / f"{nb}.ipynb")]


def test_the_layout_of_the_largest_stored_diagrams_is_the_uncached_one():
    """The cached layout (and its Sum swaps) is the one computed without the cache, for
    the book's largest diagrams."""
    from ch6.diagram import layout as LY

    for s in _big():
        LY._CACHE.clear()
        d = s.diagram
        cached = d.layout()
        fresh = LY._layout(d)                 # after the swaps: nothing left to swap
        assert _geometry(cached) == _geometry(fresh), s.name
        assert _geometry(d.layout()) == _geometry(cached), s.name


def test_the_unrolled_search_finds_the_paths_of_the_step_by_step_one(monkeypatch,
                                                                    every_block):
    """route._search writes the step costs out in its loop; it finds exactly the paths
    route._search_reference (through _step_cost) finds, on the book's largest diagrams
    (with their subsystems) and on one of every block type."""
    from ch6.diagram import layout as LY
    from ch6.diagram import route as R

    diagrams = [s.diagram for s in _big()] + [every_block]
    diagrams += [b.params["diagram"] for d in diagrams for b in d._blocks.values()
                 if b.type == "Subsystem"]
    fast = [_geometry(LY._layout(d)) for d in diagrams]
    monkeypatch.setattr(R, "_search", R._search_reference)
    assert [_geometry(LY._layout(d)) for d in diagrams] == fast
