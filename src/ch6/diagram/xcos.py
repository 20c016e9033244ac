"""Xcos export: a :class:`~ch6.diagram.Diagram` written as a Scilab Xcos model (``.zcos``).

Each Simulink block type maps to its Xcos palette block (:data:`XCOS_BLOCKS`, one small
function per type below: the interface function, its dialog expressions ``exprs`` and
the model fields the interface function would compute from them). The canvas keeps the
book's layout (:meth:`Diagram.layout`, 40 pixels per drawing unit); a block the book
draws flipped (a left-pointing triangle) is Xcos's *mirrored* block (style
``mirror=true``: inputs on its right side, outputs on its left; Xcos's ``flip`` is
up-down). Every Scope input (and every Outport of a subsystem exported on its own)
also goes to a To Workspace block (``TOWS_c``) named after its signal by one rule
(:func:`variable_name`: the wire's label in ASCII, ``\\dot z_1`` -> ``z1_dot``, else
the signal's source), sampled by its own ``SampleCLK`` at the step ``h``, so that a
script can read a run::

    importXcosDiagram("p6_01.zcos"); scicos_simulate(scs_m, list(), "nw");
    theta.time, theta.values

On the canvas, links carry their wire's label, blocks their name and what the book
writes under them (an Integrator's initial condition) as their Xcos identifier, a
superblock's ports the names of its Inports and Outports, and each Scope is named
after its inputs' variables (the title of its plot window; a text block beside it
says which plot is which). Xcos's scopes label their axes "t" and "y" themselves and
have no legend parameter: each Scope input port is labelled with its signals and
units (``x (m); v (m/s)``), and the script :data:`SCOPES_SCRIPT` (``ch6_scopes.sce``,
shipped with the models), executed once, makes Xcos label every Scope window from
them after each run (a time axis not in seconds is a comment line of the context).
A subsystem shown on its own has free Inports, and Scilab 6.1 never returns from
simulating that: :func:`runnable` gives the diagram to ship instead, its Inports as
Constants at the values the full model feeds them at t = 0.

Setup: final time ``t_end`` and Xcos's fixed-step solver "Runge-Kutta 4(5)" (solver 6;
the step is the "maximum step size" ``h``): the classical fourth-order Runge-Kutta
method, Simulink's ode4 (``tests/diagram/test_xcos.py`` finds Scilab's runs equal to
ODE4's to round-off). Xcos's other fixed-step solvers are Dormand-Prince 4(5) and
implicit ones. Zero-crossing detection is off in every block that offers it
(Saturation, Sign, Abs, Fcn, ...), as fixed-step Simulink has none: a switch takes
effect inside a step, as it does under ODE4. Xcos still stops the integrator at events
(a Step's step time, a Pulse Generator's edges, the samples of To Workspace).

Only the standard library (zipfile, XML escaping), numpy and ``ch6`` are used: no
Scilab is needed to export. Xcos re-evaluates every block from its ``exprs`` when a
simulation starts (``do_eval``), so what runs is what the block dialogs show. The
``.zcos`` is a zip of ``mimetype``, ``content.xml`` (the diagram, values written
inline), an empty ``dictionary/dictionary.ser`` (Scilab 6.1's reader loops forever
without that entry; inline values need no dictionary) and ``META-INF/manifest.xml``.
"""

from __future__ import annotations

import io
import math
import re
import zipfile
from dataclasses import dataclass, field
from typing import Any, Callable
from xml.sax.saxutils import quoteattr

import numpy as np

from ..lti import StateSpace
from .base import DiagramError
from .blocktypes import Block

#: Pixels per drawing unit of :mod:`ch6.diagram.layout` on the Xcos canvas.
SCALE = 40.0
#: Xcos solver numbers (``scs_m.props.tol(6)``): 6 is "Runge-Kutta 4(5)", fixed step.
SOLVER_RK4 = 6
MIME = "application/x-scilab-xcos"


class XcosError(DiagramError):
    """A diagram that cannot be written as an Xcos model (the reason says which block)."""


# -- the Xcos side of one block ---------------------------------------------------------
@dataclass
class XBlock:
    """One Xcos block: interface function, simulation function, dialog and model."""

    iface: str
    sim: str
    simtype: int = 4                   # 0 DEFAULT, 2 TYPE_2, 4 C_OR_FORTRAN
    blocktype: str = "c"
    dep_ut: tuple[bool, bool] = (True, False)
    exprs: list[str] = field(default_factory=list)
    rpar: list[float] = field(default_factory=list)
    ipar: list[int] = field(default_factory=list)
    state: list[float] = field(default_factory=list)
    dstate: list[float] = field(default_factory=list)
    ins: list[tuple[int, int]] = field(default_factory=list)    # (rows, cols), -1 inherit
    outs: list[tuple[int, int]] = field(default_factory=list)
    evtin: int = 0
    evtout: int = 0
    firing: list[float] = field(default_factory=list)
    nzcross: int = 0
    nmode: int = 0
    tag: str = "BasicBlock"
    child: "XDiagram | None" = None    # a superblock's contents
    # geometry (pixels, y down) and orientation
    x: float = 0.0
    y: float = 0.0
    w: float = 40.0
    h: float = 40.0
    flip: bool = False                 # mirrored: inputs on the right, outputs on the left
    label: str = ""                    # the identifier Xcos shows under the block
    in_labels: list[str] = field(default_factory=list)     # a superblock's port names
    out_labels: list[str] = field(default_factory=list)


@dataclass
class XLink:
    src: tuple[int, int]               # (block index, output port), 1-based port
    dst: tuple[int, int]               # (block index, input port)
    points: list[tuple[float, float]] = field(default_factory=list)
    event: bool = False
    label: str = ""                    # the wire's name, shown on the link


@dataclass
class XDiagram:
    blocks: list[XBlock] = field(default_factory=list)
    links: list[XLink] = field(default_factory=list)
    title: str = ""


_SIMTYPE = {0: "DEFAULT", 1: "TYPE_1", 2: "TYPE_2", 3: "TYPE_3", 4: "C_OR_FORTRAN",
            5: "SCILAB"}


def num(v: Any) -> str:
    """A number as Scilab reads it in a dialog (``%inf`` for an infinite limit)."""
    v = _float(v)
    if math.isinf(v):
        return "%inf" if v > 0 else "-%inf"
    if v == int(v) and abs(v) < 1e15:
        return str(int(v))
    return repr(v)


def _float(v: Any) -> float:
    if isinstance(v, str):
        return float(v)          # "inf", "-inf" from a stored description
    return float(v)


def mat(a: Any) -> str:
    """A matrix as a Scilab literal: ``[1 2;3 4]``."""
    a = np.atleast_2d(np.asarray([[_float(x) for x in row] for row in np.atleast_2d(
        np.asarray(a, dtype=object))], dtype=float))
    return "[" + ";".join(" ".join(num(x) for x in row) for row in a) + "]"


def mat_expr(a: Any) -> str:
    """A matrix whose entries may be :class:`ch6.params.Value` as a Scilab matrix
    expression of the context: ``[0, 1; -k/m1, -b/m1]`` (a plain entry as its number;
    commas, as ``[a -b]`` would be two entries)."""
    rows = np.atleast_2d(np.asarray(a, dtype=object))
    return "[" + "; ".join(", ".join(getattr(x, "expr", None) or num(x) for x in row)
                           for row in rows) + "]"


def poly(coeffs: Any) -> str:
    """Coefficients in descending powers of s as a Scilab polynomial in ``s``."""
    c = [float(x) for x in np.atleast_1d(coeffs)]
    n = len(c) - 1
    terms = []
    for k, ck in enumerate(c):
        p = n - k
        if ck == 0:
            continue
        mono = "" if p == 0 else ("s" if p == 1 else f"s^{p}")
        coef = num(ck)
        if mono and coef == "1":
            term = mono
        elif mono and coef == "-1":
            term = "-" + mono
        else:
            term = coef + ("*" + mono if mono else "")
        terms.append(term)
    return "+".join(terms).replace("+-", "-") or "0"


# -- one mapping per Simulink block type -------------------------------------------------
def _signs(s: str, plus: str, minus: str) -> list[int]:
    return [1 if c == plus else -1 for c in s.replace("|", "") if c in (plus, minus)]


def _vec_str(v: list[int]) -> str:
    return "[" + ";".join(str(x) for x in v) + "]"


def _inh(n: int) -> list[tuple[int, int]]:
    return [(-1, -2)] * n


def x_constant(b: Block, ctx) -> XBlock:
    v = np.asarray(b.params["value"], dtype=float)
    if v.ndim > 1:
        raise XcosError(f"Constant {b.name!r}: only a scalar or a vector is exported")
    ex = num(v) if v.ndim == 0 else mat(v.reshape(-1, 1))
    return XBlock("CONST_m", "cstblk4", blocktype="d", dep_ut=(False, False),
                  exprs=[ex], rpar=v.ravel().tolist(), outs=[(v.size, 1)])


def x_clock(b: Block, ctx) -> XBlock:
    return XBlock("TIME_f", "timblk", simtype=0, dep_ut=(False, True), outs=[(1, 1)])


def x_step(b: Block, ctx) -> XBlock:
    p = b.params
    T, v0, v1 = (_float(p[k]) for k in ("step_time", "initial_value", "final_value"))
    step = XBlock("STEP", "step_func", dep_ut=(False, False),
                  exprs=[num(T), num(v0), num(v1)],
                  rpar=[v1, v1] if T == 0 else [v0, v1], outs=[(1, 1)],
                  evtin=1, evtout=1, firing=[T], x=0, y=0)
    out = XBlock("OUT_f", "output", simtype=0, dep_ut=(False, False), exprs=["1"],
                 ipar=[1], ins=[(-1, -2)], tag="ExplicitOutBlock", x=80, y=10, w=20,
                 h=20)
    child = XDiagram([step, out], [XLink((0, 1), (1, 1)),
                                   XLink((0, 1), (0, 1), event=True)])
    return XBlock("STEP_FUNCTION", "csuper", simtype=0, dep_ut=(False, False),
                  outs=[(1, 1)], child=child)


def x_pulse(b: Block, ctx) -> XBlock:
    """PULSE_SC (a masked superblock): two SampleCLKs at the period, offset by the
    pulse width, make a SELECT_m pass the amplitude or 0."""
    p = b.params
    A, F, W, D = (_float(p[k]) for k in ("amplitude", "period", "pulse_width",
                                          "phase_delay"))
    c_on = XBlock("CONST_m", "cstblk4", blocktype="d", dep_ut=(False, False),
                  exprs=["A"], rpar=[A], outs=[(1, 1)], x=0, y=0)
    c_off = XBlock("CONST_m", "cstblk4", blocktype="d", dep_ut=(False, False),
                   exprs=["0"], rpar=[0.0], outs=[(1, 1)], x=0, y=80)
    sel = XBlock("SELECT_m", "selector_m", exprs=["1", "2", "1"], dstate=[1.0],
                 ins=[(-1, -2), (-1, -2)], outs=[(-1, -2)], evtin=2, x=100, y=40)
    on = XBlock("SampleCLK", "sampleclk", simtype=0, blocktype="d",
                dep_ut=(False, False), exprs=["F", "D"], rpar=[F, D], evtout=1,
                firing=[-1], x=60, y=-80)
    off = XBlock("SampleCLK", "sampleclk", simtype=0, blocktype="d",
                 dep_ut=(False, False), exprs=["F", "D + W*F/100"],
                 rpar=[F, D + W * F / 100], evtout=1, firing=[-1], x=140, y=-80)
    out = XBlock("OUT_f", "output", simtype=0, dep_ut=(False, False), exprs=["1"],
                 ipar=[1], ins=[(-1, -2)], tag="ExplicitOutBlock", x=200, y=50, w=20,
                 h=20)
    child = XDiagram([c_on, c_off, sel, on, off, out],
                     [XLink((0, 1), (2, 1)), XLink((1, 1), (2, 2)),
                      XLink((3, 1), (2, 1), event=True), XLink((4, 1), (2, 2), event=True),
                      XLink((2, 1), (5, 1))])
    child.context = [f"A = {num(A)}", f"F = {num(F)}", f"W = {num(W)}", f"D = {num(D)}"]
    return XBlock("PULSE_SC", "csuper", simtype=0, blocktype="h", dep_ut=(False, False),
                  exprs=[num(D), num(W), num(F), num(A)], ipar=[1], outs=[(-1, -2)],
                  child=child)


def x_sine(b: Block, ctx) -> XBlock:
    p = b.params
    vals = [_float(p[k]) for k in ("amplitude", "frequency", "phase")]
    sine = XBlock("GENSIN_f", "gensin", simtype=0, dep_ut=(False, True),
                  exprs=[num(v) for v in vals], rpar=vals, outs=[(1, 1)])
    bias = _float(p["bias"])
    if bias == 0:
        return sine
    # GENSIN_f has no bias: a superblock adds it
    sine.x, sine.y = 0, 0
    const = XBlock("CONST_m", "cstblk4", blocktype="d", dep_ut=(False, False),
                   exprs=[num(bias)], rpar=[bias], outs=[(1, 1)], x=0, y=80,
                   label="bias")
    add = XBlock("SUMMATION", "summation", exprs=["[1;1]"], ipar=[1, 1],
                 ins=_inh(2), outs=[(-1, -2)], x=100, y=40)
    out = XBlock("OUT_f", "output", simtype=0, dep_ut=(False, False), exprs=["1"],
                 ipar=[1], ins=[(-1, -2)], tag="ExplicitOutBlock", x=180, y=50, w=20,
                 h=20)
    child = XDiagram([sine, const, add, out], [XLink((0, 1), (2, 1)),
                     XLink((1, 1), (2, 2)), XLink((2, 1), (3, 1))],
                     title="Sine Wave with bias")
    return XBlock("SUPER_f", "super", simtype=0, blocktype="h", dep_ut=(False, False),
                  outs=[(1, 1)], child=child, tag="SuperBlock")


def x_ramp(b: Block, ctx) -> XBlock:
    p = b.params
    vals = [_float(p[k]) for k in ("slope", "start_time", "initial_output")]
    return XBlock("RAMP", "ramp", dep_ut=(False, True), exprs=[num(v) for v in vals],
                  rpar=vals, outs=[(1, 1)], nzcross=1, nmode=1)


def x_gain(b: Block, ctx) -> XBlock:
    g = np.asarray(b.params["gain"], dtype=float)
    ex = num(g) if g.ndim == 0 else mat(g)
    ins, outs = [(-1, -2)], [(-1, -2)]
    if g.ndim == 2:
        ins, outs = [(g.shape[1], 1)], [(g.shape[0], 1)]
    return XBlock("GAINBLK", "gainblk", exprs=[ex], rpar=g.ravel(order="F").tolist(),
                  ins=ins, outs=outs)


def x_sum(b: Block, ctx) -> XBlock:
    s = _signs(b.params["signs"], "+", "-")
    return XBlock("SUMMATION", "summation", exprs=[_vec_str(s)], ipar=s,
                  ins=_inh(len(s)), outs=[(-1, -2)])


def x_product(b: Block, ctx) -> XBlock:
    s = _signs(b.params["inputs"], "*", "/")
    return XBlock("PRODUCT", "product", exprs=[_vec_str(s)], ipar=s,
                  ins=[(-1, 1)] * len(s), outs=[(-1, 1)])


def fcn_expression(name: str, expression: str) -> str:
    """Simulink Fcn syntax in ``u`` -> an Xcos EXPRESSION in ``u1``."""
    if re.search(r"\bu\s*\(", expression):
        raise XcosError(f"Fcn {name!r}: u(k) (a Fcn fed by a Mux) is not exported; "
                        f"EXPRESSION takes one scalar per input")
    return _no_sqrt(re.sub(r"\bu\b", "u1", expression))


def _no_sqrt(expr: str) -> str:
    """``sqrt(x)`` -> ``(x)^0.5``: EXPRESSION's compiler (Scilab 6.1) has no sqrt."""
    while (m := re.search(r"\bsqrt\s*\(", expr)):
        depth, i = 1, m.end()
        while depth and i < len(expr):
            depth += {"(": 1, ")": -1}.get(expr[i], 0)
            i += 1
        if depth:
            raise XcosError(f"unbalanced parentheses in {expr!r}")
        expr = expr[:m.start()] + "(" + expr[m.end():i - 1] + ")^0.5" + expr[i:]
    return expr


def _expression(expr: str) -> XBlock:
    # rpar/ipar (the compiled expression) are computed by EXPRESSION's dialog, which
    # Xcos re-runs from exprs at the start of every simulation
    return XBlock("EXPRESSION", "evaluate_expr", exprs=["1", expr, "0"],
                  ins=[(1, 1)], outs=[(1, 1)])


def x_fcn(b: Block, ctx) -> XBlock:
    return _expression(fcn_expression(b.name, b.params["expression"]))


def x_coulomb(b: Block, ctx) -> XBlock:
    p = b.params
    return _expression(f"{num(p['gain'])}*u1 + {num(p['offset'])}*sign(u1)")


_MATH_EXPR = {"exp": "exp(u1)", "log": "log(u1)", "log10": "log10(u1)",
              "reciprocal": "1/u1"}


def x_math(b: Block, ctx) -> XBlock:
    f, e = b.params["function"], b.params["exponent"]
    if f in ("square", "pow"):
        a = 2.0 if f == "square" else _float(e)
        return XBlock("POWBLK_f", "powblk", simtype=0, exprs=[num(a)], rpar=[a],
                      ins=[(-1, 1)], outs=[(-1, 1)])
    if f == "sqrt":
        return XBlock("SQRT", "mat_sqrt", exprs=["1"], ins=[(-1, -2)], outs=[(-1, -2)])
    if f in _MATH_EXPR:
        return _expression(_MATH_EXPR[f])
    raise XcosError(f"Math Function {b.name!r}: no Xcos block for {f!r}")


def x_saturation(b: Block, ctx) -> XBlock:
    hi, lo = _float(b.params["upper_limit"]), _float(b.params["lower_limit"])
    return XBlock("SATURATION", "satur", exprs=[num(hi), num(lo), "0"], rpar=[hi, lo],
                  ins=[(1, 1)], outs=[(1, 1)])


def x_deadzone(b: Block, ctx) -> XBlock:
    lo, hi = _float(b.params["start"]), _float(b.params["end"])
    return XBlock("DEADBAND", "deadband", exprs=[num(hi), num(lo), "0"], rpar=[hi, lo],
                  ins=[(1, 1)], outs=[(1, 1)])


def x_sign(b: Block, ctx) -> XBlock:
    return XBlock("SIGNUM", "signum", exprs=["0"], ins=[(-1, 1)], outs=[(-1, 1)])


def x_abs(b: Block, ctx) -> XBlock:
    return XBlock("ABS_VALUE", "absolute_value", exprs=["0"], ins=[(-1, 1)],
                  outs=[(-1, 1)])


def x_integrator(b: Block, ctx) -> XBlock:
    ic = np.atleast_1d(np.asarray(b.params["initial_condition"], dtype=float))
    ex = num(ic[0]) if ic.size == 1 else mat(ic.reshape(-1, 1))
    return XBlock("INTEGRAL_m", "integral_func", dep_ut=(False, True),
                  exprs=[ex, "0", "0", "1", "-1"], state=ic.tolist(),
                  ins=[(ic.size, 1)], outs=[(ic.size, 1)])


def _lti(ss, x0) -> dict:
    rpar = np.concatenate([m.ravel(order="F") for m in (ss.A, ss.B, ss.C, ss.D)])
    return dict(rpar=rpar.tolist(), state=list(map(float, x0)),
                dep_ut=(bool(np.any(ss.D != 0)), True),
                ins=[(ss.B.shape[1], 1)], outs=[(ss.C.shape[0], 1)])


def x_tf(b: Block, ctx) -> XBlock:
    ss = StateSpace.from_tf(b.params["numerator"], b.params["denominator"])
    return XBlock("CLR", "csslti4", exprs=[poly(b.params["numerator"]),
                                           poly(b.params["denominator"])],
                  **_lti(ss, np.zeros(ss.n_states)))


def x_ss(b: Block, ctx) -> XBlock:
    p = b.params
    ss = StateSpace(p["A"], p["B"], p["C"], p["D"])
    x0 = (np.zeros(ss.n_states) if p["initial_conditions"] is None
          else np.asarray(p["initial_conditions"], dtype=float).ravel())
    return XBlock("CLSS", "csslti4",
                  exprs=[mat(ss.A), mat(ss.B), mat(ss.C), mat(ss.D),
                         mat(x0.reshape(-1, 1))], **_lti(ss, x0))


def x_derivative(b: Block, ctx) -> XBlock:
    return XBlock("DERIV", "deriv", blocktype="x", ins=[(-1, 1)], outs=[(-1, 1)])


def x_switch(b: Block, ctx) -> XBlock:
    k = int(b.params["position"])
    return XBlock("SWITCH_f", "switchn", simtype=2, dep_ut=(True, True),
                  exprs=["2", str(k)], ipar=[k - 1], ins=[(-1, 1)] * 2,
                  outs=[(-1, 1)])


def x_mux(b: Block, ctx) -> XBlock:
    n = int(b.params["inputs"])
    return XBlock("MUX", "multiplex", exprs=[str(n)], ipar=[n],
                  ins=[(-(k + 1), 1) for k in range(n)], outs=[(0, 1)])


def x_demux(b: Block, ctx) -> XBlock:
    n = int(b.params["outputs"])
    return XBlock("DEMUX", "multiplex", exprs=[str(n)], ipar=[n], ins=[(0, 1)],
                  outs=[(-(k + 1), 1) for k in range(n)])


def _g(v: float) -> str:
    return f"{v:.4g}"


def x_scope(b: Block, ctx) -> XBlock:
    """CSCOPE (one input) or CMSCOPE; the time axis is the run, the y axes the ranges
    of ``ctx.ranges`` (from :func:`scope_ranges`), else -1 to 1."""
    widths = ctx.widths_in(b.name, b.n_in)
    t_end = ctx.t_end
    lims = [ctx.ranges.get(f"{ctx.prefix}{b.name}:{k}", (-1.0, 1.0))
            for k in range(1, b.n_in + 1)]
    if len(widths) == 1:
        lo, hi = lims[0]
        return XBlock("CSCOPE", "cscope", evtin=1, ins=[(-1, 1)],
                      exprs=["1 3 5 7 9 11 13 15", "-1", "[]", "[600;400]", _g(lo),
                             _g(hi), num(t_end), "20", "0", ""],
                      rpar=[0.0, lo, hi, t_end],
                      ipar=[-1, 1, 20, 1, 3, 5, 7, 9, 11, 13, 15, -1, -1, 600, 400])
    n = len(widths)
    return XBlock("CMSCOPE", "cmscope", evtin=1, ins=[(w, 1) for w in widths],
                  exprs=[" ".join(str(w) for w in widths),
                         " ".join(str(2 * k + 1) for k in range(sum(widths))),
                         "-1", "[]", "[]", " ".join(_g(lo) for lo, _ in lims),
                         " ".join(_g(hi) for _, hi in lims),
                         " ".join([num(t_end)] * n), "20", "0", ""],
                  rpar=[0.0] + [t_end] * n + [v for lh in lims for v in lh],
                  ipar=[-1, 20, n, -1, -1, -1, -1] + [1] * n + widths
                  + [2 * k + 1 for k in range(sum(widths))])


def scope_ranges(diagram, t_end: float, h: float, max_steps: int = 2000) -> dict:
    """The y range of every Scope input ("scope:k", subsystems "sub/scope:k") over an
    ODE4 run at the page's step h, or at t_end/max_steps if that is coarser (to keep a
    book build quick), padded by 5 %; {} if the diagram does not run on its own or the
    run is not finite."""
    from scipy.integrate import solve_ivp

    from ..solvers import ODE4
    try:
        cd = diagram.compile()
        n = max(1, min(int(round(t_end / h)), max_steps))
        with np.errstate(all="ignore"):
            sol = solve_ivp(cd.rhs, (0.0, t_end), cd.x0, method=ODE4, dt=t_end / n)
            out = {}
            for name, b in cd._blocks.items():
                if b.type != "Scope":
                    continue
                for k in range(1, b.n_in + 1):
                    y = np.asarray(cd.signal(name, sol.t, sol.y, k), dtype=float)
                    if not np.all(np.isfinite(y)):
                        return {}
                    lo, hi = float(y.min()), float(y.max())
                    pad = 0.05 * (hi - lo) if hi > lo else max(1.0, abs(hi))
                    out[f"{name}:{k}"] = (lo - pad, hi + pad)
    except (DiagramError, ValueError, ZeroDivisionError, FloatingPointError):
        return {}
    return out


def tows(name: str, buffer: int) -> XBlock:
    return XBlock("TOWS_c", "tows_c", blocktype="d", dep_ut=(False, False),
                  exprs=[str(buffer), name, "0"],
                  ipar=[buffer, len(name)] + [ord(c) for c in name],
                  ins=[(-1, -2)], evtin=1, w=80, h=40)


def x_tows(b: Block, ctx) -> XBlock:
    return tows(b.params["variable_name"], ctx.buffer)


def x_inport(b: Block, ctx) -> XBlock:
    k = int(b.params["port"])
    return XBlock("IN_f", "input", simtype=0, dep_ut=(False, False), exprs=[str(k)],
                  ipar=[k], outs=[(-1, -2)], tag="ExplicitInBlock", w=20, h=20)


def x_outport(b: Block, ctx) -> XBlock:
    k = int(b.params["port"])
    return XBlock("OUT_f", "output", simtype=0, dep_ut=(False, False), exprs=[str(k)],
                  ipar=[k], ins=[(-1, -2)], tag="ExplicitOutBlock", w=20, h=20)


def x_subsystem(b: Block, ctx) -> XBlock:
    inner = b.params["diagram"]
    child = ctx.sub(b.name).convert(inner)

    def names(kind: str, n: int) -> list[str]:
        ports = {int(p.params["port"]): canvas_text(p.shown_name)
                 for p in inner._blocks.values() if p.type == kind}
        return [ports.get(k, "") for k in range(1, n + 1)]
    return XBlock("SUPER_f", "super", simtype=0, blocktype="h", dep_ut=(False, False),
                  ins=_inh(b.n_in), outs=_inh(b.n_out), child=child, tag="SuperBlock",
                  in_labels=names("Inport", b.n_in), out_labels=names("Outport", b.n_out))


#: Simulink block type -> (its Xcos block, in words for the book; the mapping function).
#: A test checks it covers every block type.
XCOS_BLOCKS: dict[str, tuple[str, Callable]] = {
    "Constant": ("CONST_m", x_constant),
    "Clock": ("TIME_f", x_clock),
    "Step": ("STEP_FUNCTION (a STEP in a superblock)", x_step),
    "Pulse Generator": ("PULSE_SC", x_pulse),
    "Sine Wave": ("GENSIN_f (with a bias: a superblock adding a CONST_m)", x_sine),
    "Ramp": ("RAMP", x_ramp),
    "Gain": ("GAINBLK", x_gain),
    "Sum": ("SUMMATION (its signs)", x_sum),
    "Product": ("PRODUCT (1 multiplies, -1 divides)", x_product),
    "Fcn": ("EXPRESSION (u becomes u1, sqrt(x) becomes (x)^0.5)", x_fcn),
    "Math Function": ("POWBLK_f (square, pow), SQRT (sqrt), EXPRESSION (others)",
                      x_math),
    "Saturation": ("SATURATION", x_saturation),
    "Dead Zone": ("DEADBAND", x_deadzone),
    "Sign": ("SIGNUM", x_sign),
    "Abs": ("ABS_VALUE", x_abs),
    "Coulomb & Viscous Friction": ("EXPRESSION gain*u1 + offset*sign(u1)", x_coulomb),
    "Integrator": ("INTEGRAL_m (its initial condition)", x_integrator),
    "Transfer Fcn": ("CLR (polynomials in s)", x_tf),
    "State-Space": ("CLSS", x_ss),
    "Derivative": ("DERIV (numerical: a difference quotient)", x_derivative),
    "Manual Switch": ("SWITCH_f (the connected input)", x_switch),
    "Mux": ("MUX", x_mux),
    "Demux": ("DEMUX", x_demux),
    "Scope": ("CSCOPE (one input), CMSCOPE (several), each input also to a TOWS_c",
              x_scope),
    "To Workspace": ("TOWS_c", x_tows),
    "Subsystem": ("SUPER_f (a superblock)", x_subsystem),
    "Inport": ("IN_f", x_inport),
    "Outport": ("OUT_f", x_outport),
}


def xcos_block(block_type: str) -> str:
    """The Xcos block of a Simulink block type, in words (for the book's index)."""
    if block_type not in XCOS_BLOCKS:
        raise XcosError(f"no Xcos mapping for the block type {block_type!r}")
    return XCOS_BLOCKS[block_type][0]


# -- signal names ------------------------------------------------------------------------
#: The longest variable name a To Workspace block (TOWS_c) accepts.
MAX_NAME = 19
_OPS = {"-": "_minus_", "+": "_plus_", "/": "_over_", "*": "_times_", r"\cdot": "_times_",
        "^": "_pow_"}
_GREEK = {"alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "epsilon": "ε",
          "zeta": "ζ", "eta": "η", "theta": "θ", "lambda": "λ", "mu": "μ", "nu": "ν",
          "xi": "ξ", "pi": "π", "rho": "ρ", "sigma": "σ", "tau": "τ", "phi": "φ",
          "chi": "χ", "psi": "ψ", "omega": "ω", "Gamma": "Γ", "Delta": "Δ",
          "Theta": "Θ", "Lambda": "Λ", "Pi": "Π", "Sigma": "Σ", "Phi": "Φ", "Psi": "Ψ",
          "Omega": "Ω"}
_SUB_DIGITS = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")


def _untex(label: str) -> str:
    s = label.replace("$", "")
    return re.sub(r"\\(mathrm|text|mathit|operatorname)\s*\{([^}]*)\}", r"{\2}", s)


def _subscripts(s: str, glue: Callable[[str, str], str]) -> str:
    """``x_1``, ``x_{in}``, ``x_\\theta`` -> ``glue(base, subscript)`` applied in place."""
    return re.sub(r"_\s*(?:\{([^}]*)\}|\\([A-Za-z]+)|([A-Za-z0-9]))",
                  lambda m: glue("", m.group(1) or m.group(2) or m.group(3)), s)
    # one character without braces, as TeX reads it


def variable_name(label: str | None, fallback: str) -> str:
    """The Scilab variable a To Workspace block writes a signal to, by one rule.

    The name is the signal's wire label, spelled in ASCII (else ``fallback``, the name
    of the signal at its source): TeX commands lose their backslash (``\\theta`` ->
    ``theta``); a one-character subscript follows its symbol directly (``z_1`` ->
    ``z1``), a longer one after an underscore (``E_\\mathrm{lost}`` -> ``E_lost``); a dot
    accent becomes the suffix ``_dot`` (``\\dot\\theta`` -> ``theta_dot``, ``\\dot z_1``
    -> ``z1_dot``; two dots ``_ddot``); an operator becomes a word (``z_1 - z_2`` ->
    ``z1_minus_z2``; ``/`` is ``_over_``); anything else that cannot be in a name
    becomes ``_``. At most :data:`MAX_NAME` characters (TOWS_c's limit).
    """
    if not label:
        s = re.sub(r"\W+", "_", fallback).strip("_")
        return ("s_" + s if not s or s[0].isdigit() else s)[:MAX_NAME].rstrip("_")
    s = _subscripts(_untex(label), lambda _, sub: sub if len(sub) == 1 else "_" + sub)
    s = re.sub(r"\\(ddot|dot)\s*(?:\{\s*\\?([A-Za-z]\w*)\s*\}|\\?([A-Za-z]\w*))",
               lambda m: (m.group(2) or m.group(3)) + "_" + m.group(1), s)
    for op, word in _OPS.items():
        s = s.replace(op, word)
    s = re.sub(r"\W+", "_", s.replace("\\", "")).strip("_")
    s = re.sub(r"_+", "_", s)
    if not s or s[0].isdigit():
        s = "s_" + s
    return s[:MAX_NAME].rstrip("_")


def canvas_text(label: str | None) -> str:
    """A TeX label as plain text for the Xcos canvas (``\\dot\\theta`` -> ``θ̇``,
    ``z_1`` -> ``z₁``, ``E_\\mathrm{lost}`` -> ``E_lost``, ``\\to`` -> ``→``)."""
    if not label:
        return ""
    s = _untex(label)

    def sub(_, t: str) -> str:
        return t.translate(_SUB_DIGITS) if t.isdigit() else "_" + t
    s = _subscripts(s, sub)
    s = re.sub(r"\\(ddot|dot)\s*(?:\{\s*(\\?[A-Za-z]+)\s*\}|(\\?[A-Za-z]+))",
               lambda m: (m.group(2) or m.group(3))
               + ("\u0308" if m.group(1) == "ddot" else "\u0307"), s)
    s = re.sub(r"\\frac\s*\{([^}]*)\}\s*\{([^}]*)\}", r"\1/\2", s)
    s = s.replace(r"\to", "→").replace(r"\cdot", "·").replace(r"\times", "×")
    s = re.sub(r"\\([A-Za-z]+) ?", lambda m: _GREEK.get(m.group(1), m.group(0)[1:]), s)
    s = s.replace("{", "").replace("}", "").replace("\\,", " ").replace("\\", "")
    return re.sub(r"\s+", " ", s).strip()


def block_label(b: Block) -> str:
    """The identifier Xcos shows under a block: its name, and what the book writes
    under its icon (an Integrator's initial condition, a Step's times)."""
    icon, under = b.spec.glyph(b.params)
    name = canvas_text(b.shown_name)
    if b.type == "Subsystem":
        name = canvas_text(icon) or name
    under = canvas_text(under)
    return f"{name} ({under})" if under else name


# -- converting a diagram ----------------------------------------------------------------
class _Context:
    def __init__(self, widths: dict, t_end: float, h: float, prefix: str = "",
                 taps: list | None = None, ranges: dict | None = None) -> None:
        self.widths = widths          # flattened "path:port" of an input -> width
        self.ranges = ranges or {}    # flattened "path:port" of a Scope input -> y range
        self.t_end, self.h = t_end, h
        self.buffer = int(round(t_end / h)) + 2
        self.prefix = prefix
        self.taps = taps if taps is not None else []   # (variable, flattened signal)

    def sub(self, name: str) -> "_Context":
        c = _Context(self.widths, self.t_end, self.h, self.prefix + name + "/",
                     self.taps, self.ranges)
        c.params = getattr(self, "params", {})     # the top diagram's context
        c.top = getattr(self, "top", None)         # the top diagram (its wire units)
        return c

    def widths_in(self, block: str, n: int) -> list[int]:
        return [int(self.widths.get(f"{self.prefix}{block}:{k}", 1))
                for k in range(1, n + 1)]

    def convert(self, diagram) -> XDiagram:
        return _convert(diagram, self)


def _clock(h: float, x: float, y: float) -> XBlock:
    return XBlock("SampleCLK", "sampleclk", simtype=0, blocktype="d",
                  dep_ut=(False, False), exprs=[num(h), "0"], rpar=[h, 0.0], evtout=1,
                  firing=[-1], x=x, y=y, w=40, h=40)


def _geometry(lay, name: str, xb: XBlock, y_top: float, x_left: float) -> None:
    bl = lay.blocks[name]
    w, h = bl.w * SCALE, bl.h * SCALE
    if xb.tag in ("ExplicitInBlock", "ExplicitOutBlock"):
        w, h = min(w, 30.0), min(h, 20.0)
    xb.w, xb.h = max(w, 10.0), max(h, 10.0)
    xb.x = (bl.x - x_left) * SCALE - xb.w / 2
    xb.y = (y_top - bl.y) * SCALE - xb.h / 2
    xb.flip = bl.flip


def _px(p, x_left: float, y_top: float) -> tuple[float, float]:
    return ((p[0] - x_left) * SCALE, (y_top - p[1]) * SCALE)


def _convert(diagram, ctx: _Context) -> XDiagram:
    return _Converter(diagram, ctx).run()


class _Converter:
    """One diagram (or subsystem) converted: its blocks placed as in the book's layout,
    the To Workspace taps added, the wires linked (through splits where they branch)."""

    def __init__(self, diagram, ctx: _Context) -> None:
        self.diagram, self.ctx = diagram, ctx
        self.lay = diagram.layout()
        self.x_left, _, _, self.y_top = self.lay.bounds
        self.xd = XDiagram(title=diagram.title)
        self.index: dict[str, int] = {}
        self.used: set[str] = set()

    def px(self, p) -> tuple[float, float]:
        return _px(p, self.x_left, self.y_top)

    def add(self, xb: XBlock) -> int:
        self.xd.blocks.append(xb)
        return len(self.xd.blocks) - 1

    def run(self) -> XDiagram:
        self._blocks()
        self._signals()
        for b in self.diagram._blocks.values():
            if b.type == "To Workspace":          # sampled at the step, by its own clock
                tb = self.xd.blocks[self.index[b.name]]
                self.ctx.taps.append((b.params["variable_name"],
                                      f"{self.ctx.prefix}{b.name}", 1))
                self._clocked(self.index[b.name], tb.x + tb.w / 2 - 20, tb.y - 55)
            # a Scope's inputs, and at the top level an Outport's (a subsystem shown on
            # its own), are also written to the workspace
            if b.type == "Scope" or (b.type == "Outport" and not self.ctx.prefix):
                self._taps(b)
        self._links()
        return self.xd

    def _blocks(self) -> None:
        for b in self.diagram._blocks.values():
            if b.type not in XCOS_BLOCKS:
                raise XcosError(f"block {self.ctx.prefix}{b.name!r}: no Xcos mapping for "
                                f"the block type {b.type!r}")
            xb = XCOS_BLOCKS[b.type][1](b, self.ctx)
            use_expressions(b, xb, getattr(self.ctx, "params", {}))
            xb.label = block_label(b)
            _geometry(self.lay, b.name, xb, self.y_top, self.x_left)
            self.index[b.name] = self.add(xb)

    def _signals(self) -> None:
        """Each output port -> the (input port, polyline) it feeds; its label."""
        self.dests: dict[tuple[str, int], list] = {}
        self.labels: dict[tuple[str, int], str] = {}
        for w, wl in zip(self.diagram._wires, self.lay.wires):
            self.dests.setdefault((w.src, w.src_port), []).append(
                ((self.index[w.dst], w.dst_port), wl.points))
            if w.label:
                self.labels[(w.src, w.src_port)] = w.label

    def _clocked(self, target: int, x: float, y: float) -> None:
        """A SampleCLK at the step, at (x, y), firing block ``target``."""
        ci = self.add(_clock(self.ctx.h, x, y))
        self.xd.links.append(XLink((ci, 1), (target, 1), event=True))

    def _taps(self, b) -> None:
        si = self.index[b.name]
        sb = self.xd.blocks[si]
        if b.type == "Scope":
            self._clocked(si, sb.x + sb.w / 2 - 20, sb.y - 55)
        names = [self._tap(b, si, sb, k)
                 for k in range(1, (b.n_in if b.type == "Scope" else 1) + 1)]
        if b.type == "Scope":
            self._name_scope(b, sb, names)

    def _name_scope(self, b, sb: XBlock, names: list[str]) -> None:
        """A Scope's name (its plot window's title, CSCOPE/CMSCOPE's last parameter)
        lists its inputs by their To Workspace variables, top plot first; a text block
        under it says the same on the canvas. Its input ports carry the signals and
        units that ``ch6_scopes.sce`` writes on the plots (Xcos's scopes label their
        axes "t" and "y" themselves and have no legend parameter)."""
        title = f"{canvas_text(b.shown_name)}: " + ", ".join(names)
        sb.exprs[-1] = title
        sb.label = title
        sb.in_labels = ["; ".join(self._signals_into(b.name, k))
                        for k in range(1, b.n_in + 1)]
        key = ("plots, top to bottom: " if len(names) > 1 else "plot: ")
        note = XBlock("TEXT_f", "", tag="TextBlock", x=sb.x - 20, y=sb.y - 85,
                      w=max(120.0, 7.0 * (len(key) + len(" ".join(names)) + 4)), h=20,
                      label=key + "; ".join(names) + " against t (s)")
        self.add(note)

    def _signals_into(self, block: str, k: int) -> list[str]:
        """The signals into input ``k`` of ``block`` as "name (unit)" (the unit left
        out where dimensionless or unknown), one per signal: through a Mux, each of
        its inputs; a vector signal of n elements as name(1), ..., name(n). The
        Scope's input port labels, which ``ch6_scopes.sce`` (:data:`SCOPES_SCRIPT`)
        turns into each plot's y label and legend."""
        w = next(w for w in self.diagram._wires if w.dst == block and w.dst_port == k)
        src = self.diagram._blocks[w.src]
        if src.type == "Mux":
            return [e for i in range(1, src.n_in + 1)
                    for e in self._signals_into(src.name, i)]
        label, fallback = _source_name(self.diagram, w.src, w.src_port,
                                       self.labels.get((w.src, w.src_port)))
        name = canvas_text(label) if label else fallback
        top = getattr(self.ctx, "top", None)
        unit = None
        if hasattr(top, "wire_unit"):      # by its source: layout may swap a Mux's inputs
            unit = (top.wire_unit(f"{self.ctx.prefix}{block}:{k}", "to")
                    if src.type == "Subsystem" else
                    top.wire_unit(f"{self.ctx.prefix}{w.src}:{w.src_port}"))
        width = self.ctx.widths_in(block, k)[k - 1]
        units = ([u.strip() for u in unit[1:-1].split(",")] if unit and
                 unit.startswith("[") else [unit] * width)
        names = [name] if width == 1 else [f"{name}({i})" for i in range(1, width + 1)]
        return [n if u in (None, "", "1") else f"{n} ({u})"
                for n, u in zip(names, units + [None] * (len(names) - len(units)))]

    def _tap(self, b, si: int, sb: XBlock, k: int) -> str:
        """Input ``k`` of sink ``b`` also to a To Workspace right of it, its clock above
        it, fed through a split on the input wire, routed below the sink."""
        w = next(w for w in self.diagram._wires if w.dst == b.name and w.dst_port == k)
        var = variable_name(*_source_name(self.diagram, w.src, w.src_port,
                                          self.labels.get((w.src, w.src_port))))
        base, n = var, 1
        while var in self.used:
            n += 1
            var = f"{base[:MAX_NAME - 1 - len(str(n))]}_{n}"
        self.used.add(var)
        self.ctx.taps.append((var, f"{self.ctx.prefix}{b.name}", k))
        tw = tows(var, self.ctx.buffer)
        tw.label = var
        tw.x = sb.x + sb.w + 60 + 10 * b.n_in
        tw.y = sb.y + 55 + (k - 1) * 100
        ti = self.add(tw)
        self._clocked(ti, tw.x + tw.w / 2 - 20, tw.y - 55)
        port = self.lay.blocks[b.name].inputs[k - 1]
        tap_at = (port.x - 0.25 * (b.n_in - k + 1), port.y)
        xs, ys = self.px(tap_at)
        spi = self.add(_split(xs, ys, 2))
        ds = self.dests[(w.src, w.src_port)]
        j = next(j for j, (dst, _) in enumerate(ds) if dst == (si, k))
        pts = list(ds[j][1])
        ds[j] = ((spi, 1), pts[:-1] + [tap_at])
        self.xd.links.append(XLink((spi, 1), (si, k)))
        below = sb.y + sb.h + 12 * k
        x_in = tw.x - 10 * k
        self.xd.links.append(XLink((spi, 2), (ti, 1), [(xs, below), (x_in, below),
                                                       (x_in, tw.y + tw.h / 2)]))
        return var

    def _links(self) -> None:
        """The wires; an output feeding several inputs goes through a SPLIT_f."""
        for (src, sp), ds in self.dests.items():
            s = (self.index[src], sp)
            name = canvas_text(self.labels.get((src, sp)))
            if len(ds) == 1:
                (dst, pts), = ds
                self.xd.links.append(XLink(s, dst, [self.px(p)
                                                    for p in (pts or [])[1:-1]],
                                           label=name))
                continue
            polys = [pts for _, pts in ds if pts]
            split_at = _branch_point(polys)
            si = self.add(_split(*self.px(split_at), len(ds)))
            first = polys[0] if polys else []
            k0 = first.index(split_at) if split_at in first else 0
            self.xd.links.append(XLink(s, (si, 1), [self.px(q) for q in first[1:k0]],
                                       label=name))
            for k, (dst, pts) in enumerate(ds, start=1):
                mid = []
                if pts and split_at in pts:
                    mid = [self.px(q) for q in pts[pts.index(split_at) + 1:-1]]
                self.xd.links.append(XLink((si, k), dst, mid))


def _source_name(diagram, src: str, port: int, label: str | None
                 ) -> tuple[str | None, str]:
    """(label, fallback) naming the signal leaving output ``port`` of block ``src``:
    the wire's label; else, out of a subsystem, the name of its Outport inside (the
    label of the wire into it, else the Outport's name); else the block's name (and
    ``_k`` for its output k > 1)."""
    b = diagram._blocks[src]
    if label:
        return label, src
    if b.type == "Subsystem":
        inner = b.params["diagram"]
        out = next((o for o in inner._blocks.values() if o.type == "Outport"
                    and int(o.params["port"]) == port), None)
        if out is not None:
            w = next((w for w in inner._wires if w.dst == out.name), None)
            if w is not None and w.label:
                return w.label, out.name
            return (out.shown_name if "$" in out.shown_name else None), out.name
    return None, f"{src}_{port}" if port > 1 else src


def _split(x: float, y: float, n: int) -> XBlock:
    """A SPLIT_f (Xcos's branch point) centred at (x, y) pixels, with n outputs."""
    return XBlock("SPLIT_f", "lsplit", simtype=0, dep_ut=(True, False), ins=[(-1, 1)],
                  outs=[(-1, 1)] * n, tag="SplitBlock", x=x - 3.5, y=y - 3.5, w=7, h=7)


def _branch_point(polys: list) -> tuple[float, float]:
    """The last point the polylines of one signal share (where it branches)."""
    if not polys:
        return (0.0, 0.0)
    common = polys[0][0]
    for i in range(min(len(p) for p in polys)):
        pts = {tuple(p[i]) for p in polys}
        if len(pts) != 1:
            break
        common = polys[0][i]
    return tuple(common)


# -- the signal widths, from the compiled diagram -----------------------------------------
def _widths(diagram) -> dict[str, int]:
    try:
        cd = diagram.compile()
    except DiagramError:      # a subsystem on its own (free Inports): widths unknown
        return {}
    with np.errstate(all="ignore"):       # only the sizes are wanted
        sig = cd._evaluate(0.0, cd.x0)
    out = {}
    for name, srcs in cd._inputs.items():
        for k, s in enumerate(srcs, start=1):
            if s in sig:
                out[f"{name}:{k}"] = int(np.size(sig[s]))
    return out


# -- XML ---------------------------------------------------------------------------------
class _Ids:
    def __init__(self) -> None:
        self.n = 0

    def __call__(self) -> str:
        self.n += 1
        return f"ch6:{self.n}"


def _f(v: float) -> str:
    v = float(v)
    if math.isinf(v):
        return "Infinity" if v > 0 else "-Infinity"
    if math.isnan(v):
        return "NaN"
    return repr(v)


def _double(as_: str, values: list[float], column: bool = True) -> str:
    if not values:
        return f'<ScilabDouble as="{as_}" height="0" width="0"/>'
    h, w = (len(values), 1) if column else (1, len(values))
    cells = "".join(f'<data line="{i if column else 0}" column="{0 if column else i}" '
                    f'realPart="{_f(v)}"/>' for i, v in enumerate(values))
    return f'<ScilabDouble as="{as_}" height="{h}" width="{w}">{cells}</ScilabDouble>'


def _int(as_: str, values: list[int]) -> str:
    if not values:
        return f'<ScilabDouble as="{as_}" height="0" width="0"/>'
    cells = "".join(f'<data line="{i}" column="0" value="{int(v)}"/>'
                    for i, v in enumerate(values))
    return (f'<ScilabInteger as="{as_}" height="{len(values)}" width="1" '
            f'intPrecision="sci_int32">{cells}</ScilabInteger>')


def _strings(as_: str, values: list[str]) -> str:
    if not values:
        return f'<ScilabDouble as="{as_}" height="0" width="0"/>'
    cells = "".join(f'<data line="{i}" column="0" value={quoteattr(v)}/>'
                    for i, v in enumerate(values))
    return (f'<ScilabString as="{as_}" height="{len(values)}" width="1">{cells}'
            f'</ScilabString>')


#: Port styles as Xcos writes them: a block's inputs on its left, its outputs on its
#: right; a mirrored block (the book's flipped one: a left-pointing triangle) has them
#: the other way round, rotated by 180 degrees.
PORT_STYLE = {
    ("ExplicitInputPort", False): "align=left;verticalAlign=middle;spacing=10.0;rotation=0",
    ("ExplicitInputPort", True): "align=right;verticalAlign=middle;spacing=10.0;rotation=180",
    ("ExplicitOutputPort", False): "align=right;verticalAlign=middle;spacing=10.0;rotation=0",
    ("ExplicitOutputPort", True): "align=left;verticalAlign=middle;spacing=10.0;rotation=180",
    ("ControlPort", False): "align=center;verticalAlign=top;spacing=10.0;rotation=90",
    ("CommandPort", False): "align=center;verticalAlign=bottom;spacing=10.0;rotation=90",
}
_PORT = 8.0          # a port's size (pixels)


def _port_geometry(kind: str, k: int, n: int, xb: XBlock) -> tuple[float, float]:
    """Where port ``k`` of ``n`` of ``kind`` sits, relative to the block's corner."""
    if kind in ("ControlPort", "CommandPort"):
        return (xb.w * k / (n + 1) - _PORT / 2,
                -_PORT if kind == "ControlPort" else xb.h)
    left = (kind == "ExplicitInputPort") != xb.flip
    return (-_PORT if left else xb.w, xb.h * k / (n + 1) - _PORT / 2)


def _port_xml(kind: str, pid: str, parent: str, k: int, n: int, xb: XBlock, size=None,
              label: str = "") -> str:
    dims = ""
    if size is not None:
        dims = (f' dataType="REAL_MATRIX" dataColumns="{size[1]}" '
                f'dataLines="{size[0]}"')
    style = f"{kind};" + PORT_STYLE[(kind, xb.flip and kind.startswith("Explicit"))]
    x, y = _port_geometry(kind, k, n, xb)
    return (f'<{kind} id="{pid}" parent="{parent}" ordering="{k}"{dims} '
            f'initialState="0.0" style="{style}" value={quoteattr(label)}>'
            f'<mxGeometry as="geometry" x="{_f(x)}" y="{_f(y)}" width="{_f(_PORT)}" '
            f'height="{_f(_PORT)}"/></{kind}>')


def _diagram_xml(xd: XDiagram, ids: _Ids, root_id: str, layer_id: str) -> list[str]:
    out: list[str] = [f'<mxCell id="{root_id}"/>',
                      f'<mxCell id="{layer_id}" parent="{root_id}"/>']
    ports: list[dict] = []
    for xb in xd.blocks:
        lines, pd = _block_xml(xb, ids, layer_id)
        out += lines
        ports.append(pd)
    for ln in xd.links:
        out.append(_link_xml(ln, ports, ids, layer_id))
    return out


def _block_xml(xb: XBlock, ids: _Ids, layer_id: str) -> tuple[list[str], dict]:
    """The XML of one block (a superblock's contents included) and of its ports; the
    ids of its ports by kind."""
    bid = ids()
    if xb.tag == "TextBlock":                 # a note on the canvas (TEXT_f)
        return [f'<TextBlock id="{bid}" parent="{layer_id}" interfaceFunctionName='
                f'"TEXT_f" style="TEXT_f" value={quoteattr(xb.label)}>'
                f'<mxGeometry as="geometry" x="{_f(xb.x)}" y="{_f(xb.y)}" '
                f'width="{_f(xb.w)}" height="{_f(xb.h)}"/></TextBlock>'], {}
    style = xb.iface + (";mirror=true" if xb.flip else "")
    value = f' value={quoteattr(xb.label)}' if xb.label else ""
    out = [f'<{xb.tag} id="{bid}" parent="{layer_id}" interfaceFunctionName="{xb.iface}"'
           f' blockType="{xb.blocktype}" dependsOnU="{int(xb.dep_ut[0])}"'
           f' dependsOnT="{int(xb.dep_ut[1])}" simulationFunctionName="{xb.sim}"'
           f' simulationFunctionType="{_SIMTYPE[xb.simtype]}" style="{style}"{value}>',
           _strings("exprs", xb.exprs),
           _double("realParameters", xb.rpar),
           _int("integerParameters", xb.ipar),
           '<Array as="objectsParameters" scilabClass="ScilabList"/>',
           _int("nbZerosCrossing", [xb.nzcross]),
           _int("nmode", [xb.nmode]),
           _double("state", xb.state),
           _double("dState", xb.dstate),
           '<Array as="oDState" scilabClass="ScilabList"/>',
           '<Array as="equations" scilabClass="ScilabList"/>',
           f'<mxGeometry as="geometry" x="{_f(xb.x)}" y="{_f(xb.y)}" '
           f'width="{_f(xb.w)}" height="{_f(xb.h)}"/>']
    if xb.child is not None:
        out += _child_xml(xb.child, ids)
    out.append(f"</{xb.tag}>")
    pd: dict[str, list[str]] = {"in": [], "out": [], "ein": [], "eout": []}
    kinds = (("in", "ExplicitInputPort", xb.ins, xb.in_labels),
             ("out", "ExplicitOutputPort", xb.outs, xb.out_labels),
             ("ein", "ControlPort", [(1, 1)] * xb.evtin, []),
             ("eout", "CommandPort", [(1, 1)] * xb.evtout, []))
    for key, kind, sizes, labels in kinds:
        for k, size in enumerate(sizes, start=1):
            pid = ids()
            pd[key].append(pid)
            label = labels[k - 1] if k <= len(labels) else ""
            out.append(_port_xml(kind, pid, bid, k, len(sizes), xb, size, label))
    return out, pd


def _child_xml(child: XDiagram, ids: _Ids) -> list[str]:
    """A superblock's contents (and its context, the masked parameters)."""
    r2, l2 = ids(), ids()
    ctx_lines = getattr(child, "context", [])
    ctx_xml = "".join(f'<add value={quoteattr(c)}/>' for c in ctx_lines)
    return ([f'<SuperBlockDiagram as="child" background="-1" gridEnabled="1" '
             f'title={quoteattr(child.title)}>'
             f'<Array as="context" scilabClass="String[]">{ctx_xml}</Array>'
             f'<mxGraphModel as="model"><root>']
            + _diagram_xml(child, ids, r2, l2)
            + [f'</root></mxGraphModel><mxCell as="defaultParent" id="{l2}" '
               f'parent="{r2}"/></SuperBlockDiagram>'])


def _link_xml(ln: XLink, ports: list[dict], ids: _Ids, layer_id: str) -> str:
    s = ports[ln.src[0]]["eout" if ln.event else "out"][ln.src[1] - 1]
    d = ports[ln.dst[0]]["ein" if ln.event else "in"][ln.dst[1] - 1]
    tag = "CommandControlLink" if ln.event else "ExplicitLink"
    pts = "".join(f'<mxPoint x="{_f(x)}" y="{_f(y)}"/>' for x, y in ln.points)
    return (f'<{tag} id="{ids()}" parent="{layer_id}" source="{s}" target="{d}" '
            f'style="" value={quoteattr(ln.label)}><mxGeometry as="geometry"><Array as="points">'
            f'{pts}</Array></mxGeometry></{tag}>')


#: The Scilab script shipped with the models (``ch6_scopes.sce``): executed once,
#: it labels every Scope window after each run (see its first lines).
SCOPES_SCRIPT_NAME = "ch6_scopes.sce"
SCOPES_SCRIPT = r"""// ch6_scopes.sce: labels the Scope windows of the book's Xcos models.
// Scilab's scopes label their axes "t" and "y" and have no legend. Once per Scilab
// session, exec("ch6_scopes.sce", -1); then open a model and press Start: after each
// run every Scope window gets its time axis label, each plot a y label from the
// signals shown (their units in parentheses) and a legend, one entry per signal.
// What it writes comes from the model: a Scope's input port labels ("x (m); v (m/s)");
// the time axis is "Time (s)", or what a context line "// ch6_xlabel: Time" says.
// It registers itself in post_xcos_simulate, the list of functions Xcos calls after
// a simulation (xcos_simulate.sci), the GUI's Start included.

function ch6_label_scopes(%cpr, scs_m, needcompile)
    xl = "Time (s)";
    for c = scs_m.props.context(:)'
        if part(c, 1:15) == "// ch6_xlabel: " then
            xl = part(c, 16:length(c));
        end
    end
    ch6_label_objs(scs_m.objs, %cpr.cor, xl);
endfunction

function ch6_label_objs(objs, cor, xl)
    for k = 1:length(objs)
        o = objs(k);
        if typeof(o) <> "Block" then
            continue
        end
        if typeof(o.model.rpar) == "diagram" then
            ch6_label_objs(o.model.rpar.objs, cor(k), xl);
            continue
        end
        if and(o.gui <> ["CSCOPE", "CMSCOPE"]) then
            continue
        end
        win = o.model.ipar(1);
        if win < 0 then
            win = 20000 + cor(k);
        end
        if and(winsid() <> win) then
            continue
        end
        f = findobj("figure_id", win);
        ax = f.children(f.children.type == "Axes");
        ys = [];
        for i = 1:size(ax, "*")
            b = ax(i).axes_bounds;
            ys(i) = b(2);
        end
        [ys, top] = gsort(ys, "g", "i");
        labs = o.graphics.in_label;
        for i = 1:min(size(ax, "*"), size(labs, "*"))
            ch6_label_axes(ax(top(i)), xl, labs(i));
        end
    end
endfunction

function ch6_label_axes(a, xl, lab)
    if lab == "" then
        return
    end
    a.x_label.text = xl;
    entries = strsplit(lab, "; ");
    names = entries;
    units = emptystr(entries);
    for i = 1:size(entries, "*")
        [s, e, m, tok] = regexp(entries(i), "/^(.*) \(([^()]*)\)$/");
        if size(tok, "*") == 2 then
            names(i) = tok(1);
            units(i) = tok(2);
        end
    end
    if units(1) <> "" & and(units == units(1)) then
        a.y_label.text = strcat(names, ", ") + " (" + units(1) + ")";
    else
        a.y_label.text = strcat(entries, ", ");
    end
    old = a.children(a.children.type == "Legend");
    if old <> [] then
        delete(old);
    end
    curves = a.children(a.children.type == "Polyline");
    n = min(size(curves, "*"), size(names, "*"));
    if n > 0 then
        legend(curves(1:n), names(1:n));
    end
endfunction

if ~isdef("post_xcos_simulate") then
    post_xcos_simulate = list("ch6_label_scopes");
elseif type(post_xcos_simulate) == 15 then
    ch6_known = %f;
    for ch6_f = post_xcos_simulate
        ch6_known = ch6_known | ch6_f == "ch6_label_scopes";
    end
    if ~ch6_known then
        post_xcos_simulate($+1) = "ch6_label_scopes";
    end
    clear ch6_known ch6_f
else
    ch6_previous_post_xcos_simulate = post_xcos_simulate;
    post_xcos_simulate = list("ch6_previous_post_xcos_simulate", "ch6_label_scopes");
end
"""


# -- the page's parameters: the context, and dialogs written as expressions -------------
def context_lines(context: dict) -> list[str]:
    """The diagram's context as Scilab statements (``J = 2``, ``b = 0.5``), one per
    parameter of the page, in the order of its table."""
    return [f"{name} = {num(v)}" for name, v in context.items()]


def time_label(time_unit: str) -> str:
    """The time axis label of the Scope windows: "Time (s)", "Time" for a
    dimensionless system."""
    return "Time (s)" if time_unit == "s" else "Time" if time_unit == "1" else \
        f"Time ({time_unit})"


def context_xml(context: dict, time_unit: str = "s") -> str:
    """The ``<Array as="context">`` of a diagram: its parameters, so that a block
    dialog can say ``-b/J`` and ``scicos_simulate(scs_m, list(), struct("b", 1),
    "nw")`` runs the model with another ``b``. Time not in seconds adds the comment
    line ``// ch6_xlabel: Time``, the time axis label ``ch6_scopes.sce`` writes (the
    context is the one place of a diagram that Xcos keeps as written)."""
    lines = context_lines(context)
    if time_unit != "s":
        lines.append(f"// ch6_xlabel: {time_label(time_unit)}")
    body = "".join(f'<add value={quoteattr(c)}/>' for c in lines)
    return f'<Array as="context" scilabClass="String[]">{body}</Array>'


def use_expressions(b: Block, xb: XBlock, context: dict) -> None:
    """Write each dialog entry of ``xb`` that shows a parameter of ``b`` held as a
    :class:`ch6.params.Value` as its expression (``-b/J`` in place of ``-0.25``). An
    entry is matched by the number it shows, and only where that is unambiguous: the
    entries showing a number are as many as the Values showing it (then paired in
    order). A masked superblock (its dialog feeds its own context) keeps its numbers.
    Xcos evaluates the expressions in the diagram's context (:func:`context_xml`): an
    expression naming a parameter the context lacks (a subsystem exported on its own
    has none) is not written."""
    from ..params import Value
    if xb.child is not None:
        return
    names = set(context)

    def known(expr: str) -> bool:
        return set(re.findall(r"(?<![\d.])[A-Za-z_]\w*", expr)) <= names
    values: dict[str, list[str]] = {}
    for v in b.params.values():
        if isinstance(v, Value) and np.ndim(v) == 0 and math.isfinite(v) and known(
                v.expr):
            values.setdefault(num(v), []).append(v.expr)
        elif isinstance(v, (list, tuple, np.ndarray)) and np.size(v) > 0:
            a = np.atleast_2d(np.asarray(v, dtype=object))
            if not any(isinstance(x, Value) for x in a.ravel()):
                continue
            for m in (a, a.reshape(-1, 1)) if a.shape[0] == 1 else (a,):
                ex = mat_expr(m)
                if known(ex):
                    values.setdefault(mat(m), []).append(ex)
    for shown, exprs in values.items():
        slots = [i for i, e in enumerate(xb.exprs) if e == shown]
        if len(slots) == len(exprs):
            for i, ex in zip(slots, exprs):
                xb.exprs[i] = ex


def content_xml(diagram, t_end: float, h: float, ranges: dict | None = None) -> str:
    """The ``content.xml`` of the ``.zcos`` (also a valid ``.xcos`` file)."""
    return _content(diagram, t_end, h, ranges)[0]


def _content(diagram, t_end: float, h: float,
             ranges: dict | None = None) -> tuple[str, list]:
    if not (t_end > 0 and h > 0):
        raise XcosError(f"{diagram.title!r}: t_end and h must be positive")
    ctx = _Context(_widths(diagram), float(t_end), float(h), ranges=ranges)
    ctx.params = dict(getattr(diagram, "context", {}))
    ctx.top = diagram
    xd = _convert(diagram, ctx)
    ids = _Ids()
    body = _diagram_xml(xd, ids, "0:1:0", "0:2:0")
    head = (f'<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<XcosDiagram debugLevel="0" finalIntegrationTime="{_f(t_end)}" '
            f'integratorAbsoluteTolerance="1.0E-6" integratorRelativeTolerance="1.0E-6" '
            f'toleranceOnTime="1.0E-10" maxIntegrationTimeInterval="{_f(t_end)}" '
            f'maximumStepSize="{_f(h)}" realTimeScaling="0.0" solver="{SOLVER_RK4}.0" '
            f'background="-1" gridEnabled="1" title={quoteattr(diagram.title)}>\n'
            f'<!-- written by ch6.diagram.xcos -->\n'
            f'{context_xml(getattr(diagram, "context", {}), getattr(diagram, "time_unit", "s"))}\n'
            f'<mxGraphModel as="model"><root>\n')
    tail = ('\n</root></mxGraphModel>\n<mxCell as="defaultParent" id="0:2:0" '
            'parent="0:1:0"/>\n</XcosDiagram>\n')
    return head + "\n".join(body) + tail, ctx.taps


_MANIFEST = ('<?xml version="1.0" encoding="UTF-8" standalone="no"?>\n'
             '<manifest:manifest xmlns:manifest="urn:scilab:xcos:xmlns:manifest:0.1">\n'
             f' <manifest:file-entry manifest:full-path="/" manifest:media-type="{MIME}" '
             'manifest:version="0.2"/>\n'
             ' <manifest:file-entry manifest:full-path="content.xml" '
             'manifest:media-type="text/xml"/>\n'
             ' <manifest:file-entry manifest:full-path="dictionary/dictionary.ser" '
             'manifest:media-type="bin/ser"/>\n'
             '</manifest:manifest>\n')


def zcos_bytes(diagram, t_end: float, h: float, ranges: dict | None = None) -> bytes:
    """The ``.zcos`` file of ``diagram`` (final time ``t_end``, fixed step ``h``;
    ``ranges``: the Scopes' y ranges, see :func:`scope_ranges`)."""
    return zcos_and_taps(diagram, t_end, h, ranges)[0]


def zcos_and_taps(diagram, t_end: float, h: float, ranges: dict | None = None
                  ) -> tuple[bytes, list[tuple[str, str, int]]]:
    """:func:`zcos_bytes` and :func:`taps` from one conversion."""
    xml, taps_ = _content(diagram, t_end, h, ranges)
    buf = io.BytesIO()
    date = (2026, 1, 1, 0, 0, 0)             # fixed: the same bytes on every build
    with zipfile.ZipFile(buf, "w") as z:
        for name, data, how in (("mimetype", MIME.encode(), zipfile.ZIP_STORED),
                                ("content.xml", xml.encode("utf-8"), zipfile.ZIP_DEFLATED),
                                ("dictionary/dictionary.ser", b"", zipfile.ZIP_STORED),
                                ("META-INF/manifest.xml", _MANIFEST.encode(),
                                 zipfile.ZIP_DEFLATED)):
            info = zipfile.ZipInfo(name, date)
            info.compress_type = how
            z.writestr(info, data)
    return buf.getvalue(), taps_


def write_zcos(diagram, path, t_end: float, h: float,
               ranges: dict | None = None) -> list[tuple[str, str, int]]:
    """Write ``diagram`` to ``path`` as a ``.zcos``; returns its To Workspace taps
    (see :func:`taps`)."""
    from pathlib import Path
    Path(path).write_bytes(zcos_bytes(diagram, t_end, h, ranges))
    return taps(diagram, t_end, h)


def taps(diagram, t_end: float, h: float) -> list[tuple[str, str, int]]:
    """(variable name, sink block, its input port) of each To Workspace written for a
    Scope input, and of each To Workspace block of the diagram (port 1)."""
    return _content(diagram, t_end, h)[1]


# -- a subsystem shown on its own ----------------------------------------------------------
def _subsystem_paths(diagram, prefix: str = ""):
    for b in diagram._blocks.values():
        if b.type == "Subsystem":
            inner = b.params["diagram"]
            yield prefix + b.name, inner
            yield from _subsystem_paths(inner, prefix + b.name + "/")


def held_inputs(sub, full) -> list | None:
    """The values the model ``full`` feeds the subsystem ``sub`` (a diagram equal,
    block for block, to one of its subsystems) at t = 0, per Inport number; None if
    ``full`` has no such subsystem."""
    want = sub.describe()
    path = next((p for p, inner in _subsystem_paths(full) if inner.describe() == want),
                None)
    if path is None:
        return None
    cd = full.compile()
    with np.errstate(all="ignore"):
        sig = cd._evaluate(0.0, cd.x0)
    ports = {int(b.params["port"]): f"{path}/{b.name}" for b in sub._blocks.values()
             if b.type == "Inport"}
    return [np.asarray(sig[(ports[k], 1)], dtype=float).tolist() for k in sorted(ports)]


def hold_inputs(sub, values: list):
    """``sub`` as a model that runs on its own: Inport k becomes a Constant
    ``values[k-1]`` (same name, place and displayed name); the rest is unchanged."""
    from .description import Diagram
    d = Diagram(sub.title)
    for b in sub._blocks.values():
        if b.type == "Inport":
            d.add(b.name, "Constant", at=b.at, flip=b.flip, display_name=b.shown_name,
                  value=values[int(b.params["port"]) - 1])
        else:
            d.add(b.name, b.type, at=b.at, flip=b.flip, display_name=b.display_name,
                  **b.params)
    for w in sub._wires:
        d.connect(f"{w.src}:{w.src_port}", f"{w.dst}:{w.dst_port}", label=w.label)
    return d


def runnable(diagram, models=()) -> tuple[Any, str]:
    """The diagram to write as a ``.zcos`` that runs, and a note saying what it is.

    A diagram that compiles is itself (note ""). A subsystem shown on its own (free
    Inports: Xcos hangs simulating such a file) is written with its inputs as sources,
    held at the values one of ``models`` (the page's full models) feeds it at t = 0;
    with no such model it is an :class:`XcosError`.
    """
    try:
        diagram.compile()
        return diagram, ""
    except DiagramError:
        pass
    for full in models:
        try:
            values = held_inputs(diagram, full)
        except DiagramError:
            continue
        if values is not None:
            held = hold_inputs(diagram, values)
            held.compile()
            return held, (f"the subsystem {diagram.title!r} of {full.title!r} on its "
                          f"own: its inputs are Constants at the values the full model "
                          f"feeds it at t = 0")
    raise XcosError(f"{diagram.title!r} does not run on its own (free Inports) and no "
                    f"model given contains it: Xcos would hang simulating it; give the "
                    f"full model it belongs to")
