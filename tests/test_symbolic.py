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
    model = state_model([sp.Eq(x1.diff(t), x2),
                         sp.Eq(x2.diff(t), -2 * x1 ** sp.Rational(1, 4) - 3 * x2 + u)],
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
    model = state_model([sp.Eq(J * th.diff(t, 2) + b * th.diff(t), 0)], [th], t,
                        names=["theta", "omega"])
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


# --- recover_parameters: physical parameters from printed numeric matrices -------------

def _pantograph():
    from ch6.symbolic import recover_parameters
    m1, m2, k1, k2, b1, b2 = sp.symbols("m_1 m_2 k_1 k_2 b_1 b_2", positive=True)
    A = sp.Matrix([[0, 1, 0, 0], [-(k1 + k2) / m1, -b1 / m1, k2 / m1, b1 / m1],
                   [0, 0, 0, 1], [k2 / m2, b1 / m2, -k2 / m2, -(b1 + b2) / m2]])
    B = sp.Matrix([[0, 0], [k1 / m1, 0], [0, 0], [0, 1 / m2]])
    A_printed = [["0", "1", "0", "0"], ["-9888.9", "-14.444", "777.778", "14.444"],
                 ["0", "0", "0", "1"], ["411.76", "7.6471", "-411.76", "-9.4118"]]
    B_printed = [["0", "0"], ["9111.1", "0"], ["0", "0"], ["0", "0.058824"]]
    unknowns = [m1, m2, k1, k2, b1, b2]
    return recover_parameters([A, B], [A_printed, B_printed], unknowns), unknowns


def test_recover_parameters_solves_a_determined_subset_exactly():
    r, unknowns = _pantograph()
    assert len(r.used) == len(unknowns) and r.used[0] == "B[4,2]"    # 1/m2: one unknown
    m1, m2, k1, k2, b1, b2 = unknowns
    assert r.solved[m2] == 1 / sp.Rational("0.058824")                  # exact decimals
    used = [e for e in r.entries() if e.solved]
    assert all(e.recomputed == sp.Rational(e.printed) for e in used)    # solved exactly
    # the rounding of the solved entries propagates: the raw solution misses b1/m2 ...
    assert not r.agree() and r.worst() > 1
    # ... but the round values the author started from reproduce every printed entry
    round_values = r.rounded(3)
    assert round_values == {m1: 9, m2: 17, k1: 82000, k2: 7000, b1: 130, b2: 30}
    assert r.agree(round_values) and r.worst(round_values) <= 1
    r.check(round_values)
    with pytest.raises(ValueError, match=r"A\[4,2\] = b_1/m_2: printed 7.6471"):
        r.check()


def test_recover_parameters_table_lists_every_parameter_entry():
    r, unknowns = _pantograph()
    text = str(r.table(r.rounded(3)))
    lines = text.splitlines()
    assert len(lines) == 2 + 10                          # header, rule, 10 non-constant entries
    assert max(map(len, lines)) <= 88
    assert "A[4,2]  $b_1 / m_2$" in text and " NO" not in text    # typeset in the book
    assert "$(- b_1 - b_2) / m_2$" in text                       # no \\left( in it
    assert "0.0588235" in text                           # one digit more than printed
    assert len(str(r.table(constants=True)).splitlines()) == 2 + 16 + 8


def test_recover_parameters_printed_digits_from_strings_and_floats():
    from ch6.symbolic import recover_parameters
    J, k = sp.symbols("J k", positive=True)
    A = sp.Matrix([[0, 1], [-k / J, 0]])
    B = sp.Matrix([0, 1 / J])
    r = recover_parameters([A, B], [[["0", "1"], ["-20,000", "0"]], ["0", "3.3333"]], [J, k])
    e = {x.name: x for x in r.entries(r.rounded(2))}
    assert e["A[2,1]"].half_unit == sp.Rational(1, 2)                  # "20,000": units
    assert e["B[2,1]"].half_unit == sp.Rational(1, 2) * sp.Rational(10) ** -4
    r2 = recover_parameters([A, B], [[[0, 1], [-2e4, 0]], [0.0, 3.3333]], [J, k])
    assert r2.solved == r.solved
    e2 = {x.name: x for x in r2.entries()}
    assert e2["A[2,1]"].half_unit == sp.Rational(1, 20)                # repr "-20000.0"


def test_recover_parameters_errors():
    from ch6.symbolic import recover_parameters
    m, k, b = sp.symbols("m k b", positive=True)
    A = sp.Matrix([[0, 1], [-k / m, -b / m]])
    with pytest.raises(ValueError, match="determine only 2 of the 3 unknowns"):
        recover_parameters(A, [["0", "1"], ["-100", "-2"]], [m, k, b])
    with pytest.raises(ValueError, match=r"symbols \['b'\] that are not unknowns"):
        recover_parameters(A, [["0", "1"], ["-100", "-2"]], [m, k])
    with pytest.raises(ValueError, match="shape"):
        recover_parameters(A, [["0", "1", "0"], ["-100", "-2", "0"]], [k, b])
    with pytest.raises(ValueError, match="cannot read the printed entry 'x1'"):
        recover_parameters(A, [["0", "1"], ["x1", "-2"]], [k, b])
    with pytest.raises(ValueError, match="unknowns must be"):
        recover_parameters(A, [["0", "1"], ["-100", "-2"]], [])
    r = recover_parameters(A.subs(m, 2), [["0", "1"], ["-100", "-2"]], [k, b])
    with pytest.raises(ValueError, match="no entry for"):
        r.entries({k: 200})
    with pytest.raises(ValueError, match="positive whole number"):
        r.rounded(0)


# --- bad input (issue 6, item 6) -------------------------------------------------------------

_t = sp.Symbol("t")
_x = sp.Function("x")(_t)


@pytest.mark.parametrize("bad", ["x'' = 0", 3.0, None, sp.Symbol("a") > 0],
                         ids=["str", "float", "None", "inequality"])
def test_state_model_rejects_a_non_equation(bad):
    with pytest.raises(TypeError, match="equation 0 is a .*not a sympy equation.*sp.Eq"):
        state_model([bad], [_x], _t)


def test_state_model_rejects_an_equation_sympy_already_evaluated():
    with pytest.raises(ValueError, match="equation 0 is True: sympy evaluated"):
        state_model([sp.Eq(_x, _x)], [_x], _t)
    with pytest.raises(ValueError, match="no coordinates in it"):
        state_model([sp.Integer(3)], [_x], _t)


def test_state_model_wants_a_list_of_equations():
    with pytest.raises(TypeError, match=r"equations must be a list.*wrap it in \[ \]"):
        state_model(sp.Eq(_x.diff(_t, 2), 0), [_x], _t)


def test_state_model_accepts_expressions_and_a_matrix():
    m = state_model([_x.diff(_t, 2) + _x], [_x], _t)
    assert list(m.f) == [sp.Symbol("x2", real=True), -sp.Symbol("x1", real=True)]
    m2 = state_model(sp.Matrix([_x.diff(_t, 2) + _x]), [_x], _t)
    assert list(m2.f) == list(m.f)


def test_subs_refuses_a_state_an_input_or_the_time():
    t = sp.Symbol("t")
    R, L = sp.symbols("R L", positive=True)
    e_in = sp.Symbol("e_in")
    i = sp.Function("i")(t)
    model = state_model([sp.Eq(L * i.diff(t), e_in - R * i)], [i], t, inputs=[e_in])
    assert model.subs({R: 2, L: 1}).f[0] == e_in - 2 * model.states[0]
    with pytest.raises(ValueError, match="e_in is an input of the model"):
        model.subs({R: 2, e_in: 5})
    with pytest.raises(ValueError, match="is a state of the model"):
        model.subs({model.states[0]: 0.0})
    with pytest.raises(ValueError, match="is the time"):
        model.subs({t: 0.0})


def test_fit_latex_splits_a_long_sum_at_its_terms_and_keeps_a_short_one_whole():
    from ch6.symbolic import _columns, fit_latex

    x = sp.Function("x")(t)
    short = sp.Eq(x, 3 * sp.sin(2 * t))
    assert fit_latex(short) == r"\begin{aligned}" + sp.latex(x) + " &= " \
        + sp.latex(3 * sp.sin(2 * t)) + r"\end{aligned}"
    terms = [sp.Rational(k + 1, 7 * k + 3) * sp.sin((k + 2) * t) * sp.exp(-k * t)
             for k in range(8)]
    long_rhs = sp.Add(*terms) - 5 * sp.cos(t)
    eq = sp.Eq(x, long_rhs)
    assert _columns(eq) > 60
    tex = fit_latex(eq, columns=60)
    lines = tex.removeprefix(r"\begin{aligned}").removesuffix(r"\end{aligned}").split(r" \\ ")
    assert len(lines) >= 3 and lines[0].startswith(sp.latex(x) + " &= ")
    assert all(line.startswith((r"&\quad + ", r"&\quad - ")) for line in lines[1:])
    # the same sum: every term on some line, each once, with its sign
    body = " ".join(line.split("&", 1)[1].replace(r"=", "").replace(r"\quad", "")
                    for line in lines)
    assert body.count(r"\sin") == 8 and body.count(r"\cos") == 1
    assert r"- 5 \cos" in body
    # a long left side (a sum = 0) ends with "= 0"
    zero = fit_latex(sp.Eq(long_rhs, 0), columns=40)
    assert zero.endswith(r"= 0\end{aligned}") and zero.count(r"\\") >= 2
    with pytest.raises(ValueError, match="at least one"):
        fit_latex()
    with pytest.raises(ValueError, match="columns"):
        fit_latex(eq, columns=3)


def test_display_fit_gives_a_math_object():
    from ch6.symbolic import display_fit

    shown = display_fit(sp.Eq(sp.Symbol("y"), t**2))
    assert r"\begin{aligned}y &= t^{2}\end{aligned}" in shown._repr_latex_()
