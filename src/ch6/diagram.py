"""Simulink models as plain data: blocks, wires, a compiled right-hand side and a picture.

The worked solutions are built around Simulink diagrams whose figures are lost. A
:class:`Diagram` describes one of them: its blocks, with their Simulink names and dialog
parameters, and the wires between their ports. Nothing more. From that description

* :meth:`Diagram.compile` builds the right-hand side ``f(t, x)`` the diagram stands for:
  the Integrators (and the states of Transfer Fcn and State-Space blocks) are the state
  vector, every other block is evaluated in dependency order. A problem notebook asserts
  that this ``f`` equals its sympy model's at sample states, so the picture cannot drift
  from the model that runs;
* ``display(diagram)`` draws it (with schemdraw) and stores, beside the PNG, a plain-text
  listing of the blocks and wires (which nbval compares) and a machine-readable copy in
  the output metadata (key ``ch6.diagram``, collected by the book's Simulink index).

Example
-------
>>> d = Diagram("free decay")
>>> _ = d.add("gain", "Gain", gain=-0.25, at=(0, 0), flip=True)
>>> _ = d.add("int", "Integrator", initial_condition=20.0, state="omega", at=(1, 0))
>>> _ = d.connect("gain", "int", label=r"$\\dot\\omega$")
>>> _ = d.connect("int", "gain", label=r"$\\omega$")
>>> sim = d.compile()
>>> sim.state_names, sim.x0.tolist(), sim.rhs(0.0, [4.0]).tolist()
(['omega'], [20.0], [-1.0])

Blocks and their dialog parameters (``ch6.blocks`` names)
----------------------------------------------------------
Sources: ``Constant(value)``, ``Clock()``, ``Step(step_time, initial_value,
final_value)``, ``Pulse Generator(amplitude, period, pulse_width, phase_delay)``,
``Sine Wave(amplitude, frequency, phase, bias)``, ``Ramp(slope, start_time,
initial_output)``.

Math: ``Gain(gain)`` (a scalar, or a matrix for a vector signal), ``Sum(signs="++")``
(one ``+``/``-`` per input; ``|`` is ignored, as in Simulink), ``Product(inputs="**")``
(``*`` multiplies, ``/`` divides), ``Fcn(expression)`` (Simulink syntax in ``u``, or
``u(1)``, ``u(2)`` when fed by a Mux; ``^`` is a power; sin cos tan exp log sqrt abs sign
tanh atan), ``Math Function(function, exponent)``, ``Saturation(upper_limit,
lower_limit)``, ``Dead Zone(start, end)``, ``Sign()``, ``Abs()``, ``Coulomb & Viscous
Friction(offset, gain)``.

Continuous: ``Integrator(initial_condition=0, state=None)`` (``state`` names its state;
a vector initial condition makes a vector integrator), ``Transfer Fcn(numerator,
denominator)``, ``State-Space(A, B, C, D, initial_conditions)``, ``Derivative()``.
Simulink's Derivative block differentiates numerically (its output is 0 at the first
step); here it is exact, and therefore only accepts an input built from sources, Gain and
Sum (a known function of time), which is how the solutions use it.

Routing: ``Manual Switch(position=1)`` (passes input 1 or 2), ``Mux(inputs=2)``,
``Demux(outputs=2)``, ``Subsystem(diagram)`` (a :class:`Diagram` holding ``Inport(port)``
and ``Outport(port)`` blocks), ``Inport(port)``, ``Outport(port)``.
Sinks: ``Scope(inputs=1)``, ``To Workspace(variable_name)``.

Every block also takes the layout hints ``at=(col, row)`` (grid position; row 0 is the main
path, rows below hold the feedback paths) and ``flip=True`` (input on the right, output on
the left, as Simulink draws a block on a feedback path). Wires are ``connect(src, dst,
label)`` with ``"block"`` meaning port 1 and ``"block:k"`` port ``k`` (1-based; an output
port for ``src``, an input port for ``dst``).

Errors
------
:class:`DiagramError` (a ``ValueError``) names the problem: an unknown block type, a
missing, unknown or invalid parameter, a duplicate name, a port that does not exist, an
input port with no wire or with two, an algebraic loop (the blocks on it are listed), a
Derivative of a signal that depends on the state.
"""

from __future__ import annotations

import base64
import io
import json
import math
import os
import re
import textwrap
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from . import blocks as B
from .lti import StateSpace

__all__ = ["Diagram", "CompiledDiagram", "DiagramError", "BLOCK_TYPES", "METADATA_KEY"]

#: The output-metadata key under which ``display(diagram)`` stores the description.
METADATA_KEY = "ch6.diagram"


class DiagramError(ValueError):
    """A diagram that cannot be compiled or drawn, with the reason."""


