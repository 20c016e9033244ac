"""Math operations: Gain, Sum, Product, Fcn, Math Function, Sign, Abs."""

from __future__ import annotations

import re
from typing import Any, Callable

import numpy as np

from ... import blocks as B
from ..base import DiagramError
from ..glyphs import math_expr, num
from ._spec import REQUIRED, BlockType, by_function

FCN_FUNCS = {"sin": np.sin, "cos": np.cos, "tan": np.tan, "exp": np.exp, "log": np.log,
             "sqrt": np.sqrt, "abs": np.abs, "sign": np.sign, "tanh": np.tanh,
             "atan": np.arctan, "pi": np.pi}


def compile_fcn(name: str, expression: str) -> Callable:
    """Simulink Fcn syntax -> a numpy function of u (scalar, or a vector for u(k))."""
    if not isinstance(expression, str) or not expression.strip():
        raise DiagramError(f"Fcn block {name!r}: expression must be a non-empty string "
                           f"in u, e.g. '97.3*u^3 + 4.2*u'")
    py = re.sub(r"\bu\s*\(\s*(\d+)\s*\)", lambda m: f"u[{int(m.group(1)) - 1}]",
                expression)
    py = py.replace("^", "**")
    names = set(re.findall(r"[A-Za-z_]\w*", py)) - {"u"} - set(FCN_FUNCS)
    if names:
        raise DiagramError(f"Fcn block {name!r}: unknown name(s) {sorted(names)} in "
                           f"{expression!r}; use u (or u(1), u(2), ...), numbers and "
                           f"{sorted(FCN_FUNCS)}")
    try:
        code = compile(py, f"<Fcn {name}>", "eval")
    except SyntaxError as exc:
        raise DiagramError(f"Fcn block {name!r}: cannot parse {expression!r} "
                           f"({exc.msg})") from None
    env = {"__builtins__": {}, **FCN_FUNCS}

    def fcn(u: Any) -> Any:
        return eval(code, env, {"u": u})

    return fcn


def signed_sum(signs: str, values: list) -> Any:
    """``values`` added or subtracted by ``signs`` (``|`` ignored)."""
    total = 0.0
    for s, v in zip(signs.replace("|", ""), values):
        total = total + v if s == "+" else total - v
    return total


def _product(ops: str, values: list) -> Any:
    total = 1.0
    for s, v in zip(ops, values):
        total = total * v if s == "*" else total / v
    return total


def _check_gain(b) -> None:
    g = np.asarray(b.params["gain"], dtype=float)
    if g.ndim > 2 or not np.all(np.isfinite(g)):
        raise DiagramError(f"Gain block {b.name!r}: gain must be a finite scalar or "
                           f"matrix")


def _gain(b, t, u) -> list:
    g = b.params["gain"]
    return [np.asarray(g) @ np.asarray(u[0]) if np.ndim(g) == 2 else g * u[0]]


def _check_sum(b) -> None:
    signs = b.params.get("signs")
    if (not isinstance(signs, str) or set(signs) - set("+-|")
            or not signs.replace("|", "")):
        raise DiagramError(f"Sum block {b.name!r}: signs must be a string of '+' and "
                           f"'-' (one per input), got {signs!r}")


def _check_product(b) -> None:
    ins = b.params.get("inputs")
    if not isinstance(ins, str) or set(ins) - set("*/") or not ins:
        raise DiagramError(f"Product block {b.name!r}: inputs must be a string of '*' "
                           f"and '/', got {ins!r}")


def _check_fcn(b) -> None:
    b.fcn = compile_fcn(b.name, b.params["expression"])


_MATH_FUNCTION = {"square": "$u^2$", "sqrt": r"$\sqrt{u}$", "exp": "$e^u$",
                  "log": r"$\ln u$", "log10": r"$\log_{10} u$", "reciprocal": "$1/u$"}


def _math_glyph(p: dict) -> tuple[str, str]:
    return (_MATH_FUNCTION.get(p["function"]) or f"$u^{{{num(p['exponent'])}}}$"), ""


TYPES = [
    BlockType(
        "Gain", "math", {"gain": REQUIRED}, "multiplication (K*u, or K @ u)",
        "a product `k * u`", check=_check_gain, output=_gain,
        derivative=lambda p, t, d_in, n: p["gain"] * d_in(0),
        glyph=lambda p: ((f"${num(p['gain'])}$" if np.ndim(p["gain"]) == 0 else "$K$"),
                         "")),
    BlockType(
        "Sum", "math", {"signs": "++"}, "addition",
        "`u1 + u2 - u3` (the signs of the block)",
        n_in=lambda p: len(p["signs"].replace("|", "")), check=_check_sum,
        output=lambda b, t, u: [signed_sum(b.params["signs"], u)],
        derivative=lambda p, t, d_in, n: signed_sum(p["signs"],
                                                    [d_in(k) for k in range(n)])),
    BlockType(
        "Product", "math", {"inputs": "**"}, "multiplication / division",
        "`u1 * u2` (`u1 / u2` for a `/` input)", n_in=lambda p: len(p["inputs"]),
        check=_check_product, output=lambda b, t, u: [_product(b.params["inputs"], u)],
        glyph=lambda p: (("$\\times$" if "/" not in p["inputs"] else ""), "")),
    BlockType(
        "Fcn", "math", {"expression": REQUIRED}, "a Python function of u",
        "a Python expression in `u`: `^` is `**`, `sin` is `np.sin`",
        check=_check_fcn, output=lambda b, t, u: [b.fcn(u[0])],
        glyph=lambda p: (math_expr(p["expression"]), "")),
    BlockType(
        "Math Function", "math", {"function": "square", "exponent": None},
        "ch6.blocks.math_function", "{py:func}`ch6.blocks.math_function`",
        check=by_function(lambda p: B.math_function(1.0, p["function"], p["exponent"])),
        output=lambda b, t, u: [B.math_function(u[0], b.params["function"],
                                                b.params["exponent"])],
        glyph=_math_glyph),
    BlockType(
        "Sign", "math", {}, "ch6.blocks.sign", "{py:func}`ch6.blocks.sign`",
        output=lambda b, t, u: [B.sign(u[0])], glyph=lambda p: ("sgn", "")),
    BlockType(
        "Abs", "math", {}, "ch6.blocks.abs_block", "{py:func}`ch6.blocks.abs_block`",
        output=lambda b, t, u: [B.abs_block(u[0])], glyph=lambda p: ("$|u|$", "")),
]
