"""Dense output of the fixed-step solvers: the interpolant over one step.

Every interpolant returns the stored step values at the step's two ends (to within a few
units of round-off), so ``t_eval`` on the step grid reads the step values exactly.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.integrate import DenseOutput

__all__ = ["HermiteDenseOutput", "LinearDenseOutput", "PolyDenseOutput"]

_EPS = float(np.finfo(float).eps)
#: A time this many units of round-off from a step end *is* the step end.
_GRID_ULPS = 8.0


class HermiteDenseOutput(DenseOutput):
    """Cubic Hermite interpolant over one step (values and slopes at both ends).

    Grid points (to within a few units of round-off) return the stored step values.
    """

    def __init__(self, t_old: float, t: float, y_old: np.ndarray, y: np.ndarray,
                 f_old: np.ndarray, f: np.ndarray) -> None:
        # Set the attributes directly (cheaper than DenseOutput.__init__: this object is
        # created once per step when solve_ivp evaluates t_eval).
        self.t_old = t_old
        self.t = t
        if t >= t_old:
            self.t_min, self.t_max = t_old, t
        else:
            self.t_min, self.t_max = t, t_old
        self.y_old = y_old
        self.y = y
        self.f_old = f_old
        self.f = f

    def __call__(self, t: Any) -> np.ndarray:
        # Fast path: solve_ivp asks for the step end itself (t_eval on the grid, to
        # within round-off: np.linspace and np.arange grids differ from the solver's
        # correctly rounded one by an ulp here and there).
        if type(t) is np.ndarray and t.ndim == 1 and 0 < t.size <= 2:
            tol_new = _GRID_ULPS * _EPS * abs(self.t)
            tol_old = _GRID_ULPS * _EPS * abs(self.t_old)
            cols = []
            for tf in t.tolist():
                if abs(tf - self.t) <= tol_new:
                    cols.append(self.y)
                elif abs(tf - self.t_old) <= tol_old:   # an ulp past the previous step end
                    cols.append(self.y_old)
                else:
                    break
            else:
                return cols[0][:, None] if len(cols) == 1 else np.stack(cols, axis=1)
        return super().__call__(t)

    def _interpolate(self, t: np.ndarray) -> np.ndarray:
        h = self.t - self.t_old
        x = (t - self.t_old) / h
        x2 = x * x
        h00 = (1.0 + 2.0 * x) * (1.0 - x) ** 2
        h10 = x * (1.0 - x) ** 2
        h01 = x2 * (3.0 - 2.0 * x)
        h11 = x2 * (x - 1.0)
        return (np.multiply.outer(self.y_old, h00) + np.multiply.outer(h * self.f_old, h10)
                + np.multiply.outer(self.y, h01) + np.multiply.outer(h * self.f, h11))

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

