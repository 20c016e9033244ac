"""The implicit family: Simulink's ``ode1be`` and ``ode14x``.

:class:`ImplicitFixedStepSolver` adds to the fixed-step contract of
:class:`~ch6.solvers.base.FixedStepSolver` the Jacobian (the user's or finite
differences), the iteration matrix ``I - h J`` and Newton's method for the implicit
equation ``Y = y_start + h f(t_end, Y)``; :class:`ODE1BE` and :class:`ODE14X` arrange
those equations into a step. There is no Butcher tableau here.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from .base import FixedStepSolver, LeftLimit, _describe
from .dense import LinearDenseOutput

__all__ = ["ImplicitFixedStepSolver", "ODE1BE", "ODE14X"]

_SQRT_EPS = math.sqrt(float(np.finfo(float).eps))

#: Newton's method iterated to convergence stops after this many iterations (a failure).
_NEWTON_MAX_ITER = 30
#: ... and it has converged when every correction is below this fraction of the state's
#: typical size (the largest magnitude of that component so far in the run).
_NEWTON_RTOL = 1e-10
#: ... plus this fraction of the largest typical size or change per step, whichever is
#: larger (the absolute part of the tolerance, see ``_newton_tolerance``).
_NEWTON_ABS = 1e-5
#: A correction that shrinks by less than this factor per iteration refreshes the Jacobian.
_NEWTON_SLOW = 0.5
#: The iteration matrix M = I - h J is singular to working precision when the condition
#: number of M (rows and columns equilibrated) is beyond this.
_SINGULAR = 1e12


def _check_newton_iterations(value: Any) -> int | None:
    """``newton_iterations`` as an int >= 1 or None, or a ValueError."""
    if value is None:
        return None
    if (isinstance(value, bool) or not isinstance(value, (int, np.integer))
            or value < 1):
        raise ValueError(
            f"newton_iterations must be a whole number >= 1 (a fixed number of "
            f"Newton iterations per step, as Simulink's dialog) or None (iterate "
            f"to convergence), got {value!r}")
    return int(value)


class _StepFailure(Exception):
    """An implicit step could not be taken; the message says why (for ``_fail``)."""


class ImplicitFixedStepSolver(FixedStepSolver):
    """Base class of the implicit fixed-step solvers :class:`ODE1BE` and :class:`ODE14X`.

    The step grid, the edge rule (a stage at the end of a step sees the inputs' left-hand
    limit), the blow-up check and the checks of bad input are those of
    :class:`FixedStepSolver`, whose parameters it takes too. What is new is an implicit
    equation per step (or per substep), ``Y = y_start + h_j f(t_end, Y)``, solved by
    Newton's method with the iteration matrix ``I - h_j J``.

    The run stops with ``sol.success == False`` and a message naming the step, its end
    time and ``dt`` when the Jacobian is not finite, when ``I - h J`` is singular to
    working precision, when Newton's method iterated to convergence does not converge,
    or (as for every solver here) when the state passes ``1e100`` or becomes NaN.

    Parameters
    ----------
    jac : callable, array_like or None, default None
        The Jacobian ``df/dy``, scipy's convention: ``jac(t, y)`` returning an
        ``(n, n)`` array, or a constant ``(n, n)`` matrix. ``None``: forward finite
        differences, ``n`` extra right-hand-side calls per Jacobian (column ``j``
        perturbed by ``sqrt(eps) * max(|y_j|, typical |y_j|, h |f_j|)``, or by
        ``sqrt(eps)`` while the component has been exactly 0; Simulink calls this
        "perturbation"). A sympy model's
        exact Jacobian is :meth:`ch6.symbolic.StateModel.jacobian`.
    newton_iterations : int or None
        ``k >= 1``: exactly ``k`` Newton iterations per implicit equation, with the
        Jacobian of the start of the step: a fixed cost per step, as Simulink's
        "Number of Newton's iterations" (no convergence test: an iteration that has not
        converged is used as it is). ``None``: iterate until every correction is below
        ``1e-10`` of the component's typical size plus an absolute part, ``1e-15`` of
        the largest typical size or of the largest change ``h |f|`` of the step,
        whichever is larger (so a state that starts at zero converges too); at most 30
        iterations; the Jacobian is refreshed at the current iterate when an iteration
        shrinks the correction by less than half, and a step is halved while it makes the
        next correction grow. Not converging is then a failure.

    Attributes
    ----------
    njev, nlu : int
        Jacobian evaluations and factorisations (inversions) of ``I - h_j J``, as in
        ``sol.njev`` and ``sol.nlu``.
    """

    _default_newton_iterations: int | None = None
    _options_hint = "dt= (the fixed step), exact=, jac= and newton_iterations="

    def __init__(self, fun: Callable, t0: float, y0: Any, t_bound: float,
                 dt: float | None = None, exact: bool = False, vectorized: bool = False,
                 jac: Any = None, newton_iterations: Any = "default",
                 **extraneous: Any) -> None:
        super().__init__(fun, t0, y0, t_bound, dt=dt, exact=exact, vectorized=vectorized,
                         **extraneous)
        if isinstance(newton_iterations, str) and newton_iterations == "default":
            newton_iterations = self._default_newton_iterations
        self.newton_iterations = _check_newton_iterations(newton_iterations)
        self._jac = self._prepare_jac(jac)
        self._typical = np.abs(self.y).astype(float)
        self._eye = np.eye(self.n)

    # -- the Jacobian ------------------------------------------------------------------

    def _prepare_jac(self, jac: Any) -> Callable | None:
        if jac is None:
            return None
        if callable(jac):
            def checked(t, y):
                return self._check_jac(jac(t, y), t)
            return checked
        if isinstance(jac, str):
            raise TypeError(f"jac must be a callable jac(t, y), an (n, n) matrix or None, "
                            f"got the string {jac!r}")
        matrix = self._check_jac(jac, self.t)
        return lambda t, y: matrix

    def _check_jac(self, raw: Any, t: float) -> np.ndarray:
        n = self.n
        if raw is None:
            raise TypeError(f"jac(t, y) returned None at t = {float(t):g}: it must return "
                            f"the {n} x {n} matrix df/dy (is a `return` missing?)")
        if hasattr(raw, "toarray"):               # a scipy sparse matrix
            raw = raw.toarray()
        try:
            J = np.asarray(raw, dtype=float)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"jac returned {_describe(raw)} at t = {float(t):g}, not "
                            f"numbers ({exc}); it must be the {n} x {n} matrix df/dy"
                            ) from None
        if n == 1 and J.size == 1:
            J = J.reshape(1, 1)
        if J.shape != (n, n):
            raise ValueError(f"jac must be the {n} x {n} matrix df/dy (row i: the "
                             f"derivatives of f_i), got shape {J.shape} at "
                             f"t = {float(t):g}")
        return J

    def _jacobian(self, t: float, y: np.ndarray, f0: np.ndarray, h: float) -> np.ndarray:
        """df/dy at (t, y): the user's, or forward differences about f0 = f(t, y).

        Column ``j`` is perturbed by ``sqrt(eps)`` times the component's scale: the
        larger of ``|y_j|`` and its typical size, and of its change ``h |f0_j|`` over a
        step too; 1 while the component has been exactly 0. The change keeps the
        perturbation above round-off for a component that is nearly zero but moving:
        ``1e-11`` beside ``1`` would otherwise be perturbed by ``1e-19`` and give a
        Jacobian column of round-off.
        """
        self.njev += 1
        if self._jac is not None:
            J = self._jac(t, y)
        else:
            f = self._single
            scale = np.maximum(np.abs(y), self._typical)
            delta = _SQRT_EPS * np.where(scale > 0.0, np.maximum(scale, np.abs(h * f0)), 1.0)
            J = np.empty((self.n, self.n))
            for j in range(self.n):
                yj = y.copy()
                yj[j] += delta[j]
                J[:, j] = (f(t, yj) - f0) / (yj[j] - y[j])
            self.nfev += self.n
        if not np.isfinite(J).all():
            raise _StepFailure(
                "the Jacobian df/dy is not finite (the model's slope is infinite or "
                "undefined there, e.g. a square root at zero); leave jac out (finite "
                "differences) or pass a finite jac=")
        return J

    def _inverse(self, h: float, J: np.ndarray) -> np.ndarray:
        """(I - h J)^-1, or a _StepFailure if that matrix is singular."""
        return self._inverses([h], J)[0]

    def _inverses(self, hs: list[float], J: np.ndarray) -> list[np.ndarray]:
        """``(I - h J)^-1`` for every ``h`` of ``hs``, in one batched call (LAPACK inverts
        each matrix of the stack alone: the numbers of one call per matrix), or a
        _StepFailure for the first ``h`` whose matrix is singular to working precision."""
        M = self._eye - np.asarray(hs, dtype=float)[:, None, None] * J
        try:
            Minv = np.linalg.inv(M)
        except np.linalg.LinAlgError:
            Minv, ok = None, np.zeros(len(hs), dtype=bool)
        else:
            # the condition number of each M with its rows and columns equilibrated
            # (largest entry 1 in each), so that the units of the states do not matter
            # (|M| r is |M r| exactly, as r > 0: one abs and one product fewer per step)
            with np.errstate(invalid="ignore", over="ignore"):
                A = np.abs(M)
                r = 1.0 / A.max(axis=2)
                Ar = A * r[:, :, None]
                c = 1.0 / Ar.max(axis=1)
                cond = ((Ar * c[:, None, :]).sum(axis=1).max(axis=1)
                        * (np.abs(Minv) / c[:, :, None] / r[:, None, :]).sum(axis=1).max(axis=1))
            ok = np.isfinite(Minv).all(axis=(1, 2)) & (cond <= _SINGULAR)
        if ok.all():
            self.nlu += len(hs)
            return list(Minv)
        bad = int(np.argmin(ok))               # the first singular one
        self.nlu += bad + 1
        raise _StepFailure(
            f"the iteration matrix I - h*J (h = {hs[bad]:g}) is singular to working "
            f"precision: h times an eigenvalue of the Jacobian is (close to) 1, the pole "
            f"of backward Euler's R(z) = 1/(1 - z); choose another dt")

    # -- Newton's method ---------------------------------------------------------------

    def _solve_implicit(self, t_end: float, y_start: np.ndarray, h: float,
                        J: np.ndarray, Minv: np.ndarray) -> np.ndarray:
        """Y with Y = y_start + h f(t_end, Y), by Newton's method from Y = y_start."""
        if self.newton_iterations is not None:
            return self._newton_fixed(t_end, y_start, h, Minv)
        return self._newton_converged(t_end, y_start, h, Minv)

    def _newton_fixed(self, t_end: float, y_start: np.ndarray, h: float,
                      Minv: np.ndarray) -> np.ndarray:
        """``newton_iterations`` Newton iterations with ``Minv``, no convergence test."""
        f = self._single
        Y = y_start
        fixed = self.newton_iterations
        for _ in range(fixed):
            fY = f(t_end, Y)
            Y = Y - Minv @ (Y - y_start - h * fY)
        self.nfev += fixed
        return Y

    def _newton_tolerance(self, y_start: np.ndarray, change: np.ndarray) -> np.ndarray:
        """The size below which every component of a Newton correction is negligible.

        ``1e-10`` of the component's typical size (the largest magnitude it has had in
        the run), plus an absolute part: ``1e-15`` of the larger of the largest typical
        size and the largest change ``h |f(t_end, y_start)|`` of the step. The change
        keeps the tolerance meaningful when every state is still (near) zero: from
        ``y0 = 0`` the typical sizes are 0, and a tolerance from them alone would ask
        for a correction below round-off.
        """
        typical = np.maximum(self._typical, np.abs(y_start))
        scale = max(float(typical.max()), float(np.abs(change).max()))
        return _NEWTON_RTOL * typical + _NEWTON_RTOL * _NEWTON_ABS * scale + 1e-300

    def _newton_converged(self, t_end: float, y_start: np.ndarray, h: float,
                          Minv: np.ndarray) -> np.ndarray:
        """Newton's method iterated until the correction is below the tolerance."""
        f = self._single
        Y = y_start
        fY = f(t_end, Y)
        self.nfev += 1
        residual = Y - y_start - h * fY
        tol = self._newton_tolerance(y_start, residual)   # residual = -h f(t_end, y_start)
        previous = math.inf
        size = math.inf
        for _ in range(_NEWTON_MAX_ITER):
            step = Minv @ residual
            size = float(np.max(np.abs(step) / tol))
            if not math.isfinite(size):
                raise _StepFailure("Newton's method produced a non-finite correction")
            if size <= 1.0:                       # the next correction is negligible
                return Y - step
            if size > _NEWTON_SLOW * previous:    # slow: a Jacobian at this iterate
                Minv = self._inverse(h, self._jacobian(t_end, Y, fY, h))
                step = Minv @ residual
                previous = size
                size = float(np.max(np.abs(step) / tol))
            else:                                 # (the same step: its size is known)
                previous = size
            Y, fY, residual = self._damped(t_end, y_start, h, Y, step, size, Minv, tol)
        raise _StepFailure(
            f"Newton's method did not converge in {_NEWTON_MAX_ITER} iterations (the "
            f"last correction was {size:.3g} times the tolerance): the implicit equation "
            f"may have no solution near the state (a jump in the right-hand side?) or "
            f"dt is too large for it; try a smaller dt")

    def _damped(self, t_end: float, y_start: np.ndarray, h: float, Y: np.ndarray,
                step: np.ndarray, size: float, Minv: np.ndarray,
                tol: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The Newton step, halved while the next correction would grow.

        Deuflhard's monotonicity test, blind to the units of the states: a square root
        near zero makes the plain Newton step jump across the root and back. Returns the
        new iterate, its slope and its residual.
        """
        f = self._single
        damping = 1.0
        for _ in range(12):
            Y_try = Y - damping * step
            f_try = f(t_end, Y_try)
            self.nfev += 1
            r_try = Y_try - y_start - h * f_try
            if float(np.max(np.abs(Minv @ r_try) / tol)) <= size:
                break
            damping *= 0.5
        return Y_try, f_try, r_try

    # -- the step ------------------------------------------------------------------------

    def _implicit_step(self, t: float, t_new: float, h: float) -> np.ndarray:
        raise NotImplementedError

    def _step_impl(self) -> tuple[bool, str | None]:
        t = self.t
        t_new = self._next_time()
        h = t_new - t
        try:
            y_new = self._implicit_step(t, t_new, h)
        except _StepFailure as exc:
            return False, (f"{self.name}: in step {self._k + 1} ending at "
                           f"t = {t_new:.6g} with dt = {self.dt:g}, {exc}.")
        if not self._bounded(y_new):
            return self._fail(t_new, y_new)
        f_new = self._single(t_new, y_new)
        self.nfev += 1
        self.y_old, self.f_old = self.y, self.f
        self.t, self.y, self.f = t_new, y_new, f_new
        np.maximum(self._typical, np.abs(y_new), out=self._typical)
        self._k += 1
        return True, None



class ODE1BE(ImplicitFixedStepSolver):
    """Backward Euler with a fixed step (Simulink ``ode1be``); order 1, implicit.

    Each step solves ``y_new = y + h f(t_new, y_new)`` by Newton's method (from
    ``y_new = y``, with the iteration matrix ``I - h J`` and ``J`` the Jacobian at the
    start of the step). Applied to ``y' = lambda y`` it multiplies ``y`` by
    ``R(z) = 1/(1 - z)``, ``z = h lambda``: ``|R| < 1`` on the whole left half-plane
    (A-stable) and ``R -> 0`` as ``z -> -inf`` (L-stable), so no step makes a decaying
    mode grow; the price is order 1 and strong damping of every mode with
    ``|h lambda|`` not small. ``|R| < 1`` also outside the disk ``|1 - z| <= 1`` of the
    right half-plane: a *growing* mode with ``h lambda > 2`` comes out decaying.

    What MathWorks documents of ``ode1be``: a backward Euler type solver that uses
    Newton's method with a fixed number of iterations per step (the "Number of
    Newton's iterations" of the Solver pane, default 1), so each step has a fixed
    cost, and a Jacobian by perturbation or analytical ("Solver Jacobian method").
    Here ``newton_iterations=None`` (the default) iterates Newton to convergence, so
    the result *is* backward Euler and a failure to converge is reported;
    ``newton_iterations=1`` is the fixed-cost variant (one Newton step from the
    current state: the linearly implicit Euler method, identical on a linear model).

    Calls per step: the Jacobian (``n`` calls by finite differences, or one ``jac``),
    one per Newton iteration, and one for the slope at the step end (dense output and
    the next Jacobian). Dense output: linear.
    """

    name = "ODE1BE (backward Euler)"
    order = 1
    n_stages = 1
    _default_newton_iterations = None

    def _implicit_step(self, t, t_new, h):
        J = self._jacobian(t, self.y, self.f, h)
        Minv = self._inverse(h, J)
        return self._solve_implicit(LeftLimit(t_new), self.y, h, J, Minv)

    def _dense_output_impl(self):
        return LinearDenseOutput(self.t_old, self.t, self.y_old, self.y, self.f_old, self.f)


class ODE14X(ImplicitFixedStepSolver):
    """Implicit Euler with extrapolation (Simulink ``ode14x``); order 1 to 4.

    **What MathWorks documents.** ``ode14x`` is an implicit fixed-step solver that
    computes the next state "as an implicit function of the state and the state
    derivative at the next time step" with "a combination of Newton's method and
    extrapolation from the current value". Its dialog parameters are the
    "Extrapolation order" (1, 2, 3 or 4; default 4; higher is more accurate and more
    expensive) and the "Number of Newton's iterations" (default 1); the Jacobian is
    computed by perturbation or analytically ("Solver Jacobian method"). The
    documentation does not give the algorithm.

    **This implementation (our reading).** The name's "1-4 x" and the parameters fit
    the classical extrapolation of the implicit Euler method (Deuflhard's, and Hairer
    and Wanner's SEULEX, with a fixed step): for ``p = extrapolation_order`` the step
    ``h`` is covered by ``j = 1, 2, ..., p`` implicit Euler substeps of ``h/j`` (the
    harmonic sequence), each substep's equation solved by ``newton_iterations`` Newton
    iterations from the substep's starting value with the matrix ``I - (h/j) J``
    (``J`` the Jacobian at the start of the step), and the ``p`` results ``Y_1 ... Y_p``
    are combined by Aitken-Neville (Richardson) extrapolation in ``h`` into ``T_pp``,
    of order ``p``. With one Newton iteration each substep is a linearly implicit
    Euler step; on a linear model it is exact implicit Euler whatever the number of
    iterations. Whether Simulink's ``ode14x`` uses this sequence, this Jacobian and
    this starting value is not documented: expect agreement in order and stability
    behaviour, not to the last digit.

    Stability (``y' = lambda y``): ``R(z)`` is the extrapolation of ``(1 - z/j)^-j``.
    Orders 1 and 2 are A-stable; orders 3 and 4 are stable on all of the left
    half-plane except a sliver along the imaginary axis (A(alpha)-stable, alpha just
    under 90 degrees: ``|R(1.2i)| = 1.005`` for order 4). ``R(z) -> 0`` as
    ``z -> -inf`` for every order.

    The parameters are those of :class:`ImplicitFixedStepSolver` and these two.

    Parameters
    ----------
    extrapolation_order : int, default 4
        ``p`` in 1-4 (Simulink's "Extrapolation order"). 1 is the linearly implicit
        (or, with ``newton_iterations=None``, the exact) backward Euler method.
    newton_iterations : int or None, default 1
        As Simulink's default; ``None`` iterates each substep to convergence.

    Calls per step: the Jacobian (``n`` calls by finite differences), ``p(p+1)/2``
    substeps of ``newton_iterations`` calls each, ``p`` matrix inversions, and one call
    for the slope at the step end. Dense output: cubic Hermite.
    """

    name = "ODE14X (implicit Euler extrapolation)"
    order = 4
    n_stages = 1
    _default_newton_iterations = 1
    _options_hint = ("dt= (the fixed step), exact=, jac=, newton_iterations= and "
                     "extrapolation_order=")

    def __init__(self, fun, t0, y0, t_bound, dt=None, exact=False, vectorized=False,
                 jac=None, newton_iterations="default", extrapolation_order=4,
                 **extraneous):
        if (isinstance(extrapolation_order, bool)
                or not isinstance(extrapolation_order, (int, np.integer))
                or not 1 <= extrapolation_order <= 4):
            raise ValueError(f"extrapolation_order must be 1, 2, 3 or 4 (Simulink's "
                             f"'Extrapolation order'), got {extrapolation_order!r}")
        super().__init__(fun, t0, y0, t_bound, dt=dt, exact=exact, vectorized=vectorized,
                         jac=jac, newton_iterations=newton_iterations, **extraneous)
        self.order = int(extrapolation_order)
        self.name = f"ODE14X (implicit Euler extrapolation, order {self.order})"

    def _implicit_step(self, t, t_new, h):
        y = self.y
        J = self._jacobian(t, y, self.f, h)
        rows: list[list[np.ndarray]] = []
        Minvs = self._inverses([h / j for j in range(1, self.order + 1)], J)
        for j in range(1, self.order + 1):
            hj = h / j
            Minv = Minvs[j - 1]
            Y = y
            for i in range(1, j + 1):
                ti = LeftLimit(t_new) if i == j else t + i * hj
                Y = self._solve_implicit(ti, Y, hj, J, Minv)
            row = [Y]
            for k in range(1, j):   # Aitken-Neville for the harmonic sequence n_j = j
                row.append(row[k - 1] + (row[k - 1] - rows[-1][k - 1]) / (j / (j - k) - 1.0))
            rows.append(row)
        return rows[-1][-1]
