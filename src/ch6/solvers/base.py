"""The fixed-step contract shared by every solver of :mod:`ch6.solvers`.

:class:`FixedStepSolver` checks the input (``dt``, ``t_span``, ``y0``, the options and
the right-hand side's values), lays out the step grid, takes the steps, reports failures
and hands out the dense output. A solver family adds only ``_step_impl`` (one step) and,
where it differs from the cubic Hermite one, ``_dense_output_impl``. This module is the
one place that uses a private class of scipy (``ConstantDenseOutput``, for a run of
zero length) and the one place that looks at how ``solve_ivp`` drives a solver (block
steps, below).

Block steps. ``solve_ivp`` called with ``t_eval`` (and without ``events``) reads a solver
only through its dense output at the points of ``t_eval``; its own bookkeeping per
``step()`` call (a ``searchsorted`` on ``t_eval``, a slice, an interpolant) then costs
about as much as an RK4 step of a small model. So there, and only there, a solver whose
dense output is the cubic Hermite one takes up to ``BLOCK_STEPS`` steps per ``step()``
call and hands out one interpolant over all of them (:class:`BlockHermiteDenseOutput`),
which gives every point the same value, bit for bit, as the one-step interpolant of the
step that holds it. The steps themselves are the same steps. A block ends early before
a step that fails, so the failure is reported from the same step as without blocks. The
mode is read once, at the first step, from the calling ``solve_ivp``'s arguments; any
other caller (a loop calling ``step()``, ``solve_ivp`` without ``t_eval`` or with
``events``) gets one step per call. ``tests/solvers/test_block_steps.py`` checks this,
and fails if a scipy release changes ``solve_ivp`` so that the mode no longer engages.
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction
from typing import Any, Callable

import numpy as np
from scipy.integrate import DenseOutput, OdeSolver, solve_ivp
from scipy.integrate._ivp.base import ConstantDenseOutput

from .dense import BlockHermiteDenseOutput, HermiteDenseOutput

__all__ = ["LeftLimit", "FixedStepSolver"]

#: Adaptive-only options of solve_ivp that the fixed-step solvers accept and ignore.
_IGNORED_OPTIONS = frozenset({"rtol", "atol", "max_step", "first_step", "jac", "jac_sparsity",
                              "lband", "uband", "min_step"})

#: A state component beyond this magnitude means the run grows without bound. Its square
#: (1e200) is far from float overflow (1.8e308), so the check ``y.dot(y) <= _BOUND_SQ``
#: itself cannot overflow unless one step multiplies the state by more than 1e54.
_BOUND = 1e100
_BOUND_SQ = _BOUND * _BOUND

#: Steps per ``step()`` call where solve_ivp reads only ``t_eval`` (see the module text).
BLOCK_STEPS = 64


def _block_steps(solver: "FixedStepSolver", caller: Any) -> int:
    """How many steps ``solver.step()`` may take per call, from the frame that calls it:
    ``BLOCK_STEPS`` when that is scipy's ``solve_ivp`` with ``t_eval`` and no ``events``,
    and the solver's dense output is the per-step cubic Hermite one; else 1."""
    if (caller is None or caller.f_code is not solve_ivp.__code__
            or type(solver)._dense_output_impl is not FixedStepSolver._dense_output_impl):
        return 1
    args = caller.f_locals
    if args.get("t_eval", None) is None or args.get("events", None) is not None:
        return 1
    return BLOCK_STEPS


def _describe(value: Any) -> str:
    if value is None:
        return "None"
    shape = getattr(value, "shape", None)
    if shape is not None:
        return f"an array of shape {tuple(shape)}"
    try:
        return f"{len(value)} value(s)"
    except TypeError:
        return f"a {type(value).__name__}"


def _check_rhs_value(raw: Any, n: int, t: float, dtype: Any) -> np.ndarray:
    """What a right-hand side returned, as a float array of shape (n,), or a clear error."""
    if raw is None:
        raise TypeError(f"the right-hand side fun(t, y) returned None at t = {float(t):g}: "
                        f"it must return the {n} derivative(s) of the state, e.g. "
                        f"`return np.array([...])` (is a `return` missing?)")
    try:
        arr = np.asarray(raw, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"the right-hand side fun(t, y) returned {_describe(raw)} at "
                        f"t = {float(t):g}, not numbers ({exc}); return a sequence of "
                        f"{n} float derivative(s), one per state") from None
    if arr.shape != (n,) and not (n == 1 and arr.shape == ()):
        count = arr.size if arr.ndim <= 1 else None
        what = f"{count} value(s)" if count is not None else f"an array of shape {arr.shape}"
        raise ValueError(f"the right-hand side fun(t, y) returned {what} for a state of "
                         f"{n}: it must return one derivative per state, in the order of "
                         f"y0 (a flat sequence of length {n})")
    return arr


