"""ch6.diagram.glyphs: numbers and Fcn expressions as mathtext in the icons."""

from __future__ import annotations

from pathlib import Path

import pytest


ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("expr, tex", [
    ("97.3*u^3 + 4.2*u", r"$97.3\cdot u^{3} + 4.2\cdot u$"),
    ("4500*u/sqrt(u^2 + 1)", r"$4500\cdot u/\sqrt{u^{2} + 1}$"),
    ("((u - 0.3)^2 + 1^2)^(-0.5)", r"$((u - 0.3)^{2} + 1^{2})^{-0.5}$"),
    ("u(1)*u(2)^(1/4)", r"$u_{1}\cdot u_{2}^{1/4}$"),
])
def test_fcn_expressions_are_drawn_as_math(expr, tex):
    from matplotlib.mathtext import MathTextParser
    from ch6.diagram.glyphs import math_expr as _math_expr
    assert _math_expr(expr) == tex
    MathTextParser("path").parse(tex)          # mathtext can typeset it


def test_numbers_in_icons_have_short_exponents_with_a_sign_not_an_operator():
    from ch6.diagram.glyphs import num

    assert [num(v) for v in (1.4262e10, 2.527e-5, -0.25, 1500.0)] == [
        "1.426e10", "2.527e{-}5", "-0.25", "1500"]