_REQ = object()  # marks a required parameter


@dataclass(frozen=True)
class _Spec:
    params: dict                      # name -> default (or _REQ)
    n_in: Callable[[dict], int]
    n_out: Callable[[dict], int]
    feedthrough: bool = True          # output depends on the input at the same instant
    twin: str = ""                    # the ch6 / Python function it maps to


def _const(n: int) -> Callable[[dict], int]:
    return lambda p: n


_SOURCE = dict(n_in=_const(0), n_out=_const(1))
_SISO = dict(n_in=_const(1), n_out=_const(1))

BLOCK_TYPES: dict[str, _Spec] = {
    "Constant": _Spec({"value": _REQ}, **_SOURCE, twin="a constant"),
    "Clock": _Spec({}, **_SOURCE, twin="ch6.blocks.clock"),
    "Step": _Spec({"step_time": 1.0, "initial_value": 0.0, "final_value": 1.0}, **_SOURCE,
                  twin="ch6.blocks.step"),
    "Pulse Generator": _Spec({"amplitude": 1.0, "period": 1.0, "pulse_width": 50.0, "phase_delay": 0.0},
                             **_SOURCE, twin="ch6.blocks.pulse_generator"),
    "Sine Wave": _Spec({"amplitude": 1.0, "frequency": 1.0, "phase": 0.0, "bias": 0.0}, **_SOURCE,
                       twin="ch6.blocks.sine_wave"),
    "Ramp": _Spec({"slope": 1.0, "start_time": 0.0, "initial_output": 0.0}, **_SOURCE,
                  twin="ch6.blocks.ramp"),
    "Gain": _Spec({"gain": _REQ}, **_SISO, twin="multiplication (K*u, or K @ u)"),
    "Sum": _Spec({"signs": "++"}, n_in=lambda p: len(p["signs"].replace("|", "")), n_out=_const(1),
                 twin="addition"),
    "Product": _Spec({"inputs": "**"}, n_in=lambda p: len(p["inputs"]), n_out=_const(1),
                     twin="multiplication / division"),
    "Fcn": _Spec({"expression": _REQ}, **_SISO, twin="a Python function of u"),
    "Math Function": _Spec({"function": "square", "exponent": None}, **_SISO,
                           twin="ch6.blocks.math_function"),
    "Saturation": _Spec({"upper_limit": 0.5, "lower_limit": -0.5}, **_SISO, twin="ch6.blocks.saturation"),
    "Dead Zone": _Spec({"start": -0.5, "end": 0.5}, **_SISO, twin="ch6.blocks.dead_zone"),
    "Sign": _Spec({}, **_SISO, twin="ch6.blocks.sign"),
    "Abs": _Spec({}, **_SISO, twin="ch6.blocks.abs_block"),
    "Coulomb & Viscous Friction": _Spec({"offset": 1.0, "gain": 1.0}, **_SISO,
                                        twin="ch6.blocks.coulomb_viscous_friction"),
    "Integrator": _Spec({"initial_condition": 0.0, "state": None}, **_SISO, feedthrough=False,
                        twin="a state of f(t, x) (its initial value in x0)"),
    "Transfer Fcn": _Spec({"numerator": _REQ, "denominator": _REQ}, **_SISO,
                          twin="ch6.lti.StateSpace.from_tf(num, den).rhs(u)"),
    "State-Space": _Spec({"A": _REQ, "B": _REQ, "C": _REQ, "D": _REQ, "initial_conditions": None}, **_SISO,
                         twin="ch6.lti.StateSpace(A, B, C, D).rhs(u)"),
    "Derivative": _Spec({}, **_SISO, twin="the analytic derivative of the input"),
    "Manual Switch": _Spec({"position": 1}, n_in=_const(2), n_out=_const(1), twin="an if in f(t, x)"),
    "Mux": _Spec({"inputs": 2}, n_in=lambda p: int(p["inputs"]), n_out=_const(1), twin="np.array([...])"),
    "Demux": _Spec({"outputs": 2}, n_in=_const(1), n_out=lambda p: int(p["outputs"]), twin="indexing"),
    "Scope": _Spec({"inputs": 1}, n_in=lambda p: int(p["inputs"]), n_out=_const(0),
                   twin="ch6.plotting.scope"),
    "To Workspace": _Spec({"variable_name": "simout"}, n_in=_const(1), n_out=_const(0),
                          twin="the arrays of the solve_ivp solution"),
    "Subsystem": _Spec({"diagram": _REQ}, n_in=lambda p: p["diagram"]._n_ports("Inport"),
                       n_out=lambda p: p["diagram"]._n_ports("Outport"), twin="a Python function"),
    "Inport": _Spec({"port": 1}, n_in=_const(0), n_out=_const(1), twin="a function argument"),
    "Outport": _Spec({"port": 1}, n_in=_const(1), n_out=_const(0), twin="a return value"),
}

