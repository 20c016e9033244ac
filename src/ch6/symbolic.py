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

import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from .units import Unit, UnitError, dimension_of
from .units import parse as parse_unit

__all__ = ["StateModel", "state_model", "transfer_function", "equilibrium", "UnitCheck"]


def _plain_input(v: Any) -> Any:
    """An input value for a lambdified right-hand side: a float subclass (a
    ``ch6.params.Value``) as a plain float, anything else as it is."""
    return float(v) if v.__class__ is not float and isinstance(v, float) else v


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
    units: dict = field(default_factory=dict)

    def equations(self) -> list[sp.Eq]:
        """The state equations as ``Eq(Derivative(x_i, t), f_i)`` for display."""
        return [sp.Eq(sp.Symbol(_dotted(x)), fi) for x, fi in zip(self.states, self.f)]

    def subs(self, values: Mapping[Any, Any]) -> "StateModel":
        """The same model with parameters replaced by numbers (``{J: 2, b: 0.5}``).

        Only parameters: a state, an input or the time given a value would silently turn
        the model into another one (an input replaced by a constant ignores the source
        block later passed to :meth:`rhs`), so that is a :class:`ValueError` naming it.
        """
        roles = [(self.t, "the time")] + [(x, "a state") for x in self.states] + [
            (u, "an input") for u in self.inputs]
        for key in values:
            k = sp.sympify(key)
            for sym, role in roles:
                if k == sym:
                    raise ValueError(
                        f"subs: {k} is {role} of the model, not a parameter; give it no "
                        f"value here (an input comes from the block passed to rhs(u), a "
                        f"state from the initial condition)")
        out = None if self.outputs is None else self.outputs.subs(values)
        return StateModel(self.t, self.states, self.inputs, self.f.subs(values), out,
                          dict(self.meaning), dict(self.units))

    def with_outputs(self, outputs: Sequence[Any]) -> "StateModel":
        """The same model with output expressions ``y = h(t, x, u)``."""
        return StateModel(self.t, self.states, self.inputs, self.f, sp.Matrix(list(outputs)),
                          dict(self.meaning), dict(self.units))

    # -- units -------------------------------------------------------------------------
    def with_units(self, units: Mapping[Any, Any], params: Any = None, *,
                   outputs: Sequence[Any] = ()) -> "StateModel":
        """The same model knowing the units of its symbols (see :meth:`check_units`)."""
        known = dict(self.units)
        known.update(_unit_table(self, units, params, outputs))
        return StateModel(self.t, self.states, self.inputs, self.f, self.outputs,
                          dict(self.meaning), known)

    def check_units(self, units: Mapping[Any, Any] | None = None, params: Any = None, *,
                    outputs: Sequence[Any] = ()) -> "UnitCheck":
        """Check that every term of every state equation has the dimension of its state
        over time, and every term of every output equation that of its output.

        Returns a :class:`UnitCheck` (displayed as one line, "3 equations, 5 terms:
        consistent"). Raises :class:`ch6.units.UnitError` naming the equation, the term
        and both units, or the symbol that has no unit.

        Parameters
        ----------
        units : mapping, optional
            ``{symbol: unit}`` for the states, inputs and parameters (a symbol or its
            name; a unit string of :func:`ch6.units.parse`, a parameter of
            :class:`ch6.params.Parameters` such as ``P["omega0"]``, or its value
            ``P.omega0``, so that a page's ``values`` dict ``{J: P.J, ...}`` serves).
            Added to the units the model already knows (:meth:`with_units`).
        params : ch6.params.Parameters, optional
            Symbols named as a parameter (``J``, ``b``) take that parameter's unit.
        outputs : sequence of str
            The unit of each output, in order (required when the model has outputs).
        """
        table = dict(self.units)
        table.update(_unit_table(self, units or {}, params, outputs))
        t_unit = table.setdefault(self.t, parse_unit("s"))
        rows = [(f"d{x}/dt", x, fi, table.get(x), "its state over time")
                for x, fi in zip(self.states, self.f)]
        if self.outputs is not None:
            for i, hi in enumerate(self.outputs):
                rows.append((f"output {i + 1}", _OutKey(i), hi, table.get(_OutKey(i)),
                             "its output"))
        n_terms = 0
        for label, key, rhs, unit, what in rows:
            if unit is None:
                kind = "output" if isinstance(key, _OutKey) else "state"
                how = "outputs=[...]" if kind == "output" else "{" + str(key) + ": ...}"
                raise UnitError(f"units: the {kind} {key} has no unit; declare it ({how})")
            want = unit / t_unit if not isinstance(key, _OutKey) else unit
            # the summands, products distributed over sums ((a + b)/m: a/m and b/m)
            summands = sp.expand(sp.sympify(rhs), deep=False, power_exp=False,
                                 power_base=False, log=False, multinomial=False)
            for term in sp.Add.make_args(summands):
                if term == 0:
                    continue
                n_terms += 1
                try:
                    got = dimension_of(term, table, where=f"the term {term}")
                except UnitError as exc:
                    raise UnitError(f"units: equation {label} = {rhs}: {exc}") from None
                if not got.same_dimension(want):
                    raise UnitError(
                        f"units: equation {label} = {rhs}: the term {term} has unit {got}, "
                        f"but {what} has unit {want} ({key} in {unit.text or unit})")
        used = {s for row in rows for s in sp.sympify(row[2]).free_symbols}
        return UnitCheck(len(rows), n_terms,
                         {str(k): (v.text or str(v)) for k, v in table.items()
                          if not isinstance(k, _OutKey) and (k in used or k in self.states)})

    def _check_numeric(self, u: Any) -> None:
        """Raise unless every parameter has a value and the inputs have a source."""
        free = self._free(self.f)
        if free:
            raise ValueError(f"the model still has symbolic parameters {sorted(map(str, free))}; "
                             f"give them values with .subs({{...}}) first")
        if self.inputs and u is None:
            raise ValueError(f"the model has inputs {self.inputs}: pass u=, a function of t "
                             f"returning them")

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
        self._check_numeric(u)
        args = [self.t, *self.states, *self.inputs]
        F = sp.lambdify(args, list(self.f), modules="numpy", cse=True)
        n_in = len(self.inputs)
        # x.tolist() hands the lambdified code Python floats, about twice as fast as numpy scalars.
        if n_in == 0:
            return lambda t, x: np.array(F(t, *x.tolist()), dtype=float)
        inp = u if feedback else (lambda t, x: u(t))
        # An input that is a float subclass (a ch6.params.Value from a page's parameters)
        # goes in as a plain float: Value arithmetic inside F costs ~1 us per operation.
        if n_in == 1:
            def f1(t, x):
                v = inp(t, x)
                if v.__class__ is not float and isinstance(v, float):
                    v = float(v)
                return np.array(F(t, *x.tolist(), v), dtype=float)
            return f1
        return lambda t, x: np.array(F(t, *x.tolist(), *map(_plain_input, inp(t, x))),
                                     dtype=float)

    def jacobian(self, u: Callable[..., Any] | None = None
                 ) -> Callable[[float, np.ndarray], np.ndarray]:
        """The exact Jacobian ``df/dx`` as ``jac(t, x)`` for the implicit solvers.

        Pass it as ``solve_ivp(model.rhs(u), span, x0, method=ODE14X, dt=h,
        jac=model.jacobian(u))`` (scipy's convention: an ``(n, n)`` array, row ``i``
        the derivatives of ``f_i``). ``u`` is the same source-block input as for
        :meth:`rhs`, a function of ``t``; inputs fed by the state (``feedback=True``)
        are not differentiated here: leave ``jac`` out for those (finite differences).
        The derivative of ``sign`` (a Sign block), a ``DiracDelta``, is taken as zero,
        its value everywhere but at the switch. Where the slope is infinite (a square
        root at zero) the matrix is not finite, and the solvers stop with that message.
        """
        self._check_numeric(u)
        Jx = self.f.jacobian(sp.Matrix(self.states))
        Jx = Jx.replace(sp.DiracDelta, lambda *args: sp.S.Zero)
        args = [self.t, *self.states, *self.inputs]
        G = sp.lambdify(args, Jx.tolist(), modules="numpy", cse=True)
        n_in = len(self.inputs)

        def jac(t, x):
            ins = () if n_in == 0 else (u(t),) if n_in == 1 else tuple(u(t))
            with np.errstate(divide="ignore", invalid="ignore"):  # inf/NaN: reported
                return np.array(G(t, *np.asarray(x).tolist(), *ins), dtype=float)
        return jac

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

    def linearize(self, x_op: Sequence[Any], u_op: Sequence[Any] = ()
                  ) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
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