class LeftLimit(float):
    """A time value approached from the left.

    The solvers pass the time of a stage that sits at the *end* of a step as a
    ``LeftLimit``. It is an ordinary ``float`` with the same value (arithmetic on it
    gives plain floats), so a model's smooth terms see the exact time. Source blocks in
    :mod:`ch6.blocks` check for it and, at an edge that falls on this time, return the
    value from *before* the edge.
    """

    __slots__ = ()

    def __repr__(self) -> str:
        return f"LeftLimit({float(self)!r})"


def _as_fraction(x: float) -> Fraction | None:
    """Return the short rational that rounds to ``x``, or None if there is none."""
    if not math.isfinite(x):
        return None
    frac = Fraction(x).limit_denominator(10**9)
    return frac if float(frac) == x else None


class _Grid:
    """Step times ``t0 + k*direction*dt`` computed from ``k`` without accumulation."""

    def __init__(self, t0: float, dt: float, direction: float) -> None:
        self.t0 = t0
        self.step = direction * dt
        f0, fd = _as_fraction(t0), _as_fraction(dt)
        if f0 is not None and fd is not None:
            den = f0.denominator * fd.denominator // math.gcd(f0.denominator, fd.denominator)
            self._num0 = f0.numerator * (den // f0.denominator)
            self._numd = int(direction) * fd.numerator * (den // fd.denominator)
            self._den = den
            self.rational = True
        else:
            self.rational = False

    def __call__(self, k: int) -> float:
        if self.rational:
            return (self._num0 + k * self._numd) / self._den  # int / int: correctly rounded
        return self.t0 + k * self.step

    def steps_in(self, span: float, dt: float) -> tuple[int, bool]:
        """Number of steps needed to cover ``span`` (> 0) and whether it is whole."""
        ratio = span / dt
        nearest = round(ratio)
        if nearest >= 1 and abs(ratio - nearest) <= 1e-9 * max(1.0, ratio):
            return int(nearest), True
        return int(math.ceil(ratio)), False


def _check_dt(dt: Any, solver: str) -> float:
    """``dt`` as a finite positive float, or a ValueError that says how to pass it."""
    if dt is None:
        raise ValueError(f"{solver} is a fixed-step solver: pass the step as dt=..., e.g. "
                         f"solve_ivp(fun, t_span, y0, method={solver}, dt=1e-3)")
    try:
        dt = float(dt)
    except (TypeError, ValueError):
        raise ValueError(f"dt must be a positive number of seconds, got dt={dt!r}") from None
    if not math.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be a finite positive step, got dt={dt!r}; "
                         f"choose e.g. dt=1e-3 (a fraction of the fastest time constant)")
    return dt


def _check_span_and_state(t0: Any, t_bound: Any, y0: Any) -> None:
    """A ValueError unless ``t0``, ``t_bound`` and a numeric ``y0`` are finite."""
    for name, value in (("t0", t0), ("t_end", t_bound)):
        try:
            ok = math.isfinite(float(value))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"t_span must be two finite times (t0, t_end), got "
                             f"{name} = {value!r}")
    y0_arr = np.asarray(y0)
    if y0_arr.dtype.kind in "biuf" and not np.isfinite(y0_arr).all():
        raise ValueError(f"the initial state y0 must be finite, got {y0!r}")


