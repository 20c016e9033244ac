"""The explicit Runge-Kutta family: Simulink's ``ode1`` ... ``ode5`` with their tableaux.

:class:`ExplicitRungeKutta` takes a step from a Butcher tableau ``(A, B, C)``; each
method is a subclass that sets the tableau (read by :mod:`ch6.stability` too) and, where
it is the hot path, writes its step out.
"""

from __future__ import annotations

import numpy as np

from .base import _BOUND_SQ, FixedStepSolver, LeftLimit
from .dense import LinearDenseOutput, PolyDenseOutput

__all__ = ["ExplicitRungeKutta", "ODE1", "ODE2", "ODE3", "ODE4", "ODE5"]


class ExplicitRungeKutta(FixedStepSolver):
    """Base class of the explicit fixed-step Runge-Kutta solvers ``ODE1`` ... ``ODE5``.

    The parameters are those of :class:`FixedStepSolver`. A subclass sets its Butcher
    tableau: ``A`` (strictly lower triangular), the weights ``B`` and the nodes ``C``, and
    ``n_stages``, the number of new right-hand-side calls per step. A stage with node 1
    sits at the step end and is evaluated at a :class:`LeftLimit`.
    """

    #: Butcher tableau of the method (set by subclasses).
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray

    def _step_impl(self) -> tuple[bool, str | None]:
        t = self.t
        t_new = self._next_time()
        h = t_new - t
        y = self.y
        f = self._single
        K = [self.f]
        for i in range(1, self.n_stages):
            ci = self.C[i]
            ti = LeftLimit(t_new) if ci == 1.0 else t + ci * h
            K.append(f(ti, y + h * np.dot(self.A[i, :i], K)))
        y_new = y + h * np.dot(self.B, K)
        if not self._bounded(y_new):
            self.nfev += self.n_stages - 1     # the stages were evaluated
            return self._fail(t_new, y_new)
        f_new = f(t_new, y_new)
        self.nfev += self.n_stages
        self._K = K
        self.y_old, self.f_old = y, self.f
        self.t, self.y, self.f = t_new, y_new, f_new
        self._k += 1
        return True, None


class ODE1(ExplicitRungeKutta):
    """Forward Euler with a fixed step (Simulink ``ode1``); order 1, 1 evaluation per step."""

    name = "ODE1 (Euler)"
    order = 1
    n_stages = 1
    A = np.zeros((1, 1))
    B = np.array([1.0])
    C = np.array([0.0])

    def _step_impl(self):
        t = self.t
        t_new = self._next_time()
        y_new = self.y + (t_new - t) * self.f
        if not self._bounded(y_new):
            return self._fail(t_new, y_new)
        self.y_old, self.f_old = self.y, self.f
        self.t, self.y = t_new, y_new
        self.f = self._single(t_new, y_new)
        self.nfev += 1
        self._k += 1
        return True, None

    def _dense_output_impl(self):
        return LinearDenseOutput(self.t_old, self.t, self.y_old, self.y, self.f_old, self.f)


class ODE2(ExplicitRungeKutta):
    """Heun's method with a fixed step (Simulink ``ode2``); order 2, 2 evaluations per step."""

    name = "ODE2 (Heun)"
    order = 2
    n_stages = 2
    A = np.array([[0.0, 0.0], [1.0, 0.0]])
    B = np.array([0.5, 0.5])
    C = np.array([0.0, 1.0])


class ODE3(ExplicitRungeKutta):
    """Bogacki-Shampine with a fixed step (Simulink ``ode3``); order 3, 3 evaluations per step.

    The method's fourth (FSAL) stage is the slope at the step end, which is the next
    step's first stage, so it costs nothing extra.
    """

    name = "ODE3 (Bogacki-Shampine)"
    order = 3
    n_stages = 3
    A = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.75, 0.0]])
    B = np.array([2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0])
    C = np.array([0.0, 0.5, 0.75])


#: 2.0 as a 0-d array (see ODE4._step_impl).
_TWO = np.array(2.0)


