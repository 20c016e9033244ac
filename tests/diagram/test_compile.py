"""ch6.diagram.compile: the right-hand side, the order of the states, linear blocks,
the exact Derivative, subsystems flattened."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ch6.diagram import Diagram

ROOT = Path(__file__).resolve().parents[2]


def test_two_integrators_with_feedback_and_state_order(mass_spring_damper):
    d = mass_spring_damper()
    sim = d.compile(states=["x", "v"])
    assert sim.state_names == ["x", "v"] and sim.x0.tolist() == [0.0, 0.1]

    def f(t, x):
        return [x[1], (500 * (0.05 * np.sin(20 * t) - x[0]) - 6 * x[1]) / 0.5]
    samples = [(t, np.array([0.01 * i, -0.3 * i])) for i, t in enumerate([0.0, 0.1, 0.37, 1.2])]
    assert sim.max_difference(f, samples) < 1e-14
    assert sim.order.index("k_in") < sim.order.index("sum")


def test_linear_blocks_and_derivative_are_exact():
    d = Diagram()
    d.add("u", "Sine Wave", amplitude=0.1, frequency=10.0).add("g", "Gain", gain=3.0)
    d.add("du", "Derivative")
    d.add("tf", "Transfer Fcn", numerator=[0.02, 0.0], denominator=[0.02, 1.0])
    d.add("ss", "State-Space", A=[[0, 1], [-4, -3]], B=[[0], [1]], C=[[1, 0]], D=[[0]],
          initial_conditions=[0.0175, 0.02])
    d.add("int", "Integrator")
    d.connect("u", "g").connect("g", "du").connect("du", "int")
    d.connect("u", "tf").connect("tf", "ss")
    sim = d.compile()
    assert sim.state_names == ["tf[0]", "ss[0]", "ss[1]", "int"]
    x = np.array([0.3, 0.01, -0.2, 0.0])
    t = 0.7
    dx = sim.rhs(t, x)
    u = 0.1 * np.sin(10 * t)
    y_tf = -50 * 0.3 + u                      # 0.02 s/(0.02 s + 1) = 1 - 1/(0.02 s + 1): D = 1
    assert dx[0] == pytest.approx(-50 * 0.3 + u, rel=1e-14)
    assert dx[1:3] == pytest.approx([-0.2, -4 * 0.01 - 3 * -0.2 + y_tf], rel=1e-14)
    assert dx[3] == pytest.approx(3.0 * 0.1 * 10 * np.cos(10 * t), rel=1e-14)


def test_subsystems_are_flattened():
    inner = Diagram("flow rate")
    inner.add("in", "Inport", port=1).add("g", "Gain", gain=2.0).add("out", "Outport", port=1)
    inner.connect("in", "g").connect("g", "out")
    d = Diagram().add("c", "Constant", value=1.5).add("sub", "Subsystem", diagram=inner)
    d.add("int", "Integrator").connect("c", "sub").connect("sub", "int")
    sim = d.compile()
    assert sim.rhs(0.0, [0.0]).tolist() == [3.0]
    assert d.block_types == {"Constant", "Subsystem", "Integrator", "Inport", "Gain", "Outport"}
    assert "flow rate" in str(d) and d.describe()["subsystems"]["sub"]["title"] == "flow rate"


def _point_by_point(sim, block, t, y):
    key = sim._inputs[block][0] if sim._blocks[block].n_out == 0 else (block, 1)
    return np.array([sim._evaluate(float(tk), y[:, k])[key] for k, tk in enumerate(t)]).T


def test_signal_along_a_run_is_the_point_by_point_evaluation(mass_spring_damper):
    """signal() evaluates the blocks once with whole arrays; the result is the
    point-by-point one, a Step edge on a sample included."""
    d = mass_spring_damper()
    d.add("edge", "Step", step_time=0.5, final_value=2.0).add("both", "Sum", signs="++")
    d.connect("sum", "both:1").connect("edge", "both:2")
    sim = d.compile(states=["x", "v"])
    t = np.linspace(0.0, 1.0, 41)                       # 0.5 is a sample
    y = np.vstack([np.sin(3 * t), np.cos(2 * t)])
    assert sim._signal_vectorised(("both", 1), t, y) is not None   # the fast path ran
    for block in ("sum", "both", "k_in"):
        assert np.array_equal(sim.signal(block, t, y), _point_by_point(sim, block, t, y))


def test_signal_falls_back_to_points_where_a_block_takes_only_scalars():
    """A State-Space block with a direct feedthrough multiplies D by one input sample:
    with whole arrays that fails, and signal() evaluates point by point instead."""
    d = Diagram().add("u", "Sine Wave", amplitude=1.0, frequency=2.0)
    d.add("ss", "State-Space", A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.5]])
    d.add("scope", "Scope").connect("u", "ss").connect("ss", "scope")
    sim = d.compile()
    t = np.linspace(0.0, 2.0, 9)
    y = np.exp(-t)[None, :]
    assert sim._signal_vectorised(("ss", 1), t, y) is None
    assert np.allclose(sim.signal("scope", t, y), np.exp(-t) + 0.5 * np.sin(2 * t),
                       rtol=1e-15, atol=0)


def _same_bits(sim, t, x) -> bool:
    return sim.rhs(t, x).tobytes() == sim._rhs_reference(t, x).tobytes()


def test_generated_rhs_is_the_block_by_block_one_bit_for_bit():
    """rhs() runs one generated function (Gain and Sum inlined, linear blocks unrolled);
    it gives the numbers of the block-by-block evaluation, bit for bit, for every kind
    of block it treats on its own: scalar and matrix Gain, Sum with a ``|``, a vector
    Integrator, Transfer Fcn with and without feedthrough, State-Space, Derivative,
    Mux and Demux, a Fcn, a subsystem."""
    inner = Diagram("sub")
    inner.add("in", "Inport", port=1).add("g", "Gain", gain=-1.7).add("out", "Outport", port=1)
    inner.connect("in", "g").connect("g", "out")
    d = Diagram()
    d.add("u", "Sine Wave", amplitude=0.1, frequency=10.0).add("g", "Gain", gain=3.0)
    d.add("du", "Derivative").add("sub", "Subsystem", diagram=inner)
    d.add("tf", "Transfer Fcn", numerator=[0.02, 0.0], denominator=[0.02, 1.0])
    d.add("tf2", "Transfer Fcn", numerator=[1.0], denominator=[0.3, 1.0, 2.0])
    d.add("ss", "State-Space", A=[[0, 1], [-4, -3]], B=[[0], [1]], C=[[1, 0]], D=[[0]],
          initial_conditions=[0.0175, 0.02])
    d.add("mux", "Mux", inputs=2).add("K", "Gain", gain=[[1.0, -2.0], [0.5, 3.0]])
    d.add("vec", "Integrator", initial_condition=[1.0, 2.0]).add("dm", "Demux", outputs=2)
    d.add("s", "Sum", signs="+|-+").add("f", "Fcn", expression="u**2 - 1")
    d.add("int", "Integrator").add("int2", "Integrator")
    d.connect("u", "g").connect("g", "du").connect("du", "s:1").connect("u", "tf")
    d.connect("tf", "ss").connect("ss", "s:2").connect("tf2", "s:3").connect("s", "int")
    d.connect("int", "tf2").connect("int", "mux:1").connect("tf", "mux:2")
    d.connect("mux", "K").connect("K", "vec").connect("vec", "dm")
    d.connect("dm:2", "f").connect("f", "sub").connect("sub", "int2")
    sim = d.compile()
    rng = np.random.default_rng(1)
    for _ in range(20):
        t, x = float(rng.uniform(0, 3)), rng.normal(size=sim.n_states)
        assert _same_bits(sim, t, x)


def test_generated_rhs_matches_on_every_stored_diagram():
    """The book's diagrams (what the Xcos export runs for its Scope ranges): the
    generated rhs is the block-by-block one bit for bit along random states."""
    import ch6_stored as stored
    from ch6.diagram import DiagramError
    n = 0
    for s in stored.read_all(ROOT / "book" / "problems"):
        try:
            sim = s.diagram.compile()
        except DiagramError:
            continue
        rng = np.random.default_rng(0)
        for _ in range(5):
            t, x = float(rng.uniform(0, s.t_end)), sim.x0 + 0.1 * rng.normal(size=sim.n_states)
            try:
                with np.errstate(all="ignore"):
                    ref = sim._rhs_reference(t, x).tobytes()
            except (ValueError, ZeroDivisionError) as exc:
                with pytest.raises(type(exc)):
                    sim.rhs(t, x)
                continue
            with np.errstate(all="ignore"):
                assert sim.rhs(t, x).tobytes() == ref, s.name
            n += 1
    assert n > 100
