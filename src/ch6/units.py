"""Units as data: the book's unit strings parsed into ``sympy.physics.units``.

Every parameter of a page (:class:`ch6.params.Parameters`), every state of its model
(:meth:`ch6.symbolic.StateModel.check_units`) and every wire of its diagram
(:mod:`ch6.diagram.units`) carries a unit written as the tables print it: ``"N·s/m"``,
``"kg·m²"``, ``"°C·s/J"``, ``"A/(V·s)"``. :func:`parse` translates such a string, strictly,
into a sympy units expression: products with ``·`` (or ``*``), quotients with ``/``,
parentheses, powers as ``²``, ``³``, ``⁻¹`` or ``^n``, and only the unit names of
:data:`UNITS`. A dimensionless value says so: ``"1"`` or ``"–"`` (an empty string is an
error, as is an unknown name; the message lists the known ones).

Why sympy's units and not pint: the models are sympy expressions, and the check is
symbolic (each term of an equation, its symbols replaced by their units); sympy's
:class:`~sympy.physics.units.systems.si.SI` dimension system gives the dimensions and
scale factors of the same expressions, with no new dependency. pint works on numbers
(quantities in numpy arrays), which the book never needs: its numbers are plain floats
in SI units, and the check is on the equations, not on the arrays.

Conventions: the radian (and the revolution, ``samples``, ``%``) is dimensionless, as in
SI (a torque ``J·θ̈`` in N·m needs it). ``°C`` and ``K`` are temperature *differences*
(the models hold only differences and rates); the absolute scales are converted by
:func:`convert_temperature`, the only affine conversion the text needs.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Mapping

import sympy as sp
from sympy.physics import units as u
from sympy.physics.units.systems.si import SI, dimsys_SI

__all__ = ["UnitError", "Unit", "parse", "UNITS", "DIMENSIONLESS", "convert",
           "convert_temperature", "dimension_of", "unit_text"]


class UnitError(ValueError):
    """A unit string that cannot be parsed, or dimensions that do not agree."""


_rev = 2 * sp.pi * u.radian
_lbf = u.pound * u.acceleration_due_to_gravity

#: The unit names the translator knows, with their sympy units expression.
UNITS: dict[str, Any] = {
    "kg": u.kilogram, "g": u.gram, "t": 1000 * u.kilogram,
    "m": u.meter, "mm": u.millimeter, "cm": u.centimeter, "km": u.kilometer,
    "in": u.inch, "ft": u.foot, "mi": u.mile,
    "s": u.second, "ms": u.millisecond, "min": u.minute, "h": u.hour,
    "N": u.newton, "kN": 1000 * u.newton, "lbf": _lbf, "lb": u.pound,
    "J": u.joule, "kJ": 1000 * u.joule, "W": u.watt, "kW": 1000 * u.watt,
    "Pa": u.pascal, "kPa": 1000 * u.pascal, "MPa": 10**6 * u.pascal, "bar": u.bar,
    "psi": u.psi,
    "V": u.volt, "A": u.ampere, "Ω": u.ohm, "ohm": u.ohm, "H": u.henry,
    "mH": u.henry / 1000, "F": u.farad, "µF": u.farad / 10**6, "C": u.coulomb,
    "Wb": u.weber, "T": u.tesla, "Hz": u.hertz,
    "K": u.kelvin, "°C": u.kelvin,
    "rad": u.radian, "deg": u.degree, "°": u.degree, "rev": _rev,
    "rpm": _rev / u.minute, "mph": u.mile / u.hour, "L": u.liter,
    "%": sp.Rational(1, 100), "samples": sp.S.One,
}
_DIMENSIONLESS_WORDS = ("1", "–", "-")
#: The unit of a dimensionless value.
DIMENSIONLESS = "1"

_SUPER = {"²": "^2", "³": "^3", "⁻¹": "^-1", "⁻²": "^-2", "⁻³": "^-3", "½": "^(1/2)"}
_TOKEN = re.compile(r"\s*(?:(?P<num>\d+(?:\.\d+)?)|(?P<name>[A-Za-zΩµ°%][A-Za-zΩµ°]*)"
                    r"|(?P<op>[·*/^()\-]))")

# Named SI units tried, in order, when a dimension is written out (unit_text).
_NAMED = [("N·m", u.newton * u.meter), ("N", u.newton), ("J", u.joule), ("W", u.watt),
          ("Pa", u.pascal), ("V", u.volt), ("A", u.ampere), ("Ω", u.ohm),
          ("H", u.henry), ("F", u.farad), ("C", u.coulomb), ("Wb", u.weber)]
_BASE = [("kg", "mass"), ("m", "length"), ("s", "time"), ("A", "current"),
         ("K", "temperature"), ("mol", "amount_of_substance"), ("cd", "luminous_intensity")]


def _dims(expr: Any) -> dict[str, sp.Rational]:
    """The SI dimensions of a units expression as ``{"length": 1, "time": -2}``."""
    deps = dimsys_SI.get_dimensional_dependencies(SI.get_dimensional_expr(expr))
    return {str(k.name) if hasattr(k, "name") else str(k): sp.Rational(v)
            for k, v in deps.items() if v != 0}


def _scale(expr: Any) -> sp.Expr:
    """The factor of ``expr`` over the coherent SI unit of its dimension."""
    base = [u.kilogram, u.meter, u.second, u.ampere, u.kelvin, u.mole, u.candela]
    conv = u.convert_to(expr, base)
    return sp.nsimplify(conv.subs({q: 1 for q in base}))


@dataclass(frozen=True)
class Unit:
    """A parsed unit: its text, sympy units expression, SI dimensions and scale factor
    (1 for a coherent SI unit such as N·s/m; 0.44704 for mph)."""

    text: str
    expr: Any
    dims: tuple[tuple[str, sp.Rational], ...]
    scale: Any

    @classmethod
    def of(cls, text: str, expr: Any) -> "Unit":
        return cls(text, expr, tuple(sorted(_dims(expr).items())), _scale(expr))

    @classmethod
    def from_dims(cls, dims: Mapping[str, Any]) -> "Unit":
        """The coherent SI unit of the dimensions ``dims``."""
        d = tuple(sorted((k, sp.Rational(v)) for k, v in dims.items() if v != 0))
        return cls(unit_text(dict(d)), None, d, sp.S.One)

    @property
    def dimensionless(self) -> bool:
        return not self.dims

    def __mul__(self, other: "Unit") -> "Unit":
        d = dict(self.dims)
        for k, v in other.dims:
            d[k] = d.get(k, 0) + v
        return Unit.from_dims(d)

    def __truediv__(self, other: "Unit") -> "Unit":
        return self * other ** -1

    def __pow__(self, n: Any) -> "Unit":
        return Unit.from_dims({k: v * sp.Rational(n) for k, v in self.dims})

    def same_dimension(self, other: "Unit") -> bool:
        return self.dims == other.dims

    def __str__(self) -> str:
        return unit_text(dict(self.dims))


def unit_text(dims: Mapping[str, Any]) -> str:
    """Dimensions written as a coherent SI unit (``kg·m/s²``, ``N·m``, or ``1``)."""
    dims = {k: sp.Rational(v) for k, v in dims.items() if v != 0}
    if not dims:
        return DIMENSIONLESS
    for name, expr in _NAMED:
        if _dims(expr) == dims:
            return name
    sup = str.maketrans("0123456789-/", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻ᐟ")

    def part(sym: str, p: sp.Rational) -> str:
        return sym if p == 1 else sym + str(p).translate(sup)
    num = [part(s, dims[k]) for s, k in _BASE if dims.get(k, 0) > 0]
    den = [part(s, -dims[k]) for s, k in _BASE if dims.get(k, 0) < 0]
    top = "·".join(num) or "1"
    if not den:
        return top
    return f"{top}/{den[0]}" if len(den) == 1 else f"{top}/({'·'.join(den)})"


def parse(text: Any) -> Unit:
    """The :class:`Unit` of a unit string such as ``"N·m·s/rad"`` or ``"–"``.

    Raises :class:`UnitError` for an empty string (write ``"1"`` or ``"–"`` for a
    dimensionless value), an unknown unit name (the message lists the known ones), a
    list of units in one string (give a list, one unit per element), or bad syntax.
    """
    if isinstance(text, Unit):
        return text
    if not isinstance(text, str):
        raise UnitError(f"a unit must be a string such as 'N·s/m', got {text!r}")
    s = text.strip()
    if not s:
        raise UnitError("empty unit: write '1' (or '–') for a dimensionless value")
    if s in _DIMENSIONLESS_WORDS:
        return Unit.of(text, sp.S.One)
    if "," in s:
        raise UnitError(f"unit {text!r} holds several units: give one unit per element "
                        f"as a list (['A', 'V']) or split the parameter")
    return Unit.of(text, _Parser(text).parse())


class _Parser:
    """A strict recursive-descent parser of unit strings (products, quotients, powers)."""

    def __init__(self, text: str) -> None:
        s = text.strip()
        for k, v in _SUPER.items():
            s = s.replace(k, v)
        self.text, self.toks, pos = text, [], 0
        while pos < len(s):
            m = _TOKEN.match(s, pos)
            if not m or m.end() == pos:
                raise UnitError(f"unit {text!r}: cannot read {s[pos:]!r}")
            pos = m.end()
            kind = m.lastgroup
            self.toks.append((kind, m.group(kind)))
        self.i = 0

    def _peek(self) -> tuple[str, str] | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def _take(self) -> tuple[str, str]:
        tok = self._peek()
        if tok is None:
            raise UnitError(f"unit {self.text!r} ends too early")
        self.i += 1
        return tok

    def parse(self) -> Any:
        e = self._product()
        if self._peek() is not None:
            raise UnitError(f"unit {self.text!r}: unexpected {self._peek()[1]!r}")
        return e

    def _product(self) -> Any:
        e = self._power()
        while self._peek() in (("op", "·"), ("op", "*"), ("op", "/")):
            op = self._take()[1]
            rhs = self._power()
            e = e / rhs if op == "/" else e * rhs
        return e

    def _power(self) -> Any:
        e = self._atom()
        if self._peek() == ("op", "^"):
            self._take()
            sign = 1
            if self._peek() == ("op", "-"):
                self._take()
                sign = -1
            if self._peek() == ("op", "("):
                self._take()
                a = self._take()
                self._expect("/")
                b = self._take()
                self._expect(")")
                p = sp.Rational(int(a[1]), int(b[1]))
            else:
                kind, val = self._take()
                if kind != "num":
                    raise UnitError(f"unit {self.text!r}: exponent expected after ^")
                p = sp.Rational(val)
            e = e ** (sign * p)
        return e

    def _expect(self, op: str) -> None:
        if self._take() != ("op", op):
            raise UnitError(f"unit {self.text!r}: {op!r} expected")

    def _atom(self) -> Any:
        kind, val = self._take()
        if kind == "op" and val == "(":
            e = self._product()
            self._expect(")")
            return e
        if kind == "num":
            if val != "1":
                raise UnitError(f"unit {self.text!r}: a number other than 1 is not a unit")
            return sp.S.One
        if kind == "name":
            if val not in UNITS:
                raise UnitError(f"unknown unit {val!r} in {self.text!r}; known: "
                                f"{', '.join(UNITS)}")
            return UNITS[val]
        raise UnitError(f"unit {self.text!r}: unexpected {val!r}")


def convert(value: Any, from_unit: str, to_unit: str) -> float:
    """``value`` in ``from_unit`` expressed in ``to_unit`` (same dimension; a scale,
    by sympy's :func:`~sympy.physics.units.convert_to`): ``convert(60, "mph", "m/s")``
    is 26.8224."""
    a, b = parse(from_unit), parse(to_unit)
    if not a.same_dimension(b):
        raise UnitError(f"cannot convert {from_unit} ({a}) to {to_unit} ({b}): "
                        f"different dimensions")
    return float(value) * float(a.scale / b.scale)


#: Absolute zero on the Celsius and Fahrenheit scales (the scales' definitions).
_ZERO = {"K": (0, "K"), "°C": (sp.Rational(-27315, 100), "K"),
         "°F": (sp.Rational(-45967, 100), "°R")}
_DEG = {"K": u.kelvin, "°C": u.kelvin, "°F": sp.Rational(5, 9) * u.kelvin,
        "°R": sp.Rational(5, 9) * u.kelvin}


def convert_temperature(value: Any, from_scale: str, to_scale: str) -> float:
    """A temperature on one absolute scale ("K", "°C", "°F") on another: the size of
    a degree by sympy's units, the offset from each scale's absolute zero.
    ``convert_temperature(27.99, "°C", "°F")`` is 82.382."""
    for s in (from_scale, to_scale):
        if s not in _ZERO:
            raise UnitError(f"unknown temperature scale {s!r}; known: K, °C, °F")
    kelvin = (sp.nsimplify(value) - _ZERO[from_scale][0]) * _DEG[from_scale] / u.kelvin
    out = sp.nsimplify(kelvin) * u.kelvin / _DEG[to_scale] + _ZERO[to_scale][0]
    return float(out)


# -- dimensions of sympy expressions ----------------------------------------------------
_ONE = Unit.of("1", sp.S.One)
_PASS = (sp.Abs, sp.re, sp.im)                       # output has the input's unit
_NUMBER_OUT = (sp.sign, sp.Heaviside)                # any input, dimensionless output
_NEED_ONE = (sp.sin, sp.cos, sp.tan, sp.exp, sp.log, sp.tanh, sp.sinh, sp.cosh,
             sp.atan, sp.asin, sp.acos, sp.cot)


def dimension_of(expr: Any, units: Mapping[Any, Unit], where: str = "") -> Unit:
    """The unit (dimension, coherent SI) of a sympy expression whose symbols have the
    units ``units`` (``{symbol: Unit}``); a number is dimensionless.

    Raises :class:`UnitError` naming the sub-expression when a sum (or a Min/Max,
    Piecewise, relation) mixes dimensions, a function such as ``exp`` gets a
    dimensional argument, or a symbol has no unit.
    """
    e = sp.sympify(expr)
    ctx = f" in {where}" if where else ""
    if e.is_Number or e in (sp.pi, sp.E) or isinstance(e, sp.NumberSymbol):
        return _ONE
    if isinstance(e, (sp.Symbol, sp.Function)) and e in units:
        return units[e]
    if e.is_Symbol:
        raise UnitError(f"symbol {e} has no unit{ctx}; declare it")
    if isinstance(e, sp.Derivative):
        out = dimension_of(e.expr, units, where)
        for var, n in e.variable_count:
            out = out / dimension_of(var, units, where) ** n
        return out
    if e.is_Add or isinstance(e, (sp.Min, sp.Max)):
        parts = [dimension_of(a, units, where) for a in e.args]
        for a, p in zip(e.args, parts):
            if not p.same_dimension(parts[0]):
                raise UnitError(f"{e}{ctx}: {e.args[0]} has unit {parts[0]} but {a} has "
                                f"unit {p}")
        return Unit.from_dims(dict(parts[0].dims))
    if e.is_Mul:
        out = _ONE
        for a in e.args:
            out = out * dimension_of(a, units, where)
        return out
    if e.is_Pow:
        base, ex = e.args
        bu = dimension_of(base, units, where)
        if bu.dimensionless:
            _need_one(ex, units, where, e)
            return _ONE
        if not ex.is_Number:
            raise UnitError(f"{e}{ctx}: power {ex} of {base} (unit {bu}) is not a number")
        return bu ** ex
    if isinstance(e, sp.Piecewise):
        parts = []
        for val, cond in e.args:
            parts.append(dimension_of(val, units, where))
            if cond not in (sp.true, True):
                dimension_of(cond, units, where)
        for (val, _), p in zip(e.args, parts):
            if not p.same_dimension(parts[0]):
                raise UnitError(f"{e}{ctx}: branch {e.args[0][0]} has unit {parts[0]} "
                                f"but branch {val} has unit {p}")
        return Unit.from_dims(dict(parts[0].dims))
    if isinstance(e, sp.core.relational.Relational):
        a, b = (dimension_of(x, units, where) for x in e.args)
        if not a.same_dimension(b) and not (e.args[1] == 0 or e.args[0] == 0):
            raise UnitError(f"{e}{ctx}: compares unit {a} with unit {b}")
        return _ONE
    if isinstance(e, (sp.And, sp.Or, sp.Not)):
        for a in e.args:
            dimension_of(a, units, where)
        return _ONE
    if isinstance(e, _PASS):
        return dimension_of(e.args[0], units, where)
    if isinstance(e, _NUMBER_OUT):
        dimension_of(e.args[0], units, where)
        return _ONE
    if isinstance(e, sp.DiracDelta):
        return dimension_of(e.args[0], units, where) ** -1
    if isinstance(e, _NEED_ONE):
        _need_one(e.args[0], units, where, e)
        return _ONE
    raise UnitError(f"{e}{ctx}: no unit rule for {type(e).__name__}")


def _need_one(arg: Any, units: Mapping[Any, Unit], where: str, whole: Any) -> None:
    a = dimension_of(arg, units, where)
    if not a.dimensionless:
        raise UnitError(f"{whole}{' in ' + where if where else ''}: the argument {arg} "
                        f"has unit {a}, it must be dimensionless")
