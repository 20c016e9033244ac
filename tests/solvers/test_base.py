"""Tests of ch6.solvers.base: the fixed-step contract (grid, options, bad input, failures)."""

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from solver_models import ALL

from ch6 import ODE1, ODE4, LeftLimit
from ch6.blocks import pulse, step

def test_grid_has_no_accumulated_round_off():
    sol = solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0], method=ODE4, dt=1e-4)
    k = np.arange(10001)
    np.testing.assert_array_equal(sol.t, k / 10000)       # the correctly rounded grid
    assert sol.t[200] == 0.02 and sol.t[-1] == 1.0
    # a grid that is not a short rational still avoids accumulation
    dt = math.pi / 1000
    sol = solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0], method=ODE4, dt=dt)
    np.testing.assert_allclose(sol.t[:-1], np.arange(sol.t.size - 1) * dt, rtol=0, atol=1e-15)


def test_last_step_is_shortened_to_end_at_t_bound():
    sol = solve_ivp(lambda t, y: np.ones(1), (0.0, 1.05), [0.0], method=ODE4, dt=0.1)
    assert sol.t[-1] == 1.05
    assert np.isclose(sol.t[-1] - sol.t[-2], 0.05)
    assert sol.t.size == 12
    assert np.isclose(sol.y[0, -1], 1.05)


def test_exact_rejects_a_span_that_is_not_whole_steps():
    with pytest.raises(ValueError, match="not a whole number"):
        solve_ivp(lambda t, y: -y, (0.0, 1.05), [1.0], method=ODE4, dt=0.1, exact=True)
    sol = solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0], method=ODE4, dt=0.1, exact=True)
    assert sol.t.size == 11


def test_backward_integration():
    sol = solve_ivp(lambda t, y: -y, (1.0, 0.0), [math.exp(-1.0)], method=ODE4, dt=0.01)
    assert sol.t[-1] == 0.0
    assert abs(sol.y[0, -1] - 1.0) < 1e-9


def test_events_terminal():
    # free fall from 10 m: hits the ground at sqrt(2*10/9.81)
    def ground(t, y):
        return y[0]
    ground.terminal = True
    sol = solve_ivp(lambda t, y: np.array([y[1], -9.81]), (0, 5), [10.0, 0.0], method=ODE4, dt=0.01,
                    events=ground)
    assert sol.status == 1
    assert abs(sol.t_events[0][0] - math.sqrt(20 / 9.81)) < 1e-9
    assert abs(sol.t[-1] - sol.t_events[0][0]) < 1e-12


def test_args_and_scalar_state():
    sol = solve_ivp(lambda t, y, a: -a * y, (0, 1), [1.0], method=ODE4, dt=0.01, args=(2.0,))
    assert abs(sol.y[0, -1] - math.exp(-2.0)) < 1e-8
    sol = solve_ivp(lambda t, y: -y, (0, 1), np.array([1.0]), method=ODE4, dt=0.01)
    assert sol.y.shape == (1, 101)


def test_fun_returning_a_list_works():
    sol = solve_ivp(lambda t, y: [y[1], -y[0]], (0, math.pi), [0.0, 1.0], method=ODE4, dt=0.001)
    assert abs(sol.y[0, -1]) < 1e-10


def test_adaptive_options_are_ignored_silently():
    sol = solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=ODE4, dt=0.1, rtol=1e-3, atol=1e-6,
                    max_step=0.5)
    assert sol.success and sol.t.size == 11


def test_unknown_option_is_an_error():
    with pytest.raises(TypeError, match="unexpected option"):
        solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=ODE4, dt=0.1, step=0.1)


@pytest.mark.parametrize("bad", [None, 0.0, -1e-3, float("nan"), float("inf"), "fast"])
def test_bad_dt(bad):
    kwargs = {} if bad is None else {"dt": bad}
    with pytest.raises(ValueError, match="dt"):
        solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=ODE4, **kwargs)


@pytest.mark.parametrize("method", ALL)
def test_instability_ends_the_run_with_a_clear_message(method):
    # y' = -1000 y: RK4 is stable only for dt < 2.785e-3; dt = 0.01 blows up.
    with np.errstate(over="ignore", invalid="ignore"):
        sol = solve_ivp(lambda t, y: -1000.0 * y, (0, 50), [1.0], method=method, dt=0.01)
    assert not sol.success
    assert sol.status == -1
    assert "without bound" in sol.message and "stability limit" in sol.message
    assert "dt = 0.01" in sol.message
    assert np.all(np.isfinite(sol.y))  # no NaN reaches the output
    assert sol.t[-1] < 50


def test_rhs_producing_nan_is_reported():
    with np.errstate(invalid="ignore"):
        sol = solve_ivp(lambda t, y: np.sqrt(y - 1.0), (0, 1), [0.5], method=ODE4, dt=0.1)
    assert not sol.success and "non-finite" in sol.message


def test_pulse_edges_on_the_grid_are_integrated_exactly():
    """x' = pulse(t): the exact answer is A*width; RK4 must hit it to round-off.

    Without the left-limit rule the k4 stage of the step ending at the rising edge (and
    the step ending at the falling edge) would see the wrong side, an error of A*dt/6.
    """
    A, width, dt = 5.0, 0.02, 1e-4
    sol = solve_ivp(lambda t, y: np.array([pulse(t, A, 0.01, width)]), (0, 0.05), [0.0],
                    method=ODE4, dt=dt)
    assert abs(sol.y[0, -1] - A * width) < 1e-13
    # the same with edges 1 ulp off the grid still works (tolerance in the blocks)
    sol = solve_ivp(lambda t, y: np.array([step(t, 0.3, 0.0, 1.0)]), (0, 1.0), [0.0],
                    method=ODE4, dt=0.1)
    assert abs(sol.y[0, -1] - 0.7) < 1e-13


def test_left_limit_is_a_float():
    t = LeftLimit(0.5)
    assert t == 0.5 and isinstance(t, float) and type(t + 1.0) is float
    assert repr(t) == "LeftLimit(0.5)"


def test_zero_length_span():
    sol = solve_ivp(lambda t, y: -y, (1.0, 1.0), [2.0], method=ODE4, dt=0.1)
    assert sol.success and sol.y[0, -1] == 2.0


def test_vectorized_fun():
    def f(t, y):  # y has shape (n, k) when vectorized
        return -y
    sol = solve_ivp(f, (0, 1), [1.0, 2.0], method=ODE4, dt=0.01, vectorized=True)
    np.testing.assert_allclose(sol.y[:, -1], np.array([1.0, 2.0]) * math.exp(-1.0), rtol=1e-9)
    assert sol.nfev == 401


# --- growth without bound, bad right-hand sides, bad t_span (issue 6, item 5) ----------

@pytest.mark.parametrize("method", ALL)
def test_growth_without_bound_stops_well_before_overflow(method):
    # y' = -100 y at dt = 0.1: |R(h lambda)| = 291 per RK4 step; before, ODE4 reported
    # success with y = 2.45e246 (its finiteness check y.dot(y) overflowed silently).
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # no overflow warning may be raised
        sol = solve_ivp(lambda t, y: -100.0 * y, (0, 100), [1.0], method=method, dt=0.1)
    if method is ODE1:  # |1 - 10| = 9 per step: 9**k passes 1e100 at step 105
        assert sol.t[-1] < 11
    assert not sol.success and sol.status == -1
    assert "grew without bound" in sol.message and "stability limit" in sol.message
    assert np.abs(sol.y).max() <= 1e100 and np.all(np.isfinite(sol.y))


@pytest.mark.parametrize("method", ALL)
def test_violent_growth_gives_the_stability_message_not_a_warning(method):
    # a growth factor of ~1e80 per step: no step may overflow unnoticed
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sol = solve_ivp(lambda t, y: -1e20 * y, (0, 10), [1.0], method=method, dt=1.0)
    assert not sol.success and "stability limit" in sol.message


def test_nan_state_still_reported_as_non_finite():
    with np.errstate(invalid="ignore"):
        sol = solve_ivp(lambda t, y: np.sqrt(y - 1.0), (0, 1), [0.5], method=ODE4, dt=0.1)
    assert not sol.success and "non-finite" in sol.message


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("rhs, n_values", [
    (lambda t, y: np.array([1.0]), 1),                     # 1 value for 2 states
    (lambda t, y: [1.0, 2.0, 3.0], 3),                     # 3 values for 2 states
    (lambda t, y: 0.5, 1),                                 # a scalar for 2 states
])
def test_rhs_with_the_wrong_number_of_values(method, rhs, n_values):
    with pytest.raises(ValueError, match=f"returned {n_values} value.s. for a state of 2"):
        solve_ivp(rhs, (0, 1), [1.0, 2.0], method=method, dt=0.1)