class _OutKey(int):
    """The key of output ``i`` in a unit table (not a symbol)."""

    def __str__(self) -> str:
        return f"y{int(self) + 1}"


def _unit_table(model: StateModel, units: Mapping[Any, Any], params: Any,
                outputs: Sequence[Any]) -> dict:
    """``{symbol: Unit}`` from the declarations of :meth:`StateModel.check_units`."""
    syms = set(model.f.free_symbols) | set(model.states) | set(model.inputs) | {model.t}
    if model.outputs is not None:
        syms |= model.outputs.free_symbols
    by_name = {s.name: s for s in syms if isinstance(s, sp.Symbol)}
    table: dict = {}
    for key, unit in units.items():
        sym = by_name.get(key) if isinstance(key, str) else sp.sympify(key)
        if sym is None:
            raise UnitError(f"units: the model has no symbol named {key!r}; its symbols "
                            f"are {sorted(by_name)}")
        table[sym] = _as_unit(unit, sym, params)
    if params is not None:
        for name, sym in by_name.items():
            if sym not in table and name in getattr(params, "_p", {}):
                table[sym] = params[name].parsed
    outputs = list(outputs)
    if outputs:
        n = 0 if model.outputs is None else model.outputs.shape[0]
        if len(outputs) != n:
            raise UnitError(f"units: {len(outputs)} output units for {n} outputs")
        for i, unit in enumerate(outputs):
            table[_OutKey(i)] = _as_unit(unit, f"output {i + 1}")
    return table


