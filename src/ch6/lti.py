"""Linear time-invariant helpers: Simulink's Transfer Fcn and State-Space blocks, and
the Python twin of MATLAB's ``lsim``.

* :class:`StateSpace` holds ``A, B, C, D`` (from matrices or from a transfer function,
  as ``tf2ss`` realises it) and turns them into an ODE right-hand side driven by a block
  input: what the Transfer Fcn or State-Space block does inside a Simulink model.
* :func:`lsim` simulates a system for a sampled input, as MATLAB ``lsim(sys, u, t, x0)``
  does, with the input hold stated explicitly.
* :func:`fit_sinusoid` measures the amplitude and phase of a steady sinusoidal response,
  to compare with ``|G(jω)|`` and ``arg G(jω)``.

MATLAB and scipy differ in how they join the input samples. MATLAB's ``lsim`` chooses by
itself: it holds a non-smooth input (a pulse made of ``Fa(1:51) = 8``) constant from one
sample to the next (zero-order hold, ZOH) and interpolates a smooth one linearly
(first-order hold, FOH). scipy's ``lsim`` interpolates linearly unless told otherwise.
:func:`lsim` makes the choice a required decision: ``hold="zoh"`` or ``hold="foh"``.
"""

from __future__ import annotations

import sys as _sys
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np


def _signal():
    """scipy.signal, imported when first needed (it takes about a second to import, and
    most pages use only the state-space helpers)."""
    from scipy import signal
    return signal

__all__ = ["StateSpace", "lsim", "fit_sinusoid", "HOLDS"]


def _matrix(a: Any, name: str) -> np.ndarray:
    m = np.atleast_2d(np.asarray(a, dtype=float))
    if m.ndim != 2:
        raise ValueError(f"{name} must be a matrix (2-D), got shape {np.shape(a)}")
    return m


