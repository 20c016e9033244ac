"""Continuous: Integrator, Transfer Fcn, State-Space, Derivative.

Their states and the exact Derivative are computed by :mod:`ch6.diagram.compile`;
here are their parameters, checks and icons.
"""

from __future__ import annotations

import numpy as np

from ...lti import StateSpace
from ..base import DiagramError
from ..glyphs import num, poly
from ._spec import REQUIRED, BlockType, by_function


def _check_integrator(b) -> None:
    ic = np.asarray(b.params["initial_condition"], dtype=float)
    if ic.ndim > 1 or not np.all(np.isfinite(ic)):
        raise DiagramError(f"Integrator {b.name!r}: initial_condition must be a finite "
                           f"scalar or vector")


def _integrator_glyph(p: dict) -> tuple[str, str]:
    ic = np.atleast_1d(np.asarray(p["initial_condition"], dtype=float))
    icx = num(ic[0]) if ic.size == 1 else "[" + ", ".join(num(v) for v in ic) + "]"
    return r"$\frac{1}{s}$", f"IC = ${icx}$"


TYPES = [
    BlockType(
        "Integrator", "continuous", {"initial_condition": 0.0, "state": None},
        "a state of f(t, x) (its initial value in x0)",
        "a state of the right-hand side `f(t, x)`, integrated by `solve_ivp`; its "
        "initial condition is an entry of `x0`",
        feedthrough=False, stateful=True, check=_check_integrator,
        glyph=_integrator_glyph),
    BlockType(
        "Transfer Fcn", "continuous", {"numerator": REQUIRED, "denominator": REQUIRED},
        "ch6.lti.StateSpace.from_tf(num, den).rhs(u)",
        "`StateSpace.from_tf(num, den).rhs(u)` ({py:meth}`ch6.lti.StateSpace.from_tf`)",
        stateful=True,
        check=by_function(lambda p: StateSpace.from_tf(p["numerator"], p["denominator"]),
                          kind=""),
        glyph=lambda p: (rf"$\frac{{{poly(p['numerator'])}}}"
                         rf"{{{poly(p['denominator'])}}}$", "")),
    BlockType(
        "State-Space", "continuous",
        {"A": REQUIRED, "B": REQUIRED, "C": REQUIRED, "D": REQUIRED,
         "initial_conditions": None},
        "ch6.lti.StateSpace(A, B, C, D).rhs(u)",
        "`StateSpace(A, B, C, D).rhs(u)` ({py:class}`ch6.lti.StateSpace`)",
        stateful=True,
        check=by_function(lambda p: StateSpace(p["A"], p["B"], p["C"], p["D"]), kind=""),
        glyph=lambda p: ("$\\dot{x} = Ax+Bu$\n$y = Cx+Du$", "")),
    BlockType(
        "Derivative", "continuous", {}, "the analytic derivative of the input",
        "the time derivative of the source signal, written out exactly",
        glyph=lambda p: (r"$\frac{du}{dt}$", "")),
]