def test_rhs_returning_a_column_is_rejected_with_its_shape():
    with pytest.raises(ValueError, match=r"shape \(2, 1\) for a state of 2"):
        solve_ivp(lambda t, y: np.zeros((2, 1)), (0, 1), [1.0, 2.0], method=ODE4, dt=0.1)


@pytest.mark.parametrize("method", ALL)
def test_rhs_returning_none(method):
    def forgot_return(t, y):
        np.array([y[1], -y[0]])
    with pytest.raises(TypeError, match="returned None at t = 0.*return. missing"):
        solve_ivp(forgot_return, (0, 1), [1.0, 2.0], method=method, dt=0.1)


@pytest.mark.parametrize("array", [True, False])
@pytest.mark.parametrize("method", ALL)
def test_rhs_returning_none_or_a_wrong_count_later(method, array):
    """The fast path calls fun unchecked; a bad value later still gets the clear error."""
    def none_later(t, y):
        if t >= 0.5:
            return None
        return np.array([y[1], -y[0]]) if array else [y[1], -y[0]]

    def three_later(t, y):
        return np.array([y[1], -y[0]] + ([0.0] if t >= 0.5 else []))
    with pytest.raises(TypeError, match="returned None at t = 0.5"):
        solve_ivp(none_later, (0, 1), [1.0, 2.0], method=method, dt=0.1)
    with pytest.raises(ValueError, match="returned 3 value.s. for a state of 2"):
        solve_ivp(three_later, (0, 1), [1.0, 2.0], method=method, dt=0.1)


def test_rhs_returning_text():
    with pytest.raises(TypeError, match="not numbers"):
        solve_ivp(lambda t, y: ["a", "b"], (0, 1), [1.0, 2.0], method=ODE4, dt=0.1)


def test_a_scalar_derivative_for_one_state_is_fine():
    sol = solve_ivp(lambda t, y: -y[0], (0, 1), [1.0], method=ODE4, dt=0.01)
    assert sol.success and abs(sol.y[0, -1] - math.exp(-1.0)) < 1e-9


@pytest.mark.parametrize("t_span", [(0.0, float("nan")), (float("nan"), 1.0),
                                    (0.0, float("inf")), (float("-inf"), 0.0)])
def test_t_span_must_be_finite(t_span):
    with pytest.raises(ValueError, match="t_span must be two finite times"):
        solve_ivp(lambda t, y: -y, t_span, [1.0], method=ODE4, dt=0.1)


def test_y0_must_be_finite():
    with pytest.raises(ValueError, match="initial state y0 must be finite"):
        solve_ivp(lambda t, y: -y, (0, 1), [1.0, float("nan")], method=ODE4, dt=0.1)


# --- what the blow-up check promises, and what it does not (issue 14) ------------------

def test_an_unstable_run_short_of_1e100_reports_success():
    """Only a state beyond 1e100 (or NaN) stops a run: a step 5 % beyond ODE4's
    stability limit on y' = -1000 y grows by |R(h lambda)| = 1.23 per step and, over
    342 steps, reaches 1e31 with success True. An unstable run and an exponentially
    growing true solution look alike step by step; the remedy is checking h|lambda|
    against the stability region before the run."""
    h = 1.05 * 2.785293563405282e-3
    z = -1000.0 * h
    growth = abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)
    sol = solve_ivp(lambda t, y: -1000.0 * y, (0, 1.0), [1.0], method=ODE4, dt=h)
    assert sol.success and 1.2 < growth < 1.25
    assert 1e25 < abs(sol.y[0, -1]) < 1e100
    k = sol.t.size - 2                      # the last step is shortened to end at 1 s
    np.testing.assert_allclose(abs(sol.y[0, k]), growth ** k, rtol=1e-9)
    longer = solve_ivp(lambda t, y: -1000.0 * y, (0, 10.0), [1.0], method=ODE4, dt=h)
    assert not longer.success and "without bound" in longer.message