class ODE4(ExplicitRungeKutta):
    """Classical fourth-order Runge-Kutta with a fixed step (Simulink ``ode4``).

    Order 4, 4 right-hand-side evaluations per step (``k2``, ``k3``, ``k4`` and the slope
    at the step end, which is the next step's ``k1``), plus one at the start. The dense
    output is the cubic Hermite interpolant of the step values and slopes (order 4 with
    the step values of an order-4 method); grid points return the step values exactly.

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.integrate import solve_ivp
    >>> from ch6 import ODE4
    >>> sol = solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=ODE4, dt=0.01)
    >>> y1 = sol.y[0, -1]
    >>> print(f"{y1:.10f} error {abs(y1 - np.exp(-1)):.1e} nfev {sol.nfev}")
    0.3678794412 error 3.1e-11 nfev 401
    """

    name = "ODE4 (RK4)"
    order = 4
    n_stages = 4
    A = np.array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1.0, 0]], dtype=float)
    B = np.array([1.0, 2.0, 2.0, 1.0]) / 6.0
    C = np.array([0.0, 0.5, 0.5, 1.0])

    def _step_impl(self):
        # Written out (not the generic tableau loop): this is the hot path of every
        # notebook, and each numpy call on a tiny array costs about a microsecond. An
        # array times a Python float converts the float first (a third of the call);
        # times a 0-d array it does not, and the product is the same IEEE one. So the
        # step's factors are 0-d arrays, made once per distinct h (on the exact grid
        # t_new - t takes only a few values, an ulp apart) and kept in _factors.
        t = self.t
        k = self._k + 1
        t_new = self.t_bound if k >= self.n_steps else self._grid(k)
        h = t_new - t
        try:
            a_h, a_hh, a_h6 = self._factors[h]
        except KeyError:
            a_h, a_hh, a_h6 = self._new_factors(h)
        y = self.y
        f = self._single
        k1 = self.f
        tm = t + 0.5 * h
        k2 = f(tm, y + a_hh * k1)
        k3 = f(tm, y + a_hh * k2)
        k4 = f(LeftLimit(t_new), y + a_h * k3)
        y_new = y + a_h6 * (k1 + k4 + _TWO * (k2 + k3))
        try:
            bounded = y_new.dot(y_new) <= _BOUND_SQ  # False for NaN/inf; cannot overflow
        except (RuntimeWarning, FloatingPointError):  # unless a step grows it by > 1e54
            bounded = False
        if not bounded:
            self.nfev += 3                     # k2, k3, k4 were evaluated
            return self._fail(t_new, y_new)
        self.y_old = y
        self.f_old = k1
        self.t = t_new
        self.y = y_new
        self.f = f(t_new, y_new)
        self.nfev += 4
        self._k = k
        return True, None

    def _new_factors(self, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """h, h/2 and h/6 as 0-d arrays, kept for the next step of the same h."""
        factors = self._factors
        if len(factors) > 64:         # not a fixed-step grid after all: do not pile up
            factors.clear()
        factors[h] = (np.array(h), np.array(0.5 * h), np.array(h / 6.0))
        return factors[h]


class ODE5(ExplicitRungeKutta):
    """Dormand-Prince 5(4) used with a fixed step (Simulink ``ode5``); order 5.

    Six evaluations per step; the seventh (FSAL) stage is the slope at the step end and is
    the next step's first stage. Dense output: the Dormand-Prince quartic interpolant
    (the one :class:`scipy.integrate.RK45` uses).
    """

    name = "ODE5 (Dormand-Prince)"
    order = 5
    n_stages = 6
    C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1])
    A = np.array([
        [0, 0, 0, 0, 0],
        [1 / 5, 0, 0, 0, 0],
        [3 / 40, 9 / 40, 0, 0, 0],
        [44 / 45, -56 / 15, 32 / 9, 0, 0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ])
    A = np.hstack([A, np.zeros((6, 1))])
    B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
    # Dense-output coefficients of Dormand-Prince (Shampine 1986), as in scipy's RK45.
    P = np.array([
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ])

    def _dense_output_impl(self):
        K = np.array(self._K + [self.f])  # shape (7, n)
        Q = K.T @ self.P
        return PolyDenseOutput(self.t_old, self.t, self.y_old, self.y, self.f_old, self.f, Q)
