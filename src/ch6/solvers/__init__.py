"""Fixed-step solvers that plug into :func:`scipy.integrate.solve_ivp`.

These are the Python twins of Simulink's fixed-step solvers, five explicit Runge-Kutta
methods and two implicit ones:

======  ========================  =====  ==================  ======================
class   Simulink solver           order  RHS calls per step  dense output
======  ========================  =====  ==================  ======================
ODE1    ode1 (Euler)              1      1                   linear
ODE2    ode2 (Heun)               2      2                   cubic Hermite
ODE3    ode3 (Bogacki-Shampine)   3      3                   cubic Hermite
ODE4    ode4 (classical RK4)      4      4                   cubic Hermite
ODE5    ode5 (Dormand-Prince)     5      6                   Dormand-Prince quartic
ODE1BE  ode1be (backward Euler)   1      see the class       linear
ODE14X  ode14x (extrapolation)    1-4    see the class       cubic Hermite
======  ========================  =====  ==================  ======================

Each class is an :class:`scipy.integrate.OdeSolver` subclass, so it is used as::

    from scipy.integrate import solve_ivp
    from ch6 import ODE4
    sol = solve_ivp(fun, (0.0, 1.0), y0, method=ODE4, dt=1e-4)

One more right-hand-side evaluation is made at the start (the slope at ``t0``); the slope
at the end of each step is the first stage of the next one, and it also feeds the dense
output, so ``sol.nfev == 1 + stages * n_steps`` (ODE5: 6 stages, the seventh is the
next step's first).

Step grid
---------
Step ``k`` ends at ``t0 + k*dt``, computed from ``k`` directly (never by adding ``dt``
repeatedly), so no round-off accumulates. When ``t0`` and ``dt`` are short decimals
(``dt = 1e-4``, ``t0 = 0``) the grid time is the correctly rounded value of the exact
rational ``t0 + k*dt``: step 200 of ``dt = 1e-4`` is exactly the float ``0.02``, the same
float a block parameter written as ``0.02`` holds. If the span is not a whole number of
steps, the last step is shortened so the run ends exactly at ``t_bound`` (or, with
``exact=True``, a :class:`ValueError` says so before anything runs).

Input discontinuities
---------------------
A Step or pulse edge that falls on a grid point must not leak into the step *before* it.
Every stage of step ``[t_k, t_k+1]`` must therefore see the input as it is *inside* the
step: the stages at ``t_k`` see the right-hand limit, the stages at ``t_k+1`` the
left-hand limit. The solvers pass the end-of-step stage time as a :class:`LeftLimit`, a
``float`` subclass with the same value, so the smooth part of a model sees the exact
time, while the source blocks of :mod:`ch6.blocks` (which are right-continuous, as in
Simulink) return their value from before an edge that sits at that time. Stages at the
start of a step get a plain ``float`` and so the value from after the edge. The net
effect is the one Simulink gets by holding a block's mode during the minor steps: an
edge on the grid adds no error beyond the method's own, which keeps its order (for
``x' = u(t)`` with ``u`` constant between edges, the result is exact). An edge
*between* grid points is not resolved (the step that straddles it has a local error of
order ``dt``, whatever the method's order): put edges on the grid, which
:func:`ch6.blocks.check_on_grid` verifies. The implicit solvers follow the same rule
(their implicit equation is evaluated at the step end, a ``LeftLimit``).

Failure
-------
The run stops with ``sol.success == False`` and a message giving the time and the step
number when a state component passes ``1e100`` in magnitude (far beyond any physical
state and far below float overflow, so no overflow warning is raised) or becomes NaN.
Nothing else is detected: a run that is numerically unstable but has not yet grown
past ``1e100`` reports success. At a step 5 % beyond ODE4's stability limit,
``y' = -1000 y`` grows by 1.23 per step and ends a one-second run at about ``6e30``
with ``sol.success == True``. Step by step an unstable run looks like an exponentially
growing true solution, so no test of the values alone can tell them apart early; the
remedy is to check before the run that ``h*lambda`` lies inside the method's stability
region for every eigenvalue ``lambda`` of the model's Jacobian along the run (see the
book's solvers chapter). For a right-hand side without a bounded slope (a square root
at zero) even that is only a heuristic, and the failure can be silent and bounded: a
spurious fixed point of the step (Problem 6.27). The implicit solvers add their own
failures (a Jacobian that is not finite, a singular iteration matrix, Newton's method
not converging): see :class:`ImplicitFixedStepSolver`.

Bad input raises before anything runs: ``dt`` missing or not a finite positive number,
a ``t_span`` or ``y0`` that is not finite (``ValueError``), a right-hand side that returns
``None`` or something that is not numbers (``TypeError``), or the wrong number of
derivatives for the state (``ValueError``).

Layout
------
As scipy's ``_ivp``: ``ch6.solvers.base`` holds the fixed-step contract (the checks, the
grid, the edge rule, the failures; :class:`FixedStepSolver`), ``ch6.solvers.dense`` the
interpolants, ``ch6.solvers.rk`` the explicit Runge-Kutta family with its tableaux
(:class:`ExplicitRungeKutta`, ``ODE1`` ... ``ODE5``) and ``ch6.solvers.implicit`` the
implicit one (:class:`ImplicitFixedStepSolver`, ``ODE1BE``, ``ODE14X``). Every public
name is importable from ``ch6.solvers``.
"""

from .base import FixedStepSolver, LeftLimit
from .implicit import ODE1BE, ODE14X, ImplicitFixedStepSolver
from .rk import ODE1, ODE2, ODE3, ODE4, ODE5, ExplicitRungeKutta

__all__ = [
    "LeftLimit",
    "FixedStepSolver",
    "ExplicitRungeKutta",
    "ODE1",
    "ODE2",
    "ODE3",
    "ODE4",
    "ODE5",
    "ImplicitFixedStepSolver",
    "ODE1BE",
    "ODE14X",
    "FIXED_STEP_METHODS",
]

#: Simulink solver names mapped to the classes.
FIXED_STEP_METHODS = {"ode1": ODE1, "ode2": ODE2, "ode3": ODE3, "ode4": ODE4, "ode5": ODE5,
                      "ode1be": ODE1BE, "ode14x": ODE14X}