def _as_unit(unit: Any, what: Any, params: Any = None) -> Unit:
    if isinstance(unit, Unit):
        return unit
    if hasattr(unit, "expr") and isinstance(unit, float):           # a ch6.params.Value
        if params is None:
            raise UnitError(f"units: {what} is given the value {unit.expr}: pass params= "
                            f"(the Parameters it comes from) for its unit")
        return params.unit_of(unit)
    if hasattr(unit, "parsed") and hasattr(unit, "provenance"):     # a Parameter
        return unit.parsed
    try:
        return parse_unit(unit)
    except UnitError as exc:
        raise UnitError(f"units: {what}: {exc}") from None


@dataclass(frozen=True)
class UnitCheck:
    """What :meth:`StateModel.check_units` checked: it displays as one line and stores
    the symbols' units in the output metadata (``ch6.units``), where the book's tests
    find that the page's model was checked."""

    equations: int
    terms: int
    symbols: dict

    def __str__(self) -> str:
        eq = "equation" if self.equations == 1 else "equations"
        te = "term" if self.terms == 1 else "terms"
        return f"{self.equations} {eq}, {self.terms} {te}: consistent"

    __repr__ = __str__

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None):
        return ({"text/plain": str(self)},
                {UNITS_METADATA_KEY: {"equations": self.equations, "terms": self.terms,
                                      "symbols": self.symbols}})


#: The output-metadata key of a displayed :class:`UnitCheck`.
UNITS_METADATA_KEY = "ch6.units"