_FCN_FUNCS = {"sin": np.sin, "cos": np.cos, "tan": np.tan, "exp": np.exp, "log": np.log, "sqrt": np.sqrt,
              "abs": np.abs, "sign": np.sign, "tanh": np.tanh, "atan": np.arctan, "pi": np.pi}


@dataclass
class _Block:
    name: str
    type: str
    params: dict
    at: tuple[float, float] | None = None
    flip: bool = False
    fcn: Callable | None = field(default=None, repr=False)

    @property
    def spec(self) -> _Spec:
        return BLOCK_TYPES[self.type]

    @property
    def n_in(self) -> int:
        return self.spec.n_in(self.params)

    @property
    def n_out(self) -> int:
        return self.spec.n_out(self.params)


@dataclass(frozen=True)
class _Wire:
    src: str
    src_port: int
    dst: str
    dst_port: int
    label: str | None = None


def _compile_fcn(name: str, expression: str) -> Callable:
    """Simulink Fcn syntax -> a numpy function of u (scalar, or a vector for u(k))."""
    if not isinstance(expression, str) or not expression.strip():
        raise DiagramError(f"Fcn block {name!r}: expression must be a non-empty string in u, "
                           f"e.g. '97.3*u^3 + 4.2*u'")
    py = re.sub(r"\bu\s*\(\s*(\d+)\s*\)", lambda m: f"u[{int(m.group(1)) - 1}]", expression)
    py = py.replace("^", "**")
    names = set(re.findall(r"[A-Za-z_]\w*", py)) - {"u"} - set(_FCN_FUNCS)
    if names:
        raise DiagramError(f"Fcn block {name!r}: unknown name(s) {sorted(names)} in {expression!r}; "
                           f"use u (or u(1), u(2), ...), numbers and {sorted(_FCN_FUNCS)}")
    try:
        code = compile(py, f"<Fcn {name}>", "eval")
    except SyntaxError as exc:
        raise DiagramError(f"Fcn block {name!r}: cannot parse {expression!r} ({exc.msg})") from None
    env = {"__builtins__": {}, **_FCN_FUNCS}

    def fcn(u: Any) -> Any:
        return eval(code, env, {"u": u})

    return fcn


def _validate(b: _Block) -> None:
    """Check a block's parameters by the rules of the ch6 function it maps to."""
    p, t = b.params, b.type
    try:
        if t == "Saturation":
            B.saturation(0.0, p["upper_limit"], p["lower_limit"])
        elif t == "Dead Zone":
            B.dead_zone(0.0, p["start"], p["end"])
        elif t == "Pulse Generator":
            B.pulse_generator(0.0, p["amplitude"], p["period"], p["pulse_width"], p["phase_delay"])
        elif t == "Step":
            B.step(0.0, p["step_time"], p["initial_value"], p["final_value"])
        elif t == "Math Function":
            B.math_function(1.0, p["function"], p["exponent"])
        elif t == "Coulomb & Viscous Friction":
            B.coulomb_viscous_friction(0.0, p["offset"], p["gain"])
    except ValueError as exc:
        raise DiagramError(f"{t} block {b.name!r}: {exc}") from None
    if t == "Sum" and (not isinstance(p["signs"], str) or set(p["signs"]) - set("+-|")
                       or not p["signs"].replace("|", "")):
        raise DiagramError(f"Sum block {b.name!r}: signs must be a string of '+' and '-' (one per input), "
                           f"got {p['signs']!r}")
    if t == "Product" and (not isinstance(p["inputs"], str) or set(p["inputs"]) - set("*/") or not p["inputs"]):
        raise DiagramError(f"Product block {b.name!r}: inputs must be a string of '*' and '/', "
                           f"got {p['inputs']!r}")
    if t == "Manual Switch" and p["position"] not in (1, 2):
        raise DiagramError(f"Manual Switch {b.name!r}: position must be 1 or 2, got {p['position']!r}")
    if t in ("Mux", "Scope") and not (isinstance(p["inputs"], int) and p["inputs"] >= 1):
        raise DiagramError(f"{t} block {b.name!r}: inputs must be a whole number >= 1, got {p['inputs']!r}")
    if t == "Demux" and not (isinstance(p["outputs"], int) and p["outputs"] >= 1):
        raise DiagramError(f"Demux block {b.name!r}: outputs must be a whole number >= 1, got {p['outputs']!r}")
    if t == "Subsystem" and not isinstance(p["diagram"], Diagram):
        raise DiagramError(f"Subsystem {b.name!r}: diagram must be a ch6.diagram.Diagram")
    if t in ("Inport", "Outport") and not (isinstance(p["port"], int) and p["port"] >= 1):
        raise DiagramError(f"{t} {b.name!r}: port must be a whole number >= 1, got {p['port']!r}")
    if t == "Gain":
        g = np.asarray(p["gain"], dtype=float)
        if g.ndim > 2 or not np.all(np.isfinite(g)):
            raise DiagramError(f"Gain block {b.name!r}: gain must be a finite scalar or matrix")
    if t == "Integrator":
        ic = np.asarray(p["initial_condition"], dtype=float)
        if ic.ndim > 1 or not np.all(np.isfinite(ic)):
            raise DiagramError(f"Integrator {b.name!r}: initial_condition must be a finite scalar or vector")
    if t == "Transfer Fcn":
        try:
            StateSpace.from_tf(p["numerator"], p["denominator"])
        except (ValueError, TypeError) as exc:
            raise DiagramError(f"Transfer Fcn {b.name!r}: {exc}") from None
    if t == "State-Space":
        try:
            StateSpace(p["A"], p["B"], p["C"], p["D"])
        except (ValueError, TypeError) as exc:
            raise DiagramError(f"State-Space {b.name!r}: {exc}") from None


