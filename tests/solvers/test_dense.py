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
