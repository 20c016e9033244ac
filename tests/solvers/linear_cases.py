"""Random linear test systems ``y' = A y + b u(t)`` and their exact solutions (expm).

Used by the property tests (tests/solvers/test_properties.py) and by hand to measure the
error constants. ``A = Q T Q^T`` with ``Q`` orthogonal and ``T`` block diagonal (real
eigenvalues and 2 x 2 rotation blocks), so ``A`` is normal: its eigenvalues are known
exactly, ``||exp(A t)||_2 <= 1`` when they have no positive real part, and a step's
amplification is ``max |R(h lambda)|``. ``u`` is a Simulink Step from 0 to ``amp`` at
``t_edge``, on the step grid or between two grid points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from ch6.blocks import step


@dataclass
class Case:
    A: np.ndarray
    b: np.ndarray
    eigenvalues: np.ndarray
    y0: np.ndarray
    t0: float
    t_end: float
    dt: float
    t_edge: float
    amp: float
    edge_on_grid: bool

    @property
    def rho(self) -> float:
        return float(np.max(np.abs(self.eigenvalues)))

    def fun(self, t, y):
        return self.A @ y + self.b * step(t, self.t_edge, 0.0, self.amp)

    def jac(self, t, y):
        return self.A

    def exact(self, times: np.ndarray) -> np.ndarray:
        """The exact solution at the increasing ``times`` (shape (n, len(times))), from
        ``t0``: segment by segment (split at the edge) with ``expm`` of the augmented
        matrix, one ``expm`` per distinct segment length."""
        n = self.y0.size
        cache: dict[tuple[float, bool], np.ndarray] = {}

        def propagate(z: np.ndarray, tau: float, on: bool) -> np.ndarray:
            if tau <= 0.0:
                return z
            if (tau, on) not in cache:
                aug = np.zeros((n + 1, n + 1))
                aug[:n, :n] = self.A
                aug[:n, n] = self.b * (self.amp if on else 0.0)
                cache[tau, on] = expm(aug * tau)
            return cache[tau, on] @ z

        out = np.empty((n, len(times)))
        z, t_prev = np.append(self.y0, 1.0), self.t0
        for i, t in enumerate(times):
            if t_prev < self.t_edge < t:
                z = propagate(z, self.t_edge - t_prev, False)
                z = propagate(z, t - self.t_edge, True)
            else:
                z = propagate(z, t - t_prev, t_prev >= self.t_edge)
            out[:, i] = z[:n]
            t_prev = t
        return out

    def size(self) -> float:
        """A bound on ``||y(t)||_2`` over the run (A normal and stable)."""
        return float(np.linalg.norm(self.y0)
                     + (self.t_end - self.t0) * np.linalg.norm(self.b) * abs(self.amp))


def eigenvalues(kind: str, n: int, rates: list[float], damping: list[float],
                stiffness: float) -> np.ndarray:
    """``n`` eigenvalues, closed under conjugation, ``|lambda| <= 1`` unless stiff.

    ``rates`` (in (0, 1]) set the magnitudes, ``damping`` (in [0, 1]) the damping ratio
    of the complex pairs; ``stiff``: real, from -1 down to ``-stiffness`` (<= 1e6).
    """
    lam: list[complex] = []
    i = 0
    while len(lam) < n:
        r, z = rates[i % len(rates)], damping[i % len(damping)]
        i += 1
        if kind == "stiff":
            k = len(lam)
            lam.append(-(stiffness ** (k / max(n - 1, 1))) if n > 1 else -stiffness)
        elif kind == "oscillatory" and n - len(lam) >= 2:
            zeta = 0.2 * z
            lam += [complex(-zeta * r, r * np.sqrt(1 - zeta**2)),
                    complex(-zeta * r, -r * np.sqrt(1 - zeta**2))]
        else:
            lam.append(-r)
    return np.array(lam[:n])


def normal_matrix(lam: np.ndarray, seed: int) -> np.ndarray:
    """A real normal matrix with the eigenvalues ``lam`` (conjugate pairs adjacent)."""
    n = lam.size
    T = np.zeros((n, n))
    i = 0
    while i < n:
        if abs(lam[i].imag) > 0 and i + 1 < n:
            a, w = lam[i].real, abs(lam[i].imag)
            T[i:i + 2, i:i + 2] = [[a, w], [-w, a]]
            i += 2
        else:
            T[i, i] = lam[i].real
            i += 1
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return Q @ T @ Q.T


SCALES = (0.0, 1e-9, 1.0, 1e6)


def make_case(kind: str, n: int, rates: list[float], damping: list[float], stiffness: float,
              seed: int, scales: list[int], t0: float, span: float, n_steps: int,
              whole: bool, edge_step: int, edge_frac: float, amp: float) -> Case:
    """A case from plain parameters (what the hypothesis strategy draws)."""
    lam = eigenvalues(kind, n, rates, damping, stiffness)
    A = normal_matrix(lam, seed)
    rng = np.random.default_rng(seed + 1)
    y0 = np.array([SCALES[scales[i % len(scales)]] for i in range(n)]) \
        * rng.uniform(-1.0, 1.0, n)
    b = rng.standard_normal(n)
    dt = span / n_steps if whole else span / (n_steps - 0.37)
    k = min(edge_step, n_steps - 1)
    on_grid = edge_frac == 0.0
    t_edge = t0 + (k + edge_frac) * dt
    return Case(A, b, lam, y0, t0, t0 + span, dt, t_edge, amp, on_grid)