def _parse_end(end: str, what: str) -> tuple[str, int]:
    if not isinstance(end, str) or not end:
        raise DiagramError(f"wire {what} must be 'block' or 'block:port', got {end!r}")
    name, _, port = end.rpartition(":") if ":" in end else (end, "", "1")
    if not port.isdigit() or int(port) < 1:
        raise DiagramError(f"wire {what} {end!r}: the port must be a whole number >= 1")
    return name, int(port)


class Diagram:
    """A Simulink model (or subsystem): named blocks and the wires between their ports.

    Parameters
    ----------
    title : str
        What the model is (shown in the text listing, not in the picture).
    """

    def __init__(self, title: str = "") -> None:
        self.title = title
        self._blocks: dict[str, _Block] = {}
        self._wires: list[_Wire] = []

    # -- building ----------------------------------------------------------------------
    def add(self, name: str, block_type: str, *, at: tuple[float, float] | None = None, flip: bool = False,
            **params: Any) -> "Diagram":
        """Add a block ``name`` of the Simulink type ``block_type`` with its dialog parameters."""
        if block_type not in BLOCK_TYPES:
            raise DiagramError(f"unknown block type {block_type!r}; known: {', '.join(sorted(BLOCK_TYPES))}")
        if not isinstance(name, str) or not name or ":" in name or "/" in name:
            raise DiagramError(f"block name must be a non-empty string without ':' or '/', got {name!r}")
        if name in self._blocks:
            raise DiagramError(f"a block named {name!r} is already in the diagram")
        spec = BLOCK_TYPES[block_type]
        unknown = set(params) - set(spec.params)
        if unknown:
            raise DiagramError(f"{block_type} block {name!r}: unknown parameter(s) {sorted(unknown)}; "
                               f"its parameters are {sorted(spec.params) or 'none'}")
        full = {}
        for key, default in spec.params.items():
            if key in params:
                full[key] = params[key]
            elif default is _REQ:
                raise DiagramError(f"{block_type} block {name!r}: parameter {key!r} is required")
            else:
                full[key] = default
        b = _Block(name, block_type, full, tuple(at) if at is not None else None, bool(flip))
        _validate(b)
        if block_type == "Fcn":
            b.fcn = _compile_fcn(name, full["expression"])
        self._blocks[name] = b
        return self

    def connect(self, src: str, dst: str, label: str | None = None) -> "Diagram":
        """Wire output port ``src`` (``"block"`` or ``"block:k"``) to input port ``dst``."""
        s, sp_ = _parse_end(src, "source")
        d, dp = _parse_end(dst, "destination")
        for name in (s, d):
            if name not in self._blocks:
                raise DiagramError(f"wire {src} -> {dst}: no block named {name!r}")
        if sp_ > self._blocks[s].n_out:
            raise DiagramError(f"wire {src} -> {dst}: {self._blocks[s].type} {s!r} has "
                               f"{self._blocks[s].n_out} output port(s)")
        if dp > self._blocks[d].n_in:
            raise DiagramError(f"wire {src} -> {dst}: {self._blocks[d].type} {d!r} has "
                               f"{self._blocks[d].n_in} input port(s)")
        self._wires.append(_Wire(s, sp_, d, dp, label))
        return self

    def _n_ports(self, kind: str) -> int:
        ports = sorted(b.params["port"] for b in self._blocks.values() if b.type == kind)
        if ports != list(range(1, len(ports) + 1)):
            raise DiagramError(f"subsystem {self.title!r}: {kind} ports must be numbered 1..n, got {ports}")
        return len(ports)

    @property
    def block_types(self) -> set[str]:
        """The Simulink block types used, subsystems included."""
        out = set()
        for b in self._blocks.values():
            out.add(b.type)
            if b.type == "Subsystem":
                out |= b.params["diagram"].block_types
        return out

    # -- compiling ---------------------------------------------------------------------
    def compile(self, states: Sequence[str] | None = None) -> "CompiledDiagram":
        """The right-hand side this diagram stands for (see :class:`CompiledDiagram`).

        ``states`` orders the state vector by state name (a permutation of all of them);
        by default the states come in the order the blocks were added.
        """
        flat, wires = self._flatten("")
        return CompiledDiagram(flat, wires, states)

    def _flatten(self, prefix: str) -> tuple[dict[str, _Block], list[_Wire]]:
        flat: dict[str, _Block] = {}
        wires: list[_Wire] = []
        sub_in: dict[tuple[str, int], str] = {}
        sub_out: dict[tuple[str, int], str] = {}
        for b in self._blocks.values():
            if b.type == "Subsystem":
                inner = b.params["diagram"]
                f2, w2 = inner._flatten(prefix + b.name + "/")
                flat.update(f2)
                wires.extend(w2)
                for ib in inner._blocks.values():
                    if ib.type == "Inport":
                        sub_in[(b.name, ib.params["port"])] = prefix + b.name + "/" + ib.name
                    elif ib.type == "Outport":
                        sub_out[(b.name, ib.params["port"])] = prefix + b.name + "/" + ib.name
            else:
                flat[prefix + b.name] = b
        for w in self._wires:
            src, sport = (sub_out[(w.src, w.src_port)], 1) if (w.src, w.src_port) in sub_out \
                else (prefix + w.src, w.src_port)
            dst, dport = (sub_in[(w.dst, w.dst_port)], 1) if (w.dst, w.dst_port) in sub_in \
                else (prefix + w.dst, w.dst_port)
            wires.append(_Wire(src, sport, dst, dport, w.label))
        return flat, wires

    # -- describing --------------------------------------------------------------------
    def describe(self) -> dict:
        """A JSON-ready description: title, blocks (name, type, params), wires, subsystems."""
        out = {"title": self.title, "blocks": [], "wires": [], "subsystems": {}}
        for b in self._blocks.values():
            params = {k: _jsonable(v) for k, v in b.params.items() if k != "diagram"}
            out["blocks"].append({"name": b.name, "type": b.type, "params": params})
            if b.type == "Subsystem":
                out["subsystems"][b.name] = b.params["diagram"].describe()
        for w in self._wires:
            out["wires"].append({"from": f"{w.src}:{w.src_port}", "to": f"{w.dst}:{w.dst_port}",
                                 "label": w.label})
        return out

    def __str__(self) -> str:
        """The text listing: blocks with their parameters, then the wires (88 columns)."""
        return "\n".join(self._listing(""))

    def _listing(self, indent: str) -> list[str]:
        lines = [f"{indent}{self.title or 'Diagram'}: {len(self._blocks)} blocks, {len(self._wires)} wires"]
        for b in self._blocks.values():
            params = ", ".join(f"{k}={_fmt(v)}" for k, v in b.params.items()
                               if k != "diagram" and v is not None)
            lines.extend(textwrap.wrap(f"{b.name} [{b.type}] {params}".rstrip(), 88,
                                       initial_indent=indent + "  ",
                                       subsequent_indent=indent + "      ",
                                       break_long_words=True, break_on_hyphens=False))
            if b.type == "Subsystem":
                lines.extend(b.params["diagram"]._listing(indent + "    "))
        for w in self._wires:
            lab = f"  ({_plain(w.label)})" if w.label else ""
            lines.append(f"{indent}  {w.src}:{w.src_port} -> {w.dst}:{w.dst_port}{lab}")
        return lines

    def __repr__(self) -> str:
        return str(self)

    def draw(self, *, max_width: float = 7.5):
        """Draw the diagram with schemdraw; returns the matplotlib Figure (at most
        ``max_width`` inches wide)."""
        from ._drawing import draw_diagram
        return draw_diagram(self, max_width=max_width)

    def png(self, dpi: int = 110) -> bytes:
        """The picture as PNG bytes (white background)."""
        import matplotlib.pyplot as plt
        # schemdraw places every element itself: no constrained layout (the book's style has it)
        with plt.rc_context({"figure.constrained_layout.use": False}):
            fig = self.draw()
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=dpi, facecolor="white", bbox_inches="tight",
                        pad_inches=0.1, metadata={"Software": None})
        plt.close(fig)
        return buf.getvalue()

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> tuple[dict, dict]:
        data = {"image/png": base64.b64encode(self.png()).decode("ascii"), "text/plain": str(self)}
        return data, {METADATA_KEY: self.describe()}


