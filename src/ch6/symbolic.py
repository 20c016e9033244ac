"""Symbolic helpers: from sympy equations of motion to a first-order state model.

The chain a notebook follows is the textbook's:

1. write the physical law (torque balance, Newton, Kirchhoff) as sympy equations in the
   coordinates ``q(t)`` and their derivatives;
2. :func:`state_model` picks the states (each coordinate and its derivatives below the
   highest order), solves for the highest derivatives and returns a :class:`StateModel`
   ``x' = f(t, x, u)``;
3. :meth:`StateModel.rhs` lambdifies ``f`` to a numpy right-hand side for ``solve_ivp``;
   :meth:`StateModel.linearize` gives ``(A, B, C, D)`` about an operating point;
   :func:`transfer_function` gives ``C (sI - A)^-1 B + D``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import sympy as sp

__all__ = ["StateModel", "state_model", "transfer_function", "equilibrium"]


def _dotted(x: sp.Symbol) -> str:
    """LaTeX of the time derivative of a state symbol: the dot goes on the base letter
    (``\\dot{E}_{\\mathrm{lost}}``, not a dot over the whole subscripted name)."""
    tex = sp.latex(x)
    base, sep, sub = tex.partition("_")
    return r"\dot{" + base + "}" + sep + sub


@dataclass
class StateModel:
    """A first-order state model ``x' = f(t, x, u)`` with optional outputs ``y = h(t, x, u)``.

    Attributes
    ----------
    t : sympy.Symbol
        Time.
    states : list of sympy.Symbol
        The state variables, in order.
    inputs : list of sympy.Symbol
        The input variables (may be empty).
    f : sympy.Matrix
        The state derivatives, one row per state.
    outputs : sympy.Matrix or None
        Output expressions in the states and inputs.
    meaning : dict
        For each state symbol, the expression in the original coordinates it stands for
        (``theta(t)``, ``Derivative(theta(t), t)``).
    """

    t: sp.Symbol
    states: list
    inputs: list
    f: sp.Matrix
    outputs: sp.Matrix | None = None
    meaning: dict = field(default_factory=dict)

    def equations(self) -> list[sp.Eq]:
        """The state equations as ``Eq(Derivative(x_i, t), f_i)`` for display."""
        return [sp.Eq(sp.Symbol(_dotted(x)), fi) for x, fi in zip(self.states, self.f)]

    def subs(self, values: Mapping[Any, Any]) -> "StateModel":
        """The same model with parameters replaced by numbers (``{J: 2, b: 0.5}``)."""
        out = None if self.outputs is None else self.outputs.subs(values)
        return StateModel(self.t, self.states, self.inputs, self.f.subs(values), out, dict(self.meaning))

    def with_outputs(self, outputs: Sequence[Any]) -> "StateModel":
        """The same model with output expressions ``y = h(t, x, u)``."""
        return StateModel(self.t, self.states, self.inputs, self.f, sp.Matrix(list(outputs)), dict(self.meaning))

    def _free(self, expr: sp.Matrix) -> set:
        return expr.free_symbols - set(self.states) - set(self.inputs) - {self.t}

    def rhs(self, u: Callable[..., Any] | None = None, *, feedback: bool = False
            ) -> Callable[[float, np.ndarray], np.ndarray]:
        """A numpy right-hand side ``fun(t, x)`` for ``solve_ivp``.

        Parameters
        ----------
        u : callable, optional
            The input(s), returning one value per input (a scalar for a single input).
            Called as ``u(t)`` (a source block, e.g. a :mod:`ch6.blocks` Step), or as
            ``u(t, x)`` with ``feedback=True`` (a block fed by the states, such as the
            Sign block of dry friction: ``lambda t, x: sign(x[1])``). Required when the
            model has inputs.
        feedback : bool, default False
            Whether ``u`` takes the state as well.

        Raises
        ------
        ValueError
            If a parameter has no numerical value yet (use :meth:`subs` first), or an
            input function is missing.
        """
        free = self._free(self.f)
        if free:
            raise ValueError(f"the model still has symbolic parameters {sorted(map(str, free))}; "
                             f"give them values with .subs({{...}}) first")
        if self.inputs and u is None:
            raise ValueError(f"the model has inputs {self.inputs}: pass u=, a function of t returning them")
        args = [self.t, *self.states, *self.inputs]
        F = sp.lambdify(args, list(self.f), modules="numpy", cse=True)
        n_in = len(self.inputs)
        # x.tolist() hands the lambdified code Python floats, about twice as fast as numpy scalars.
        if n_in == 0:
            return lambda t, x: np.array(F(t, *x.tolist()), dtype=float)
        inp = u if feedback else (lambda t, x: u(t))
        if n_in == 1:
            return lambda t, x: np.array(F(t, *x.tolist(), inp(t, x)), dtype=float)
        return lambda t, x: np.array(F(t, *x.tolist(), *inp(t, x)), dtype=float)

    def evaluate(self, expr: Any, t: Any, x: np.ndarray, u: Any = ()) -> np.ndarray:
        """Evaluate an expression in ``t``, the states and inputs along a trajectory
        (``x`` of shape (n, N), ``u`` of shape (m, N) or (N,) for one input)."""
        args = [self.t, *self.states, *self.inputs]
        g = sp.lambdify(args, expr, modules="numpy")
        x = np.asarray(x, dtype=float)
        uu = np.asarray(u, dtype=float)
        ins = [uu] if (len(self.inputs) == 1 and uu.ndim <= 1) else list(uu)
        val = g(np.asarray(t, dtype=float), *x, *ins)
        return np.broadcast_to(np.asarray(val, dtype=float), np.shape(t)).copy()

    def linearize(self, x_op: Sequence[Any], u_op: Sequence[Any] = ()) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
        """Jacobians ``(A, B, C, D)`` at the operating point ``(x_op, u_op)``.

        ``C`` and ``D`` come from the outputs (the identity and zero when there are none).
        """
        point = dict(zip(self.states, x_op)) | dict(zip(self.inputs, u_op))
        xs, us = sp.Matrix(self.states), sp.Matrix(self.inputs)
        h = self.outputs if self.outputs is not None else xs
        A = self.f.jacobian(xs).subs(point)
        B = self.f.jacobian(us).subs(point) if self.inputs else sp.zeros(len(self.states), 0)
        C = h.jacobian(xs).subs(point)
        D = h.jacobian(us).subs(point) if self.inputs else sp.zeros(h.shape[0], 0)
        return sp.simplify(A), sp.simplify(B), sp.simplify(C), sp.simplify(D)


def _order(expr: Any, q: Any, t: sp.Symbol) -> int:
    orders = [d.derivative_count for d in expr.atoms(sp.Derivative) if d.expr == q]
    return max(orders, default=0)


def state_model(equations: Sequence[sp.Eq], coordinates: Sequence[Any], t: sp.Symbol,
                inputs: Sequence[Any] = (), names: Sequence[str] | None = None) -> StateModel:
    """Turn equations of motion into a first-order state model.

    Parameters
    ----------
    equations : sequence of sympy.Eq
        One equation per coordinate, in the coordinates ``q(t)`` and their derivatives
        (``J*theta(t).diff(t, 2) + b*theta(t).diff(t) = 0``).
    coordinates : sequence of applied functions
        The coordinates ``q(t)``. A coordinate whose highest derivative is ``n`` gives
        ``n`` states: ``q, q', ..., q^(n-1)``.
    t : sympy.Symbol
        Time.
    inputs : sequence of sympy.Symbol or applied functions
        Input signals; an applied function ``u(t)`` is replaced by a plain symbol.
    names : sequence of str, optional
        Names of the state symbols (default: ``x1, x2, ...``).

    Returns
    -------
    StateModel

    Examples
    --------
    >>> t, J, b = sp.symbols("t J b", positive=True)
    >>> th = sp.Function("theta")(t)
    >>> m = state_model([sp.Eq(J*th.diff(t, 2) + b*th.diff(t), 0)], [th], t)
    >>> m.f.T
    Matrix([[x2, -b*x2/J]])
    """
    eqs = [e if isinstance(e, sp.Eq) else sp.Eq(e, 0) for e in equations]
    if len(eqs) != len(coordinates):
        raise ValueError(f"need one equation per coordinate: {len(eqs)} equations for {len(coordinates)} coordinates")
    orders = [max(_order(e.lhs - e.rhs, q, t) for e in eqs) for q in coordinates]
    for q, n in zip(coordinates, orders):
        if n == 0:
            raise ValueError(f"coordinate {q} appears without a time derivative; it is not a state")
    n_states = sum(orders)
    if names is None:
        names = [f"x{i + 1}" for i in range(n_states)]
    if len(names) != n_states:
        raise ValueError(f"{n_states} states but {len(names)} names")
    symbols = [sp.Symbol(nm, real=True) for nm in names]
    meaning: dict = {}
    replace: dict = {}
    highest = []
    k = 0
    for q, n in zip(coordinates, orders):
        for d in range(n):
            expr = q if d == 0 else sp.Derivative(q, (t, d))
            meaning[symbols[k]] = expr
            replace[expr] = symbols[k]
            k += 1
        highest.append(sp.Derivative(q, (t, n)))
    in_syms = []
    in_replace = {}
    for i, u in enumerate(inputs):
        if isinstance(u, sp.Symbol):
            in_syms.append(u)
        else:
            s = sp.Symbol(str(u.func), real=True)
            in_syms.append(s)
            in_replace[u] = s
    dd = [sp.Symbol(f"_dd{i}") for i in range(len(highest))]
    sub_high = dict(zip(highest, dd))

    def flat(e: Any) -> Any:
        # Replace highest derivatives first, then the lower ones, so that
        # Derivative(q, (t, 2)) is not partly rewritten through Derivative(q, t).
        e = e.subs(sub_high)
        for expr in sorted(replace, key=lambda z: -(z.derivative_count if isinstance(z, sp.Derivative) else 0)):
            e = e.subs(expr, replace[expr])
        return e.subs(in_replace)

    flat_eqs = [flat(e.lhs - e.rhs) for e in eqs]
    sol = sp.solve(flat_eqs, dd, dict=True)
    if len(sol) != 1:
        raise ValueError("could not solve the equations uniquely for the highest derivatives "
                         f"{highest}; check that each equation involves them")
    sol = sol[0]
    f = []
    k = 0
    for j, (q, n) in enumerate(zip(coordinates, orders)):
        for d in range(n - 1):
            f.append(symbols[k + d + 1])
        f.append(sp.simplify(sol[dd[j]]))
        k += n
    return StateModel(t, symbols, in_syms, sp.Matrix(f), None, meaning)


def transfer_function(A: Any, B: Any, C: Any, D: Any, s: sp.Symbol | None = None) -> sp.Matrix:
    """``G(s) = C (sI - A)^-1 B + D``, simplified, as a sympy matrix (outputs x inputs)."""
    s = s if s is not None else sp.Symbol("s")
    A, B, C, D = (sp.Matrix(m) for m in (A, B, C, D))
    G = C * (s * sp.eye(A.shape[0]) - A).inv() * B + D
    return G.applyfunc(lambda g: sp.factor(sp.cancel(g)))


def equilibrium(model: StateModel, u_op: Sequence[Any] = (), guess: Sequence[float] | None = None) -> dict:
    """The equilibrium ``f(x, u_op) = 0`` as ``{state: value}`` (the first real solution,
    or the one nearest ``guess`` through :func:`sympy.nsolve` when given)."""
    f = model.f.subs(dict(zip(model.inputs, u_op)))
    if guess is not None:
        vals = sp.nsolve(list(f), model.states, list(guess))
        return dict(zip(model.states, list(vals)))
    sols = sp.solve(list(f), model.states, dict=True)
    real = [s for s in sols if all(sp.im(v) == 0 for v in s.values())]
    if not real:
        raise ValueError("no real equilibrium found; pass guess= for a numerical search")
    return real[0]
