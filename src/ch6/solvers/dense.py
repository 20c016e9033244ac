"""Dense output of the fixed-step solvers: the interpolant over one step.

Every interpolant returns the stored step values at the step's two ends (to within a few
units of round-off), so ``t_eval`` on the step grid reads the step values exactly.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.integrate import DenseOutput

__all__ = ["BlockHermiteDenseOutput", "HermiteDenseOutput", "LinearDenseOutput",
           "PolyDenseOutput"]

_EPS = float(np.finfo(float).eps)
#: A time this many units of round-off from a step end *is* the step end.
_GRID_ULPS = 8.0


def _hermite(t: np.ndarray, t0: Any, t1: Any, y0: np.ndarray, y1: np.ndarray,
             f0: np.ndarray, f1: np.ndarray) -> np.ndarray:
    """The cubic Hermite interpolant at the points ``t`` (shape (m,)) of steps from
    ``t0`` to ``t1`` (scalars, or one per point) with end values ``y0``, ``y1`` and
    slopes ``f0``, ``f1`` (shape (n, 1) for one step, (n, m) for one step per point)."""
    h = t1 - t0
    x = (t - t0) / h
    x2 = x * x
    h00 = (1.0 + 2.0 * x) * (1.0 - x) ** 2
    h10 = x * (1.0 - x) ** 2
    h01 = x2 * (3.0 - 2.0 * x)
    h11 = x2 * (x - 1.0)
    return y0 * h00 + (h * f0) * h10 + y1 * h01 + (h * f1) * h11


class HermiteDenseOutput(DenseOutput):
    """Cubic Hermite interpolant over one step (values and slopes at both ends).

    Grid points (to within a few units of round-off) return the stored step values.

    A solver stepping one step per call (``events``, ``dense_output=True`` without
    ``t_eval``, a hand-written loop) hands out one of these per step, and solve_ivp with
    ``t_eval`` would call it at once, usually at the one point that is the step's end. So
    creating it only keeps references (no arithmetic), and a call at the step end
    returns the step's value without interpolating. (With ``t_eval`` the solvers take
    block steps and hand out a :class:`BlockHermiteDenseOutput` instead.)
    """

    __slots__ = ("t_old", "t", "y_old", "y", "f_old", "f")

    def __init__(self, t_old: float, t: float, y_old: np.ndarray, y: np.ndarray,
                 f_old: np.ndarray, f: np.ndarray) -> None:
        # Not DenseOutput.__init__: t_min and t_max are properties, computed if asked.
        self.t_old = t_old
        self.t = t
        self.y_old = y_old
        self.y = y
        self.f_old = f_old
        self.f = f

    @property
    def t_min(self) -> float:
        return min(self.t_old, self.t)

    @property
    def t_max(self) -> float:
        return max(self.t_old, self.t)

    def __call__(self, t: Any) -> np.ndarray:
        # Fast path: t_eval's one point in this step is the step end (to within round-off:
        # np.linspace and np.arange grids differ from the solver's correctly rounded one
        # by an ulp here and there). Anything else goes to _call_impl, which interpolates
        # and also returns the stored values at points within round-off of either end.
        # A point an ulp past the previous step end falls in this step: it is the start.
        if t.__class__ is np.ndarray:
            shape = t.shape
            if shape == (1,):
                tf = t.item()
                if abs(tf - self.t) <= _GRID_ULPS * _EPS * abs(self.t):
                    return self.y[:, None]
                if abs(tf - self.t_old) <= _GRID_ULPS * _EPS * abs(self.t_old):
                    return self.y_old[:, None]
            elif shape == (2,):
                ta, tb = t.tolist()
                if (abs(tb - self.t) <= _GRID_ULPS * _EPS * abs(self.t)
                        and abs(ta - self.t_old) <= _GRID_ULPS * _EPS * abs(self.t_old)):
                    out = np.empty((self.y.size, 2))
                    out[:, 0] = self.y_old
                    out[:, 1] = self.y
                    return out
        return super().__call__(t)

    def _interpolate(self, t: np.ndarray) -> np.ndarray:
        return _hermite(t, self.t_old, self.t, self.y_old[:, None], self.y[:, None],
                        self.f_old[:, None], self.f[:, None])

    def _call_impl(self, t: np.ndarray) -> np.ndarray:
        tt = np.atleast_1d(t).astype(float)
        y = self._interpolate(tt)
        scale = _GRID_ULPS * _EPS * max(abs(self.t), abs(self.t_old))
        y[:, np.abs(tt - self.t_old) <= scale] = self.y_old[:, None]
        y[:, np.abs(tt - self.t) <= scale] = self.y[:, None]
        return y[:, 0] if t.ndim == 0 else y


class LinearDenseOutput(HermiteDenseOutput):
    """Linear interpolant over one step (the dense output of Euler's method)."""

    def _interpolate(self, t: np.ndarray) -> np.ndarray:
        x = (t - self.t_old) / (self.t - self.t_old)
        return np.multiply.outer(self.y_old, 1.0 - x) + np.multiply.outer(self.y, x)


class PolyDenseOutput(HermiteDenseOutput):
    """Polynomial interpolant ``y_old + h * sum_j Q[:, j] x**(j+1)`` (Dormand-Prince)."""

    def __init__(self, t_old, t, y_old, y, f_old, f, Q: np.ndarray) -> None:
        super().__init__(t_old, t, y_old, y, f_old, f)
        self.Q = Q

    def _interpolate(self, t: np.ndarray) -> np.ndarray:
        h = self.t - self.t_old
        x = (t - self.t_old) / h
        p = np.cumprod(np.tile(x, (self.Q.shape[1], 1)), axis=0)
        return self.y_old[:, None] + h * (self.Q @ p)



class BlockHermiteDenseOutput(DenseOutput):
    """The cubic Hermite interpolants of several consecutive steps, as one.

    ``ts``, ``ys``, ``fs``: the times, states and slopes at the block's step ends, from
    its start. A point gets exactly what :class:`HermiteDenseOutput` of the step holding
    it gives (the stored step value within round-off of a step end, else the same
    arithmetic), so a run in block steps (:mod:`ch6.solvers.base`) and one step by step
    agree bit for bit. Points on the step grid, the usual ``t_eval``, are read straight
    from the stored steps.
    """

    def __init__(self, ts: list, ys: list, fs: list) -> None:
        super().__init__(ts[0], ts[-1])
        self.ts = np.array(ts)
        self.ys = np.array(ys).T          # (n, steps + 1)
        self._fs = fs
        self._f: np.ndarray | None = None

    def _call_impl(self, t: np.ndarray) -> np.ndarray:
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        T = self.ts
        if T[-1] < T[0]:                    # a backward run: search the reversed grid
            i = T.size - 1 - np.searchsorted(T[::-1], tt, side="right")
        else:
            i = np.searchsorted(T, tt, side="left") - 1
        i = np.clip(i, 0, T.size - 2)       # the step (T[i], T[i+1]] holds the point
        t0, t1 = T[i], T[i + 1]
        scale = _GRID_ULPS * _EPS * np.maximum(np.abs(t0), np.abs(t1))
        at0, at1 = np.abs(tt - t0) <= scale, np.abs(tt - t1) <= scale
        if (at0 | at1).all():               # grid points: the stored values
            y = self.ys[:, np.where(at1, i + 1, i)]
        else:
            if self._f is None:
                self._f = np.array(self._fs).T
            y0, y1 = self.ys[:, i], self.ys[:, i + 1]
            y = _hermite(tt, t0, t1, y0, y1, self._f[:, i], self._f[:, i + 1])
            y[:, at0] = y0[:, at0]
            y[:, at1] = y1[:, at1]
        return y[:, 0] if np.ndim(t) == 0 else y