def _order(expr: Any, q: Any, t: sp.Symbol) -> int:
    orders = [d.derivative_count for d in expr.atoms(sp.Derivative) if d.expr == q]
    return max(orders, default=0)


def _as_list(items: Any, what: str) -> list:
    if isinstance(items, sp.MatrixBase):
        return list(items)
    if isinstance(items, (sp.Basic, str)) or not hasattr(items, "__iter__"):
        raise TypeError(f"{what} must be a list, e.g. [sp.Eq(...)], got a single "
                        f"{type(items).__name__}: wrap it in [ ]")
    return list(items)


def _as_equation(e: Any, i: int) -> sp.Eq:
    """An equation of motion: a sympy Eq, or an expression meaning ``expr = 0``."""
    if isinstance(e, sp.Eq):
        return e
    if isinstance(e, (bool, sp.logic.boolalg.BooleanAtom)):
        raise ValueError(f"equation {i} is {e}: sympy evaluated the equation itself (both "
                         f"sides are equal, or are numbers); pass sp.Eq(lhs, rhs) with the "
                         f"coordinates' derivatives in it")
    if isinstance(e, sp.Expr):
        eq = sp.Eq(e, 0)
        if isinstance(eq, sp.Eq):
            return eq
        raise ValueError(f"equation {i} is {e} = 0, which sympy evaluates to {eq}: it has "
                         f"no coordinates in it; pass sp.Eq(lhs, rhs) of the model")
    raise TypeError(f"equation {i} is a {type(e).__name__} ({e!r:.60}), not a sympy "
                    f"equation: build it with sp.Eq(lhs, rhs), or give an expression "
                    f"that equals 0")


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
    eqs = [_as_equation(e, i) for i, e in enumerate(_as_list(equations, "equations"))]
    if len(eqs) != len(coordinates):
        raise ValueError(f"need one equation per coordinate: {len(eqs)} equations for "
                         f"{len(coordinates)} coordinates")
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

        def order(z):
            return -(z.derivative_count if isinstance(z, sp.Derivative) else 0)
        for expr in sorted(replace, key=order):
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


def equilibrium(model: StateModel, u_op: Sequence[Any] = (),
                guess: Sequence[float] | None = None) -> dict:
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


# --- Recovering physical parameters from printed numeric matrices ----------------------
#
# Several worked solutions print only the numeric state matrices (A, B) of a model whose
# symbolic form they also give. The physical parameters follow from a few entries; the
# other entries are redundant and must agree with them to the printed rounding.


def _printed_value(value: Any) -> tuple[sp.Rational, sp.Rational]:
    """The exact rational a printed number stands for, and half a unit of its last digit.

    ``value`` is the number as printed: a string (``"777.778"``, ``"20,000"``,
    ``"-1.2e-4"``) or a number, whose shortest repr is taken as the printed digits.
    """
    if isinstance(value, (sp.Basic, np.generic)):
        value = float(value)
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise TypeError(f"a printed entry must be a string or a number, got {value!r}")
    text = value if isinstance(value, str) else repr(value)
    text = text.strip().replace(",", "").replace("_", "")
    mantissa, _, exponent = text.lower().partition("e")
    try:
        exact = sp.Rational(text)
        exp10 = int(exponent) if exponent else 0
    except (TypeError, ValueError, SyntaxError):
        raise ValueError(f"cannot read the printed entry {value!r} as a number") from None
    if not exact.is_finite:
        raise ValueError(f"the printed entry {value!r} is not a finite number")
    decimals = len(mantissa.partition(".")[2]) - exp10
    return exact, sp.Rational(1, 2) * sp.Rational(10) ** (-decimals)


def _sig(x: sp.Rational, digits: int) -> sp.Rational:
    """``x`` rounded to ``digits`` significant digits, exactly."""
    if x == 0:
        return sp.Integer(0)
    return sp.Rational(f"{float(x):.{digits - 1}e}")


@dataclass
class EntryCheck:
    """One matrix entry: its symbolic form, the printed number, the value recomputed from
    the parameters, and whether the two agree to the printed rounding."""

    name: str
    expression: sp.Expr
    printed: str
    recomputed: sp.Expr
    half_unit: sp.Rational
    solved: bool

    @property
    def difference(self) -> float:
        """``recomputed - printed`` (exact arithmetic, then a float)."""
        return float(self.recomputed - _printed_value(self.printed)[0])

    @property
    def agrees(self) -> bool:
        """``|recomputed - printed| <= half a unit of the last printed digit``."""
        return bool(abs(self.recomputed - _printed_value(self.printed)[0]) <= self.half_unit)


@dataclass
class Recovery:
    """The result of :func:`recover_parameters`.

    Attributes
    ----------
    unknowns : list of sympy.Symbol
        The parameters solved for.
    solved : dict
        ``{symbol: exact sympy number}``: the solution of the equations ``entry = printed``
        for the entries in :attr:`used` (as many as there are unknowns).
    used : list of str
        The entries solved exactly (``"B[2,1]"``, 1-based as in MATLAB); every other entry
        is a redundant check.
    """

    unknowns: list
    solved: dict
    used: list
    _entries: list = field(repr=False)       # (name, expression, printed string)

    def rounded(self, significant: int) -> dict:
        """The solved values rounded to ``significant`` digits (the round physical values
        a textbook author starts from), exact, as ``{symbol: sympy.Rational}``."""
        if not isinstance(significant, int) or significant < 1:
            raise ValueError(f"significant must be a positive whole number of digits, got "
                             f"{significant!r}")
        return {s: _sig(v, significant) for s, v in self.solved.items()}

    def entries(self, values: Mapping[Any, Any] | None = None) -> list[EntryCheck]:
        """Every entry recomputed from ``values`` (default: :attr:`solved`)."""
        vals = self._values(values)
        out = []
        for name, expr, printed in self._entries:
            exact, half = _printed_value(printed)
            out.append(EntryCheck(name, expr, printed, sp.sympify(expr.subs(vals)), half,
                                  name in self.used))
        return out

    def agree(self, values: Mapping[Any, Any] | None = None) -> bool:
        """Whether every entry recomputed from ``values`` agrees with its print."""
        return all(e.agrees for e in self.entries(values))

    def worst(self, values: Mapping[Any, Any] | None = None) -> float:
        """The largest ``|recomputed - printed|`` in units of half the last printed digit
        (at most 1 when every entry agrees)."""
        return max(float(abs(e.recomputed - _printed_value(e.printed)[0]) / e.half_unit)
                   for e in self.entries(values))

    def table(self, values: Mapping[Any, Any] | None = None, *, constants: bool = False) -> "Any":
        """A :class:`ch6.tables.Table` of the entries recomputed from ``values``: entry,
        symbolic form, printed, recomputed (one digit more than printed), difference,
        the difference the printed rounding allows (half a unit of the last digit),
        the role (``solve``: one of the entries solved for the unknowns; ``check``: a
        redundant entry) and whether it agrees. Entries that hold no
        parameter (the 0 and 1 of a state matrix) are left out unless ``constants``."""
        from .tables import Table
        rows = []
        for e in self.entries(values):
            if not constants and not (e.expression.free_symbols & set(self.unknowns)):
                continue
            half = e.half_unit
            decimals = max(0, -int(sp.floor(sp.log(2 * half, 10)))) + 1
            diff = e.recomputed - _printed_value(e.printed)[0]
            rows.append([e.name, _inline_latex(e.expression), e.printed,
                         f"{float(e.recomputed):.{decimals}f}",
                         "0" if diff == 0 else f"{float(diff):.1e}", f"±{float(half):.0e}",
                         "solve" if e.solved else "check", "yes" if e.agrees else "NO"])
        return Table(["entry", "symbolic", "printed", "recomputed", "difference", "allowed",
                      "role", "ok"], rows, align="llrrrrll")

    def check(self, values: Mapping[Any, Any] | None = None) -> None:
        """Raise ``ValueError`` naming every entry that does not agree with its print."""
        bad = [e for e in self.entries(values) if not e.agrees]
        if bad:
            lines = [f"{e.name} = {e.expression}: printed {e.printed}, recomputed "
                     f"{float(e.recomputed):.6g} (allowed ±{float(e.half_unit):.1e})" for e in bad]
            raise ValueError("entries that do not agree with the printed rounding:\n"
                             + "\n".join(lines))

    def _values(self, values: Mapping[Any, Any] | None) -> dict:
        if values is None:
            return dict(self.solved)
        missing = [s for s in self.unknowns if s not in values]
        if missing:
            raise ValueError(f"values has no entry for {missing}; give every unknown a value")
        return {s: sp.nsimplify(values[s], rational=True) if isinstance(values[s], float)
                else sp.sympify(values[s]) for s in self.unknowns}


