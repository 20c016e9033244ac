"""ODE4 through scipy's solve_ivp against a bare numpy RK4 loop, measured side by side;
then the implicit solvers ODE1BE and ODE14X per step against ODE4, and the wall times of
the stiffness table's 6.27 runs (the solvers chapter prints only their counts).

Run:  make bench     (or: .venv/bin/python benchmarks/bench_ode4.py [--repeats N])

For each right-hand side the two are run alternately, several times, in this one process,
and the best time of each is compared (the best is the least disturbed by other load on
the machine). The times are this process's CPU time (time.process_time), which a loaded
machine disturbs less than the wall clock. The ratio is solve_ivp's time over the bare
loop's: 1.00 would mean solve_ivp costs nothing extra. Both compute the same numbers
(checked). This is a measurement, not a test: nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import math
import platform
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp

import ch6.solvers.base as base
from ch6 import ODE1BE, ODE4, ODE14X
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


def one_step_per_call(f, span, y0, dt, t_eval):
    """solve_ivp with t_eval as it was before block steps: one ODE4 step per step() call,
    so solve_ivp's per-call bookkeeping (searchsorted, a slice, an interpolant) is paid
    per step (ch6.solvers.base.BLOCK_STEPS = 1)."""
    keep, base.BLOCK_STEPS = base.BLOCK_STEPS, 1
    try:
        return solve_ivp(f, span, y0, method=ODE4, dt=dt, t_eval=t_eval)
    finally:
        base.BLOCK_STEPS = keep


def best_of(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.process_time()
        fn()
        best = min(best, time.process_time() - start)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    print(f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}; "
          f"best of {args.repeats} interleaved runs")
    print(f"{'right-hand side':38s} {'steps':>7s} {'bare loop':>10s} {'solve_ivp':>10s} "
          f"{'ratio':>6s} {'max |dy|':>9s}  mode")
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
                bare = best_of(lambda: bare_rk4(f, span[0], span[1], y0, dt), 1)
                times["bare"] = min(times["bare"], bare)
                ivp = best_of(lambda: solve_ivp(f, span, y0, method=ODE4, dt=dt, **kw), 1)
                times["ivp"] = min(times["ivp"], ivp)
            print(f"{name:38s} {t_ref.size - 1:7d} {times['bare']:9.3f}s {times['ivp']:9.3f}s "
                  f"{times['ivp'] / times['bare']:6.2f} {diff:9.1e}  {mode}")
            if "t_eval" in kw:
                single = min(best_of(lambda: one_step_per_call(f, span, y0, dt, t_ref), 1)
                             for _ in range(args.repeats))
                print(f"{name:38s} {t_ref.size - 1:7d} {times['bare']:9.3f}s {single:9.3f}s "
                      f"{single / times['bare']:6.2f} {'':9s}  t_eval, one step per call")
    print(f"t_eval: solve_ivp reads the solver only at the t_eval points, so ODE4 takes up to "
          f"{base.BLOCK_STEPS} steps\nper call there (ch6.solvers.base); 'one step per call' "
          f"is the same run without that.")
    print("max |dy|: largest difference between the two results. It is round-off for a smooth "
          "RHS; with the\n"
          "pulse it is the bare loop's error: its last stage sees the input from the wrong side "
          "of each edge.")

    implicit(args.repeats)


# Problem 6.27 (compressible damper), as in the solvers chapter: the text's force, pulse,
# orifice coefficient and pressures; A, V0 and A0 follow from them.
F_A, T_P, C_Q, P0, P1_PULSE, P1_END, X_P = 12.0, 0.5, 30202.91, 8e6, 7.95e6, 7.991e6, 0.01
M_P, B_P, RHO, CD, BETA = 0.5, 1.0, 850.0, 0.6, 1.5e9
A_P = F_A / (2 * (P0 - P1_PULSE))
V0 = X_P * F_A / (2 * (P0 - P1_END))
KQ = CD * math.sqrt(RHO * A_P**3 / (2 * CD**2 * C_Q)) * math.sqrt(2 / RHO)


def damper(t, y, force=None):
    """6.27: x, v, P1, P2 with the square-root orifice law (force: the pulse, or fixed)."""
    x, v, p1, p2 = y.tolist()
    d = p2 - p1
    q = KQ * math.copysign(math.sqrt(abs(d)), d)
    fa = pulse(t, F_A, 0.0, T_P) if force is None else force
    return np.array([v, ((p1 - p2) * A_P + fa - B_P * v) / M_P,
                     BETA / (V0 + A_P * x) * (q - A_P * v),
                     BETA / (V0 - A_P * x) * (A_P * v - q)])


def adaptive_627(method):
    """An adaptive solver on 6.27, restarted at the pulse edge (as the chapter does)."""
    y = np.array([0.0, 0.0, P0, P0])
    for (ta, tb), fa in (((0.0, T_P), F_A), ((T_P, 1.0), 0.0)):
        r = solve_ivp(damper, (ta, tb), y, method=method, args=(fa,), rtol=1e-6,
                      atol=[1e-9, 1e-8, 1e-2, 1e-2])
        y = r.y[:, -1]
    return y


def interleaved(runs: dict, repeats: int) -> dict:
    """Best wall time of each run, the runs alternating so they share the machine load."""
    best = {name: float("inf") for name in runs}
    for _ in range(repeats):
        for name, fn in runs.items():
            best[name] = min(best[name], best_of(fn, 1))
    return best


def implicit(repeats: int) -> None:
    print()
    print("implicit solvers per step against ODE4 (same step, same model, default options)")
    print(f"{'model':34s} {'steps':>6s} {'solver':28s} {'us/step':>8s} {'/ ODE4':>7s}")
    cases = [
        ("linear 2-state, A @ y, h = 1e-3 s", linear, (0.0, 2.0), [1.0, 0.0], 1e-3),
        ("6.27 damper, h = 1e-4 s (0.1 s)", damper, (0.0, 0.1), [0.0, 0.0, P0, P0], 1e-4),
    ]
    solvers = {"ODE4": (ODE4, {}), "ODE1BE (Newton converged)": (ODE1BE, {}),
               "ODE1BE, 1 Newton iteration": (ODE1BE, {"newton_iterations": 1}),
               "ODE14X (order 4, 1 iteration)": (ODE14X, {}),
               "ODE14X, order 2": (ODE14X, {"extrapolation_order": 2})}
    for label, f, span, y0, dt in cases:
        n = round((span[1] - span[0]) / dt)
        runs = {name: (lambda m=m, kw=kw: solve_ivp(f, span, y0, method=m, dt=dt, **kw))
                for name, (m, kw) in solvers.items()}
        best = interleaved(runs, repeats)
        for name in solvers:
            print(f"{label:34s} {n:6d} {name:28s} {1e6 * best[name] / n:8.1f} "
                  f"{best[name] / best['ODE4']:7.2f}")
    print()
    print("the solvers chapter's 6.27 runs over 1 s (its table gives steps and calls)")
    runs = {"ODE4, h = 1e-4 s": lambda: solve_ivp(damper, (0, 1), [0, 0, P0, P0],
                                                   method=ODE4, dt=1e-4),
            "ODE14X, h = 1e-4 s": lambda: solve_ivp(damper, (0, 1), [0, 0, P0, P0],
                                                     method=ODE14X, dt=1e-4)}
    runs |= {f"{m}, rtol = 1e-6": (lambda m=m: adaptive_627(m))
             for m in ("Radau", "BDF", "LSODA")}
    best = interleaved(runs, max(1, repeats // 3))
    for name, sec in best.items():
        print(f"{name:34s} {sec:8.3f} s {sec / best['ODE14X, h = 1e-4 s']:7.3f} x ODE14X's")


if __name__ == "__main__":
    main()
