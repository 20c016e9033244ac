"""Tests of ch6.solvers.implicit: ODE1BE and ODE14X (issue 17)."""

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from solver_models import oscillator, oscillator_exact

from ch6 import ODE1BE, ODE4, ODE14X
from ch6.blocks import pulse

IMPLICIT = [(ODE1BE, {}), (ODE1BE, {"newton_iterations": 1})] + [
    (ODE14X, {"extrapolation_order": p}) for p in (1, 2, 3, 4)] + [
    (ODE14X, {"newton_iterations": None})]
IMPLICIT_IDS = ["ODE1BE", "ODE1BE-1iter", "ODE14X-1", "ODE14X-2", "ODE14X-3", "ODE14X-4",
                "ODE14X-4-converged"]


def _order_of(method, kw):
    return kw.get("extrapolation_order", 4) if method is ODE14X else 1


@pytest.mark.parametrize("method, kw", IMPLICIT, ids=IMPLICIT_IDS)
def test_implicit_order_of_accuracy(method, kw):
    """ODE1BE is of order 1, ODE14X of its extrapolation order, on a smooth problem."""
    dts = [0.05, 0.025, 0.0125, 0.00625]
    errs = []
    for dt in dts:
        sol = solve_ivp(oscillator, (0.0, 2.0), [1.0, 0.0], method=method, dt=dt, **kw)
        errs.append(np.max(np.abs(sol.y[0] - oscillator_exact(sol.t))))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert abs(slope - _order_of(method, kw)) < 0.15, (slope, errs)


def _R_extrapolated(z, p):
    """Independent formula: Richardson weights of the harmonic sequence on (1 - z/j)^-j."""
    total = 0.0
    for j in range(1, p + 1):
        c = math.prod(j / (j - i) for i in range(1, p + 1) if i != j)
        total = total + c * (1 - z / j) ** (-j)
    return total


def _one_step(method, z, **kw):
    """One step (h = 1) on y' = z y, y = u + iv as a real pair: R(z)."""
    a, b = z.real, z.imag
    J = np.array([[a, -b], [b, a]])
    sol = solve_ivp(lambda t, y: J @ y, (0.0, 1.0), [1.0, 0.0], method=method, dt=1.0,
                    **kw)
    assert sol.success, sol.message
    return complex(sol.y[0, -1], sol.y[1, -1])


Z_POINTS = [-0.5 + 0.0j, -1.0 + 2.0j, 0.3j, -3.0 + 1.0j, -1e6 + 0.0j, 1e3j, -50 + 400j]


@pytest.mark.parametrize("jac", ["fd", "exact"])
def test_ode1be_stability_function(jac):
    for z in Z_POINTS:
        kw = {} if jac == "fd" else {"jac": np.array([[z.real, -z.imag], [z.imag, z.real]])}
        R = _one_step(ODE1BE, z, **kw)
        assert abs(R - 1 / (1 - z)) <= 1e-9 * abs(1 / (1 - z)), (z, R)
    # stable on the whole left half-plane: large negative and large imaginary h*lambda
    for z in (-1e6 + 0j, 1e3j, 1e6j, -1e-3 + 50j, -1e4 + 1e4j):
        assert abs(_one_step(ODE1BE, z)) < 1.0, z


@pytest.mark.parametrize("p", [1, 2, 3, 4])
def test_ode14x_stability_function(p):
    for z in Z_POINTS:
        R = _one_step(ODE14X, z, extrapolation_order=p)
        ref = _R_extrapolated(z, p)
        assert abs(R - ref) <= 1e-9 * max(abs(ref), 1e-12), (z, R, ref)
    assert abs(_one_step(ODE14X, -1e6 + 0j, extrapolation_order=p)) < 1e-5   # R(-inf) = 0
    assert abs(_one_step(ODE14X, 1e3j, extrapolation_order=p)) < 1.0
    y = np.linspace(0.0, 20.0, 4001)
    top = np.max(np.abs(_R_extrapolated(1j * y, p)))
    if p <= 2:      # A-stable: |R| <= 1 on the imaginary axis (and so on the left half)
        assert top <= 1.0 + 1e-12
    else:           # not A-stable: a sliver of instability along the imaginary axis
        assert 1.0 < top < 1.01
    if p == 4:
        assert abs(_one_step(ODE14X, 1.2165j)) > 1.004   # the docstring's 1.005


def _stiff(t, y):
    return -1000.0 * (y - np.cos(t))


