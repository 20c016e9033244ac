"""Block steps (ch6.solvers.base): under ``solve_ivp`` with ``t_eval`` a solver whose dense
output is the cubic Hermite one takes up to ``BLOCK_STEPS`` steps per ``step()`` call.

The results must be those of one step per call, bit for bit: the states at the grid, the
interpolated points between (and a hair either side of a step end), ``sol.sol`` with
``dense_output=True``, the counts, a backward run, and a run that fails inside a block.
And the mode must engage where it should (a scipy release that renames solve_ivp's
arguments fails here, not silently slower) and nowhere else (events, a hand-written loop).
"""

from __future__ import annotations

from unittest import mock

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import ch6.solvers.base as base
from ch6 import ODE1, ODE1BE, ODE2, ODE3, ODE4, ODE5, ODE14X
from ch6.blocks import pulse

HERMITE = [ODE2, ODE3, ODE4, ODE14X]      # the solvers that take block steps
OTHERS = [ODE1, ODE5, ODE1BE]             # their own dense output: one step per call


def damped(t, y):
    """A damped oscillator pushed by a 0.02-s pulse (an edge on the grid)."""
    return np.array([y[1], (pulse(t, 5.0, 0.0, 0.02) - 3.0 * y[1]) / 0.5 - 4.0 * y[0]])


def _points(grid: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Random points, every 7th grid point, and points an ulp either side of grid points."""
    inner = grid[1:60]
    return np.sort(np.r_[rng.uniform(grid.min(), grid.max(), 400), grid[::7],
                         np.nextafter(inner, np.inf), np.nextafter(inner, -np.inf)])


def _one_step_per_call():
    return mock.patch.object(base, "BLOCK_STEPS", 1)


def _calls(method, *args, **kwargs) -> tuple[object, int]:
    """solve_ivp's result and how many ``step()`` calls it made: the interpolants of its
    dense output, one per call (counting by wrapping ``step`` would hide solve_ivp from
    the solver, which looks at its caller)."""
    sol = solve_ivp(damped, *args, method=method, dense_output=True, **kwargs)
    return sol, len(sol.sol.interpolants)


@pytest.mark.parametrize("method", HERMITE + OTHERS, ids=lambda m: m.__name__)
def test_t_eval_on_the_grid_is_the_default_output_bit_for_bit(method):
    every = solve_ivp(damped, (0.0, 0.3), [0.1, 0.0], method=method, dt=1e-3)
    sampled = solve_ivp(damped, (0.0, 0.3), [0.1, 0.0], method=method, dt=1e-3,
                        t_eval=every.t)
    assert np.array_equal(sampled.t, every.t)
    assert np.array_equal(sampled.y, every.y)
    assert sampled.nfev == every.nfev and sampled.status == every.status == 0


@pytest.mark.parametrize("method", HERMITE, ids=lambda m: m.__name__)
@pytest.mark.parametrize("span", [(0.0, 0.3), (0.3, 0.0), (0.0, 0.2995)],
                         ids=["forward", "backward", "shortened last step"])
def test_block_steps_give_the_one_step_interpolants_bit_for_bit(method, span):
    rng = np.random.default_rng(6)
    grid = solve_ivp(damped, span, [0.1, 0.0], method=method, dt=1e-3).t
    pts = _points(grid, rng)
    pts = pts if span[1] > span[0] else pts[::-1]
    kw = dict(method=method, dt=1e-3, t_eval=pts, dense_output=True)
    with _one_step_per_call():
        single = solve_ivp(damped, span, [0.1, 0.0], **kw)
    block = solve_ivp(damped, span, [0.1, 0.0], **kw)
    assert np.array_equal(block.t, single.t)
    assert np.array_equal(block.y, single.y)
    q = rng.uniform(min(span), max(span), 300)
    assert np.array_equal(block.sol(q), single.sol(q))
    assert np.array_equal(block.sol(0.5), single.sol(0.5))     # a scalar: shape (2,)
    assert block.sol(0.5).shape == (2,)
    assert block.nfev == single.nfev
    # the block run's OdeSolution has one interpolant per block, not per step
    assert len(block.sol.interpolants) < len(single.sol.interpolants) / 4


@pytest.mark.parametrize("method", HERMITE, ids=lambda m: m.__name__)
def test_the_mode_engages_under_solve_ivp_with_t_eval(method):
    n = 300
    _, default_calls = _calls(method, (0.0, 0.3), [0.1, 0.0], dt=1e-3)
    _, sampled_calls = _calls(method, (0.0, 0.3), [0.1, 0.0], dt=1e-3,
                              t_eval=np.linspace(0.0, 0.3, 11))
    assert default_calls == n
    # if this fails, scipy's solve_ivp no longer looks as ch6.solvers.base expects (its
    # arguments t_eval and events): the block mode is off and t_eval runs are slower
    assert sampled_calls == -(-n // base.BLOCK_STEPS)


@pytest.mark.parametrize("method", OTHERS, ids=lambda m: m.__name__)
def test_solvers_with_their_own_dense_output_step_one_by_one(method):
    _, calls = _calls(method, (0.0, 0.5), [0.1, 0.0], dt=1e-3, t_eval=[0.25, 0.5])
    assert calls == 500


def test_no_block_steps_with_events_or_from_a_hand_written_loop():
    def crossing(t, y):
        return y[1] - 0.01
    sol, calls = _calls(ODE4, (0.0, 1.0), [0.1, 0.0], dt=1e-3, t_eval=[0.5, 1.0],
                        events=crossing)
    assert calls == 1000 and sol.t_events[0].size >= 1
    solver = ODE4(damped, 0.0, np.array([0.1, 0.0]), 1.0, dt=1e-3)
    solver.step()
    assert solver.t == 1e-3 and solver.t_old == 0.0


def test_a_failure_inside_a_block_is_reported_as_step_by_step():
    # y' = y^2 from 1 blows up at t = 1: past 1e100 in step ~ 1000 of dt = 1e-3
    def blow(t, y):
        return y * y
    pts = np.linspace(0.0, 2.0, 2001)
    with _one_step_per_call():
        single = solve_ivp(blow, (0.0, 2.0), [1.0], method=ODE4, dt=1e-3, t_eval=pts)
    block = solve_ivp(blow, (0.0, 2.0), [1.0], method=ODE4, dt=1e-3, t_eval=pts)
    assert single.status == block.status == -1
    assert block.message == single.message and "grew without bound" in block.message
    assert np.array_equal(block.t, single.t) and np.array_equal(block.y, single.y)
    assert single.t.size % base.BLOCK_STEPS != 0   # the failing step is inside a block
