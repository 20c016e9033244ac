"""Rendering: a :class:`~ch6.diagram.geometry.Layout` drawn with matplotlib, SVG or PNG.

Nothing is placed here: every position comes from the layout. The SVG keeps text as
text (``svg.fonttype: none``: sharp at any zoom, searchable) and is byte-stable: a
fixed ``svg.hashsalt`` for its ids and no date.
"""

from __future__ import annotations

import io
import re
from functools import lru_cache

from .geometry import ARROW_HALF, ARROW_LEN, FONT, FONT_RC, INCH_PER_UNIT, Layout

LINE = 1.0                        # line width, points
DOT = 0.065
SUBSYSTEM_FILL = "#eef3fb"
EPS = 1e-9
RC = {"svg.fonttype": "none", "svg.hashsalt": "ch6.diagram", "svg.id": None,
      "figure.constrained_layout.use": False, **FONT_RC}


def _shape(ax, b) -> None:
    from matplotlib import patches

    x0, y0, x1, y1 = b.box
    style = dict(lw=LINE, ec="black", zorder=2)
    if b.shape == "circle":
        ax.add_patch(patches.Circle((b.x, b.y), b.w / 2, fc="white", **style))
    elif b.shape == "triangle":
        base, tip = (x1, x0) if b.flip else (x0, x1)
        ax.add_patch(patches.Polygon([(base, y1), (tip, b.y), (base, y0)], closed=True,
                                     fc="white", **style))
    elif b.shape == "round":
        ax.add_patch(patches.FancyBboxPatch((x0, y0), b.w, b.h, fc="white",
                                            boxstyle="round,pad=0,rounding_size=0.2",
                                            **style))
    else:
        fill = {"bar": "black", "box": "white"}[b.shape]
        if b.type == "Subsystem":
            fill = SUBSYSTEM_FILL
        ax.add_patch(patches.Rectangle((x0, y0), b.w, b.h, fc=fill, **style))


def _text(ax, t) -> None:
    ax.text(t.x, t.y, t.text, fontsize=t.size, fontfamily=FONT, color=t.color,
            ha="center", va="center", zorder=4)


def _arrowhead(ax, a, b) -> None:
    from matplotlib import patches

    dx, dy = b[0] - a[0], b[1] - a[1]
    n = max(abs(dx), abs(dy)) or 1.0
    ux, uy = dx / n, dy / n
    base = (b[0] - ux * ARROW_LEN, b[1] - uy * ARROW_LEN)
    pts = [b, (base[0] - uy * ARROW_HALF, base[1] + ux * ARROW_HALF),
           (base[0] + uy * ARROW_HALF, base[1] - ux * ARROW_HALF)]
    ax.add_patch(patches.Polygon(pts, closed=True, fc="black", ec="black", lw=0.5,
                                 zorder=3))


def _covered(a, b, segments) -> float:
    """How far from ``a`` towards ``b`` the axis-parallel segment a-b runs on
    ``segments`` without a gap (0: not at all)."""
    length = abs(b[0] - a[0]) + abs(b[1] - a[1])
    i = 0 if abs(a[1] - b[1]) < EPS else 1          # the coordinate that varies
    sign = 1.0 if b[i] >= a[i] else -1.0
    reach, grown = 0.0, True
    while grown and reach < length - EPS:
        grown = False
        for c, d in segments:
            if abs(c[1 - i] - a[1 - i]) > EPS or abs(d[1 - i] - a[1 - i]) > EPS:
                continue                              # not on the same line
            lo, hi = sorted(((c[i] - a[i]) * sign, (d[i] - a[i]) * sign))
            if lo <= reach + EPS and hi > reach + EPS:
                reach, grown = min(hi, length), True
    return reach


def _new_part(points, segments) -> list:
    """The part of a wire's polyline not yet drawn: a wire that branches off another of
    its signal repeats the shared part (see the layout), which drawn twice would look
    bold; it starts where the wire leaves ``segments``."""
    for k, (a, b) in enumerate(zip(points, points[1:])):
        reach = _covered(a, b, segments)
        length = abs(b[0] - a[0]) + abs(b[1] - a[1])
        if reach < length - EPS:
            t = reach / length
            start = (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t)
            return [start] + list(points[k + 1:])
    return list(points[-2:])


