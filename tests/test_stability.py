"""Tests of ch6.stability: R(z) of the explicit solvers and their stability limits."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ch6 import ODE1, ODE1BE, ODE2, ODE3, ODE4, ODE5
from ch6.stability import largest_stable_step, stability_function

EXPLICIT = [ODE1, ODE2, ODE3, ODE4, ODE5]


@pytest.mark.parametrize("method", EXPLICIT, ids=lambda m: m.__name__)
def test_R_is_one_step_of_the_solver_on_the_test_equation(method):
    z = np.array([-2.7, -0.3 + 1.1j, 0.4 - 2.2j, 1.5j, -1.0 - 3.0j])
    # one step of h = 1 of the solver itself on y' = z y, as a real system
    a, b = z.real, z.imag
    n = z.size
    r = solve_ivp(lambda t, y: np.r_[a * y[:n] - b * y[n:], b * y[:n] + a * y[n:]],
                  (0.0, 1.0), np.r_[np.ones(n), np.zeros(n)], method=method, dt=1.0)
    stepped = r.y[:n, -1] + 1j * r.y[n:, -1]
    assert np.allclose(stability_function(method, z), stepped, rtol=1e-13, atol=1e-13)


def test_known_real_axis_and_imaginary_axis_limits():
    assert largest_stable_step(ODE1, [-1.0]) == pytest.approx(2.0, rel=1e-10)
    assert largest_stable_step(ODE2, [-1.0]) == pytest.approx(2.0, rel=1e-10)
    assert largest_stable_step(ODE3, [-1.0]) == pytest.approx(2.5127453266, rel=1e-9)
    assert largest_stable_step(ODE4, [-1.0]) == pytest.approx(2.7852935634, rel=1e-9)
    assert largest_stable_step(ODE4, [3j, -3j]) == pytest.approx(2 * np.sqrt(2) / 3,
                                                                 rel=1e-10)
    # scaling: a mode ten times faster allows a step ten times smaller
    assert largest_stable_step(ODE4, [-10.0]) == pytest.approx(0.27852935634, rel=1e-9)


def test_ODE5_is_less_stable_than_ODE4_near_the_imaginary_axis():
    assert abs(stability_function(ODE5, 2.5j)) == pytest.approx(1.15, abs=0.005)
    assert abs(stability_function(ODE4, 2.5j)) == pytest.approx(0.51, abs=0.005)
    assert largest_stable_step(ODE5, [1j]) < 2.5 < largest_stable_step(ODE4, [1j])


def test_the_limit_is_the_first_one_met_from_below():
    lam = [-1.0 + 2.0j, -1.0 - 2.0j, -50.0]
    h = largest_stable_step(ODE4, lam)
    R = np.abs(stability_function(ODE4, np.outer(np.linspace(1e-6, h, 200), lam)))
    assert np.all(R <= 1 + 1e-12)
    assert np.max(np.abs(stability_function(ODE4, 1.001 * h * np.asarray(lam)))) > 1


@pytest.mark.parametrize("eigs, error, match", [
    ([0.1 - 2j], ValueError, "positive real part"),
    ([0.0, 0.0], ValueError, "all were zero"),
    ([], ValueError, "all were zero"),
    ([1j], ValueError, "not even a step"),               # ODE1 on the imaginary axis
])
def test_bad_eigenvalues_are_clear_errors(eigs, error, match):
    with pytest.raises(error, match=match):
        largest_stable_step(ODE1, eigs)


def test_implicit_solvers_have_no_polynomial_R():
    with pytest.raises(TypeError, match="explicit fixed-step solvers"):
        stability_function(ODE1BE, -1.0)


def _reference_limit(method, lam, tol=1e-12):
    """The search written out step by step, with R from stability_function per step."""
    lam = np.asarray(lam, dtype=complex)

    def stable(h):
        return bool(np.all(np.abs(stability_function(method, h * lam)) <= 1 + tol))

    grid = 1e-3 / np.max(np.abs(lam)) * 1.05 ** np.arange(400)
    i = next(i for i, h in enumerate(grid) if not stable(h))
    lo, hi = float(grid[i - 1]), float(grid[i])
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


@pytest.mark.parametrize("method", EXPLICIT, ids=lambda m: m.__name__)
def test_limit_is_the_step_by_step_search_bit_for_bit(method):
    # modes of different speeds and damping: the limit is set by one of them, which the
    # vectorised grid search must find as the search one step at a time does
    lam = [-7.79 + 98.76j, -7.79 - 98.76j, -4.13 + 19.1j, -4.13 - 19.1j, -250.0, -0.5]
    assert largest_stable_step(method, lam) == _reference_limit(method, lam)
    if method not in (ODE1, ODE2):          # these two are unstable on the imaginary axis
        assert largest_stable_step(method, [1j, -1j]) == _reference_limit(method, [1j, -1j])
