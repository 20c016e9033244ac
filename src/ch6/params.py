"""Parameter tables with units and provenance.

The solutions text gives only some numbers; every value a notebook uses is tagged as

* **stated**: written in the solutions text;
* **derived**: computed from stated values (computed in the notebook, never typed);
* **assumed**: chosen because the problem statement is missing (the reason is given).

A notebook builds one :class:`Parameters` object, shows it as a table, and uses the
same object in its code, so the table is what runs. The displayed table also stores its
values in the output metadata (``ch6.parameters``), where the book's check of typed
numbers finds the page's parameters.
"""

from __future__ import annotations

import html
import math
import numbers
from dataclasses import dataclass
from typing import Any, Iterator, Sequence

import numpy as np

import sympy as sp

from ._text import text_table
from .units import Unit, UnitError, dimension_of, parse

__all__ = ["Parameter", "Parameters", "PROVENANCES", "Value", "evaluate", "matrix_of"]

PROVENANCES = ("stated", "derived", "assumed")

#: The output-metadata key under which a displayed table stores its parameters.
METADATA_KEY = "ch6.parameters"


# Precedence of an expression's top operator, for parentheses in MATLAB/Scilab syntax.
_ADD, _MUL, _NEG, _POW, _ATOM = range(5)


def _number_expr(x: Any) -> tuple[str, int]:
    v = float(x)
    if v == round(v) and abs(v) < 1e15:
        text = str(int(v))
    else:
        text = repr(v)
    return text, (_NEG if text.startswith("-") else _ATOM)


class Value(float):
    """A parameter's value that remembers its expression in parameter names.

    ``P.b`` is ``Value(0.5, "b")``; arithmetic with numbers and other Values gives a
    Value whose :attr:`expr` is the MATLAB/Scilab expression of the result
    (``(-P.b / P.J).expr == "-b/J"``), so a diagram block can show ``-b/J`` in its
    dialog and a parameter study can change ``b``. It *is* the float: it prints,
    formats, compares and hashes as the float, and numpy and sympy take it as one
    (numpy functions return plain floats). :meth:`Parameters.unit_of` gives its unit.

    The expression is built only when it is asked for: arithmetic records its operands
    and an operator, so a Value in a right-hand side evaluated a million times costs
    little more than the float.
    """

    __slots__ = ("_e", "_lazy")

    def __new__(cls, value: Any, expr: str | None = None, prec: int | None = None):
        obj = float.__new__(cls, value)
        obj._e = None if expr is None else (expr, _ATOM if prec is None else prec)
        obj._lazy = None
        return obj

    def _pair(self) -> tuple[str, int]:
        """(expression, precedence of its top operator), built on first use."""
        e = self._e
        if e is None:
            lazy = self._lazy
            if lazy is None:
                e = _number_expr(self)
            elif lazy[0] == "neg":
                e = _neg_pair(_operand(lazy[1]))
            else:
                e = _binary(lazy[0], _operand(lazy[1]), _operand(lazy[2]))
            self._e, self._lazy = e, None
        return e

    @property
    def expr(self) -> str:
        """The MATLAB/Scilab expression of this value in parameter names."""
        return self._pair()[0]

    @property
    def _expr(self) -> str:
        return self._pair()[0]

    @property
    def _prec(self) -> int:
        return self._pair()[1]

    def __repr__(self) -> str:
        return float.__repr__(self)

    __str__ = __repr__

    def __reduce__(self):
        expr, prec = self._pair()
        return (Value, (float(self), expr, prec))

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self


def _is_number(x: Any) -> bool:
    t = type(x)
    if t is float or t is int or t is Value:
        return True
    return (isinstance(x, numbers.Real) and not isinstance(x, bool)
            and not isinstance(x, np.ndarray))


def _operand(x: Any) -> tuple[str, int]:
    if isinstance(x, Value):
        return x._pair()
    return _number_expr(x)


def _wrap(e: tuple[str, int], need: int) -> str:
    return e[0] if e[1] >= need else f"({e[0]})"