@dataclass(frozen=True)
class StateSpace:
    """A state-space model ``x' = A x + B u``, ``y = C x + D u`` (Simulink State-Space block).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    C : array_like, shape (p, n)
    D : array_like, shape (p, m)

    Examples
    --------
    >>> G = StateSpace.from_tf([1.0], [0.5, 3.0])   # Transfer Fcn 1/(0.5 s + 3)
    >>> G.A, G.B, G.C, G.D
    (array([[-6.]]), array([[1.]]), array([[2.]]), array([[0.]]))
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def __post_init__(self) -> None:
        A, B, C, D = (_matrix(m, k) for m, k in zip((self.A, self.B, self.C, self.D), "ABCD"))
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValueError(f"A must be square, got shape {A.shape}")
        if B.shape[0] != n:
            if B.shape == (1, n):  # a row given for a single-input column
                B = B.T
            else:
                raise ValueError(f"B must have {n} rows (one per state), got shape {B.shape}")
        if C.shape[1] != n:
            raise ValueError(f"C must have {n} columns (one per state), got shape {C.shape}")
        if D.shape == (1, 1) and (C.shape[0], B.shape[1]) != (1, 1) and D[0, 0] == 0:
            D = np.zeros((C.shape[0], B.shape[1]))   # MATLAB's D = 0 shorthand
        if D.shape != (C.shape[0], B.shape[1]):
            raise ValueError(f"D must have shape {(C.shape[0], B.shape[1])} (outputs x inputs), "
                             f"got {D.shape}")
        for k, m in zip("ABCD", (A, B, C, D)):
            object.__setattr__(self, k, m)

    @classmethod
    def from_tf(cls, num: Sequence[float], den: Sequence[float]) -> "StateSpace":
        """Realise the transfer function ``num(s)/den(s)`` (coefficients in descending
        powers of s, as in MATLAB ``tf(num, den)``) in controller canonical form."""
        den = np.atleast_1d(np.asarray(den, dtype=float))
        num = np.atleast_1d(np.asarray(num, dtype=float))
        if den.size == 0 or den[0] == 0:
            raise ValueError("den must start with a non-zero coefficient of the highest power of s")
        if num.size > den.size:
            raise ValueError("improper transfer function: the numerator degree exceeds the "
                             "denominator's")
        if not (np.isfinite(num).all() and np.isfinite(den).all()):
            raise ValueError(f"num and den must be finite coefficients, got {num} and {den}")
        # scipy.signal.tf2ss's arithmetic, written out (importing scipy.signal takes about
        # a second, and a Transfer Fcn block is realised on pages that never call lsim):
        # both normalised by den[0], num padded with zeros to den's length, and
        # A = [-den[1:]; I 0], B = e1, C = num[1:] - num[0] den[1:], D = num[0].
        # (Unlike scipy, a tiny leading numerator coefficient, |b| <= 1e-14 after the
        # normalisation, is kept as given, as MATLAB's tf keeps it; scipy drops it with a
        # BadCoefficients warning. Exact zeros give the same matrices either way.)
        num, den = num / den[0], den / den[0]
        num = np.concatenate([np.zeros(den.size - num.size), num])
        K = den.size
        if K == 1:  # a gain: no state (scipy's 1x1 zero A, B and C)
            return cls(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), num[None, :1])
        A = np.vstack([-den[None, 1:], np.eye(K - 2, K - 1)])
        return cls(A, np.eye(K - 1, 1), (num[1:] - num[0] * den[1:])[None, :],
                   num[None, :1])

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.B.shape[1]

    def to_scipy(self) -> Any:
        """The same model as a :class:`scipy.signal.StateSpace`."""
        return _signal().StateSpace(self.A, self.B, self.C, self.D)

    def output(self, x: np.ndarray, u: Any) -> np.ndarray:
        """``C x + D u``. ``x`` may be one state (n,) or a trajectory (n, N), and ``u``
        the matching input values (m,) or (m, N) (a scalar input may be given as (N,))."""
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        if x.ndim == 2 and u.ndim == 1 and self.n_inputs == 1 and u.shape[0] == x.shape[1]:
            u = u[None, :]
        elif u.ndim == 0:
            u = u[None]
        return self.C @ x + self.D @ u

    def rhs(self, u: Callable[[float], Any] | None = None
            ) -> Callable[[float, np.ndarray], np.ndarray]:
        """The right-hand side ``f(t, x) = A x + B u(t)`` for ``solve_ivp``.

        Parameters
        ----------
        u : callable, optional
            The input as a function of time (for example a :mod:`ch6.blocks` source
            with its parameters bound). ``None`` means no input (``u = 0``).
        """
        A = self.A
        if u is None:
            return lambda t, x: A @ x
        if self.n_inputs == 1:
            b = self.B[:, 0].copy()
            return lambda t, x: A @ x + b * u(t)
        B = self.B
        return lambda t, x: A @ x + B @ np.asarray(u(t), dtype=float)


#: The input holds :func:`lsim` offers (one must be chosen).
HOLDS = ("zoh", "foh")


def lsim(sys: Any, u: Any, t: Any, x0: Any = None, *, hold: str | None = None
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Python twin of MATLAB ``[y, t, x] = lsim(sys, u, t, x0)``.

    Parameters
    ----------
    sys : StateSpace, scipy.signal.lti, or tuple
        The system: a :class:`StateSpace`, a scipy LTI object, ``(num, den)`` as in
        MATLAB ``tf(num, den)``, or ``(A, B, C, D)`` as in ``ss(A, B, C, D)``.
    u : array_like, shape (N,) or (N, m)
        Input samples at the times ``t`` (MATLAB's column convention: one row per time).
    t : array_like, shape (N,)
        Evenly spaced sample times, starting at 0 as in MATLAB.
    x0 : array_like, optional
        Initial state (zero if omitted). For a transfer function it refers to the
        controller-canonical realisation, as MATLAB's does to its own; give the system as
        a state-space model when the initial state matters.
    hold : {"zoh", "foh"}, required (keyword)
        How the input is joined between samples (there is no default: MATLAB picks one
        by itself from the input, so a twin must say which it means): ``"zoh"`` holds each
        sample until the next (what MATLAB chooses for a pulse or a step, and the exact
        discretisation for piecewise-constant inputs); ``"foh"`` interpolates linearly
        (what MATLAB chooses for a smooth input and scipy's default).

    Returns
    -------
    y : ndarray, shape (N,) or (N, p)
        Outputs at ``t`` (one column per output; a vector for a single output).
    t : ndarray, shape (N,)
    x : ndarray, shape (N, n)
        States at ``t``.

    Raises
    ------
    TypeError
        If ``hold`` is not given (it names the two choices).
    ValueError
        If ``hold`` is neither choice; if ``u`` is a single number (give one sample per time, e.g.
        ``np.full(t.size, value)`` for a constant), has the wrong number of samples or
        of columns (one per input), or ``u``, ``t`` or ``x0`` hold NaN or infinite
        values; if ``t`` starts before 0; or if the response overflows.
        An unstable system is simulated as it is (its response grows, as in MATLAB);
        only when the response exceeds the floating-point range is it an error, which
        names the unstable poles.
    """
    if hold is None:
        raise TypeError('lsim() needs hold="zoh" (zero-order hold: each sample held to the '
                        'next, what MATLAB uses for a pulse or step) or hold="foh" '
                        '(first-order hold: linear between samples, what MATLAB uses for '
                        'a smooth input); there is no default')
    if hold not in HOLDS:
        raise ValueError(f'hold must be "zoh" (zero-order hold) or "foh" (first-order hold), '
                         f'got {hold!r}')
    # (a scipy LTI object can only come from a caller that imported scipy.signal)
    signal = _sys.modules.get("scipy.signal")
    if isinstance(sys, StateSpace):
        model = sys
    elif signal is not None and isinstance(sys, signal.lti):
        ss = sys.to_ss()
        model = StateSpace(ss.A, ss.B, ss.C, ss.D)
    elif isinstance(sys, tuple) and len(sys) == 2:
        model = StateSpace.from_tf(*sys)
    elif isinstance(sys, tuple) and len(sys) == 4:
        model = StateSpace(*sys)
    else:
        raise TypeError("sys must be a StateSpace, a scipy.signal.lti, (num, den) or (A, B, C, D)")
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError("t must be a 1-D vector of at least two sample times")
    if not np.isfinite(t).all():
        raise ValueError("t holds NaN or infinite times; give finite, evenly spaced times")
    dts = np.diff(t)
    if np.any(dts <= 0) or not np.allclose(dts, dts[0], rtol=1e-6, atol=0):
        raise ValueError("t must be increasing and evenly spaced, as MATLAB lsim requires")
    try:
        u = np.asarray(u, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"u must be input samples (numbers), one per time, got "
                        f"{type(u).__name__}") from None
    if u.ndim == 0:
        raise ValueError(f"u is a single number ({float(u)!r}); lsim needs one input sample "
                         f"per time, as MATLAB does: for a constant input give "
                         f"np.full(t.size, {float(u)!r})")
    if u.shape[0] != t.size:
        raise ValueError(f"u has {u.shape[0]} samples but t has {t.size}; give one input "
                         f"sample per time")
    if (u.shape[1] if u.ndim > 1 else 1) != model.n_inputs or u.ndim > 2:
        raise ValueError(f"u has shape {u.shape} but the system has {model.n_inputs} "
                         f"input(s): give u as (N,) for one input or (N, m), one column "
                         f"per input")
    if t[0] < 0:
        raise ValueError(f"t starts at {t[0]:g} < 0; lsim's times start at 0 (or later, "
                         f"with the input taken as zero before)")
    if not np.isfinite(u).all():
        raise ValueError("u holds NaN or infinite samples; the input must be finite")
    if x0 is not None and not np.isfinite(np.asarray(x0, dtype=float)).all():
        raise ValueError(f"x0 must be finite, got {x0!r}")
    with np.errstate(over="ignore", invalid="ignore"):
        tout, y, x = _lsim(model, u, t, x0, foh=(hold == "foh"))
    if not (np.isfinite(y).all() and np.isfinite(x).all()):
        poles = np.linalg.eigvals(np.atleast_2d(model.A)) if np.size(model.A) else np.array([])
        unstable = poles[poles.real > 0]
        which = (", ".join(f"{complex(p):.4g}" for p in unstable) if unstable.size
                 else "none with a positive real part")
        raise ValueError(f"lsim: the response overflowed (inf/NaN) before t = {t[-1]:g}: "
                         f"the system grows without bound (unstable poles: {which}); "
                         f"simulate a shorter time or check the model")
    x = np.asarray(x)
    if x.ndim == 1:
        x = x[:, None]
    return np.asarray(y), tout, x