def _inline_latex(expr: Any) -> str:
    """``expr`` as inline math for a table cell (``$(- k_1 - k_2) / m_1$``): the book
    typesets it, and the plain text stays readable (no ``\\frac``, ``\\left(`` or ``_{1}``)."""
    tex = sp.latex(expr, fold_short_frac=True).replace("\\left(", "(").replace("\\right)", ")")
    return "$" + re.sub(r"_\{(\w)\}", r"_\1", tex) + "$"


def recover_parameters(symbolic: Any, printed: Any, unknowns: Sequence[sp.Symbol], *,
                       names: Sequence[str] | None = None) -> Recovery:
    """Recover physical parameters from numeric matrices printed with a symbolic model.

    The entries of the symbolic matrices are equations ``expression = printed number`` in
    the unknowns. They are taken one at a time, those with the fewest unknowns (and then
    the most printed digits) first; an entry is *used* when it raises the rank of the
    system (its Jacobian at a generic point), until there are as many independent
    equations as unknowns. sympy solves these exactly (the printed numbers read as exact
    decimals). Every other entry is redundant: :meth:`Recovery.table` shows whether it
    agrees with the print to the printed rounding.

    Parameters
    ----------
    symbolic : sympy.Matrix or sequence of sympy.Matrix
        The symbolic matrices (``A``, or ``[A, B]`` to solve from both).
    printed : array_like or sequence of array_like
        The matrices as printed, entry for entry the same shape. Give entries as strings
        (``"777.778"``, ``"20,000"``) so that the number of printed digits is known; a
        float counts the digits of its shortest repr.
    unknowns : sequence of sympy.Symbol
        The parameters to solve for.
    names : sequence of str, optional
        Names of the matrices in the table (default ``"A"``, ``"B"``, ...).

    Returns
    -------
    Recovery

    Raises
    ------
    ValueError
        If the shapes differ, an entry cannot be read, the entries do not determine every
        unknown, or the equations have no unique positive real solution.

    Examples
    --------
    >>> m, k = sp.symbols("m k", positive=True)
    >>> A = sp.Matrix([[0, 1], [-k / m, 0]])
    >>> B = sp.Matrix([[0], [1 / m]])
    >>> printed = [[["0", "1"], ["-33.333", "0"]], [["0"], ["0.33333"]]]
    >>> r = recover_parameters([A, B], printed, [m, k])
    >>> {str(s): f"{float(v):.4f}" for s, v in r.solved.items()}
    {'m': '3.0000', 'k': '100.0000'}
    >>> r.used
    ['B[2,1]', 'A[2,1]']
    >>> r.agree(r.rounded(3))
    True
    """
    single = isinstance(symbolic, sp.MatrixBase)
    sym_list = [symbolic] if single else list(symbolic)
    printed_list = [printed] if single else list(printed)
    if len(sym_list) != len(printed_list):
        raise ValueError(f"{len(sym_list)} symbolic matrices but {len(printed_list)} printed ones")
    if names is None:
        names = ["ABCDEFGH"[i] for i in range(len(sym_list))]
    if len(names) != len(sym_list):
        raise ValueError(f"{len(sym_list)} matrices but {len(names)} names")
    unknowns = list(unknowns)
    if not unknowns or not all(isinstance(s, sp.Symbol) for s in unknowns):
        raise ValueError("unknowns must be a non-empty sequence of sympy Symbols")
    entries = []
    for name, S, Pm in zip(names, sym_list, printed_list):
        S = sp.Matrix(S)
        Pm = np.array(Pm, dtype=object)
        if Pm.ndim == 1 and S.shape[1] == 1:
            Pm = Pm[:, None]
        if Pm.shape != S.shape:
            raise ValueError(f"{name}: the printed matrix has shape {Pm.shape}, the symbolic "
                             f"one {S.shape}")
        for i in range(S.rows):
            for j in range(S.cols):
                p = Pm[i, j]
                _printed_value(p)                              # fails early on a bad entry
                entries.append((f"{name}[{i + 1},{j + 1}]", sp.sympify(S[i, j]),
                                p if isinstance(p, str) else repr(p)))
    others = set().union(*(e[1].free_symbols for e in entries)) - set(unknowns)
    if others:
        raise ValueError(f"the matrices contain symbols {sorted(map(str, others))} that are not "
                         f"unknowns; substitute their values first")

    def digits(p: str) -> int:
        return len(p.strip().lstrip("-+").replace(",", "").replace(".", "").lower()
                   .partition("e")[0].lstrip("0"))

    candidates = [e for e in entries if e[1].free_symbols & set(unknowns)]
    candidates.sort(key=lambda e: (len(e[1].free_symbols), -digits(e[2])))
    rng = np.random.default_rng(12345)
    point = {s: sp.Float(v) for s, v in zip(unknowns, rng.uniform(0.5, 2.0, len(unknowns)))}
    rows: list = []
    used, eqs = [], []
    for name, expr, p in candidates:
        grad = [float(expr.diff(s).subs(point)) for s in unknowns]
        if np.linalg.matrix_rank(np.array(rows + [grad]), tol=1e-9) > len(rows):
            rows.append(grad)
            used.append(name)
            eqs.append(sp.Eq(expr, _printed_value(p)[0]))
        if len(rows) == len(unknowns):
            break
    if len(rows) < len(unknowns):
        raise ValueError(f"the entries determine only {len(rows)} of the {len(unknowns)} "
                         f"unknowns {unknowns}; add the matrix whose entries hold the "
                         f"others, or substitute the ones that are known")
    sols = sp.solve(eqs, unknowns, dict=True, check=False, simplify=False)
    good = [s for s in sols if len(s) == len(unknowns)
            and all(v.is_real and v > 0 for v in s.values())
            and all(sp.simplify(e.lhs.subs(s) - e.rhs) == 0 for e in eqs)]
    if len(good) != 1:
        raise ValueError(f"the equations {eqs} have {len(good)} positive real solutions, not one")
    solved = {s: good[0][s] for s in unknowns}
    return Recovery(unknowns, solved, used, entries)


