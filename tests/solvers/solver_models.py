"""Models shared by the solver tests (tests/solvers/test_*.py).

A damped, forced oscillator with a closed form, and the explicit solvers with their
stage counts.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

from ch6 import ODE1, ODE2, ODE3, ODE4, ODE5

ALL = [ODE1, ODE2, ODE3, ODE4, ODE5]
STAGES = {ODE1: 1, ODE2: 2, ODE3: 3, ODE4: 4, ODE5: 6}


def oscillator(t, y):
    """Damped, forced oscillator with a known closed form (smooth in t and y)."""
    return np.array([y[1], -4.0 * y[0] - 0.4 * y[1] + math.cos(t)])


def oscillator_exact(t):
    # particular solution of x'' + 0.4 x' + 4 x = cos t, plus homogeneous part for x(0)=1, x'(0)=0
    wd = math.sqrt(4.0 - 0.04)
    # particular: x_p = a cos t + b sin t with (4-1) a + 0.4 b = 1, (4-1) b - 0.4 a = 0
    a = 3.0 / (9.0 + 0.16)
    b = 0.4 / (9.0 + 0.16)
    c1 = 1.0 - a
    c2 = (0.0 - b + 0.2 * c1) / wd
    e = np.exp(-0.2 * t)
    x = e * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t)) + a * np.cos(t) + b * np.sin(t)
    return x


def observed_order(method, dts, t_end=2.0):
    """The slope of log(max error) against log(dt) on the oscillator, and the errors."""
    errs = []
    for dt in dts:
        sol = solve_ivp(oscillator, (0.0, t_end), [1.0, 0.0], method=method, dt=dt)
        errs.append(np.max(np.abs(sol.y[0] - oscillator_exact(sol.t))))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    return slope, errs
