"""Units on the wires: every signal of a compiled diagram gets a unit, as Simulink's unit
propagation gives one.

The units come from the blocks' parameters (a parameter of a page is a
:class:`ch6.params.Value` whose expression in the page's parameters has a unit,
:meth:`ch6.params.Parameters.unit_of`) and from declarations (``{block or state:
unit}``, the unit of the block's output), and travel along the wires:

* a Gain multiplies by the unit of its gain (a plain number is dimensionless), a
  Transfer Fcn by the unit of its ratio (from its coefficients), an Integrator by
  seconds and a Derivative divides by them;
* a Sum (and a Manual Switch, Saturation's limits, Dead Zone's) needs one unit on all
  its inputs: unlike units are a :class:`~ch6.diagram.DiagramError` naming the block
  and the units;
* a Product (Divide) multiplies (divides) its inputs' units, Math Function's square,
  sqrt, reciprocal and pow take their powers, exp and log need a dimensionless input;
* a Fcn (its numbers hide units), a State-Space block and a matrix Gain declare their
  output's unit (a Fcn without one gets the unit of its expression with dimensionless
  numbers); a source's unit is its parameter's (a Step's final value, a Sine Wave's
  amplitude), or is declared; Clock is in seconds;
* an Integrator's output is its state: the unit of its initial condition when that is a
  parameter, or declared, or the unit of its input times seconds;
* a Mux makes a vector of units, a Demux splits it, subsystem ports pass them through.

Nothing here knows a problem; the page declares what its parameters do not say.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
import sympy as sp

from ..units import Unit, UnitError, dimension_of, parse
from .base import DiagramError, Wire
from .blocktypes import Block

__all__ = ["propagate", "WireUnits", "METADATA_KEY"]

#: The output-metadata key of a displayed :class:`WireUnits`.
METADATA_KEY = "ch6.wire_units"

Port = tuple[str, int]
Sig = Any                       # a Unit, or a tuple of Units (a vector signal)
_ONE = parse("1")
_SECOND = parse("s")


def _text(s: Sig) -> str:
    if isinstance(s, tuple):
        return "[" + ", ".join(_text(x) for x in s) + "]"
    return str(s)


def _same(a: Sig, b: Sig) -> bool:
    if isinstance(a, tuple) or isinstance(b, tuple):
        if not (isinstance(a, tuple) and isinstance(b, tuple)) or len(a) != len(b):
            return False
        return all(_same(x, y) for x, y in zip(a, b))
    return a.same_dimension(b)


def _map(f: Callable, *sigs: Sig) -> Sig:
    """``f`` elementwise over vector signals (a scalar broadcast)."""
    n = max((len(s) for s in sigs if isinstance(s, tuple)), default=None)
    if n is None:
        return f(*sigs)
    return tuple(f(*(s[i] if isinstance(s, tuple) else s for s in sigs)) for i in range(n))


@dataclass
class WireUnits:
    """The unit of every wire of a diagram (``{(src, port, dst, port): unit}``), shown as
    one line; the units by wire are in the output metadata (``ch6.wire_units``)."""

    wires: dict
    declared: int

    def unit(self, src: str, port: int = 1) -> str:
        """The unit of output ``port`` of block ``src`` (a subsystem block as
        ``"sub/block"``)."""
        for (s, sp_, _, _), u in self.wires.items():
            if (s, sp_) == (src, port):
                return _text(u)
        raise DiagramError(f"no wire leaves {src}:{port}")

    def __str__(self) -> str:
        n, k = len(self.wires), self.declared
        return (f"{n} wire{'' if n == 1 else 's'}, {k} unit{'' if k == 1 else 's'} "
                f"declared: units consistent")

    __repr__ = __str__

    def records(self) -> list[dict]:
        return [{"from": f"{s}:{a}", "to": f"{d}:{b}", "unit": _text(u)}
                for (s, a, d, b), u in self.wires.items()]

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None):
        return {"text/plain": str(self)}, {METADATA_KEY: {"wires": self.records()}}


class _Propagation:
    def __init__(self, flat: dict[str, Block], inputs: dict[str, list[Port]],
                 value_unit: Callable[[Any], Unit | None],
                 declared: Mapping[str, Any], time: Unit = _SECOND) -> None:
        self.flat, self.inputs, self.value_unit = flat, inputs, value_unit
        self.time = time
        self.declared: dict[str, Sig] = {}
        states = {(b.params.get("state") or n): n for n, b in flat.items()
                  if b.type == "Integrator"}
        for key, unit in declared.items():
            name = key if key in flat else states.get(key)
            if name is None:            # a block inside a subsystem, by its own name
                inner = [n for n in flat if n.endswith("/" + key)]
                name = inner[0] if len(inner) == 1 else None
            if name is None:
                raise DiagramError(f"units: {key!r} is neither a block nor a state of the "
                                   f"diagram")
            try:
                self.declared[name] = (tuple(parse(x) for x in unit)
                                       if isinstance(unit, (list, tuple)) else parse(unit))
            except UnitError as exc:
                raise DiagramError(f"units: block {name!r}: {exc}") from None

    def param(self, b: Block, key: str) -> Unit | None:
        """The unit of parameter ``key`` of ``b`` (None: a plain number)."""
        try:
            return self.value_unit(b.params.get(key))
        except UnitError as exc:
            raise DiagramError(f"units: {b.type} block {b.name!r}, parameter {key}: "
                               f"{exc}") from None

    def fail(self, b: Block, what: str) -> None:
        raise DiagramError(f"units: {b.type} block {b.name!r}: {what}")

    def equal(self, b: Block, sigs: list[Sig], what: str = "inputs") -> Sig:
        for k, s in enumerate(sigs[1:], start=2):
            if not _same(s, sigs[0]):
                listed = ", ".join(f"{i} {_text(x)}" for i, x in enumerate(sigs, 1))
                self.fail(b, f"its {what} have unlike units ({listed}); a sum needs one "
                             f"unit on all of them")
        return sigs[0]

    # The rule of each block: (output units or None where not known yet, opaque).
    # ``opaque``: the rule cannot see the units (plain numbers), so a declaration wins.
    def rule(self, name: str, b: Block, ins: list[Sig | None]) -> tuple[list, bool]:
        t, p = b.type, b.params
        known = all(x is not None for x in ins)
        if t == "Clock":
            return [self.time], False
        if t in ("Constant", "Step", "Pulse Generator", "Sine Wave"):
            keys = {"Constant": ["value"], "Step": ["final_value", "initial_value"],
                    "Pulse Generator": ["amplitude"],
                    "Sine Wave": ["amplitude", "bias"]}[t]
            units = [u for u in (self.param(b, k) for k in keys) if u is not None]
            if not units:
                return [_ONE], True
            return [self.equal(b, units, "parameters")], False
        if t == "Ramp":
            units = [u for u in (self.param(b, "slope"), self.param(b, "initial_output"))
                     if u is not None]
            if self.param(b, "slope") is not None:
                units[0] = units[0] * self.time
            if not units:
                return [_ONE], True
            return [self.equal(b, units, "parameters")], False
        if t in ("Inport", "Outport"):
            return [ins[0] if ins else None], False
        if t == "Integrator":
            ic = self.param(b, "initial_condition")
            if ic is not None:
                return [ic], False
            return [None if ins[0] is None else _map(lambda x: x * self.time, ins[0])], True
        if t == "Derivative":
            return [None if ins[0] is None else _map(lambda x: x / self.time, ins[0])], False
        if t in ("State-Space",):
            return [None], True
        if t in ("Sum", "Manual Switch") and not known:
            part = [x for x in ins if x is not None]     # one unit on all inputs: the
            return [self.equal(b, part) if part else None], False   # known ones give it
        if not known:
            return [None] * b.n_out, False
        if t == "Gain":
            if np.ndim(p["gain"]) > 0:
                return [None], True
            g = self.param(b, "gain")
            return [_map(lambda x: x * (g or _ONE), ins[0])], g is None
        if t == "Sum":
            return [self.equal(b, ins)], False
        if t == "Product":
            ops = [c for c in p["inputs"] if c in "*/"] if isinstance(p["inputs"], str) \
                else ["*"] * int(p["inputs"])
            out = _ONE
            for op, x in zip(ops, ins):
                out = _map(lambda a, y, op=op: a / y if op == "/" else a * y, out, x)
            return [out], False
        if t == "Manual Switch":
            return [self.equal(b, ins)], False
        if t in ("Saturation", "Dead Zone"):
            lims = [u for k in (("upper_limit", "lower_limit") if t == "Saturation"
                                else ("start", "end")) if (u := self.param(b, k))]
            self.equal(b, [ins[0], *lims], "input and limits")
            return [ins[0]], False
        if t == "Abs":
            return [ins[0]], False
        if t == "Sign":
            return [_map(lambda x: _ONE, ins[0])], False
        if t == "Coulomb & Viscous Friction":
            off, g = self.param(b, "offset"), self.param(b, "gain")
            out = [u for u in (off, None if g is None else ins[0] * g) if u is not None]
            if not out:
                return [ins[0]], True
            return [self.equal(b, out, "offset and gain·input")], False
        if t == "Math Function":
            return [self.math(name, b, ins[0])], True
        if t == "Fcn":
            return [self.fcn(name, b, ins[0])], True
        if t == "Transfer Fcn":
            ratio, opaque = self.tf_ratio(b)
            return [_map(lambda x: x * ratio, ins[0])], opaque
        if t == "Mux":
            flat: list = []
            for x in ins:
                flat.extend(x if isinstance(x, tuple) else [x])
            return [tuple(flat)], False
        if t == "Demux":
            x = ins[0]
            n = b.n_out
            if not isinstance(x, tuple) or len(x) != n:
                return [x] * n if not isinstance(x, tuple) else [None] * n, True
            return list(x), False
        if b.n_out == 0:
            return [], False
        raise DiagramError(f"units: no unit rule for the {t} block {name!r}")

    def math(self, name: str, b: Block, x: Sig) -> Sig | None:
        f = b.params["function"]
        if f == "square":
            return _map(lambda a: a ** 2, x)
        if f == "sqrt":
            return _map(lambda a: a ** sp.Rational(1, 2), x)
        if f == "reciprocal":
            return _map(lambda a: a ** -1, x)
        if f == "pow":
            return _map(lambda a: a ** sp.nsimplify(b.params["exponent"]), x)
        if name in self.declared:
            return None
        ok = all(a.dimensionless for a in (x if isinstance(x, tuple) else (x,)))
        if not ok:
            self.fail(b, f"{f} of a signal in {_text(x)}: its input must be "
                         f"dimensionless (or declare the output's unit)")
        return x

    def fcn(self, name: str, b: Block, x: Sig) -> Sig | None:
        if name in self.declared:
            return None
        expr = b.params["expression"]
        xs = x if isinstance(x, tuple) else (x,)
        syms = sp.symbols(f"u1:{len(xs) + 1}")
        py = expr.replace("^", "**")
        import re
        py = re.sub(r"\bu\s*\(\s*(\d+)\s*\)", lambda m: f"u{m.group(1)}", py)
        py = re.sub(r"\bu\b(?!\d)", "u1", py)
        try:
            e = sp.sympify(py, locals={f"u{i + 1}": s for i, s in enumerate(syms)}
                           | {"abs": sp.Abs, "sign": sp.sign})
            return dimension_of(e, dict(zip(syms, xs)), where=f"Fcn {expr!r}")
        except (UnitError, sp.SympifyError, TypeError) as exc:
            self.fail(b, f"{exc}; declare the unit of its output")

    def tf_ratio(self, b: Block) -> tuple[Unit, bool]:
        num, den = (np.atleast_1d(np.asarray(b.params[k], dtype=object)).tolist()
                    for k in ("numerator", "denominator"))
        units = []
        for coeffs, sign in ((num, 1), (den, -1)):
            n = len(coeffs) - 1
            for i, c in enumerate(coeffs):
                if isinstance(c, (int, float)) and float(c) == 0.0:
                    continue
                cu = self.value_unit(c)
                if cu is None:
                    continue
                units.append((cu * self.time ** -(n - i), sign))      # c s^(n-i)
        if not units:
            return _ONE, True                      # plain numbers: declare the output
        nums = [u for u, s in units if s == 1]
        dens = [u for u, s in units if s == -1]
        for group, what in ((nums, "numerator"), (dens, "denominator")):
            if group:
                self.equal(b, group, f"{what} terms")
        top = nums[0] if nums else _ONE
        bottom = dens[0] if dens else _ONE
        return top / bottom, False

    def run(self, wires: list[Wire]) -> dict[Port, Sig]:
        known: dict[Port, Sig] = {}
        changed = True
        while changed:
            changed = False
            for name, b in self.flat.items():
                ins = [known.get(port) for port in self.inputs[name]]
                outs, opaque = self.rule(name, b, ins)
                if name in self.declared and b.n_out:
                    d = self.declared[name]
                    if outs and outs[0] is not None and not opaque and not _same(outs[0], d):
                        self.fail(b, f"declared {_text(d)}, but its parameters and inputs "
                                     f"give {_text(outs[0])}")
                    outs = [d] * max(1, b.n_out) if b.n_out == 1 else outs
                for k, o in enumerate(outs, start=1):
                    if o is None:
                        continue
                    old = known.get((name, k))
                    if old is None:
                        known[(name, k)] = o
                        changed = True
                    elif not _same(old, o):
                        self.fail(b, f"output {k} is {_text(old)} and {_text(o)}")
                if b.type == "Integrator" and ins[0] is not None and (name, 1) in known:
                    want = _map(lambda a: a / self.time, known[(name, 1)])
                    if not _same(ins[0], want):
                        state = b.params.get("state") or name
                        self.fail(b, f"its input is in {_text(ins[0])}, but its state "
                                     f"{state} is in {_text(known[(name, 1)])}, so the "
                                     f"input must be {_text(want)}")
        missing = [w for w in wires if (w.src, w.src_port) not in known]
        if missing:
            names = sorted({w.src for w in missing})
            raise DiagramError(f"units: no unit reaches the outputs of {', '.join(names)}; "
                               f"declare them (units={{block or state: unit}})")
        return known


def propagate(flat: dict[str, Block], inputs: dict[str, list[Port]], wires: list[Wire],
              value_unit: Callable[[Any], Unit | None],
              declared: Mapping[str, Any] | None = None, time: Any = "s") -> WireUnits:
    """The unit of every wire (see the module's text). ``inputs`` maps each block to the
    ports feeding it (:class:`~ch6.diagram.CompiledDiagram`'s), ``value_unit(v)`` gives
    the unit of a parameter value (None for a plain number), ``declared`` the declared
    output units by block or state name, ``time`` the unit of time (seconds; "1" for a
    dimensionless system). Raises :class:`~ch6.diagram.DiagramError`."""
    prop = _Propagation(flat, inputs, value_unit, declared or {}, parse(time))
    known = prop.run(wires)
    return WireUnits({(w.src, w.src_port, w.dst, w.dst_port): known[(w.src, w.src_port)]
                      for w in wires}, len(prop.declared))
