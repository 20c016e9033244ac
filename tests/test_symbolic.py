"""Tests of ch6.symbolic: state models, linearisation, transfer functions, equilibria."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from ch6 import ODE4
from ch6.symbolic import equilibrium, state_model, transfer_function

t = sp.Symbol("t", real=True)


def test_mass_spring_damper_state_model_and_tf():
    m, b, k = sp.symbols("m b k", positive=True)
    x = sp.Function("x")(t)
    F = sp.Function("F")(t)
    model = state_model([sp.Eq(m * x.diff(t, 2) + b * x.diff(t) + k * x, F)], [x], t, inputs=[F],
                        names=["x", "v"])
    X, V = model.states
    Fs = model.inputs[0]
    assert model.f[0] == V
    assert sp.simplify(model.f[1] - (Fs - b * V - k * X) / m) == 0
    A, B, C, D = model.with_outputs([X]).linearize([0, 0], [0])
    s = sp.Symbol("s")
    G = transfer_function(A, B, C, D, s)
    assert sp.simplify(G[0] - 1 / (m * s**2 + b * s + k)) == 0


def test_linearization_of_the_quarter_power_model():
    # 6.12's model: x1' = x2, x2' = -2 x1^(1/4) - 3 x2 + u, about u* = 1, x* = (0.0625, 0)
    x1, x2 = sp.Function("x1")(t), sp.Function("x2")(t)
    u = sp.Symbol("u")
    model = state_model([sp.Eq(x1.diff(t), x2), sp.Eq(x2.diff(t), -2 * x1 ** sp.Rational(1, 4) - 3 * x2 + u)],
                        [x1, x2], t, inputs=[u])
    eq = equilibrium(model, [1])
    assert eq[model.states[0]] == sp.Rational(1, 16) and eq[model.states[1]] == 0
    A, B, C, D = model.linearize([sp.Rational(1, 16), 0], [1])
    assert A == sp.Matrix([[0, 1], [-4, -3]])
    assert B == sp.Matrix([[0], [1]])
    assert C == sp.eye(2)


def test_rhs_runs_and_matches_closed_form():
    J, b = sp.symbols("J b", positive=True)
    th = sp.Function("theta")(t)
    model = state_model([sp.Eq(J * th.diff(t, 2) + b * th.diff(t), 0)], [th], t, names=["theta", "omega"])
    f = model.subs({J: 2, b: 0.5}).rhs()
    sol = solve_ivp(f, (0, 4), [0.0, 20.0], method=ODE4, dt=1e-3)
    assert sol.y[1, -1] == pytest.approx(20 * np.exp(-1.0), rel=1e-12)
    assert sol.y[0, -1] == pytest.approx(80 * (1 - np.exp(-1.0)), rel=1e-12)


def test_rhs_with_a_block_fed_by_the_state():
    """Dry friction: J w' = -Td sgn(w); the Sign block takes the state (feedback=True)."""
    from ch6.blocks import sign
    J, Td = sp.symbols("J T_d", positive=True)
    w = sp.Function("w")(t)
    s = sp.Symbol("s")
    model = state_model([sp.Eq(J * w.diff(t), -Td * s)], [w], t, inputs=[s]).subs({J: 2, Td: 4})
    f = model.rhs(lambda t, x: sign(x[0]), feedback=True)
    np.testing.assert_allclose(f(0.0, np.array([3.0])), [-2.0])
    np.testing.assert_allclose(f(0.0, np.array([0.0])), [0.0])
    np.testing.assert_allclose(model.rhs(lambda t: 1.0)(0.0, np.array([3.0])), [-2.0])


def test_rhs_errors():
    J = sp.Symbol("J", positive=True)
    th = sp.Function("theta")(t)
    u = sp.Symbol("u")
    model = state_model([sp.Eq(J * th.diff(t, 2), u)], [th], t, inputs=[u])
    with pytest.raises(ValueError, match="symbolic parameters"):
        model.rhs(lambda t: 0.0)
    with pytest.raises(ValueError, match="pass u="):
        model.subs({J: 1}).rhs()


def test_state_model_errors():
    x = sp.Function("x")(t)
    y = sp.Function("y")(t)
    with pytest.raises(ValueError, match="one equation per coordinate"):
        state_model([sp.Eq(x.diff(t), 1)], [x, y], t)
    with pytest.raises(ValueError, match="without a time derivative"):
        state_model([sp.Eq(x.diff(t), y), sp.Eq(y, 1)], [x, y], t)


def test_evaluate_along_a_trajectory():
    x = sp.Function("x")(t)
    model = state_model([sp.Eq(x.diff(t), -x)], [x], t)
    X = model.states[0]
    tt = np.linspace(0, 1, 5)
    np.testing.assert_allclose(model.evaluate(X**2, tt, np.exp(-tt)[None, :]), np.exp(-2 * tt))
    np.testing.assert_allclose(model.evaluate(sp.Integer(3), tt, np.exp(-tt)[None, :]), 3.0)
