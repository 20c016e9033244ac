"""ch6.diagram.render: the picture, byte-stable SVG with text kept as text."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np


ROOT = Path(__file__).resolve().parents[2]


def test_svg_keeps_text_and_is_byte_stable(mass_spring_damper):
    a, b = mass_spring_damper().svg(), mass_spring_damper().svg()
    assert a == b and a.startswith("<?xml")
    assert "<text" in a and "int_v" in a and "<dc:date>" not in a


def test_picture_is_stable(tmp_path, mass_spring_damper):
    """Golden check: the picture of a small diagram is pixel-stable (tolerance for fonts)."""
    import matplotlib.image as mpimg
    golden = ROOT / "tests" / "data" / "diagram_golden.png"
    png = mass_spring_damper().png()
    got = mpimg.imread(io.BytesIO(png), format="png")
    want = mpimg.imread(golden, format="png")
    assert got.shape == want.shape, ("the diagram's picture changed size; regenerate "
                                     "tests/data if intended")
    assert np.sqrt(np.mean((got - want) ** 2)) < 0.01


def test_svg_accents_are_spacing_characters(good):
    """rsvg-convert (make pdf) draws a lone combining dot on a dotted circle."""
    from ch6.diagram.render import svg

    text = svg(good)
    assert "\u0307" not in text and "\u0308" not in text
    assert ">\u02d9</tspan>" in text                     # the dot of the label x_dot


def test_a_branch_draws_only_its_own_part():
    """The layout repeats the shared part of a branching signal in each wire; drawn
    again it would look bold, so each wire draws from where it leaves the others."""
    from ch6.diagram.render import _new_part

    trunk = [(0.0, 0.0), (1.0, 0.0), (1.0, -3.0), (0.0, -3.0)]
    drawn = list(zip(trunk, trunk[1:]))
    branch = [(0.0, 0.0), (1.0, 0.0), (1.0, -4.0), (5.0, -4.0)]
    assert _new_part(branch, drawn) == [(1.0, -3.0), (1.0, -4.0), (5.0, -4.0)]
    assert _new_part(trunk, []) == trunk


def test_text_is_measured_as_it_is_drawn_whatever_the_page_sets(mass_spring_damper):
    # measure() sets the diagram's font settings itself (geometry.FONT_RC, which the
    # renderer's RC includes, and the font given to each text): a page that sets another
    # mathtext font or font family gets the same block sizes and the same picture
    import matplotlib

    from ch6.diagram import geometry, render

    text = "$\\dot{x}$ = v\nGain"
    assert geometry.FONT_RC.items() <= render.RC.items()
    geometry.measure.cache_clear()
    plain = geometry.measure(text, 10.0)
    geometry.measure.cache_clear()
    page = {"mathtext.fontset": "cm", "font.family": "serif"}
    with matplotlib.rc_context(page):
        assert geometry.measure(text, 10.0) == plain
    geometry.measure.cache_clear()
    d = mass_spring_damper()          # its wire labels are mathtext
    svg = d.svg()
    geometry.measure.cache_clear()
    with matplotlib.rc_context(page):
        assert d.svg() == svg
    geometry.measure.cache_clear()