def _binary(op: str, a: tuple[str, int], b: tuple[str, int]) -> tuple[str, int]:
    if b[1] == _NEG:                 # a - (-x), a*(-x): a sign after an operator
        b = (f"({b[0]})", _ATOM)
    if op == "+":
        return f"{a[0]} + {_wrap(b, _ADD)}", _ADD
    if op == "-":
        return f"{a[0]} - {_wrap(b, _MUL)}", _ADD
    if op == "*":
        return f"{_wrap(a, _MUL)}*{_wrap(b, _POW)}", _MUL
    if op == "/":
        return f"{_wrap(a, _MUL)}/{_wrap(b, _POW)}", _MUL
    return f"{_wrap(a, _ATOM)}^{_wrap(b, _ATOM)}", _POW


def _arith(op: str, fop: str, swap: bool = False):
    fmethod = getattr(float, fop)

    def method(self, other):
        res = fmethod(self, other)
        if type(res) is not float or not _is_number(other):
            return res
        out = float.__new__(Value, res)
        out._e = None
        out._lazy = (op, other, self) if swap else (op, self, other)
        return out
    method.__name__ = fop
    return method


for _op, _name in (("+", "add"), ("-", "sub"), ("*", "mul"), ("/", "truediv"),
                   ("^", "pow")):
    setattr(Value, f"__{_name}__", _arith(_op, f"__{_name}__"))
    setattr(Value, f"__r{_name}__", _arith(_op, f"__r{_name}__", swap=True))


def _neg_pair(e: tuple[str, int]) -> tuple[str, int]:
    if e[1] in (_ADD, _NEG):          # -(a + b); -(-x): keep it readable
        return f"-({e[0]})", _NEG
    return "-" + e[0], min(e[1], _NEG)


def _neg(self):
    out = float.__new__(Value, -float(self))
    out._e = None
    out._lazy = ("neg", self)
    return out


Value.__neg__ = _neg
Value.__pos__ = lambda self: self


def evaluate(expr: str, context: dict[str, Any]) -> float:
    """The value of a MATLAB/Scilab expression of :attr:`Value.expr` in the parameter
    values ``context`` (``evaluate("-b/J", {"b": 1, "J": 2})`` is -0.5); a name that is
    not in the context is an error naming it."""
    names = {n: sp.Symbol(n) for n in context}
    try:
        e = sp.sympify(expr.replace("^", "**"), locals=names)
    except (sp.SympifyError, SyntaxError, TypeError) as exc:
        raise ValueError(f"cannot read the expression {expr!r}: {exc}") from None
    missing = sorted(str(s) for s in e.free_symbols if str(s) not in context)
    if missing:
        raise ValueError(f"expression {expr!r}: no value for {', '.join(missing)}")
    return float(e.subs({names[n]: sp.Float(float(v), 17) for n, v in context.items()
                         if n in names}))


def matrix_of(m: Any, values: dict) -> list[list[Any]]:
    """A symbolic matrix (a sympy ``Matrix``, or one expression) evaluated entry by
    entry with the page's parameters ``values`` (``{symbol: P.name}``): a nested list
    whose entries that depend on a parameter are :class:`Value` (``-k/m1``: a diagram
    block shows it in its dialog, and a parameter study changes it with ``k``), the
    others plain floats. A symbol without a value is an error naming it."""
    mat = sp.Matrix(m) if not isinstance(m, sp.MatrixBase) else m
    syms = list(values)
    args = [values[s] for s in syms]
    out = []
    for i in range(mat.rows):
        row = []
        for j in range(mat.cols):
            e = sp.sympify(mat[i, j])
            missing = sorted(str(s) for s in e.free_symbols - set(syms))
            if missing:
                raise ValueError(f"matrix_of: entry ({i + 1}, {j + 1}) = {e} has no "
                                 f"value for {', '.join(missing)}; add it to values")
            row.append(sp.lambdify(syms, e, "math")(*args) if e.free_symbols
                       else float(e))
        out.append(row)
    return out


