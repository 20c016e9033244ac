"""Text for block icons: numbers, polynomials and Fcn expressions as mathtext.

Each block type's ``glyph`` (:mod:`ch6.diagram.blocktypes`) writes its icon with these.
Numbers are shortened for the picture (the text listing keeps them in full); a Fcn
expression is typeset as mathtext (powers raised, roots drawn, products as dots).
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np


def num(v: Any) -> str:
    """A number for mathtext, to 4 significant digits."""
    v = float(v)
    if v == np.inf:
        return r"\infty"
    if v == -np.inf:
        return r"-\infty"
    s = f"{v:.4g}"
    if "e" in s:                   # 1.426e+10 -> 1.426e10, 6.814e-08 -> 6.814e{-}8
        mantissa, exponent = s.split("e")
        # braced, the exponent's minus is a sign in mathtext, not an operator with
        # spaces around it (2.527e - 5)
        s = f"{mantissa}e{int(exponent)}".replace("e-", "e{-}")
    return s


def poly(c: Any) -> str:
    """Polynomial coefficients (highest power first) as mathtext in s."""
    c = [float(x) for x in np.atleast_1d(c)]
    n = len(c) - 1
    terms = []
    for i, a in enumerate(c):
        p = n - i
        if a == 0:
            continue
        mag = num(abs(a))
        s = "" if p == 0 else ("s" if p == 1 else f"s^{p}")
        coef = mag if (p == 0 or mag != "1") else ""
        terms.append(("-" if a < 0 else "+") + coef + s)
    return "".join(terms).lstrip("+") or "0"


def _group(text: str, i: int) -> int:
    """Index just past the bracket group that opens at ``text[i] == "("``."""
    depth = 0
    for j in range(i, len(text)):
        depth += {"(": 1, ")": -1}.get(text[j], 0)
        if depth == 0:
            return j + 1
    return len(text)


def _short_numbers(expr: str) -> str:
    """Number literals with more than 6 significant digits shortened."""
    return re.sub(r"(?<![\w.])\d+\.\d{5,}(?:e[-+]?\d+)?",
                  lambda m: f"{float(m.group(0)):.6g}", expr)


def math_expr(expr: str) -> str:
    """A Simulink Fcn expression as mathtext: powers raised, roots drawn, products as
    dots."""
    e = re.sub(r"\bu\s*\(\s*(\d+)\s*\)", r"u_{\1}", _short_numbers(expr))
    e = e.replace(" ", "")
    out, i = [], 0
    while i < len(e):
        if e.startswith("sqrt(", i):
            j = _group(e, i + 4)
            out.append(r"\sqrt{" + math_expr(e[i + 5:j - 1]).strip("$") + "}")
            i = j
        elif e[i] == "^":
            if i + 1 < len(e) and e[i + 1] == "(":
                j = _group(e, i + 1)
                inner = math_expr(e[i + 2:j - 1]).strip("$")
            else:
                m = re.match(r"[-+]?[\w.]+", e[i + 1:])
                j = i + 1 + (m.end() if m else 0)
                inner = e[i + 1:j]
            out.append("^{" + inner + "}")
            i = j
        elif e[i] == "*":
            out.append(r"\cdot ")
            i += 1
        elif e[i] in "+-" and i > 0 and e[i - 1] not in "(^e":
            out.append(f" {e[i]} ")
            i += 1
        else:
            out.append(e[i])
            i += 1
    text = "".join(out).replace("exp(", r"\exp(")
    return f"${text}$"
