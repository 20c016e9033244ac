"""Linear stability of the explicit fixed-step solvers: R(z) and the largest stable step.

A Runge-Kutta method applied to :math:`y' = \\lambda y` multiplies the state by
:math:`R(h\\lambda)` each step, with the stability function

.. math:: R(z) = 1 + z\\, b^T (I - zA)^{-1} \\mathbf 1

of its Butcher tableau :math:`(A, b)`. A linear model's run decays only if
:math:`|R(h\\lambda)| \\le 1` for every eigenvalue :math:`\\lambda` of its matrix: the
step's stability limit. These two functions compute both, for ``ODE1`` ... ``ODE5``.

>>> from ch6 import ODE4
>>> print(f"{largest_stable_step(ODE4, [-1.0]):.6f}")     # the real-axis limit of RK4
2.785294
>>> print(f"{largest_stable_step(ODE4, [1j, -1j]):.6f}")  # 2*sqrt(2) on the imaginary axis
2.828427
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["stability_function", "largest_stable_step"]


def _tableau(method: Any) -> tuple[np.ndarray, np.ndarray]:
    A, b = getattr(method, "A", None), getattr(method, "B", None)
    if A is None or b is None or getattr(method, "implicit", False):
        raise TypeError(f"{getattr(method, '__name__', method)!r} is not one of the explicit "
                        f"fixed-step solvers ODE1 ... ODE5 (it has no Butcher tableau A, B)")
    A, b = np.asarray(A, dtype=float), np.asarray(b, dtype=float)
    return A[: b.size, : b.size], b


def stability_function(method: Any, z: Any) -> np.ndarray:
    """:math:`R(z)` of an explicit solver (``ODE1`` ... ``ODE5``), for an array of ``z``."""
    return np.polyval(_coefficients(method), np.asarray(z, dtype=complex))


def _coefficients(method: Any) -> list[float]:
    """R's polynomial coefficients, highest power first (for ``np.polyval``)."""
    A, b = _tableau(method)
    n = b.size
    # R(z) = 1 + z b^T (I - zA)^{-1} 1; A is strictly lower triangular, so the inverse is
    # the finite Neumann series sum_k (zA)^k, and R is a polynomial in z
    coeffs = [1.0] + [float(b @ np.linalg.matrix_power(A, k) @ np.ones(n))
                      for k in range(n)]                 # R = sum_k coeffs[k] z^k
    return coeffs[::-1]


def largest_stable_step(method: Any, eigenvalues: Any, *, h_max: float = 1e6,
                        tol: float = 1e-12) -> float:
    """The largest step ``h`` such that every step up to it keeps
    :math:`|R(h\\lambda)| \\le 1` for all the given eigenvalues.

    Eigenvalues of (numerically) zero magnitude are left out: they neither grow nor
    decay. A step is searched from small to large, so where a stability region has
    islands (ODE5 near the imaginary axis) the answer is the first limit, the one a
    step reduced from above meets. Raises :class:`ValueError` when an eigenvalue has a
    positive real part (no step makes a growing mode decay, so there is no limit to
    give) or none is given.
    """
    lam = np.ravel(np.asarray(eigenvalues, dtype=complex))
    if lam.size:
        lam = lam[np.abs(lam) > 1e-12 * max(1.0, float(np.max(np.abs(lam))))]
    if lam.size == 0:
        raise ValueError("give the eigenvalues of the model (all were zero or none given)")
    if np.any(lam.real > 0):
        raise ValueError(f"eigenvalue(s) {lam[lam.real > 0][:3]} have a positive real part: "
                         "the model grows by itself, and no step size is stable for it")

    coeffs = _coefficients(method)      # once: R is evaluated at a few hundred steps

    def stable(h: float) -> bool:
        return bool(np.all(np.abs(np.polyval(coeffs, h * lam)) <= 1 + tol))

    scale = 1.0 / float(np.max(np.abs(lam)))
    grid = scale * 1e-3 * 1.05 ** np.arange(400)        # up to ~3e5 / |lambda|_max
    grid = grid[grid <= h_max]
    # the whole grid in one evaluation (row i is grid[i] * lam, as stable(grid[i]) has it)
    ok = list(np.all(np.abs(np.polyval(coeffs, grid[:, None] * lam)) <= 1 + tol, axis=1))
    if not ok[0]:
        raise ValueError("not even a step of 1e-3/|lambda| is stable: is a mode on the "
                         "imaginary axis for ODE1 or ODE2, which are unstable there?")
    first_bad = next((i for i, s in enumerate(ok) if not s), None)
    if first_bad is None:
        return float(grid[-1])
    lo, hi = float(grid[first_bad - 1]), float(grid[first_bad])
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo
