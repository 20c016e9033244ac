"""Property-based tests of the fixed-step solvers (issue 27), with hypothesis.

Random linear systems ``y' = A y + b u(t)`` (tests/solvers/linear_cases.py): sizes 1-6;
stable, oscillatory or stiff (eigenvalues from -1 to -1e6); initial states with exact
zeros and mixed scales (1e-9 beside 1e6); random spans, steps (whole or with a shortened
last step) and a Step input whose edge is on the grid or between two grid points. The
example budget is bounded by the hypothesis profile of tests/conftest.py ("ci", the
default, is derandomized; ``--hypothesis-profile=long`` runs many more by hand). Each
failure found and shrunk here is kept as a plain regression test at the end.
"""

from __future__ import annotations

import math
import re
from unittest import mock

import numpy as np
from hypothesis import given, note
from hypothesis import strategies as st
from linear_cases import Case, make_case
from scipy.integrate import solve_ivp

from ch6 import ODE1, ODE1BE, ODE2, ODE3, ODE4, ODE5, ODE14X

ORDER = {ODE1: 1, ODE2: 2, ODE3: 3, ODE4: 4, ODE5: 5}
#: C in the bound C * T * (h rho)^p * (rho |y| + |b u|) of the global error, measured per
#: method over random stable and oscillatory cases with h rho <= 0.2 (the largest ratio
#: seen in 400 cases, times about 2): see _error_bound.
ERROR_CONSTANT = {ODE1: 1.0, ODE2: 0.35, ODE3: 0.08, ODE4: 0.016, ODE5: 5e-4}
#: The documented bound of |R(z)| of ODE14X orders 3 and 4 on the left half-plane.
R_MAX_ORDERS_34 = 1.005
FAILURE = re.compile(r"in step \d+ ending at t = -?[0-9.e+-]+ with dt = ")


@st.composite
def cases(draw, kinds=("stable", "oscillatory", "stiff"), max_step_rho=None,
          max_steps=80) -> Case:
    """A random linear case; ``max_step_rho`` bounds h * |lambda|_max (by the step count)."""
    kind = draw(st.sampled_from(kinds))
    n = draw(st.integers(1, 6))
    span = draw(st.floats(0.5, 10.0))
    min_steps = 1 if max_step_rho is None else math.ceil(span / max_step_rho)
    params = dict(
        kind=kind, n=n,
        rates=draw(st.lists(st.floats(0.01, 1.0), min_size=1, max_size=3)),
        damping=draw(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=3)),
        stiffness=draw(st.sampled_from([1e2, 1e4, 1e6])),
        seed=draw(st.integers(0, 2**31 - 1)),
        scales=draw(st.lists(st.integers(0, 3), min_size=1, max_size=6)),
        t0=draw(st.sampled_from([0.0, -0.5, 1.25])),
        span=span,
        n_steps=draw(st.integers(min_steps, max(min_steps, max_steps))),
        whole=draw(st.booleans()),
        edge_step=draw(st.integers(0, max_steps)),
        edge_frac=draw(st.sampled_from([0.0, 0.5]) | st.floats(0.05, 0.95)),
        amp=draw(st.sampled_from([0.0, 1.0, -2.5])),
    )
    note(f"make_case(**{params!r})")
    return make_case(**params)


def _run(case: Case, method, **kw):
    return solve_ivp(case.fun, (case.t0, case.t_end), case.y0, method=method, dt=case.dt,
                     **kw)


def _error_bound(case: Case, method) -> float:
    """C T (h rho)^p (rho |y| + |b u|), plus the O(h) error of a step that straddles an
    edge off the grid (documented), plus round-off."""
    p, h, span = ORDER[method], case.dt, case.t_end - case.t0
    forcing = float(np.linalg.norm(case.b)) * abs(case.amp)
    truncation = (ERROR_CONSTANT[method] * span * (h * case.rho) ** p
                  * (case.rho * case.size() + forcing))
    straddle = 0.0 if case.edge_on_grid else 2.0 * h * forcing
    return truncation + straddle + 1e-12 * case.size()