def _jsonable(v: Any) -> Any:
    """A parameter value for JSON: lists for arrays, and "inf"/"-inf"/"nan" as strings
    (JSON has no infinite numbers; a Saturation's open limit is ``inf``)."""
    if isinstance(v, np.ndarray):
        return [_jsonable(x) for x in v.tolist()]
    if isinstance(v, (np.floating, np.integer)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


def _fmt(v: Any) -> str:
    if isinstance(v, str):
        return repr(v)
    a = np.asarray(v, dtype=float) if not isinstance(v, bool) else None
    if a is None:
        return str(v)
    if a.ndim == 0:
        return f"{float(a):.6g}"
    if a.ndim == 1:
        return "[" + " ".join(f"{x:.6g}" for x in a) + "]"
    return "[" + "; ".join(" ".join(f"{x:.6g}" for x in row) for row in a) + "]"


def _plain(label: str) -> str:
    """A wire label without TeX markup, for the text listing."""
    s = label.replace("$", "")
    s = re.sub(r"\\(mathrm|text|mathit)\{([^}]*)\}", r"\2", s)
    s = re.sub(r"\\dot\{?\\?(\w+)\}?", r"\1_dot", s)
    s = re.sub(r"\\ddot\{?\\?(\w+)\}?", r"\1_ddot", s)
    return s.replace("\\", "").replace("{", "").replace("}", "")


class CompiledDiagram:
    """A diagram compiled to ``f(t, x)``: the Integrators' (and linear blocks') states.

    Attributes
    ----------
    state_names : list of str
        The name of each state (an Integrator's ``state`` or its block name; a Transfer Fcn
        or State-Space block's states are ``name[0]``, ``name[1]``, ...).
    x0 : ndarray
        The initial state from the blocks' initial conditions.
    order : list of str
        The blocks in the order they are evaluated.
    """

    def __init__(self, flat: dict[str, _Block], wires: list[_Wire], states: Sequence[str] | None) -> None:
        self._blocks = flat
        feeds: dict[tuple[str, int], tuple[str, int]] = {}
        for w in wires:
            key = (w.dst, w.dst_port)
            if key in feeds:
                raise DiagramError(f"input port {w.dst}:{w.dst_port} has two wires (from "
                                   f"{feeds[key][0]}:{feeds[key][1]} and {w.src}:{w.src_port})")
            feeds[key] = (w.src, w.src_port)
        def n_in(b: _Block) -> int:      # Inport/Outport pass a subsystem's signal through
            return 1 if b.type in ("Inport", "Outport") else b.n_in
        for name, b in flat.items():
            for k in range(1, n_in(b) + 1):
                if (name, k) not in feeds:
                    where = (" (an Inport of the top-level diagram is fed by nothing)"
                             if b.type == "Inport" else "")
                    raise DiagramError(f"input port {k} of {b.type} block {name!r} is not connected{where}")
        self._inputs = {n: [feeds[(n, k)] for k in range(1, n_in(b) + 1)] for n, b in flat.items()}

        # States: Integrators, Transfer Fcn and State-Space blocks.
        self._ss: dict[str, StateSpace] = {}
        slots: list[tuple[str, str, float]] = []   # (block, state name, initial value)
        for name, b in flat.items():
            if b.type == "Integrator":
                ic = np.atleast_1d(np.asarray(b.params["initial_condition"], dtype=float))
                base = b.params["state"] or name
                names = [base] if ic.size == 1 else [f"{base}[{i}]" for i in range(ic.size)]
                slots += [(name, nm, v) for nm, v in zip(names, ic)]
            elif b.type in ("Transfer Fcn", "State-Space"):
                p = b.params
                ss = (StateSpace.from_tf(p["numerator"], p["denominator"]) if b.type == "Transfer Fcn"
                      else StateSpace(p["A"], p["B"], p["C"], p["D"]))
                self._ss[name] = ss
                ic = np.zeros(ss.n_states) if p.get("initial_conditions") is None \
                    else np.asarray(p["initial_conditions"], dtype=float).ravel()
                if ic.size != ss.n_states:
                    raise DiagramError(f"{b.type} {name!r}: {ic.size} initial conditions for "
                                       f"{ss.n_states} states")
                slots += [(name, f"{name}[{i}]", v) for i, v in enumerate(ic)]
        all_names = [s[1] for s in slots]
        if len(set(all_names)) != len(all_names):
            raise DiagramError(f"two states share a name: {all_names}")
        if states is not None:
            if sorted(states) != sorted(all_names):
                raise DiagramError(f"states= must list every state once: the diagram has {all_names}, "
                                   f"got {list(states)}")
            pos = {nm: i for i, nm in enumerate(states)}
        else:
            pos = {nm: i for i, nm in enumerate(all_names)}
        self.state_names = [None] * len(all_names)
        self.x0 = np.zeros(len(all_names))
        self._index: dict[str, list[int]] = {}
        for blk, nm, v in slots:
            i = pos[nm]
            self.state_names[i] = nm
            self.x0[i] = v
            self._index.setdefault(blk, []).append(i)

        # Evaluation order: a block waits for the blocks feeding it directly.
        def direct(name: str) -> bool:
            b = flat[name]
            if b.type in ("Transfer Fcn", "State-Space"):
                return bool(np.any(self._ss[name].D != 0))
            return b.spec.feedthrough
        self._direct = {n for n in flat if direct(n)}
        deps = {n: ({src for src, _ in self._inputs[n]} if n in self._direct else set()) for n in flat}
        order, done = [], set()
        pending = dict(deps)
        while pending:
            ready = [n for n, d in pending.items() if d <= done]
            if not ready:
                loop = sorted(pending)
                raise DiagramError("algebraic loop: these blocks feed each other with no Integrator (or "
                                   f"other state) between them: {', '.join(loop)}")
            for n in ready:
                order.append(n)
                done.add(n)
                del pending[n]
        self.order = order
        for n in order:
            if flat[n].type == "Derivative":
                self._check_time_only(*self._inputs[n][0], path=n)

    def _check_time_only(self, name: str, port: int, path: str) -> None:
        b = self._blocks[name]
        if b.type in ("Constant", "Clock", "Step", "Pulse Generator", "Sine Wave", "Ramp"):
            return
        if b.type in ("Gain", "Sum", "Inport", "Outport"):
            for src, sp_ in self._inputs[name]:
                self._check_time_only(src, sp_, path)
            return
        raise DiagramError(f"Derivative block {path!r}: its input depends on {b.type} {name!r}. Here the "
                           f"Derivative is exact and accepts only a known function of time (sources, Gain, "
                           f"Sum); differentiate the model instead")

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    def _evaluate(self, t: Any, x: np.ndarray) -> dict[tuple[str, int], Any]:
        sig: dict[tuple[str, int], Any] = {}
        for n in self.order:
            b = self._blocks[n]
            u = [sig[s] for s in self._inputs[n]] if n in self._direct else []
            for k, y in enumerate(self._output(b, n, t, x, u), start=1):
                sig[(n, k)] = y
        return sig

    def _output(self, b: _Block, n: str, t: Any, x: np.ndarray, u: list) -> list:
        p, typ = b.params, b.type
        if typ == "Integrator":
            idx = self._index[n]
            return [x[idx[0]] if len(idx) == 1 else x[idx]]
        if typ in ("Transfer Fcn", "State-Space"):
            ss = self._ss[n]
            z = x[self._index[n]]
            y = ss.C @ z + (ss.D @ np.atleast_1d(u[0]) if u else 0.0)
            return [y[0] if y.size == 1 else y]
        if typ == "Constant":
            return [p["value"]]
        if typ == "Clock":
            return [B.clock(t)]
        if typ == "Step":
            return [B.step(t, p["step_time"], p["initial_value"], p["final_value"])]
        if typ == "Pulse Generator":
            return [B.pulse_generator(t, p["amplitude"], p["period"], p["pulse_width"], p["phase_delay"])]
        if typ == "Sine Wave":
            return [B.sine_wave(t, p["amplitude"], p["frequency"], p["phase"], p["bias"])]
        if typ == "Ramp":
            return [B.ramp(t, p["slope"], p["start_time"], p["initial_output"])]
        if typ == "Gain":
            g = p["gain"]
            return [np.asarray(g) @ np.asarray(u[0]) if np.ndim(g) == 2 else g * u[0]]
        if typ == "Sum":
            total = 0.0
            for s, v in zip(p["signs"].replace("|", ""), u):
                total = total + v if s == "+" else total - v
            return [total]
        if typ == "Product":
            total = 1.0
            for s, v in zip(p["inputs"], u):
                total = total * v if s == "*" else total / v
            return [total]
        if typ == "Fcn":
            return [b.fcn(u[0])]
        if typ == "Math Function":
            return [B.math_function(u[0], p["function"], p["exponent"])]
        if typ == "Saturation":
            return [B.saturation(u[0], p["upper_limit"], p["lower_limit"])]
        if typ == "Dead Zone":
            return [B.dead_zone(u[0], p["start"], p["end"])]
        if typ == "Sign":
            return [B.sign(u[0])]
        if typ == "Abs":
            return [B.abs_block(u[0])]
        if typ == "Coulomb & Viscous Friction":
            return [B.coulomb_viscous_friction(u[0], p["offset"], p["gain"])]
        if typ == "Derivative":
            return [self._derivative(*self._inputs[n][0], t)]
        if typ == "Manual Switch":
            return [u[p["position"] - 1]]
        if typ == "Mux":
            return [np.concatenate([np.atleast_1d(np.asarray(v, dtype=float)) for v in u])]
        if typ == "Demux":
            v = np.atleast_1d(np.asarray(u[0], dtype=float))
            parts = np.array_split(v, p["outputs"])
            return [q[0] if q.size == 1 else q for q in parts]
        if typ in ("Inport", "Outport"):
            return [u[0]]
        if typ in ("Scope", "To Workspace"):
            return []
        raise DiagramError(f"no semantics for block type {typ!r}")  # pragma: no cover

    def _derivative(self, name: str, port: int, t: Any) -> Any:
        b = self._blocks[name]
        p = b.params
        if b.type == "Sine Wave":
            return p["amplitude"] * p["frequency"] * np.cos(p["frequency"] * t + p["phase"])
        if b.type in ("Constant", "Step", "Pulse Generator"):
            return 0.0
        if b.type == "Clock":
            return 1.0
        if b.type == "Ramp":
            return p["slope"] * float(B.step(t, p["start_time"], 0.0, 1.0))
        if b.type == "Gain":
            return p["gain"] * self._derivative(*self._inputs[name][0], t)
        if b.type == "Sum":
            d = 0.0
            for s, src in zip(p["signs"].replace("|", ""), self._inputs[name]):
                d = d + self._derivative(*src, t) if s == "+" else d - self._derivative(*src, t)
            return d
        if b.type in ("Inport", "Outport"):
            return self._derivative(*self._inputs[name][0], t)
        raise DiagramError(f"cannot differentiate {b.type} {name!r}")  # pragma: no cover

    def rhs(self, t: Any, x: Any) -> np.ndarray:
        """``dx/dt`` at time ``t`` and state ``x`` (use with ``solve_ivp``)."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_states,):
            raise DiagramError(f"state has shape {x.shape}; this diagram has {self.n_states} states "
                               f"{self.state_names}")
        sig = self._evaluate(t, x)
        dx = np.zeros(self.n_states)
        for n, idx in self._index.items():
            b = self._blocks[n]
            u = sig[self._inputs[n][0]]
            if b.type == "Integrator":
                dx[idx] = u
            else:
                ss = self._ss[n]
                dx[idx] = ss.A @ x[idx] + ss.B @ np.atleast_1d(np.asarray(u, dtype=float))
        return dx

    __call__ = rhs

    def signal(self, block: str, t: Any, y: Any, port: int = 1) -> np.ndarray:
        """Output ``port`` of ``block`` along a run: times ``t`` (N,), states ``y`` (n, N).

        For a sink (Scope, To Workspace), the signal feeding its input ``port``.
        Subsystem blocks are named ``"subsystem/block"``.
        """
        if block not in self._blocks:
            raise DiagramError(f"no block {block!r}; blocks: {', '.join(sorted(self._blocks))}")
        key = self._inputs[block][port - 1] if self._blocks[block].n_out == 0 else (block, port)
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        ys = np.asarray(y, dtype=float).reshape(self.n_states, ts.size)
        vals = [self._evaluate(float(tk), ys[:, k])[key] for k, tk in enumerate(ts)]
        return np.array(vals, dtype=float).T

    def max_difference(self, f: Callable[[float, np.ndarray], Any],
                       samples: Iterable[tuple[float, Any]]) -> float:
        """Largest ``|rhs(t, x) - f(t, x)| / (1 + |f(t, x)|)`` over ``samples`` of ``(t, x)``.

        Raises :class:`DiagramError` when ``f`` returns a different number of derivatives.
        With the environment variable ``CH6_DIAGRAM_LOG`` set to a file name, each result
        is also appended to that file (one JSON line), so a test run can report the
        largest difference over all notebooks.
        """
        worst = 0.0
        count = 0
        for t, x in samples:
            a = self.rhs(t, x)
            b = np.asarray(f(t, np.asarray(x, dtype=float)), dtype=float).ravel()
            if b.shape != a.shape:
                raise DiagramError(f"the model returns {b.size} derivatives, the diagram {a.size}")
            worst = max(worst, float(np.max(np.abs(a - b) / (1.0 + np.abs(b)))))
            count += 1
        if count == 0:
            raise DiagramError("max_difference needs at least one (t, x) sample")
        log = os.environ.get("CH6_DIAGRAM_LOG")     # maintainers: collect the differences of a run
        if log:
            with open(log, "a", encoding="utf-8") as fh:
                fh.write(json.dumps({"states": self.state_names, "samples": count, "max": worst}) + "\n")
        return worst
