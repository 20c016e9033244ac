"""Tests of ch6.fastrhs: the scalar-math right-hand side equals StateModel.rhs."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from ch6 import ODE4
from ch6.blocks import step
from ch6.fastrhs import fast_rhs
from ch6.symbolic import StateModel, state_model

t = sp.Symbol("t", real=True)


def _damper():
    m, b, c = sp.symbols("m b c", positive=True)
    x = sp.Function("x")(t)
    f = sp.Function("f")(t)
    eq = sp.Eq(m * x.diff(t, 2) + b * x.diff(t) + c * x.diff(t) * sp.Abs(x.diff(t)), f)
    return state_model([eq], [x], t, inputs=[f]).subs({m: 0.5, b: 1.0, c: 3e4})


def test_same_values_as_the_numpy_rhs_including_sign_and_zero():
    # built directly: state_model's simplify would rewrite sign(q)*sqrt(|q|) as
    # q/abs(sqrt(q)), which is not real for q < 0
    q = sp.Symbol("q", real=True)
    model = StateModel(t, [q], [], sp.Matrix([-3 * sp.sign(q) * sp.sqrt(sp.Abs(q)) + sp.exp(-t)]))
    fast, ref = fast_rhs(model), model.rhs()
    for tt, qq in [(0.0, 4.0), (0.3, -2.5), (1.0, 0.0), (2.0, 1e-12)]:
        x = np.array([qq])
        assert fast(tt, x) == pytest.approx(ref(tt, x), rel=1e-14, abs=1e-300)
    assert isinstance(fast(0.0, np.array([1.0])), np.ndarray)


def test_input_source_and_run_match_the_numpy_rhs():
    model = _damper()

    def u(tt):
        return step(tt, 0.0, 0.0, 12.0) + step(tt, 0.05, 0.0, -12.0)
    a = solve_ivp(fast_rhs(model, u), (0, 0.1), [0.0, 0.0], method=ODE4, dt=1e-4)
    r = solve_ivp(model.rhs(u), (0, 0.1), [0.0, 0.0], method=ODE4, dt=1e-4)
    assert np.max(np.abs(a.y - r.y)) < 1e-15


def test_feedback_and_several_inputs():
    x = sp.Function("x")(t)
    u1, u2 = sp.symbols("u1 u2")
    model = state_model([sp.Eq(x.diff(t), u1 - u2 * x)], [x], t, inputs=[u1, u2])
    f = fast_rhs(model, lambda tt, s: (2.0 * s[0], 1.0), feedback=True)
    assert f(0.0, np.array([3.0]))[0] == pytest.approx(3.0)


def test_errors_say_what_to_do():
    m = sp.Symbol("m")
    x = sp.Function("x")(t)
    with pytest.raises(ValueError, match="subs"):
        fast_rhs(state_model([sp.Eq(x.diff(t), -m * x)], [x], t))
    with pytest.raises(ValueError, match="pass u="):
        fast_rhs(_damper())
    with pytest.raises(TypeError, match="StateModel"):
        fast_rhs(lambda t, x: x)