def _stiff_exact(t):
    lam = 1000.0
    yp = (lam**2 * np.cos(t) + lam * np.sin(t)) / (lam**2 + 1)
    return yp + (1.0 - lam**2 / (lam**2 + 1)) * np.exp(-lam * t)


def test_stiff_problem_where_ode4_blows_up():
    """y' = -1000 (y - cos t) at h = 0.01: h*lambda = -10, outside ODE4's region."""
    with np.errstate(over="ignore", invalid="ignore"):
        rk4 = solve_ivp(_stiff, (0.0, 10.0), [1.0], method=ODE4, dt=0.01)
    assert not rk4.success and "without bound" in rk4.message
    h, z = 0.01, -10.0
    # backward Euler on the smooth solution y ~ cos t: its local error h^2 y''/2 is
    # divided by (1 - z) and summed over the geometric decay 1/(1 - R), R = 1/(1 - z):
    # |error| ~ h^2 max|y''| / (2 |z|) = 5e-6
    be = solve_ivp(_stiff, (0.0, 10.0), [1.0], method=ODE1BE, dt=h)
    err_be = np.max(np.abs(be.y[0] - _stiff_exact(be.t)))
    assert be.success and 0.5 * h**2 / (2 * abs(z)) < err_be < 2 * h**2 / (2 * abs(z))
    x = solve_ivp(_stiff, (0.0, 10.0), [1.0], method=ODE14X, dt=h)
    err_x = np.max(np.abs(x.y[0] - _stiff_exact(x.t)))
    assert x.success and err_x < 1e-7 and err_x < err_be / 100


