"""Tests of ch6.solvers.dense: the interpolants, t_eval on and off the grid."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from solver_models import ALL, oscillator, oscillator_exact

from ch6 import ODE4

@pytest.mark.parametrize("method", ALL)
def test_t_eval_on_grid_returns_step_values(method):
    full = solve_ivp(oscillator, (0, 1.0), [1.0, 0.0], method=method, dt=0.01)
    te = full.t[::5]
    sub = solve_ivp(oscillator, (0, 1.0), [1.0, 0.0], method=method, dt=0.01, t_eval=te)
    np.testing.assert_array_equal(sub.y, full.y[:, ::5])


@pytest.mark.parametrize("method", ALL)
def test_dense_output_order(method):
    """Off-grid dense output converges at (at least) the method's order."""
    errs = []
    dts = [0.1, 0.05, 0.025]
    for dt in dts:
        sol = solve_ivp(oscillator, (0, 2.0), [1.0, 0.0], method=method, dt=dt, dense_output=True)
        tt = np.linspace(0.013, 1.97, 97)
        errs.append(np.max(np.abs(sol.sol(tt)[0] - oscillator_exact(tt))))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert slope > min(method.order, 4) - 0.3, (method.__name__, slope, errs)


def test_t_eval_from_linspace_returns_step_values():
    """np.linspace grids differ from the solver's by an ulp here and there."""
    full = solve_ivp(oscillator, (0, 1.0), [1.0, 0.0], method=ODE4, dt=1e-3)
    te = np.linspace(0, 1.0, 1001)
    assert np.any(te != full.t)  # the premise: some points are an ulp off
    sub = solve_ivp(oscillator, (0, 1.0), [1.0, 0.0], method=ODE4, dt=1e-3, t_eval=te)
    np.testing.assert_array_equal(sub.y, full.y)
    np.testing.assert_array_equal(sub.t, te)


def test_dense_output_on_grid_is_exact():
    sol = solve_ivp(oscillator, (0, 1.0), [1.0, 0.0], method=ODE4, dt=0.1, dense_output=True)
    for k in (0, 3, 10):
        np.testing.assert_array_equal(sol.sol(sol.t[k]), sol.y[:, k])


@pytest.mark.parametrize("method", ALL)
def test_t_eval_off_grid_converges_at_dense_order(method):
    """t_eval between the steps goes through the interpolant (not the step-end fast path):
    its error falls at (at least) the method's dense order, and on-grid points mixed in
    still return the step values exactly."""
    tt = np.linspace(0.013, 1.97, 97)
    errs, dts = [], [0.1, 0.05, 0.025]
    for dt in dts:
        full = solve_ivp(oscillator, (0, 2.0), [1.0, 0.0], method=method, dt=dt)
        grid = full.t[::4]
        te = np.sort(np.concatenate([tt, grid]))
        sol = solve_ivp(oscillator, (0, 2.0), [1.0, 0.0], method=method, dt=dt, t_eval=te)
        on = np.isin(te, grid)
        np.testing.assert_array_equal(sol.y[:, on], full.y[:, ::4])
        errs.append(np.max(np.abs(sol.y[0, ~on] - oscillator_exact(te[~on]))))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert slope > min(method.order, 4) - 0.3, (method.__name__, slope, errs)


def test_step_end_fast_path_only_at_the_ends():
    """The interpolant's shortcut returns a step value only within round-off of an end."""
    from ch6.solvers.dense import HermiteDenseOutput
    y_old, y, f_old, f = (np.array([1.0, 2.0]), np.array([3.0, 5.0]),
                          np.array([0.0, 1.0]), np.array([2.0, -1.0]))
    d = HermiteDenseOutput(0.5, 0.75, y_old, y, f_old, f)
    np.testing.assert_array_equal(d(np.array([0.75])), y[:, None])
    np.testing.assert_array_equal(d(np.array([np.nextafter(0.75, 1)])), y[:, None])
    np.testing.assert_array_equal(d(np.array([np.nextafter(0.5, 1)])), y_old[:, None])
    np.testing.assert_array_equal(d(np.array([0.5, 0.75])), np.stack([y_old, y], axis=1))
    near = d(np.array([0.75 - 1e-9]))[:, 0]     # close to the end, but not round-off
    np.testing.assert_allclose(near, y - 1e-9 * f, rtol=0, atol=1e-15)
    assert not np.array_equal(near, y)
    mid = d(np.array([0.625]))[:, 0]
    h = 0.25
    want = 0.5 * (y_old + y) + h / 8 * (f_old - f)   # cubic Hermite at the midpoint
    np.testing.assert_allclose(mid, want, rtol=1e-15)
    two = d(np.array([0.625, 0.75]))
    np.testing.assert_allclose(two[:, 0], want, rtol=1e-15)
    np.testing.assert_array_equal(two[:, 1], y)
    assert (d.t_min, d.t_max) == (0.5, 0.75)
    back = HermiteDenseOutput(0.75, 0.5, y, y_old, f, f_old)
    assert (back.t_min, back.t_max) == (0.5, 0.75)
    np.testing.assert_array_equal(back(np.array([0.5])), y_old[:, None])
