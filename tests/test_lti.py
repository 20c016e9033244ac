"""Tests of ch6.lti: realisations, right-hand sides, and lsim against closed forms."""

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ch6 import ODE4
from ch6.blocks import step
from ch6.lti import StateSpace, fit_sinusoid, lsim


def test_from_tf_first_order():
    G = StateSpace.from_tf([1.0], [0.5, 3.0])
    assert G.A.shape == (1, 1) and G.A[0, 0] == -6.0
    # DC gain C(-A)^-1 B + D = 1/3
    assert (G.C @ np.linalg.solve(-G.A, G.B) + G.D).item() == pytest.approx(1 / 3)


def test_from_tf_errors():
    with pytest.raises(ValueError, match="improper"):
        StateSpace.from_tf([1, 2, 3], [1, 2])
    with pytest.raises(ValueError, match="non-zero"):
        StateSpace.from_tf([1], [0, 1])
    with pytest.raises(ValueError, match="finite"):
        StateSpace.from_tf([np.nan], [1, 2])


def _tf_cases():
    rng = np.random.default_rng(6)
    cases = [([1.0], [0.5, 3.0]), ([1, 3, 3], [1, 2, 1]), ([2.0], [4.0]), ([0, 0, 1.0], [1, 2, 3]),
             ([0.0, 2.0], [1.0, 3.0]), ([1.0, 0.0], [2, 5, 200.0])]
    for _ in range(200):
        k = int(rng.integers(1, 6))
        m = int(rng.integers(1, k + 1))
        cases.append((rng.normal(size=m) * 10.0 ** rng.integers(-3, 4),
                      rng.normal(size=k) * 10.0 ** rng.integers(-3, 4)))
    return cases


def test_from_tf_is_scipys_tf2ss_bit_for_bit():
    # from_tf writes out scipy.signal.tf2ss's controller canonical form (so that a page
    # need not import scipy.signal): the same matrices, bit for bit, shapes included.
    from scipy import signal
    for num, den in _tf_cases():
        G = StateSpace.from_tf(num, den)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", signal.BadCoefficients)
            ref = StateSpace(*signal.tf2ss(num, den))
        for k in "ABCD":
            a, b = getattr(G, k), getattr(ref, k)
            assert a.shape == b.shape and np.array_equal(a, b), (num, den, k, a, b)


def test_from_tf_keeps_a_tiny_leading_numerator_coefficient():
    # scipy's tf2ss drops it (with a warning); MATLAB's tf, and ch6, keep what is given
    G = StateSpace.from_tf([1e-15, 1.0], [1.0, 1.0])
    assert G.D[0, 0] == 1e-15 and G.C[0, 0] == 1.0 - 1e-15


def test_state_space_shape_errors_and_D_shorthand():
    with pytest.raises(ValueError, match="square"):
        StateSpace([[1, 2]], [[1]], [[1, 0]], 0)
    with pytest.raises(ValueError, match="rows"):
        StateSpace(np.eye(2), [[1], [2], [3]], [[1, 0]], 0)
    S = StateSpace([[0, 1], [-34, -2]], [[0], [2.5]], [[1, 0], [0, 1]], 0)
    assert S.D.shape == (2, 1)


def test_step_response_matches_closed_form():
    # 1/(s + 2): y = (1 - exp(-2 t))/2 for a unit step
    t = np.linspace(0, 3, 301)
    y, tt, x = lsim(([1.0], [1.0, 2.0]), np.ones_like(t), t, hold="zoh")
    np.testing.assert_allclose(y, (1 - np.exp(-2 * t)) / 2, atol=1e-12)
    assert x.shape == (301, 1)


def test_ramp_needs_foh_zoh_lags_half_a_sample():
    # 1/s integrates: ramp u = t gives y = t^2/2 exactly with FOH;
    # ZOH holds each sample, so y lags by the area of the staircase, dt*t/2.
    dt = 0.01
    t = np.arange(0, 1 + dt / 2, dt)
    y_foh, _, _ = lsim(([1.0], [1.0, 0.0]), t, t, hold="foh")
    y_zoh, _, _ = lsim(([1.0], [1.0, 0.0]), t, t, hold="zoh")
    np.testing.assert_allclose(y_foh, t**2 / 2, atol=1e-12)
    np.testing.assert_allclose(y_zoh, t**2 / 2 - dt * t / 2, atol=1e-12)