@pytest.mark.parametrize("p", [1, 2, 3, 4])
def test_ode14x_calls_per_step(p):
    n_steps, n = 100, 2
    sol = solve_ivp(oscillator, (0, 1.0), [1.0, 0.0], method=ODE14X, dt=0.01,
                    extrapolation_order=p)
    assert sol.t.size == n_steps + 1
    assert sol.nfev == 1 + n_steps * (n + p * (p + 1) // 2 + 1)
    assert sol.njev == n_steps and sol.nlu == p * n_steps
    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    sol = solve_ivp(oscillator, (0, 1.0), [1.0, 0.0], method=ODE14X, dt=0.01,
                    extrapolation_order=p, jac=A)
    assert sol.nfev == 1 + n_steps * (p * (p + 1) // 2 + 1)


@pytest.mark.parametrize("method, kw", IMPLICIT, ids=IMPLICIT_IDS)
def test_implicit_grid_edges_and_t_eval(method, kw):
    A, width, dt = 5.0, 0.02, 1e-4
    sol = solve_ivp(lambda t, y: np.array([pulse(t, A, 0.01, width)]), (0, 0.05), [0.0],
                    method=method, dt=dt, **kw)
    assert sol.t[200] == 0.02 and sol.t[-1] == 0.05
    assert abs(sol.y[0, -1] - A * width) < 1e-13
    full = solve_ivp(oscillator, (0, 1.0), [1.0, 0.0], method=method, dt=0.01, **kw)
    sub = solve_ivp(oscillator, (0, 1.0), [1.0, 0.0], method=method, dt=0.01,
                    t_eval=full.t[::5], **kw)
    np.testing.assert_array_equal(sub.y, full.y[:, ::5])
    short = solve_ivp(lambda t, y: -y, (0.0, 1.05), [1.0], method=method, dt=0.1, **kw)
    assert short.t[-1] == 1.05 and short.t.size == 12
    back = solve_ivp(lambda t, y: -y, (1.0, 0.0), [math.exp(-1.0)], method=method, dt=0.01,
                     **kw)
    assert back.t[-1] == 0.0 and abs(back.y[0, -1] - 1.0) < 0.01


def test_implicit_jac_callable_with_args_and_exact_jacobian_from_sympy():
    import sympy as sp
    from ch6.symbolic import StateModel

    t, x, v, F = sp.symbols("t x v F", real=True)
    # a stiff nonlinear spring-damper: x' = v, v' = F - 400 v - 1e4 x - 1e6 x^3
    model = StateModel(t, [x, v], [F], sp.Matrix([v, F - 400 * v - 1e4 * x - 1e6 * x**3]))
    u = lambda tt: 1.0 + 0.0 * tt                      # noqa: E731
    rhs, jac = model.rhs(u), model.jacobian(u)
    y = np.array([0.01, -0.2])
    np.testing.assert_allclose(jac(0.3, y), [[0, 1], [-1e4 - 3e6 * y[0] ** 2, -400]])
    exact = solve_ivp(rhs, (0, 0.5), [0.0, 0.0], method=ODE14X, dt=0.01, jac=jac)
    fd = solve_ivp(rhs, (0, 0.5), [0.0, 0.0], method=ODE14X, dt=0.01)
    assert exact.success and fd.success and exact.nfev < fd.nfev
    np.testing.assert_allclose(exact.y, fd.y, rtol=0, atol=1e-9)
    # solve_ivp passes args= to a callable jac as well
    sol = solve_ivp(lambda tt, yy, k: -k * yy, (0, 1), [1.0], method=ODE1BE, dt=0.01,
                    args=(50.0,), jac=lambda tt, yy, k: np.array([[-k]]))
    assert sol.success and sol.njev == 100


def test_sympy_jacobian_of_a_sign_block_and_a_square_root():
    import sympy as sp
    from ch6.symbolic import StateModel

    t, d = sp.symbols("t D", real=True)
    model = StateModel(t, [d], [], sp.Matrix([-sp.sign(d) * sp.sqrt(sp.Abs(d))]))
    jac = model.jacobian()
    assert np.isclose(jac(0.0, np.array([4.0]))[0, 0], -0.25)
    assert not np.isfinite(jac(0.0, np.array([0.0]))).all()     # the slope is infinite
    with np.errstate(divide="ignore", invalid="ignore"):
        sol = solve_ivp(model.rhs(), (0, 1), [0.0], method=ODE1BE, dt=0.1, jac=jac)
    assert not sol.success and "Jacobian df/dy is not finite" in sol.message
    assert "step 1 ending at t = 0.1" in sol.message


def test_singular_iteration_matrix_is_a_clear_failure():
    # y' = 10 y with h = 0.1: h*lambda = 1, the pole of R(z) = 1/(1 - z)
    for method in (ODE1BE, ODE14X):
        sol = solve_ivp(lambda t, y: 10.0 * y, (0, 1), [1.0], method=method, dt=0.1)
        assert not sol.success and sol.status == -1
        assert "singular" in sol.message and "step 1 ending at t = 0.1" in sol.message
        assert np.all(np.isfinite(sol.y))


def test_newton_that_does_not_converge_is_a_clear_failure():
    # y' = -100 sgn(y), h = 0.1, y = 1: y1 = 1 - 10 sgn(y1) has no solution
    sol = solve_ivp(lambda t, y: -100.0 * np.sign(y), (0, 1), [1.0], method=ODE1BE, dt=0.1)
    assert not sol.success and "did not converge" in sol.message
    assert "step 1 ending at t = 0.1" in sol.message and np.all(np.isfinite(sol.y))
    # with a fixed number of iterations (Simulink's way) nothing is checked: the result
    # is the last iterate, whatever it is
    fixed = solve_ivp(lambda t, y: -100.0 * np.sign(y), (0, 1), [1.0], method=ODE1BE,
                      dt=0.1, newton_iterations=3)
    assert fixed.success


@pytest.mark.parametrize("bad", [0, 5, 2.5, True, "4", None])
def test_bad_extrapolation_order(bad):
    with pytest.raises(ValueError, match="extrapolation_order must be 1, 2, 3 or 4"):
        solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=ODE14X, dt=0.1,
                  extrapolation_order=bad)


@pytest.mark.parametrize("method", [ODE1BE, ODE14X])
@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "two"])
def test_bad_newton_iterations(method, bad):
    with pytest.raises(ValueError, match="newton_iterations must be a whole number"):
        solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=method, dt=0.1,
                  newton_iterations=bad)


@pytest.mark.parametrize("method", [ODE1BE, ODE14X])
def test_bad_jacobians(method):
    f = lambda t, y: -y                                   # noqa: E731
    with pytest.raises(ValueError, match=r"2 x 2 matrix df/dy .* got shape \(3, 3\)"):
        solve_ivp(f, (0, 1), [1.0, 2.0], method=method, dt=0.1, jac=np.eye(3))
    with pytest.raises(ValueError, match=r"got shape \(2,\)"):
        solve_ivp(f, (0, 1), [1.0, 2.0], method=method, dt=0.1,
                  jac=lambda t, y: np.ones(2))
    with pytest.raises(TypeError, match="returned None"):
        solve_ivp(f, (0, 1), [1.0, 2.0], method=method, dt=0.1, jac=lambda t, y: None)
    with pytest.raises(TypeError, match="jac must be a callable"):
        solve_ivp(f, (0, 1), [1.0, 2.0], method=method, dt=0.1, jac="2-point")
    sol = solve_ivp(f, (0, 1), [1.0, 2.0], method=method, dt=0.1,
                    jac=lambda t, y: np.full((2, 2), np.inf))
    assert not sol.success and "not finite" in sol.message