def _max_norm(y: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(y, axis=0)))


@given(cases(kinds=("stable", "oscillatory"), max_step_rho=0.2))
def test_explicit_solvers_agree_with_the_exact_solution(case):
    for method in ORDER:
        sol = _run(case, method)
        assert sol.success, sol.message
        err = _max_norm(sol.y - case.exact(sol.t))
        assert err <= _error_bound(case, method), (method.__name__, err)


A_STABLE = [(ODE1BE, {}), (ODE1BE, {"newton_iterations": 1}),
            (ODE14X, {"extrapolation_order": 1}), (ODE14X, {"extrapolation_order": 2}),
            (ODE14X, {"extrapolation_order": 2, "newton_iterations": None})]


@given(cases(), st.booleans())
def test_a_stable_methods_stay_bounded_for_every_step(case, exact_jacobian):
    """|R| <= 1 on the left half-plane: the homogeneous part never grows, and each step
    adds at most 3 h |b u| (order 2's extrapolation weights are 2 and -1)."""
    steps = math.ceil((case.t_end - case.t0) / case.dt - 1e-9)
    bound = (1.0 + 1e-6) ** steps * (
        np.linalg.norm(case.y0)
        + 3.0 * (case.t_end - case.t0 + case.dt) * np.linalg.norm(case.b) * abs(case.amp))
    for method, kw in A_STABLE:
        jac = {"jac": case.jac} if exact_jacobian else {}
        sol = _run(case, method, **kw, **jac)
        assert sol.success, sol.message
        assert _max_norm(sol.y) <= bound + 1e-12 * case.size(), (method.__name__, kw)


@given(cases())
def test_ode14x_orders_3_and_4_grow_at_most_as_documented(case):
    """|R(z)| <= 1.005 on the left half-plane; the extrapolation weights of order 4 sum
    to less than 30 in magnitude, so each step adds at most 30 h |b u|."""
    steps = math.ceil((case.t_end - case.t0) / case.dt - 1e-9)
    growth = R_MAX_ORDERS_34 ** steps
    bound = growth * (np.linalg.norm(case.y0) + 30.0 * (case.t_end - case.t0 + case.dt)
                      * np.linalg.norm(case.b) * abs(case.amp))
    for p in (3, 4):
        sol = _run(case, ODE14X, extrapolation_order=p, jac=case.jac)
        assert sol.success, sol.message
        assert _max_norm(sol.y) <= bound + 1e-12 * case.size(), p


ALL_MODES = [(m, {}) for m in ORDER] + A_STABLE + [
    (ODE14X, {}), (ODE14X, {"newton_iterations": None}),
    (ODE14X, {"extrapolation_order": 3, "newton_iterations": 2})]


@given(cases(max_steps=30), st.sampled_from(range(len(ALL_MODES))))
def test_a_run_succeeds_with_finite_values_or_names_the_failing_step(case, mode):
    """Any step, any solver (explicit ones far beyond their stability limit too): never
    NaN with success, never an exception; a failure names its step and time."""
    method, kw = ALL_MODES[mode]
    sol = _run(case, method, **kw)
    if sol.success:
        assert np.isfinite(sol.y).all()
        assert sol.t[-1] == case.t_end
    else:
        assert sol.status == -1 and FAILURE.search(sol.message), sol.message


class _Counted:
    def __init__(self, f):
        self.f, self.calls = f, 0

    def __call__(self, *args):
        self.calls += 1
        return self.f(*args)