class FixedStepSolver(OdeSolver):
    """Base class of the fixed-step solvers, explicit and implicit.

    It holds the contract every solver of :mod:`ch6.solvers` keeps: the checks of bad
    input, the step grid, the edge rule (:class:`LeftLimit`), the blow-up check and the
    failure messages. A subclass supplies one step (``_step_impl``) and, if not the
    cubic Hermite one, its dense output.

    Parameters
    ----------
    fun : callable
        Right-hand side ``fun(t, y)``, as for :func:`scipy.integrate.solve_ivp`.
    t0 : float
        Initial time.
    y0 : array_like, shape (n,)
        Initial state.
    t_bound : float
        Final time; the run ends exactly here.
    dt : float
        The fixed step (Simulink's "Fixed-step size"). Required, finite and positive.
    exact : bool, default False
        If True, raise :class:`ValueError` unless ``t_bound - t0`` is a whole number of
        steps. If False, the last step is shortened to end at ``t_bound``.
    vectorized : bool, default False
        As for ``solve_ivp`` (only used through the single-point wrapper).
    **extraneous
        ``rtol``, ``atol``, ``max_step``, ``first_step`` and other options that only
        adaptive solvers use are accepted and ignored, so code written for the adaptive
        solvers runs unchanged. Any other unknown option raises :class:`TypeError`.

    Attributes
    ----------
    dt : float
        The step.
    n_steps : int
        The number of steps the run takes (the last may be shortened).
    """

    order: int
    name: str = ""
    #: The number of new RHS evaluations per step.
    n_stages: int
    #: The options the class takes, for the error message on an unknown one.
    _options_hint = "dt= (the fixed step) and exact="
    #: Adaptive-only options this class accepts and ignores.
    _ignored_options = _IGNORED_OPTIONS

    def __init__(self, fun: Callable, t0: float, y0: Any, t_bound: float,
                 dt: float | None = None, exact: bool = False, vectorized: bool = False,
                 **extraneous: Any) -> None:
        unknown = set(extraneous) - self._ignored_options
        if unknown:
            raise TypeError(f"{type(self).__name__} got unexpected option(s) "
                            f"{sorted(unknown)}; it takes {self._options_hint}")
        dt = _check_dt(dt, type(self).__name__)
        _check_span_and_state(t0, t_bound, y0)
        super().__init__(fun, t0, y0, t_bound, vectorized)
        self.dt = dt
        self._lay_out_grid(float(t0), float(t_bound), exact)
        self._k = 0
        self.direction = float(self.direction)  # a Python float is cheaper in the step loop
        self._first_slope(fun, vectorized)
        self.nfev = 1
        self.y_old = None
        self.f_old = None
        self._factors: dict = {}   # a step's constant factors per h (ODE4._step_impl)
        self._block = 0          # steps per step() call: decided at the first call
        self._block_data: tuple | None = None   # (ts, ys, fs) of the last block step

    def _lay_out_grid(self, t0: float, t_bound: float, exact: bool) -> None:
        """The step grid and ``n_steps``; with ``exact``, a whole number of steps or an error."""
        dt = self.dt
        span = abs(t_bound - t0)
        self._grid = _Grid(t0, dt, float(self.direction))
        if span == 0:
            self.n_steps = 0
            return
        self.n_steps, whole = self._grid.steps_in(span, dt)
        if exact and not whole:
            raise ValueError(
                f"exact=True but the span {span!r} s is {span / dt:.6g} steps of dt={dt!r}, "
                f"not a whole number: choose dt = span/N or t_end = t0 + N*dt, "
                f"or drop exact=True to allow a shortened last step")

    def _first_slope(self, fun: Callable, vectorized: bool) -> None:
        """The slope at ``t0`` (checked), and the single-point RHS the steps call."""
        if vectorized:
            self._single = self.fun_single
            self.f = _check_rhs_value(self._single(self.t, self.y), self.n, self.t,
                                      self.y.dtype)
            return
        # scipy wraps fun in np.asarray(...) on every call. If fun already returns a
        # float array of the state's shape, call it directly (saves ~1 us per call);
        # otherwise every value it returns is checked (None, wrong count).
        raw = fun(self.t, self.y)
        self.f = _check_rhs_value(raw, self.n, self.t, self.y.dtype)
        fast = (type(raw) is np.ndarray and raw.dtype == self.y.dtype
                and raw.shape == self.y.shape)
        self._single = fun if fast else self._checked(fun)

    def _checked(self, fun: Callable) -> Callable:
        n, dtype = self.n, self.y.dtype

        def checked(t, y):
            return _check_rhs_value(fun(t, y), n, t, dtype)
        checked._ch6_checked = True
        return checked

    def _diagnose(self) -> None:
        """A step raised TypeError/ValueError: if the RHS returned nonsense, say so.

        The fast path calls ``fun`` unchecked; re-run the step with every value checked,
        which raises the clear error at the call that returned None or a wrong count.
        """
        if self._single is self.fun_single or getattr(self._single, "_ch6_checked", False):
            return  # values are already checked (or vectorized): the error is the model's
        _check_rhs_value(self.f, self.n, self.t, self.y.dtype)  # the slope kept from last step
        self._single = self._checked(self._single)
        self._step_impl()

    def step(self) -> str | None:
        """Take one fixed step (a leaner version of :meth:`OdeSolver.step`); under
        ``solve_ivp`` with ``t_eval``, up to ``BLOCK_STEPS`` of them (module text)."""
        if self.status != "running":
            raise RuntimeError("Attempt to step on a failed or finished solver.")
        t = self.t
        if self.n == 0 or t == self.t_bound:
            self.t_old = t
            self.t = self.t_bound
            self.status = "finished"
            return None
        if self._block != 1:
            if not self._block:
                self._block = _block_steps(self, sys._getframe(1))
            if self._block > 1:
                return self._step_block(t)
        success, message = self._checked_step()
        if not success:
            self.status = "failed"
            return message
        self.t_old = t
        if self._k >= self.n_steps:
            self.status = "finished"
        return None

    def _checked_step(self) -> tuple[bool, str | None]:
        """``_step_impl`` with the clear errors and numpy's warnings as failures."""
        try:
            return self._step_impl()
        except (TypeError, ValueError):
            self._diagnose()   # raises a clear error if the RHS returned nonsense
            raise
        except (RuntimeWarning, FloatingPointError) as exc:  # numpy warnings as errors
            success, message = self._fail(self._next_time())
            return success, f"{message} (numpy: {exc})"

    def _step_block(self, t: float) -> str | None:
        """Up to ``self._block`` steps from ``t``; a failing step ends the block before
        it (and fails on the next call), so a failure is the same as step by step."""
        ts, ys, fs = [t], [self.y], [self.f]
        last = min(self.n_steps, self._k + self._block)
        while self._k < last:
            success, message = self._checked_step()
            if not success:
                if len(ts) == 1:
                    self.status = "failed"
                    return message
                break
            ts.append(self.t)
            ys.append(self.y)
            fs.append(self.f)
        self.t_old = t
        self._block_data = (ts, ys, fs) if len(ts) > 2 else None
        if self._k >= self.n_steps:
            self.status = "finished"
        return None

    def _next_time(self) -> float:
        k = self._k + 1
        return self.t_bound if k >= self.n_steps else self._grid(k)

    def _fail(self, t_new: float, y_new: np.ndarray | None = None) -> tuple[bool, str]:
        if y_new is not None and np.isfinite(y_new).all():
            what = (f"grew without bound (a state component beyond {_BOUND:.0e} in "
                    f"magnitude)")
        else:
            what = "became non-finite (NaN or inf)"
        return False, (
            f"{self.name}: the state {what} in step {self._k + 1} "
            f"ending at t = {t_new:.6g} with dt = {self.dt:g}. The step may exceed the "
            f"stability limit of {self.name} for this system: try a smaller dt, or check "
            f"the model for a division by zero or a root of a negative number.")

    @staticmethod
    def _bounded(y_new: np.ndarray) -> bool:
        """True if every component is finite and within ``_BOUND`` (cheap: one dot)."""
        try:
            return y_new.dot(y_new) <= _BOUND_SQ   # False for NaN and inf as well
        except (RuntimeWarning, FloatingPointError):  # overflow with warnings as errors
            return False

    def _step_impl(self) -> tuple[bool, str | None]:
        """One step: ``(True, None)``, or ``(False, message)`` (see ``_fail``)."""
        raise NotImplementedError

    def dense_output(self) -> DenseOutput:
        """Interpolant over the last step (see the class table for its kind)."""
        t_old = self.t_old
        if t_old is None:
            raise RuntimeError("Dense output is available after a successful step was made.")
        if self.t == t_old or self.n == 0:
            return ConstantDenseOutput(t_old, self.t, self.y)
        if self._block_data is not None and self._block_data[0][0] == t_old:
            return BlockHermiteDenseOutput(*self._block_data)
        return self._dense_output_impl()

    def _dense_output_impl(self) -> DenseOutput:
        return HermiteDenseOutput(self.t_old, self.t, self.y_old, self.y, self.f_old, self.f)