def test_implicit_solvers_share_the_explicit_checks():
    with pytest.raises(ValueError, match="fixed-step solver: pass the step as dt"):
        solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=ODE14X)
    with pytest.raises(ValueError, match="initial state y0 must be finite"):
        solve_ivp(lambda t, y: -y, (0, 1), [float("nan")], method=ODE1BE, dt=0.1)
    with pytest.raises(TypeError, match="unexpected option.*extrapolation_order"):
        solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=ODE1BE, dt=0.1,
                  extrapolation_order=2)
    with pytest.raises(TypeError, match="returned None at t = 0"):
        solve_ivp(lambda t, y: None, (0, 1), [1.0], method=ODE14X, dt=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sol = solve_ivp(lambda t, y: 5.0 * y, (0, 100), [1.0], method=ODE14X, dt=0.1)
    assert not sol.success and "without bound" in sol.message   # y' = 5 y grows


def test_implicit_solvers_can_damp_a_growing_mode():
    """The other side of A-stability: far in the right half-plane R(z) is small too, so
    y' = 1000 y (growing) at h = 0.1 comes out decaying, with success True."""
    for method in (ODE1BE, ODE14X):
        sol = solve_ivp(lambda t, y: 1e3 * y, (0, 1), [1.0], method=method, dt=0.1)
        assert sol.success and abs(sol.y[0, -1]) < 1e-10
    sol = solve_ivp(lambda t, y: 1e3 * y, (0, 0.2), [1.0], method=ODE1BE, dt=0.1)
    np.testing.assert_allclose(sol.y[0], [1.0, -1 / 99, 1 / 99**2], rtol=1e-9)


# --- a state that starts at zero (issue 27) -------------------------------------------

def _forced_stiff(t, y):
    return -1000.0 * (y - np.cos(t))


def _forced_stiff_exact(t):
    return ((1e6 * np.cos(t) + 1e3 * np.sin(t)) / (1e6 + 1)
            - 1e6 / (1e6 + 1) * np.exp(-1000.0 * t))


ZERO_START_MODES = [(ODE1BE, {"newton_iterations": k}) for k in (None, 1, 3)] + [
    (ODE14X, {"extrapolation_order": p, "newton_iterations": k})
    for p in (1, 2, 3, 4) for k in (None, 1, 2)]


@pytest.mark.parametrize("method, kw", ZERO_START_MODES,
                         ids=[f"{m.__name__}-{kw}" for m, kw in ZERO_START_MODES])
def test_a_state_that_starts_at_zero_converges_in_every_newton_mode(method, kw):
    """The textbook stiff test from y(0) = 0: the typical size of the state is 0 in the
    first step, so only the tolerance's absolute part (from h |f|) lets Newton stop."""
    sol = solve_ivp(_forced_stiff, (0.0, 1.0), [0.0], method=method, dt=0.01, **kw)
    assert sol.success, sol.message
    assert np.isfinite(sol.y).all()
    # the model is linear: every Newton mode gives the linearly implicit result
    one = solve_ivp(_forced_stiff, (0.0, 1.0), [0.0], method=method, dt=0.01,
                    **dict(kw, newton_iterations=1))
    np.testing.assert_allclose(sol.y, one.y, rtol=1e-9, atol=1e-12)
    late = sol.t >= 0.1                        # after the transient (h * 1000 = 10)
    assert np.max(np.abs(sol.y[0, late] - _forced_stiff_exact(sol.t[late]))) < 1e-4


@pytest.mark.parametrize("method", [ODE1BE, ODE14X])
def test_a_zero_state_beside_a_large_one_converges(method):
    """Mixed scales: 1e6 beside an exact zero that is driven away from zero."""
    def f(t, y):
        return np.array([-1000.0 * (y[0] - np.cos(t)), -0.5 * y[1]])
    sol = solve_ivp(f, (0.0, 0.2), [0.0, 1e6], method=method, dt=0.01,
                    newton_iterations=None)
    assert sol.success, sol.message
    np.testing.assert_allclose(sol.y[1, -1], 1e6 * np.exp(-0.1), rtol=1e-2)


def test_a_state_that_stays_at_zero_converges_at_once():
    sol = solve_ivp(lambda t, y: -1000.0 * y, (0.0, 0.1), [0.0, 0.0], method=ODE1BE, dt=0.01)
    assert sol.success and not sol.y.any()
    assert sol.nfev == 1 + 10 * (2 + 1 + 1)     # Jacobian (2), one Newton call, the slope
