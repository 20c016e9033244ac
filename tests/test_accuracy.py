"""Tests of ch6.accuracy: step studies measure the order and fail loudly."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ch6 import ODE1, ODE4
from ch6.accuracy import step_study


def _err(method):
    def err(h):
        s = solve_ivp(lambda t, y: -y, (0, 2), [1.0], method=method, dt=h)
        return np.max(np.abs(s.y[0] - np.exp(-s.t)))
    return err


def test_orders_of_ode4_and_euler():
    s4 = step_study(_err(ODE4), [0.2, 0.1, 0.05, 0.025], quantity="e")
    assert np.all(np.abs(s4.orders - 4) < 0.2)
    s4.check(ratio_between=(14, 19))
    s1 = step_study(_err(ODE1), [0.02, 0.01, 0.005], quantity="e")
    assert np.all(np.abs(s1.orders - 1) < 0.1)
    with pytest.raises(AssertionError, match="outside"):
        s1.check(ratio_between=(14, 19))


def test_table_has_fixed_format_and_extra_columns():
    s = step_study(_err(ODE4), [0.2, 0.1], quantity="max |y error|", unit="m",
                   extra={"λh": lambda h: 1.0 * h})
    text = str(s)
    assert text.splitlines()[0].split() == ["h", "(s)", "λh", "max", "|y", "error|", "(m)",
                                            "ratio", "order"]
    assert "5.797e-06" in text and "17.40" in text


def test_bad_input():
    with pytest.raises(ValueError, match="largest first"):
        step_study(_err(ODE4), [0.1, 0.2], quantity="e")
    with pytest.raises(ValueError, match="round-off"):
        step_study(lambda h: 0.0, [0.2, 0.1], quantity="e")
    with pytest.raises(ValueError, match="finite"):
        step_study(lambda h: math.nan, [0.2, 0.1], quantity="e")
