"""Shared models of the diagram tests, as fixtures.

``book/_ext`` (where ``ch6_stored`` and ``ch6_notebooks``, the book's code, live) is on
``sys.path`` through pytest's ``pythonpath`` setting in ``pyproject.toml``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ch6.diagram import BLOCK_TYPES, Diagram
from ch6.diagram.blocktypes import REQUIRED

ROOT = Path(__file__).resolve().parents[2]


def _mass_spring_damper(m=0.5, b=6.0, k=500.0):
    """m x'' + b x' + k x = k x_in with x_in a sine: two Integrators, feedback through Gains."""
    d = Diagram("base-excited m-b-k")
    d.add("xin", "Sine Wave", amplitude=0.05, frequency=20.0, at=(0, 0))
    d.add("k_in", "Gain", gain=k / m, at=(1, 0))
    d.add("sum", "Sum", signs="+--", at=(2, 0))
    d.add("int_v", "Integrator", initial_condition=0.1, state="v", at=(3, 0))
    d.add("int_x", "Integrator", initial_condition=0.0, state="x", at=(4, 0))
    d.add("b_m", "Gain", gain=b / m, at=(3, 1), flip=True)
    d.add("k_m", "Gain", gain=k / m, at=(3, 2), flip=True)
    d.add("scope", "Scope", at=(5, 0))
    d.connect("xin", "k_in").connect("k_in", "sum:1").connect("sum", "int_v", label=r"$\ddot x$")
    d.connect("int_v", "int_x", label=r"$\dot x$").connect("int_x", "scope", label="$x$")
    d.connect("int_v", "b_m").connect("b_m", "sum:2")
    d.connect("int_x", "k_m").connect("k_m", "sum:3")
    return d


def _loop() -> Diagram:
    """A source into a Sum, a Gain and an Integrator whose output branches to a Scope
    and back (flipped Gain) to the Sum: forward wires, a feedback, a branch, labels."""
    d = Diagram("loop")
    d.add("u", "Step", at=(0, 0), step_time=0.0)
    d.add("sum", "Sum", signs="+-", at=(1, 0))
    d.add("k", "Gain", gain=2.0, at=(2, 0))
    d.add("int", "Integrator", at=(3, 0), state="x")
    d.add("scope", "Scope", at=(4, 0))
    d.add("fb", "Gain", gain=0.5, at=(2, 1), flip=True)
    d.connect("u", "sum:1", label="$u$").connect("sum", "k", label="$e$")
    d.connect("k", "int", label=r"$\dot x$").connect("int", "scope", label="$x$")
    d.connect("int", "fb").connect("fb", "sum:2")
    return d


def _inner() -> Diagram:
    inner = Diagram("inner").add("in", "Inport", port=1, display_name="$v$")
    return inner.add("out", "Outport", port=1).connect("in", "out")


#: Values for the parameters that have no default (every other parameter keeps its
#: default in :func:`every_block_type`).
REQUIRED_EXAMPLES = {
    ("Constant", "value"): 1.0, ("Gain", "gain"): 2.0, ("Fcn", "expression"): "u^2",
    ("Transfer Fcn", "numerator"): [1.0], ("Transfer Fcn", "denominator"): [1.0, 1.0],
    ("State-Space", "A"): [[-1.0]], ("State-Space", "B"): [[1.0]],
    ("State-Space", "C"): [[1.0]], ("State-Space", "D"): [[0.0]],
}


def every_block_type() -> Diagram:
    """One diagram with a block of every type, each with its default parameters (a
    Subsystem holding an Inport and an Outport), in palette order: each input fed by
    the nearest block before it that has an output."""
    d = Diagram("every block type")
    last = None
    for i, (name, t) in enumerate(BLOCK_TYPES.items()):
        params = {k: REQUIRED_EXAMPLES[(name, k)] for k, v in t.params.items()
                  if v is REQUIRED and k != "diagram"}
        if name == "Subsystem":
            params["diagram"] = _inner()
        bid = f"b{i}"
        d.add(bid, name, at=(i % 7, 2 * (i // 7)), display_name=name, **params)
        for k in range(1, d._blocks[bid].n_in + 1):
            d.connect(last, f"{bid}:{k}")
        if d._blocks[bid].n_out:
            last = bid
    return d


@pytest.fixture
def mass_spring_damper():
    """m x'' + b x' + k x = k x_in (a function of m, b, k building the Diagram)."""
    return _mass_spring_damper


@pytest.fixture(scope="module")
def good():
    """The layout of a small loop with a branch that passes the lint."""
    return _loop().layout()


@pytest.fixture
def every_block():
    return every_block_type()