__all__ += ["recover_parameters", "Recovery", "EntryCheck"]


# ---------------------------------------------------------------------------------------
# Long equations, shown over lines so that they fit the book's column.

#: How wide a displayed equation may be, in columns of SymPy's 2-D pretty print (a
#: fraction counts as its wider part): 60 columns are about 550 px of MathJax's output at
#: the book's display size, the column of a 1280-px window less room for a margin.
FIT_COLUMNS = 60


def _columns(expr: Any) -> int:
    """Width of ``expr`` as SymPy's 2-D pretty print lays it out (a fraction counts as
    its wider part, a power as its base and exponent side by side): a stand-in for the
    width MathJax typesets it at."""
    text = sp.pretty(expr, use_unicode=True, wrap_line=False)
    return max((len(line) for line in text.splitlines()), default=0)


def _signed_terms(expr: Any) -> list[tuple[str, Any]]:
    """The top-level terms of a sum in SymPy's printing order, each as (sign, magnitude)."""
    from sympy.printing.latex import LatexPrinter

    terms = (LatexPrinter()._as_ordered_terms(expr, order=None) if isinstance(expr, sp.Add)
             else [expr])
    return [("-", -t) if t.could_extract_minus_sign() else ("+", t) for t in terms]


def _split_sum(expr: Any, columns: int) -> list[str]:
    """``expr``'s LaTeX as lines of at most ``columns`` (a term wider than that alone on
    its line), split between the top-level terms of a sum; every line after the first
    begins with its sign."""
    lines: list[str] = []
    current: list[tuple[str, Any]] = []
    for sign, term in _signed_terms(expr):
        trial = current + [(sign, term)]
        if current and _columns(sp.Add(*[t if s == "+" else -t for s, t in trial],
                                       evaluate=False)) > columns:
            lines.append(_terms_latex(current, first=not lines))
            current = [(sign, term)]
        else:
            current = trial
    if current:
        lines.append(_terms_latex(current, first=not lines))
    return lines