def draw(lay: Layout):
    """The picture of ``lay`` as a matplotlib Figure (not registered with pyplot)."""
    from matplotlib import patches
    from matplotlib.figure import Figure

    x0, y0, x1, y1 = lay.bounds
    fig = Figure(figsize=((x1 - x0) * INCH_PER_UNIT, (y1 - y0) * INCH_PER_UNIT),
                 facecolor="white")
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_axis_off()
    drawn: dict[str, list] = {}
    for w in lay.wires:
        segments = drawn.setdefault(w.signal, [])
        xs, ys = zip(*_new_part(w.points, segments))
        ax.plot(xs, ys, color="black", lw=LINE, solid_joinstyle="miter", zorder=1)
        segments.extend(zip(w.points, w.points[1:]))
        _arrowhead(ax, w.points[-2], w.points[-1])
    for b in lay.blocks.values():
        _shape(ax, b)
        for line in b.lines:
            xs, ys = zip(*line)
            ax.plot(xs, ys, color="black", lw=LINE, zorder=3)
        for m in b.marks:
            ax.add_patch(patches.Circle(m, 0.05, fc="white", ec="black", lw=LINE,
                                        zorder=4))
        for t in b.texts + b.captions:
            _text(ax, t)
    for d in lay.dots:
        ax.add_patch(patches.Circle(d, DOT, fc="black", ec="none", zorder=3))
    for t in lay.labels:
        _text(ax, t)
    return fig


def _save(lay: Layout, fmt: str, **kw) -> bytes:
    import matplotlib

    with matplotlib.rc_context(RC):
        fig = draw(lay)
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, facecolor="white", **kw)
    return buf.getvalue()


#: Mathtext writes an accent (``\\dot x``) as a combining character alone in its
#: ``<tspan>``; a renderer that shapes it on its own (rsvg-convert, which ``make pdf``
#: uses) draws it on a dotted circle. The spacing form of the same glyph draws the same
#: ink, shifted by the difference of the two glyphs' left bearings.
SPACING_ACCENTS = {"\u0307": "\u02d9", "\u0308": "\u00a8"}
_ACCENT_TSPAN = re.compile(r'<tspan x="(-?[0-9.]+)"( y="-?[0-9.]+" style="([^"]*)")>'
                           r'([\u0307\u0308])</tspan>')


@lru_cache(maxsize=None)
def _bearing_shift(accent: str, oblique: bool) -> float:
    """(combining - spacing) left bearing of ``accent``, in ems of the font."""
    from matplotlib import font_manager
    from matplotlib.ft2font import FT2Font
    try:
        from matplotlib.ft2font import LoadFlags
        no_hinting = LoadFlags.NO_HINTING
    except ImportError:                        # matplotlib < 3.10
        from matplotlib.ft2font import LOAD_NO_HINTING as no_hinting

    prop = font_manager.FontProperties(family=FONT,
                                       style="oblique" if oblique else "normal")
    font = FT2Font(font_manager.findfont(prop))
    font.set_size(100, 72)
    comb, spacing = (font.load_char(ord(c), flags=no_hinting)
                     for c in (accent, SPACING_ACCENTS[accent]))
    return (comb.horiBearingX - spacing.horiBearingX) / 64 / 100


def _spacing_accents(text: str) -> str:
    def swap(m: re.Match) -> str:
        size = float(re.search(r"font-size: ([0-9.]+)px", m.group(3)).group(1))
        shift = _bearing_shift(m.group(4), "oblique" in m.group(3)) * size
        x = f"{float(m.group(1)) + shift:f}".rstrip("0").rstrip(".")
        return f'<tspan x="{x}"{m.group(2)}>{SPACING_ACCENTS[m.group(4)]}</tspan>'
    return _ACCENT_TSPAN.sub(swap, text)


def svg(lay: Layout) -> str:
    """The picture as SVG text, the same bytes on every run (accents in their spacing
    form, :data:`SPACING_ACCENTS`)."""
    return _spacing_accents(_save(lay, "svg", metadata={"Date": None}).decode("utf-8"))


def png(lay: Layout, dpi: int = 110) -> bytes:
    return _save(lay, "png", dpi=dpi, metadata={"Software": None})