def test_zoh_holds_a_pulse_one_sample_longer():
    # MATLAB's Fa(1:51)=8 on t = 0:0.001:... is 8 N on [0, 0.051) under ZOH.
    t = np.arange(0, 0.2 + 5e-4, 0.001)
    u = np.zeros_like(t)
    u[:51] = 8.0
    y, _, _ = lsim(([1.0], [1.0, 0.0]), u, t, hold="zoh")  # integrator: y = 8 * held time
    assert y[-1] == pytest.approx(8 * 0.051, abs=1e-12)


def test_state_space_initial_state_free_response():
    A = [[0, 1], [-34, -2]]
    t = np.linspace(0, 2, 2001)
    y, _, x = lsim((A, [[0], [2.5]], [[1, 0]], 0), np.zeros_like(t), t, x0=[2.0, -1.5], hold="zoh")
    wd = np.sqrt(33.0)
    exact = np.exp(-t) * (2 * np.cos(wd * t) + (-1.5 + 2) / wd * np.sin(wd * t))
    np.testing.assert_allclose(y, exact, atol=1e-10)


def test_rhs_agrees_with_lsim():
    S = StateSpace.from_tf([1.0], [2.0, 5.0, 200.0])

    def u(t):
        return step(t, 0.0, 0.0, 8.0)
    sol = solve_ivp(S.rhs(u), (0, 1), np.zeros(2), method=ODE4, dt=1e-3)
    y_ode = S.output(sol.y, u(sol.t))[0]
    y_ls, _, _ = lsim(S, u(sol.t), sol.t, hold="zoh")
    np.testing.assert_allclose(y_ode, y_ls, atol=1e-12)


def test_multi_input_rhs():
    S = StateSpace([[-1.0]], [[1.0, 2.0]], [[1.0]], [[0.0, 0.0]])
    f = S.rhs(lambda t: np.array([1.0, 1.0]))
    np.testing.assert_allclose(f(0.0, np.array([0.0])), [3.0])
    np.testing.assert_allclose(S.rhs()(0.0, np.array([2.0])), [-2.0])


def test_lsim_errors():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="hold"):
        lsim(([1], [1, 1]), t, t, hold="linear")
    with pytest.raises(ValueError, match="evenly"):
        lsim(([1], [1, 1]), t, t**2, hold="zoh")
    with pytest.raises(ValueError, match="samples"):
        lsim(([1], [1, 1]), t[:5], t, hold="zoh")
    with pytest.raises(TypeError):
        lsim("G", t, t, hold="zoh")


def test_fit_sinusoid_recovers_the_frequency_response():
    # steady response of 1/(s + 2) to sin(3t): |G| = 1/sqrt(13), arg G = -atan(3/2)
    t = np.linspace(0, 10, 10001)
    u = np.sin(3 * t)
    y, _, _ = lsim(([1.0], [1.0, 2.0]), u, t, hold="foh")
    A, phi = fit_sinusoid(t[t > 5], y[t > 5], 3.0)
    assert A == pytest.approx(1 / np.sqrt(13), rel=1e-5)
    assert phi == pytest.approx(-np.arctan(1.5), abs=1e-5)
    with pytest.raises(ValueError, match="same length"):
        fit_sinusoid(t, y[:-1], 3.0)


# --- bad input (issue 6, item 6) -------------------------------------------------------------

T = np.linspace(0.0, 1.0, 11)


def test_lsim_scalar_u_is_an_error_that_says_what_to_do():
    with pytest.raises(ValueError, match=r"u is a single number .*np\.full\(t\.size, 2\.0\)"):
        lsim(([1.0], [1.0, 1.0]), 2.0, T, hold="zoh")


@pytest.mark.parametrize("u, match", [
    (np.r_[np.ones(10), np.nan], "u holds NaN or infinite"),
    (np.ones(5), "u has 5 samples but t has 11"),
    (["a"] * 11, "u must be input samples"),
])
def test_lsim_bad_u(u, match):
    with pytest.raises((ValueError, TypeError), match=match):
        lsim(([1.0], [1.0, 1.0]), u, T, hold="zoh")


def test_lsim_bad_t_and_x0():
    with pytest.raises(ValueError, match="t holds NaN"):
        lsim(([1.0], [1.0, 1.0]), np.ones(3), np.array([0.0, np.nan, 1.0]), hold="zoh")
    with pytest.raises(ValueError, match="x0 must be finite"):
        lsim(([1.0], [1.0, 1.0]), np.ones(11), T, x0=[np.nan], hold="zoh")


