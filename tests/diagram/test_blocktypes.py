"""ch6.diagram.blocktypes: each block type against the ch6 function it maps to, its
checks, and every stage's table covering every block type."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ch6 import blocks as B
from ch6.diagram import BLOCK_TYPES, Diagram
from ch6.solvers import LeftLimit

ROOT = Path(__file__).resolve().parents[2]


T = [0.0, 0.013, 0.02, LeftLimit(0.02), 0.5, 1.7]


def one_block(block_type, **params):
    """A source (or Clock) feeding block_type, wired to a Scope; returns the compiled model."""
    d = Diagram()
    d.add("t", "Clock")
    d.add("blk", block_type, **params)
    d.add("scope", "Scope")
    d.connect("t", "blk").connect("blk", "scope")
    return d.compile()


@pytest.mark.parametrize("block_type, params, fn", [
    ("Gain", {"gain": -2.5}, lambda u: -2.5 * u),
    ("Saturation", {"upper_limit": 0.6, "lower_limit": 0.01}, lambda u: B.saturation(u, 0.6, 0.01)),
    ("Dead Zone", {"start": -0.1, "end": 0.3}, lambda u: B.dead_zone(u, -0.1, 0.3)),
    ("Sign", {}, B.sign),
    ("Abs", {}, B.abs_block),
    ("Math Function", {"function": "pow", "exponent": 0.25},
     lambda u: B.math_function(u, "pow", 0.25)),
    ("Math Function", {"function": "square"}, lambda u: u * u),
    ("Coulomb & Viscous Friction", {"offset": 2.0, "gain": 0.5},
     lambda u: B.coulomb_viscous_friction(u, 2.0, 0.5)),
    ("Fcn", {"expression": "97.3*u^3 + 4.2*u"}, lambda u: 97.3 * u**3 + 4.2 * u),
    ("Fcn", {"expression": "4500*u/sqrt(u^2 + 1)"}, lambda u: 4500 * u / np.sqrt(u * u + 1)),
])
def test_math_blocks_match_their_ch6_functions(block_type, params, fn):
    sim = one_block(block_type, **params)
    got = sim.signal("blk", np.array(T, dtype=float), np.zeros((0, len(T))))
    assert np.allclose(got, [fn(float(t)) for t in T], rtol=1e-15, atol=0)


@pytest.mark.parametrize("block_type, params, fn", [
    ("Step", {"step_time": 0.02, "initial_value": 1.0, "final_value": -5.0},
     lambda t: B.step(t, 0.02, 1.0, -5.0)),
    ("Pulse Generator",
     {"amplitude": 5500.0, "period": 0.02, "pulse_width": 10.0, "phase_delay": 0.0},
     lambda t: B.pulse_generator(t, 5500.0, 0.02, 10.0, 0.0)),
    ("Sine Wave", {"amplitude": 0.05, "frequency": 20.0, "phase": 0.3, "bias": 1.0},
     lambda t: B.sine_wave(t, 0.05, 20.0, 0.3, 1.0)),
    ("Ramp", {"slope": 0.25, "start_time": 0.5, "initial_output": 13.0},
     lambda t: B.ramp(t, 0.25, 0.5, 13.0)),
    ("Constant", {"value": 7.0}, lambda t: 7.0),
    ("Clock", {}, lambda t: float(t)),
])
def test_sources_match_their_ch6_functions_including_left_limits(block_type, params, fn):
    d = Diagram().add("src", block_type, **params).add("int", "Integrator").connect("src", "int")
    sim = d.compile()
    for t in T:                        # the rhs sees the solver's LeftLimit times unchanged
        assert sim.rhs(t, [0.0])[0] == fn(t)


def test_sum_signs_product_and_switch():
    d = Diagram()
    for name, v in (("a", 2.0), ("b", 3.0), ("c", 5.0)):
        d.add(name, "Constant", value=v)
    d.add("sum", "Sum", signs="|+-+").add("prod", "Product", inputs="*/")
    d.add("sw", "Manual Switch", position=2)
    d.add("int", "Integrator", initial_condition=[0.0, 0.0, 0.0]).add("mux", "Mux", inputs=3)
    d.connect("a", "sum:1").connect("b", "sum:2").connect("c", "sum:3")
    d.connect("a", "prod:1").connect("c", "prod:2").connect("a", "sw:1").connect("b", "sw:2")
    d.connect("sum", "mux:1").connect("prod", "mux:2").connect("sw", "mux:3").connect("mux", "int")
    assert d.compile().rhs(0.0, np.zeros(3)).tolist() == [2 - 3 + 5, 2 / 5, 3.0]


def test_every_block_type_has_its_python_equivalent_and_draws(every_block):
    assert all(t.python and t.book for t in BLOCK_TYPES.values())
    d = every_block
    assert d.block_types == set(BLOCK_TYPES)
    lay = d.layout()
    assert set(lay.blocks) == set(d._blocks) and len(lay.wires) == len(d._wires)
    assert d.png()[:8] == b"\x89PNG\r\n\x1a\n"
    of = {b.type: n for n, b in d._blocks.items()}
    sw = lay.blocks[of["Manual Switch"]]
    assert len(sw.marks) == 3 and len(sw.lines) == 4      # Manual Switch: its lever
    assert lay.blocks[of["Subsystem"]].texts[1].text == "$v$"   # a port's name
    div = Diagram().add("a", "Constant", value=1.0).add("p", "Product", inputs="*/")
    div.connect("a", "p:1").connect("a", "p:2")
    assert {t.text for t in div.layout().blocks["p"].texts} == {r"$\times$", r"$\div$"}


def test_every_stage_table_covers_every_block_type():
    from ch6.diagram import icons, layout, xcos
    for table in (layout.SIZES, icons.ICONS, xcos.XCOS_BLOCKS):
        assert set(table) == set(BLOCK_TYPES)


def test_each_block_type_is_one_unit():
    from ch6.diagram.blocktypes import PALETTES
    for m in PALETTES:
        for t in m.TYPES:
            assert m.__name__.endswith("." + {"math": "mathops"}.get(t.palette, t.palette))
            assert (t.output is not None) != (t.stateful or t.name in ("Derivative",
                                                                       "Subsystem")), t
    assert [t.name for m in PALETTES for t in m.TYPES] == list(BLOCK_TYPES)


def test_the_derivative_accepts_only_differentiable_inputs():
    ok = {n for n, t in BLOCK_TYPES.items() if t.derivative is not None}
    assert ok == {"Constant", "Clock", "Step", "Pulse Generator", "Sine Wave", "Ramp",
                  "Gain", "Sum", "Inport", "Outport"}
