"""ch6.diagram.description: building a Diagram, its errors, listing, description and
display."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ch6.diagram import Diagram, DiagramError

ROOT = Path(__file__).resolve().parents[2]


def test_display_name_is_drawn_and_listed_but_not_the_id():
    d = Diagram().add("inv_m", "Gain", gain=0.5, display_name="Gain1")
    d.add("int_v", "Integrator").connect("inv_m", "int_v").connect("int_v", "inv_m")
    svg = d.svg()
    assert "Gain1" in svg and "inv_m" not in svg and "int_v" in svg
    assert "inv_m 'Gain1' [Gain]" in str(d)
    assert d.describe()["blocks"][0]["display_name"] == "Gain1"
    with pytest.raises(DiagramError, match="display_name must be a string"):
        Diagram().add("g", "Gain", gain=1.0, display_name=3)


def test_errors_say_what_is_wrong(mass_spring_damper):
    with pytest.raises(DiagramError, match="unknown block type 'Gian'"):
        Diagram().add("g", "Gian", gain=1)
    with pytest.raises(DiagramError, match="parameter 'gain' is required"):
        Diagram().add("g", "Gain")
    with pytest.raises(DiagramError, match="unknown parameter"):
        Diagram().add("g", "Gain", gain=1, K=2)
    with pytest.raises(DiagramError, match="lower_limit .* is above upper_limit"):
        Diagram().add("s", "Saturation", upper_limit=0.0, lower_limit=1.0)
    with pytest.raises(DiagramError, match="signs must be"):
        Diagram().add("s", "Sum", signs="+*")
    with pytest.raises(DiagramError, match="unknown name"):
        Diagram().add("f", "Fcn", expression="a*u")
    with pytest.raises(DiagramError, match="already in the diagram"):
        Diagram().add("g", "Gain", gain=1).add("g", "Gain", gain=2)
    d = Diagram().add("g", "Gain", gain=1).add("h", "Gain", gain=2)
    with pytest.raises(DiagramError, match="has 1 input port"):
        d.connect("g", "h:2")
    with pytest.raises(DiagramError, match="no block named 'k'"):
        d.connect("g", "k")
    d.connect("g", "h").connect("h", "g")
    with pytest.raises(DiagramError, match="algebraic loop.*g, h"):
        d.compile()
    d2 = Diagram().add("s", "Sum", signs="+-").add("i", "Integrator").connect("s", "i")
    with pytest.raises(DiagramError, match="input port 1 of Sum block 's' is not connected"):
        d2.compile()
    d3 = Diagram().add("c", "Constant", value=1.0).add("i", "Integrator")
    d3.connect("c", "i").connect("c", "i")
    with pytest.raises(DiagramError, match="has two wires"):
        d3.compile()
    d4 = Diagram().add("i", "Integrator").add("du", "Derivative").add("j", "Integrator")
    d4.connect("i", "du").connect("du", "j").connect("j", "i")
    with pytest.raises(DiagramError, match="Derivative block 'du'.*Integrator"):
        d4.compile()
    with pytest.raises(DiagramError, match="states= must list every state"):
        mass_spring_damper().compile(states=["x"])


def test_display_carries_listing_and_metadata(mass_spring_damper):
    data, meta = mass_spring_damper()._repr_mimebundle_()
    assert set(data) == {"image/svg+xml", "text/plain"}
    assert meta["ch6.diagram"]["lint"]["ok"], meta["ch6.diagram"]["lint"]["problems"]
    assert "int_v [Integrator] initial_condition=0.1, state='v'" in data["text/plain"]
    blocks = meta["ch6.diagram"]["blocks"]
    assert {"name": "sum", "type": "Sum", "params": {"signs": "+--"}} in blocks


def test_description_is_json_even_with_infinite_limits():
    d = Diagram().add("c", "Clock").add("sat", "Saturation", upper_limit=np.inf, lower_limit=0.0)
    d.add("int", "Integrator").connect("c", "sat").connect("sat", "int")
    text = json.dumps(d.describe(), allow_nan=False)
    assert '"upper_limit": "inf"' in text


def test_words_name_a_block_as_the_book_does():
    inner = Diagram("Chamber")
    inner.add("u", "Inport", port=1).add("w", "Inport", port=2)
    inner.add("Divide", "Product", inputs="*/").add("y", "Outport", port=1)
    inner.connect("u", "Divide:1").connect("w", "Divide:2").connect("Divide", "y")
    d = Diagram("Model")
    d.add("viscous", "Gain", gain=2.0).add("inv_m", "Gain", gain=0.5, display_name="$1/m$")
    d.add("Integrator1", "Integrator", initial_condition=0.0)
    d.add("ratio", "Product", inputs="*/").add("Product", "Product", inputs="**")
    d.add("Chamber1", "Subsystem", diagram=inner)
    assert [d.words(n) for n in ("viscous", "inv_m", "Integrator1", "ratio", "Product",
                                 "Chamber1/Divide")] == [
        "Gain viscous", "Gain $1/m$", "Integrator1 block", "Divide ratio", "Product block",
        "Divide block"]
    with pytest.raises(DiagramError, match="no block 'b' in 'Model'; its blocks are viscous"):
        d.words("b")
    with pytest.raises(DiagramError, match="'viscous' is a Gain, not a Subsystem"):
        d.words("viscous/x")