def test_lsim_unstable_system_is_simulated_while_finite():
    # documented: an unstable system grows, as in MATLAB: y = e^t - 1 for a unit step
    y, _, _ = lsim(([1.0], [1.0, -1.0]), np.ones(11), T, hold="zoh")
    assert abs(y[-1] - (np.e - 1.0)) < 1e-9


def test_lsim_unstable_system_that_overflows_names_the_poles():
    t = np.linspace(0.0, 10.0, 101)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning may escape
        with pytest.raises(ValueError, match=r"overflowed.*unstable poles: 100\+0j"):
            lsim(([1.0], [1.0, -100.0]), np.ones(101), t, hold="zoh")


def test_lsim_hold_is_required_and_named():
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(TypeError, match='hold="zoh".*hold="foh"'):
        lsim(([1.0], [1.0, 1.0]), np.ones(t.size), t)
    with pytest.raises(ValueError, match="hold must be"):
        lsim(([1.0], [1.0, 1.0]), np.ones(t.size), t, hold="linear")


def _lsim_cases():
    rng = np.random.default_rng(11)
    for trial in range(60):
        ns, ni, no = (int(rng.integers(1, k)) for k in (5, 3, 3))
        A = rng.normal(size=(ns, ns)) - 2 * np.eye(ns)
        B, C = rng.normal(size=(ns, ni)), rng.normal(size=(no, ns))
        D = rng.normal(size=(no, ni)) * (trial % 2)
        n = int(rng.integers(2, 200))
        t = (0.3 if trial % 7 == 3 else 0.0) + [1e-3, 0.01, np.pi / 1000][trial % 3] * np.arange(n)
        u = rng.normal(size=(n, ni)) if trial % 4 else np.zeros((n, ni))   # some zero inputs
        if ni == 1 and trial % 3 == 0:
            u = u[:, 0]
        x0 = None if trial % 5 == 0 else rng.normal(size=ns)
        yield StateSpace(A, B, C, D), u, t, x0


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_lsim_is_scipys_lsim_bit_for_bit(hold):
    # lsim writes out scipy.signal.lsim's discretisation (a page calling it need not
    # import scipy.signal): the same outputs, states and times, bit for bit, for MIMO
    # systems, zero inputs (scipy's own branch), a start after 0 and a transfer function
    from scipy import signal
    cases = list(_lsim_cases())
    t = np.linspace(0, 2, 401)
    cases.append((([2.0, 1.0], [1.0, 0.4, 9.0]), (t < 0.5).astype(float), t, None))
    for sys, u, t, x0 in cases:
        y, tt, x = lsim(sys, u, t, x0, hold=hold)
        ref = sys.to_scipy() if isinstance(sys, StateSpace) else signal.TransferFunction(*sys)
        ty, yy, xx = signal.lsim(ref, u, t, X0=x0, interp=(hold == "foh"))
        xx = np.asarray(xx)
        assert np.array_equal(tt, ty) and np.array_equal(y, yy), (sys, hold)
        assert np.array_equal(x, xx[:, None] if xx.ndim == 1 else xx), (sys, hold)
    # a scipy LTI object is accepted as it is
    y, _, _ = lsim(signal.TransferFunction([1.0], [0.5, 3.0]), np.ones(t.size), t, hold=hold)
    assert np.array_equal(y, lsim(([1.0], [0.5, 3.0]), np.ones(t.size), t, hold=hold)[0])


def test_lsim_needs_no_scipy_signal():
    import subprocess
    import sys
    code = ("import sys, numpy as np\nfrom ch6.lti import lsim\nt = np.linspace(0, 1, 11)\n"
            "lsim(([1.0], [1.0, 2.0]), np.ones(11), t, hold='foh')\n"
            "print('scipy.signal' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"


def test_lsim_input_columns_and_start_time_errors():
    t = np.linspace(0, 1, 11)
    two = StateSpace(-np.eye(2), np.eye(2), np.eye(2), 0)
    with pytest.raises(ValueError, match=r"2 input\(s\)"):
        lsim(two, np.ones(11), t, hold="zoh")
    with pytest.raises(ValueError, match="starts at -1 < 0"):
        lsim(([1.0], [1.0, 2.0]), np.ones(11), t - 1.0, hold="zoh")
