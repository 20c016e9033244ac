"""ODE4 through scipy's solve_ivp against a bare numpy RK4 loop, measured side by side.

Run:  make bench     (or: .venv/bin/python benchmarks/bench_ode4.py [--repeats N])

For each right-hand side the two are run alternately, several times, in this one process,
and the best time of each is compared (the best is the least disturbed by other load on
the machine). The ratio is solve_ivp's time over the bare loop's: 1.00 would mean
solve_ivp costs nothing extra. Both compute the same numbers (checked). This is a
measurement, not a test: nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp

from ch6 import ODE4
from ch6.blocks import pulse


def bare_rk4(f, t0: float, t1: float, y0, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Classical RK4 as one would write it by hand: a Python loop over numpy arrays."""
    n = int(round((t1 - t0) / dt))
    y = np.asarray(y0, dtype=float)
    Y = np.empty((n + 1, y.size))
    Y[0] = y
    h2, h6 = dt / 2.0, dt / 6.0
    for k in range(n):
        t = t0 + k * dt
        k1 = f(t, y)
        k2 = f(t + h2, y + h2 * k1)
        k3 = f(t + h2, y + h2 * k2)
        k4 = f(t + dt, y + dt * k3)
        y = y + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        Y[k + 1] = y
    return t0 + dt * np.arange(n + 1), Y.T


A = np.array([[0.0, 1.0], [-4.0, -0.4]])


def linear(t, y):
    """A 2-state linear oscillator: the cheapest RHS, so the overhead shows most."""
    return A @ y


def mass_damper_pulse(t, y):
    """Problem 6.3's model: m v' + b v = f_a(t) with a 5 N, 0.02 s pulse; x' = v."""
    return np.array([y[1], (pulse(t, 5.0, 0.0, 0.02) - 3.0 * y[1]) / 0.5])


CASES = [
    ("linear 2-state, A @ y", linear, (0.0, 20.0), [1.0, 0.0], 1e-3),
    ("6.3 mass-damper with a Pulse block", mass_damper_pulse, (0.0, 1.0), [0.0, 0.0], 1e-4),
]


def best_of(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    print(f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}; "
          f"best of {args.repeats} interleaved runs")
    print(f"{'right-hand side':38s} {'steps':>7s} {'bare loop':>10s} {'solve_ivp':>10s} {'ratio':>6s} "
          f"{'max |dy|':>9s}  mode")
    for name, f, span, y0, dt in CASES:
        t_ref, y_ref = bare_rk4(f, span[0], span[1], y0, dt)
        runs = {
            "default output (every step)": dict(),
            "t_eval = the step grid": dict(t_eval=t_ref),
        }
        for mode, kw in runs.items():
            sol = solve_ivp(f, span, y0, method=ODE4, dt=dt, **kw)
            diff = np.max(np.abs(sol.y - y_ref))
            times = {"bare": float("inf"), "ivp": float("inf")}
            for _ in range(args.repeats):  # alternate, so both see the same machine load
                times["bare"] = min(times["bare"], best_of(lambda: bare_rk4(f, span[0], span[1], y0, dt), 1))
                times["ivp"] = min(times["ivp"], best_of(lambda: solve_ivp(f, span, y0, method=ODE4, dt=dt, **kw), 1))
            print(f"{name:38s} {t_ref.size - 1:7d} {times['bare']:9.3f}s {times['ivp']:9.3f}s "
                  f"{times['ivp'] / times['bare']:6.2f} {diff:9.1e}  {mode}")
    print("max |dy|: largest difference between the two results. It is round-off for a smooth RHS; with the\n"
          "pulse it is the bare loop's error: its last stage sees the input from the wrong side of each edge.")


if __name__ == "__main__":
    main()