def _lsim(model: StateSpace, U: np.ndarray, T: np.ndarray, X0: Any, foh: bool
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """scipy.signal.lsim's arithmetic, written out (the same numbers, bit for bit: tested),
    so that a page calling :func:`lsim` does not import scipy.signal (about a second).

    Each sample interval is the exact solution for the input held (``foh=False``) or
    joined linearly (``foh=True``): the matrix exponential of the system augmented with
    the input, ``[x(dt); u(dt)] = expm([[A dt, B dt], [0, 0]]) [x0; u0]``, transposed
    because the states are rows; the states are advanced from ``t[0]`` with zero input
    if it is later than 0. ``U`` (N,) or (N, m) and ``T`` are checked by the caller."""
    from scipy import linalg

    A, B, C, D = model.A, model.B, model.C, model.D
    n_states, n_inputs, n_steps = A.shape[0], B.shape[1], T.size
    X0 = np.zeros(n_states, A.dtype) if X0 is None else X0
    xout = np.empty((n_steps, n_states), A.dtype)
    if T[0] == 0:
        xout[0] = X0
    else:
        xout[0] = np.dot(X0, linalg.expm(np.transpose(A) * T[0]))
    dt = T[1] - T[0]
    if not np.any(U):
        expAT_dt = linalg.expm(A.T * dt)
        for i in range(1, n_steps):
            xout[i] = xout[i - 1] @ expAT_dt
        return T, np.squeeze(xout @ C.T), np.squeeze(xout)
    if U.ndim == 1:
        U = U[:, np.newaxis]
    if not foh:
        M = np.vstack([np.hstack([A * dt, B * dt]),
                       np.zeros((n_inputs, n_states + n_inputs))])
        expMT = linalg.expm(M.T)
        Ad = expMT[:n_states, :n_states]
        Bd = expMT[n_states:, :n_states]
        for i in range(1, n_steps):
            xout[i] = xout[i - 1] @ Ad + U[i - 1] @ Bd
    else:
        M = np.vstack([np.hstack([A * dt, B * dt, np.zeros((n_states, n_inputs))]),
                       np.hstack([np.zeros((n_inputs, n_states + n_inputs)),
                                  np.identity(n_inputs)]),
                       np.zeros((n_inputs, n_states + 2 * n_inputs))])
        expMT = linalg.expm(M.T)
        Ad = expMT[:n_states, :n_states]
        Bd1 = expMT[n_states + n_inputs:, :n_states]
        Bd0 = expMT[n_states:n_states + n_inputs, :n_states] - Bd1
        for i in range(1, n_steps):
            xout[i] = xout[i - 1] @ Ad + U[i - 1] @ Bd0 + U[i] @ Bd1
    return T, np.squeeze(xout @ C.T) + np.squeeze(U @ D.T), np.squeeze(xout)


def fit_sinusoid(t: Any, y: Any, omega: float) -> tuple[float, float]:
    """Amplitude and phase of ``y ≈ A sin(omega t + phi)``, by least squares.

    Fits ``a sin(omega t) + c cos(omega t)`` to the samples (give only the steady part of
    a response), so ``A = hypot(a, c)`` and ``phi = atan2(c, a)``; for an input
    ``sin(omega t)`` these are ``|G(j omega)|`` and ``arg G(j omega)``.

    Examples
    --------
    >>> t = np.linspace(0, 1, 201)
    >>> A, phi = fit_sinusoid(t, 0.3 * np.sin(10 * t - 0.5), 10.0)
    >>> print(f"{A:.4f} {phi:.4f}")
    0.3000 -0.5000
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 3:
        raise ValueError("t and y must be 1-D arrays of the same length (at least 3 samples)")
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t)])
    (a, c), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return float(np.hypot(a, c)), float(np.arctan2(c, a))