def _units_of(unit: Any) -> tuple[str, tuple[Unit, ...]]:
    """The display text and the parsed units of a parameter's unit (a string, or a list
    of strings, one per element of a vector)."""
    if isinstance(unit, (list, tuple)):
        if not unit:
            raise UnitError("an empty list of units")
        parsed = tuple(parse(x) for x in unit)
        return ", ".join(unit), parsed
    return unit, (parse(unit),)


@dataclass(frozen=True)
class Parameter:
    """One parameter: name (a Python identifier), symbol (LaTeX), value, unit, provenance, note."""

    name: str
    symbol: str
    value: Any
    unit: str
    provenance: str
    note: str = ""
    units: tuple = ()

    @property
    def parsed(self) -> Unit:
        """The parsed unit (:class:`ch6.units.Unit`); a vector of mixed units has one
        per element (``units``), and asking for a single one is an error."""
        if len(self.units) != 1:
            raise UnitError(f"parameter {self.name!r} has one unit per element "
                            f"({self.unit}); use .units")
        return self.units[0]

    def value_text(self) -> str:
        v = self.value
        if isinstance(v, float):
            if math.isfinite(v) and v == round(v) and abs(v) < 1e15:  # in full: 14675760
                return str(int(round(v)))
            return f"{v:.6g}"
        return str(v)


