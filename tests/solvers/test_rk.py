"""Tests of ch6.solvers.rk: order of accuracy and calls per step of ODE1 ... ODE5."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from solver_models import ALL, STAGES, observed_order, oscillator

from ch6 import ODE4

@pytest.mark.parametrize("method", ALL)
def test_order_of_accuracy(method):
    dts = [0.05, 0.025, 0.0125, 0.00625]
    slope, errs = observed_order(method, dts)
    assert abs(slope - method.order) < 0.1, (method.__name__, slope, errs)


def test_ode4_matches_bare_rk4_loop():
    dt, n = 0.01, 300
    y = np.array([1.0, 0.0])
    ref = [y]
    for k in range(n):
        t = k * dt
        k1 = oscillator(t, y)
        k2 = oscillator(t + dt / 2, y + dt / 2 * k1)
        k3 = oscillator(t + dt / 2, y + dt / 2 * k2)
        k4 = oscillator(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ref.append(y)
    sol = solve_ivp(oscillator, (0, n * dt), [1.0, 0.0], method=ODE4, dt=dt)
    np.testing.assert_allclose(sol.y.T, np.array(ref), rtol=0, atol=1e-13)


@pytest.mark.parametrize("method", ALL)
def test_nfev(method):
    sol = solve_ivp(oscillator, (0, 1.0), [1.0, 0.0], method=method, dt=0.01)
    assert sol.t.size == 101
    assert sol.nfev == 1 + STAGES[method] * 100