def _terms_latex(terms: list[tuple[str, Any]], first: bool) -> str:
    out = []
    for i, (sign, term) in enumerate(terms):
        body = sp.latex(term)
        if isinstance(term, sp.Add):
            body = rf"\left({body}\right)"
        if i == 0 and first:
            out.append(("- " if sign == "-" else "") + body)
        else:
            out.append(f"{sign} {body}")
    return " ".join(out)


def fit_latex(*equations: Any, columns: int = FIT_COLUMNS) -> str:
    r"""LaTeX of the SymPy equations (``Eq``, or expressions), one per line of an
    ``aligned`` environment at their "=", each side that is wider than ``columns``
    (:data:`FIT_COLUMNS`) split over lines between the terms of its sum.

    An equation that fits is printed as SymPy prints it; a long side continues on the
    next lines, indented under the "=", each line beginning with its "+" or "−". A single
    term wider than ``columns`` stays whole on its line (the book's browser check then
    reports the equation as too wide: write it in another form)."""
    if not equations:
        raise ValueError("fit_latex needs at least one equation or expression")
    if not isinstance(columns, int) or columns < 10:
        raise ValueError(f"columns must be an int of at least 10, not {columns!r}")
    rows: list[str] = []
    for eq in equations:
        if isinstance(eq, sp.Eq):
            lhs, rhs = eq.lhs, eq.rhs
        else:
            lhs, rhs = None, sp.sympify(eq)
        if lhs is not None and _columns(lhs) > columns:
            # a long left side (a sum = 0): its lines first, "= rhs" at the end
            left = _split_sum(lhs, columns)
            rows += [rf"& {left[0]}"] + [rf"&\quad {line}" for line in left[1:-1]]
            rows.append(rf"&\quad {left[-1]} = {sp.latex(rhs)}" if len(left) > 1
                        else rf"& {left[0]} = {sp.latex(rhs)}")
            continue
        head = f"{sp.latex(lhs)} &= " if lhs is not None else "& "
        right = _split_sum(rhs, columns - (_columns(lhs) + 3 if lhs is not None else 0))
        rows.append(head + right[0])
        rows += [rf"&\quad {line}" for line in right[1:]]
    return r"\begin{aligned}" + r" \\ ".join(rows) + r"\end{aligned}"


def display_fit(*equations: Any, columns: int = FIT_COLUMNS) -> Any:
    """The equations as one displayed block that fits the book's column
    (:func:`fit_latex`), for ``display``: an ``IPython.display.Math`` object."""
    from IPython.display import Math

    return Math(fit_latex(*equations, columns=columns))


__all__ += ["fit_latex", "display_fit", "FIT_COLUMNS"]
