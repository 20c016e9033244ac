"""Geometry: the data model of a placed diagram (drawing units, y up).

A :class:`Layout` holds only numbers and strings: the placed blocks
(:class:`BlockLayout`, with their :class:`Port` s and :class:`Text` s), the wires
(:class:`WireLayout`), the branch dots and the signal labels. The layout stage
(:mod:`ch6.diagram.layout`, with :mod:`~ch6.diagram.icons`, :mod:`~ch6.diagram.route`
and :mod:`~ch6.diagram.labels`) fills it; the renderer, the lint and the Xcos exporter
read it. Here too are the scale, the grid, the fonts and :func:`measure` (the size of a
text as matplotlib sets it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

#: Inches per drawing unit, and points per unit: the picture is drawn at this scale.
INCH_PER_UNIT = 0.4
PT_PER_UNIT = 72 * INCH_PER_UNIT
#: The routing grid: ports, block centres and wires lie on it.
GRID = 0.25
#: Font sizes (points): block icons, names and parameters under blocks, wire labels.
FONT_ICON, FONT_NAME, FONT_LABEL, FONT_PORT = 10.0, 9.0, 10.0, 9.0
PORT_PITCH = 2 * GRID          # between neighbouring ports of a block
R_SUM = 0.3                    # radius of a round Sum
#: The arrowhead at the end of a wire (drawing units): its length and half width.
ARROW_LEN, ARROW_HALF = 0.2, 0.075
NAME_COLOR, PARAM_COLOR, LABEL_COLOR = "#555555", "#333333", "#1f3f7a"
#: The font of every text (given to each text itself), and the mathtext font under
#: which a text is both measured (:func:`measure`) and drawn (the renderer's ``RC``
#: includes it): the same sizes whatever the page's own rcParams. (Not ``font.family``:
#: matplotlib caches its font lookups per ``font.*`` setting, so leaving those as the
#: page has them shares one set of lookups between the diagram and the page's plots.)
FONT = "DejaVu Sans"
FONT_RC = {"mathtext.fontset": "dejavusans"}


class _Centred:
    """A thing placed by its centre (x, y) and size (w, h)."""

    @property
    def box(self) -> tuple[float, float, float, float]:
        """(left, bottom, right, top)."""
        return (self.x - self.w / 2, self.y - self.h / 2,
                self.x + self.w / 2, self.y + self.h / 2)


@dataclass
class Text(_Centred):
    """A text centred at (x, y), ``w`` by ``h`` drawing units at ``size`` points."""

    x: float
    y: float
    text: str
    size: float
    w: float
    h: float
    color: str = "black"
    owner: str = ""            # the block or signal it belongs to


@dataclass
class Port:
    x: float
    y: float
    side: str                  # the side of the block it is on: W, E, N or S


@dataclass
class BlockLayout(_Centred):
    """A placed block: centre, size, shape, ports, and what is in and under it."""

    name: str
    type: str
    x: float
    y: float
    w: float
    h: float
    shape: str                 # box, round, triangle, circle, bar
    flip: bool
    inputs: list[Port]
    outputs: list[Port]
    texts: list[Text] = field(default_factory=list)       # in the icon
    captions: list[Text] = field(default_factory=list)    # name and parameters under it
    lines: list[list[tuple[float, float]]] = field(default_factory=list)  # icon lines
    marks: list[tuple[float, float]] = field(default_factory=list)        # contacts


@dataclass
class WireLayout:
    """One wire: output port ``src:src_port`` to input port ``dst:dst_port``. Its
    polyline runs from the output port to the input port (a wire that branches off
    another of the same signal repeats the shared part); the arrowhead is at the end."""

    src: str
    src_port: int
    dst: str
    dst_port: int
    points: list[tuple[float, float]]

    @property
    def signal(self) -> str:
        return f"{self.src}:{self.src_port}"


@dataclass
class Layout:
    title: str
    blocks: dict[str, BlockLayout]
    wires: list[WireLayout]
    dots: list[tuple[float, float]]          # branch points
    labels: list[Text]                        # signal labels (owner: the signal)
    bounds: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    @property
    def width_in(self) -> float:
        return (self.bounds[2] - self.bounds[0]) * INCH_PER_UNIT

    @property
    def height_in(self) -> float:
        return (self.bounds[3] - self.bounds[1]) * INCH_PER_UNIT


def crossing_points(lay: Layout, eps: float = 1e-6) -> list[tuple[float, float]]:
    """Where wires of two signals cross, straight across (each point once)."""
    segs = [(w.signal, a, b) for w in lay.wires for a, b in zip(w.points, w.points[1:])]
    out = []
    for i, (s, a, b) in enumerate(segs):
        for r, c, d in segs[i + 1:]:
            if s == r:
                continue
            ha, hc = abs(a[1] - b[1]) < eps, abs(c[1] - d[1]) < eps
            if ha == hc:
                continue
            (h0, h1), (v0, v1) = ((a, b), (c, d)) if ha else ((c, d), (a, b))
            x, y = v0[0], h0[1]
            if (min(h0[0], h1[0]) + eps < x < max(h0[0], h1[0]) - eps
                    and min(v0[1], v1[1]) + eps < y < max(v0[1], v1[1]) - eps):
                out.append((x, y))
    return list(dict.fromkeys(out))


# -- text sizes ------------------------------------------------------------------------
@lru_cache(maxsize=4096)
def measure(text: str, size: float) -> tuple[float, float]:
    """Width and height (drawing units) of ``text`` set at ``size`` points, as
    matplotlib sets it (mathtext between dollars); lines split at newlines."""
    from matplotlib import rc_context
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import text_to_path

    w = h = 0.0
    with rc_context(FONT_RC):
        prop = FontProperties(family=FONT, size=size)
        for line in text.split("\n"):
            lw, lh, _ = text_to_path.get_text_width_height_descent(
                line, prop, ismath="$" in line)
            w = max(w, float(lw))
            h += max(float(lh), 0.95 * size) + 0.25 * size
    return w / PT_PER_UNIT, h / PT_PER_UNIT


def text(x: float, y: float, s: str, size: float, color: str = "black",
         owner: str = "") -> Text:
    w, h = measure(s, size)
    return Text(x, y, s, size, w, h, color, owner)


def up(v: float, step: float) -> float:
    """``v`` rounded up to a multiple of ``step``."""
    return math.ceil(v / step - 1e-9) * step


def snap(v: float) -> float:
    return round(v / GRID) * GRID