class Parameters:
    """An ordered set of named parameters; values are read as attributes (``P.J``).

    Examples
    --------
    >>> P = Parameters("6.1")
    >>> P.add("J", 2.0, "kg·m²", "assumed", symbol="J", note="½Jω0² = 400 J")
    >>> P.add("omega0", 20.0, "rad/s", "assumed", symbol=r"\\omega_0")
    >>> P.derive("E0", 0.5 * P.J * P.omega0**2, "J", symbol="E_0", note="½ J ω0²")
    >>> P.E0
    400.0
    """

    def __init__(self, problem: str) -> None:
        self.problem = problem
        self._p: dict[str, Parameter] = {}

    def add(self, name: str, value: Any, unit: str | Sequence[str], provenance: str, *,
            symbol: str | None = None, note: str = "") -> None:
        """Add a parameter. ``provenance`` is "stated", "derived" or "assumed".

        ``unit`` is parsed by :func:`ch6.units.parse` ("N·s/m"; "1" or "–" for a
        dimensionless value; an empty or unknown unit is an error); a vector of mixed
        units gives a list, one unit per element (["A", "V"]).
        """
        if provenance not in PROVENANCES:
            raise ValueError(f"provenance must be one of {PROVENANCES}, got {provenance!r}")
        if not name.isidentifier() or name.startswith("_"):
            raise ValueError(f"parameter name must be a public Python identifier, got {name!r}")
        if name in self._p:
            raise ValueError(f"parameter {name!r} is already defined")
        try:
            text, parsed = _units_of(unit)
        except UnitError as exc:
            raise UnitError(f"parameter {name!r} of problem {self.problem}: {exc}") from None
        if len(parsed) > 1 and np.size(value) != len(parsed):
            raise UnitError(f"parameter {name!r}: {len(parsed)} units for a value of "
                            f"{np.size(value)} elements")
        if isinstance(value, Value):
            value = float(value)
        self._p[name] = Parameter(name, symbol or name, value, text, provenance, note,
                                  parsed)
        if not hasattr(type(self), name):
            # read as a plain attribute (a right-hand side reads P.b at every call);
            # __getattr__ answers the names that a method of the class shadows
            self.__dict__[name] = self._value(name)

    def derive(self, name: str, value: Any, unit: str | Sequence[str], *, symbol: str | None = None,
               note: str = "") -> None:
        """Add a value computed from others (provenance "derived")."""
        self.add(name, value, unit, "derived", symbol=symbol, note=note)

    def _value(self, name: str) -> Any:
        v = self._p[name].value
        if isinstance(v, (float, np.floating)) and not isinstance(v, bool):
            return Value(v, name)
        return v

    def __getattr__(self, name: str) -> Any:
        p = self.__dict__.get("_p", {})
        if name in p:
            return self._value(name)
        raise AttributeError(f"no parameter {name!r} in problem {self.__dict__.get('problem')}")

    def __getitem__(self, name: str) -> Parameter:
        return self._p[name]

    def __iter__(self) -> Iterator[Parameter]:
        return iter(self._p.values())

    def values(self) -> dict[str, Any]:
        """``{name: value}`` for all parameters."""
        return {k: p.value for k, p in self._p.items()}

    def unit_of(self, value: Any) -> Unit:
        """The unit of a :class:`Value` (or of a MATLAB expression in parameter names),
        from the units of the parameters it is made of: ``P.unit_of(-P.b / P.J)`` is
        1/s. A plain number is dimensionless."""
        expr = value.expr if isinstance(value, Value) else value
        if not isinstance(expr, str):
            return parse("1")
        syms = {n: sp.Symbol(n) for n in self._p}
        try:
            e = sp.sympify(expr.replace("^", "**"), locals=syms)
        except (sp.SympifyError, SyntaxError, TypeError) as exc:
            raise UnitError(f"cannot read the expression {expr!r}: {exc}") from None
        units = {}
        for s in e.free_symbols:
            if s.name not in self._p:
                raise UnitError(f"expression {expr!r}: {s.name} is not a parameter of "
                                f"problem {self.problem}")
            units[s] = self._p[s.name].parsed
        return dimension_of(e, units, where=f"the expression {expr}")

    def context(self) -> dict[str, Any]:
        """``{name: value}`` of the real scalar parameters (a diagram's context)."""
        return {k: float(p.value) for k, p in self._p.items()
                if isinstance(p.value, numbers.Real) and not isinstance(p.value, bool)
                and math.isfinite(p.value)}

    def __str__(self) -> str:
        return text_table(["symbol", "value", "unit", "provenance", "note"],
                          [[p.name, p.value_text(), p.unit, p.provenance, p.note] for p in self])

    def __repr__(self) -> str:
        return str(self)

    def records(self) -> list[dict]:
        """The parameters as plain dicts (the value a float rounded to 12 significant
        digits when it is a real number, else its text), for the output metadata
        ``ch6.parameters`` that the book's checks of typed numbers read."""
        out = []
        for p in self:
            v = p.value
            is_real = isinstance(v, numbers.Real) and not isinstance(v, bool)
            value = float(f"{float(v):.12g}") if is_real and math.isfinite(v) else p.value_text()
            out.append({"name": p.name, "value": value, "unit": p.unit,
                        "provenance": p.provenance})
        return out

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> tuple[dict, dict]:
        data = {"text/plain": str(self), "text/html": self._repr_html_(),
                "text/latex": _latex_table(self)}
        return data, {METADATA_KEY: {"problem": self.problem, "parameters": self.records()}}

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{h}</th>" for h in ("Symbol", "Value", "Unit", "Provenance",
                                                 "Source / reasoning"))
        body = "".join(
            f'<tr><td>\\({p.symbol}\\)</td><td>{html.escape(p.value_text())}</td>'
            f'<td>{html.escape(p.unit)}</td>'
            f'<td class="ch6-{p.provenance}">{p.provenance}</td><td>{html.escape(p.note)}</td></tr>'
            for p in self)
        return (f'<table class="ch6-params mathjax_process"><thead><tr>{head}</tr></thead>'
                f'<tbody>{body}</tbody></table>')


def _latex_table(params: Parameters) -> str:
    """The parameter table as LaTeX (the book's PDF): symbols as math, the rest as text."""
    from .tables import latex_escape, latex_table

    rows = [[f"${p.symbol}$", latex_escape(p.value_text()), latex_escape(p.unit),
             p.provenance, latex_escape(p.note)] for p in params]
    return latex_table(["Symbol", "Value", "Unit", "Provenance", "Source / reasoning"], rows,
                       "lrlll")