@given(cases(max_steps=30), st.sampled_from(range(len(ALL_MODES))), st.booleans())
def test_nfev_njev_nlu_count_the_work_done(case, mode, exact_jacobian):
    method, kw = ALL_MODES[mode]
    fun = _Counted(case.fun)
    jac = _Counted(case.jac)
    extra = {"jac": jac} if exact_jacobian and method in (ODE1BE, ODE14X) else {}
    inv = mock.patch.object(np.linalg, "inv", side_effect=np.linalg.inv)
    with inv as inverse:
        sol = solve_ivp(fun, (case.t0, case.t_end), case.y0, method=method, dt=case.dt,
                        **kw, **extra)
    assert sol.nfev == fun.calls
    steps = sol.t.size - 1
    if method in ORDER:
        stages = {ODE1: 1, ODE2: 2, ODE3: 3, ODE4: 4, ODE5: 6}[method]
        failed = 0 if sol.success else stages - 1   # the failed step's stages, no slope
        assert sol.nfev == 1 + stages * steps + failed
        assert sol.njev == 0 and sol.nlu == 0
        return
    # nlu counts the matrices inverted: ODE14X inverts its p matrices in one stacked call
    inverted = sum(np.shape(c.args[0])[0] if np.ndim(c.args[0]) == 3 else 1
                   for c in inverse.call_args_list)
    assert sol.nlu == inverted
    if extra:
        assert sol.njev == jac.calls
    p = kw.get("extrapolation_order", 4) if method is ODE14X else 1
    k = kw.get("newton_iterations", 1 if method is ODE14X else None)
    if sol.success and k is not None:   # a fixed cost per step
        n = case.y0.size
        fd = 0 if extra else n
        assert sol.njev == steps and sol.nlu == p * steps
        assert sol.nfev == 1 + steps * (fd + k * p * (p + 1) // 2 + 1)


# --- the failures the properties found, shrunk, as plain regression tests ---------------

def test_regression_newton_converges_for_a_nearly_zero_moving_component():
    """Found by test_a_stable_methods_stay_bounded_for_every_step: a state 2.4e-11 beside
    0.9 was perturbed by sqrt(eps) * 2.4e-11 = 4e-19 for the finite-difference Jacobian,
    whose column was then round-off; Newton (ODE14X order 2, iterated to convergence)
    crawled at a rate of 0.4 per iteration and gave up after 30. The perturbation now
    includes the component's change over the step, h |f_j|."""
    case = make_case(kind="oscillatory", n=3, rates=[1.0], damping=[0.0], stiffness=100.0,
                     seed=0, scales=[1, 2], t0=0.0, span=1.0, n_steps=1, whole=False,
                     edge_step=0, edge_frac=0.0, amp=0.0)
    kw = {"extrapolation_order": 2, "newton_iterations": None}
    sol = _run(case, ODE14X, **kw)
    assert sol.success, sol.message
    exact_jac = _run(case, ODE14X, jac=case.jac, **kw)
    np.testing.assert_allclose(sol.y, exact_jac.y, rtol=1e-8, atol=1e-12)


def test_regression_linearly_implicit_euler_with_a_nearly_zero_state_stays_bounded():
    """Found by the same property: ODE1BE with one Newton iteration on a stiff system
    (eigenvalues -1 and -100) from y0 = (1e-9, 1)-scaled values grew, since the
    Jacobian column of the 1e-9 component was round-off."""
    case = make_case(kind="stiff", n=2, rates=[1.0], damping=[0.0], stiffness=100.0,
                     seed=0, scales=[1, 2], t0=0.0, span=1.0, n_steps=1, whole=False,
                     edge_step=0, edge_frac=0.0, amp=0.0)
    sol = _run(case, ODE1BE, newton_iterations=1)
    assert sol.success and _max_norm(sol.y) <= np.linalg.norm(case.y0) * (1 + 1e-9)
    exact_jac = _run(case, ODE1BE, newton_iterations=1, jac=case.jac)
    np.testing.assert_allclose(sol.y, exact_jac.y, rtol=1e-8, atol=1e-12)


def test_regression_a_failed_explicit_step_counts_its_stages():
    """Found by test_nfev_njev_nlu_count_the_work_done: the step that passed 1e100 had
    called the right-hand side for its stages, but nfev left those calls out."""
    for method, stages in ((ODE2, 2), (ODE4, 4), (ODE5, 6)):
        fun = _Counted(lambda t, y: -1e6 * y)
        sol = solve_ivp(fun, (0.0, 2.0), [2.4e-11], method=method, dt=0.188)
        assert not sol.success and FAILURE.search(sol.message)
        assert sol.nfev == fun.calls == 1 + stages * (sol.t.size - 1) + stages - 1
