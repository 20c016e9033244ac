"""A lean right-hand side for long fixed-step runs: a sympy state model compiled to
scalar Python math.

:meth:`ch6.symbolic.StateModel.rhs` lambdifies with numpy, which is what a vectorised
evaluation along a trajectory needs. Inside a fixed-step run the right-hand side is
called with one state at a time, four times per RK4 step, and numpy's per-call overhead
on scalars (``np.abs``, ``np.sign``, ``np.sqrt`` of a Python float) then dominates. A run
of 10^5 steps, as the hydraulic and pneumatic problems need at ``h = 1e-5`` s, is several
times faster with the same expressions printed for the ``math`` module, which is what
:func:`fast_rhs` does. The model, the inputs and the results are the same (to
round-off: ``math`` and numpy may differ in the last bit of a transcendental function).
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import sympy as sp

from .symbolic import StateModel, _plain_input

__all__ = ["fast_rhs"]


def fast_rhs(model: StateModel, u: Callable[..., Any] | None = None, *,
             feedback: bool = False) -> Callable[[float, np.ndarray], np.ndarray]:
    """``fun(t, x)`` for ``solve_ivp``, like :meth:`ch6.symbolic.StateModel.rhs`, compiled to
    scalar math.

    Parameters
    ----------
    model : StateModel
        A model whose parameters all have numbers (``model.subs({...})``).
    u : callable, optional
        The input(s): ``u(t)`` returning a scalar (one input) or a sequence (several), or
        ``u(t, x)`` with ``feedback=True``. Required when the model has inputs.
    feedback : bool, default False
        Whether ``u`` takes the state as well.

    Returns
    -------
    callable
        ``fun(t, x)`` returning a float array of the state's shape. It takes one state
        (shape ``(n,)``); for a whole trajectory use :meth:`ch6.symbolic.StateModel.evaluate`.

    Raises
    ------
    ValueError
        If a parameter has no number yet, or the model has inputs and ``u`` is missing.

    Examples
    --------
    >>> t, q = sp.Symbol("t"), sp.Symbol("q", real=True)
    >>> m = StateModel(t, [q], [], sp.Matrix([-2 * sp.sign(q) * sp.sqrt(sp.Abs(q))]))
    >>> f = fast_rhs(m)
    >>> f(0.0, np.array([4.0]))
    array([-4.])
    """
    if not isinstance(model, StateModel):
        raise TypeError(f"fast_rhs needs a ch6.symbolic.StateModel, got {type(model).__name__}")
    free = model.f.free_symbols - set(model.states) - set(model.inputs) - {model.t}
    if free:
        raise ValueError(f"the model still has symbolic parameters {sorted(map(str, free))}; "
                         f"give them values with model.subs({{...}}) first")
    n_in = len(model.inputs)
    if n_in and u is None:
        raise ValueError(f"the model has inputs {model.inputs}: pass u=, a function of t "
                         f"(or of t, x with feedback=True) returning them")
    F = sp.lambdify([model.t, *model.states, *model.inputs], list(model.f), modules="math",
                    cse=True)
    array = np.array
    if n_in == 0:
        return lambda t, x: array(F(t, *x.tolist()), dtype=float)
    inp = u if feedback else (lambda t, x: u(t))
    # An input that is a float subclass (a ch6.params.Value) goes in as a plain float.
    if n_in == 1:
        def f1(t, x):
            v = inp(t, x)
            if v.__class__ is not float and isinstance(v, float):
                v = float(v)
            return array(F(t, *x.tolist(), v), dtype=float)
        return f1
    return lambda t, x: array(F(t, *x.tolist(), *map(_plain_input, inp(t, x))), dtype=float)
