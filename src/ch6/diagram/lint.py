"""The layout lint: a diagram's picture checked from the router's own geometry.

Rules (each problem is one line naming the wires, blocks or labels and where):

* ``shared``: no two wires of different signals share a segment, and no wire of one
  signal turns or ends on a wire of another (it would read as a connection);
* ``block``: no wire runs through a block, its name or its parameters;
* ``label``: no label overlaps a wire, a block, a block's text or another label, and
  each signal label is nearer its own wire than any other wire (at most ``NEAR``);
* ``dot``: every branch point has a dot, and no dot is on an arrowhead;
* ``ends``: each wire runs from its output port to its input port and ends in a
  straight stub long enough for its one arrowhead;
* ``icon``: the text in a block's icon fits the icon (a Gain's value its triangle);
* ``text``: at the book's content width (``BOOK_PX``, the column of a 1280-px window)
  no text is smaller than ``MIN_TEXT_PX``.

Crossings of wires are counted, not forbidden. So are the *notes*, things that make a
picture harder to read without making it wrong (sizes in px at ``BOOK_PX``):

* ``dots``: two branch dots closer than ``NEAR_PX``;
* ``crossing``: a crossing closer than ``NEAR_PX`` to a branch dot or an arrowhead;
* ``collinear``: horizontal wires of two signals on one line with a gap under
  ``GAP_PX`` between them (they read as one wire);
* ``close``: wires of two signals side by side closer than ``CLOSE_PX`` (over more than
  their spacing).

The report's grade: A with no problem, crossing or note; B with crossings or notes
only; C with a problem. ``display(diagram)`` stores the report
in the diagram's output metadata and, the lint being strict (:data:`STRICT`, the
default), raises :class:`DiagramError` for a diagram with problems, so that a notebook
whose diagram reads badly fails. ``CH6_DIAGRAM_LINT=off`` in the environment turns that
off while a diagram's ``at=`` hints are being worked out (the report is still stored,
and the test of every stored diagram still fails on it).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from .base import DiagramError
from .geometry import ARROW_LEN, GRID, Layout, crossing_points

STRICT = os.environ.get("CH6_DIAGRAM_LINT", "strict").strip().lower() != "off"
BOOK_PX = 672.0                # the content column of the book at a 1280-px window
MIN_TEXT_PX = 9.0
NEAR_PX, GAP_PX, CLOSE_PX = 8.0, 12.0, 6.0
NEAR = 0.3
EPS = 1e-6


@dataclass
class LintReport:
    problems: list[str] = field(default_factory=list)
    crossings: int = 0
    min_text_px: float = 0.0
    width_px: float = 0.0
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def grade(self) -> str:
        """A: clean; B: crossings or notes, no problem; C: a problem."""
        if self.problems:
            return "C"
        return "B" if self.crossings or self.notes else "A"

    def summary(self) -> dict:
        """The report as JSON-ready data (stored in the diagram's output metadata)."""
        return {"ok": self.ok, "grade": self.grade, "crossings": self.crossings,
                "min_text_px": round(self.min_text_px, 1),
                "width_px": round(self.width_px), "problems": self.problems,
                "notes": self.notes}


def _pt(p) -> str:
    return f"({p[0]:.2f}, {p[1]:.2f})"


def _segments(lay: Layout):
    return [(w, a, b) for w in lay.wires for a, b in zip(w.points, w.points[1:])]


def _horizontal(a, b) -> bool:
    return abs(a[1] - b[1]) < EPS


def _on(p, a, b) -> bool:
    """Whether point p lies on segment a-b (ends included)."""
    return (min(a[0], b[0]) - EPS <= p[0] <= max(a[0], b[0]) + EPS
            and min(a[1], b[1]) - EPS <= p[1] <= max(a[1], b[1]) + EPS
            and abs((b[0] - a[0]) * (p[1] - a[1])
                    - (b[1] - a[1]) * (p[0] - a[0])) < EPS)


def _overlap(a, b, c, d) -> float:
    """Length two collinear axis-parallel segments share (0 if not collinear)."""
    if _horizontal(a, b) and _horizontal(c, d) and abs(a[1] - c[1]) < EPS:
        i = 0
    elif not _horizontal(a, b) and not _horizontal(c, d) and abs(a[0] - c[0]) < EPS:
        i = 1
    else:
        return 0.0
    lo = max(min(a[1 - i], b[1 - i]), min(c[1 - i], d[1 - i]))
    hi = min(max(a[1 - i], b[1 - i]), max(c[1 - i], d[1 - i]))
    return hi - lo


def _hits_box(a, b, box, pad: float = 0.0) -> bool:
    x0, y0, x1, y1 = box[0] - pad, box[1] - pad, box[2] + pad, box[3] + pad
    return (min(a[0], b[0]) < x1 - EPS and max(a[0], b[0]) > x0 + EPS
            and min(a[1], b[1]) < y1 - EPS and max(a[1], b[1]) > y0 + EPS)


def _boxes_hit(p, q) -> bool:
    return (p[0] < q[2] - EPS and p[2] > q[0] + EPS and p[1] < q[3] - EPS
            and p[3] > q[1] + EPS)


def _box_distance(box, a, b) -> float:
    """Distance from a box to an axis-parallel segment."""
    dx = max(box[0] - max(a[0], b[0]), min(a[0], b[0]) - box[2], 0.0)
    dy = max(box[1] - max(a[1], b[1]), min(a[1], b[1]) - box[3], 0.0)
    return (dx * dx + dy * dy) ** 0.5


def _wire(w) -> str:
    return f"wire {w.src}:{w.src_port} -> {w.dst}:{w.dst_port}"


def _shared(lay: Layout, out: list[str]) -> int:
    segs = _segments(lay)
    for i, (w, a, b) in enumerate(segs):
        for v, c, d in segs[i + 1:]:
            if w.signal != v.signal and _overlap(a, b, c, d) > EPS:
                out.append(f"shared: {_wire(w)} and {_wire(v)} run along the same line "
                           f"{_pt(a)}-{_pt(b)}")
    crossings = len(crossing_points(lay))
    for w in lay.wires:
        for p in w.points[1:-1]:
            for v, c, d in segs:
                if v.signal != w.signal and _on(p, c, d):
                    out.append(f"shared: {_wire(w)} turns on {_wire(v)} at {_pt(p)}")
    return crossings


def _through_blocks(lay: Layout, out: list[str]) -> None:
    for w, a, b in _segments(lay):
        for bl in lay.blocks.values():
            if _hits_box(a, b, bl.box):
                out.append(f"block: {_wire(w)} runs through block {bl.name!r} at "
                           f"{_pt(a)}-{_pt(b)}")
            for t in bl.captions + [t for t in bl.texts if not _inside(t.box, bl.box)]:
                if _hits_box(a, b, t.box):
                    out.append(f"block: {_wire(w)} runs through the text {t.text!r} of "
                               f"block {bl.name!r}")


def _inside(box, outer) -> bool:
    return (box[0] >= outer[0] - EPS and box[1] >= outer[1] - EPS
            and box[2] <= outer[2] + EPS and box[3] <= outer[3] + EPS)


def _labels(lay: Layout, out: list[str]) -> None:
    segs = _segments(lay)
    texts = [(bl.name, t) for bl in lay.blocks.values() for t in bl.texts + bl.captions]
    for i, t in enumerate(lay.labels):
        what = f"label {t.text!r} of signal {t.owner}"
        for w, a, b in segs:
            if _hits_box(a, b, t.box):
                out.append(f"label: {what} overlaps {_wire(w)}")
        for bl in lay.blocks.values():
            if _boxes_hit(t.box, bl.box):
                out.append(f"label: {what} overlaps block {bl.name!r}")
        for name, u in texts:
            if _boxes_hit(t.box, u.box):
                out.append(f"label: {what} overlaps the text {u.text!r} of {name!r}")
        for u in lay.labels[i + 1:]:
            if _boxes_hit(t.box, u.box):
                out.append(f"label: {what} overlaps label {u.text!r}")
        own = min((_box_distance(t.box, a, b) for w, a, b in segs
                   if w.signal == t.owner),
                  default=float("inf"))
        other = min((_box_distance(t.box, a, b) for w, a, b in segs
                     if w.signal != t.owner), default=float("inf"))
        if own > NEAR or other <= own:
            out.append(f"label: {what} is not by its wire (its wire {own:.2f} away, "
                       f"another {other:.2f})")


def _at(points, s: float) -> tuple[float, float] | None:
    """The point at arc length ``s`` along a polyline (None past its end)."""
    for a, b in zip(points, points[1:]):
        n = abs(b[0] - a[0]) + abs(b[1] - a[1])
        if s <= n + EPS:
            f = s / n if n else 0.0
            return (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f)
        s -= n
    return None


def _fork(p, q, step: float) -> tuple[float, float]:
    """Where two polylines from the same point part (to within ``step``)."""
    s, last = 0.0, p[0]
    while True:
        a, b = _at(p, s + step), _at(q, s + step)
        if a is None or b is None or not _same(a, b):
            return last
        s, last = s + step, a


def _same(p, q) -> bool:
    return abs(p[0] - q[0]) < 1e-4 and abs(p[1] - q[1]) < 1e-4


def _dots(lay: Layout, out: list[str]) -> None:
    wires = lay.wires
    for i, w in enumerate(wires):
        for v in wires[i + 1:]:
            if v.signal != w.signal:
                continue
            fork = _fork(w.points, v.points, GRID / 4)
            if not any(abs(fork[0] - d[0]) + abs(fork[1] - d[1]) < GRID / 2
                       for d in lay.dots):
                out.append(f"dot: {_wire(w)} and {_wire(v)} branch at {_pt(fork)} "
                           f"without a dot")
    for d in lay.dots:
        for w in wires:
            tip, before = w.points[-1], w.points[-2]
            if _box_distance((d[0], d[1], d[0], d[1]), tip, before) < 0.1 and \
                    abs(d[0] - tip[0]) + abs(d[1] - tip[1]) < ARROW_LEN + 0.15:
                out.append(f"dot: the branch dot at {_pt(d)} is on the arrowhead of "
                           f"{_wire(w)}")


def _ends(lay: Layout, out: list[str]) -> None:
    for w in lay.wires:
        src = lay.blocks[w.src].outputs[w.src_port - 1]
        dst = lay.blocks[w.dst].inputs[w.dst_port - 1]
        if not _same(w.points[0], (src.x, src.y)) or not _same(w.points[-1],
                                                                  (dst.x, dst.y)):
            out.append(f"ends: {_wire(w)} does not run from its output port to its "
                       f"input port")
            continue
        a, b = w.points[-2], w.points[-1]
        along = {"W": (1, 0), "E": (-1, 0), "N": (0, -1), "S": (0, 1)}[dst.side]
        n = max(abs(b[0] - a[0]), abs(b[1] - a[1]))
        if n < ARROW_LEN + 0.05 or not _same(((b[0] - a[0]) / n, (b[1] - a[1]) / n),
                                             along):
            out.append(f"ends: {_wire(w)} has no straight stub for its arrowhead")
    for w in lay.wires:
        for v in lay.wires:
            if _same(w.points[0], v.points[-1]):
                out.append(f"ends: {_wire(w)} starts where {_wire(v)} has its "
                           f"arrowhead")


def _icons(lay: Layout, out: list[str]) -> None:
    for bl in lay.blocks.values():
        if bl.shape == "circle":
            continue
        for t in bl.texts:
            x0, y0, x1, y1 = t.box
            fits = _inside(t.box, bl.box)
            if fits and bl.shape == "triangle":
                base = bl.box[2] if bl.flip else bl.box[0]
                far = x0 if bl.flip else x1
                room = bl.h / 2 * (1 - abs(far - base) / bl.w)
                fits = max(abs(y1 - bl.y), abs(y0 - bl.y)) <= room + EPS
            if not fits:
                out.append(f"icon: the text {t.text!r} does not fit block {bl.name!r}")


def min_text_px(lay: Layout) -> tuple[float, float]:
    """The smallest text (px) at the book's content width, and the picture's natural
    width (px; 96 px per inch, shown at most ``BOOK_PX`` wide)."""
    width_px = lay.width_in * 96
    px_per_pt = 96 / 72 * min(1.0, BOOK_PX / width_px)
    sizes = [t.size for bl in lay.blocks.values() for t in bl.texts + bl.captions]
    sizes += [t.size for t in lay.labels]
    return min(sizes, default=99.0) * px_per_pt, width_px


def _px_per_unit(lay: Layout) -> float:
    width_px = lay.width_in * 96
    return lay.width_in * 96 / max(lay.bounds[2] - lay.bounds[0], EPS) * min(
        1.0, BOOK_PX / max(width_px, EPS))


def _notes(lay: Layout) -> list[str]:
    """The notes (see the module docstring)."""
    unit = _px_per_unit(lay)
    out = []
    dots = lay.dots
    for i, p in enumerate(dots):
        for q in dots[i + 1:]:
            if _dist(p, q) * unit < NEAR_PX:
                out.append(f"dots: the branch dots at {_pt(p)} and {_pt(q)} are "
                           f"{_dist(p, q) * unit:.0f} px apart")
    tips = [w.points[-1] for w in lay.wires]
    for x in crossing_points(lay):
        near = [d for d in dots + tips if _dist(x, d) * unit < NEAR_PX]
        if near:
            out.append(f"crossing: wires cross at {_pt(x)}, {_dist(x, near[0]) * unit:.0f}"
                       f" px from a branch dot or an arrowhead")
    segs = _segments(lay)
    for i, (w, a, b) in enumerate(segs):
        for v, c, d in segs[i + 1:]:
            if w.signal == v.signal or _horizontal(a, b) != _horizontal(c, d):
                continue
            k = 1 if _horizontal(a, b) else 0         # the coordinate across them
            lo = max(min(a[1 - k], b[1 - k]), min(c[1 - k], d[1 - k]))
            hi = min(max(a[1 - k], b[1 - k]), max(c[1 - k], d[1 - k]))
            apart = abs(a[k] - c[k])
            if apart < EPS and k == 1 and 0 < lo - hi < GAP_PX / unit:
                out.append(f"collinear: {_wire(w)} and {_wire(v)} are on one line "
                           f"{(lo - hi) * unit:.0f} px apart at {_pt(a)}")
            elif EPS < apart < CLOSE_PX / unit and hi - lo > apart + EPS:
                out.append(f"close: {_wire(w)} and {_wire(v)} run "
                           f"{apart * unit:.0f} px apart at {_pt(a)}")
    return list(dict.fromkeys(out))


def _dist(p, q) -> float:
    return abs(p[0] - q[0]) + abs(p[1] - q[1])


def lint(lay: Layout) -> LintReport:
    """Check ``lay`` by the rules above."""
    out: list[str] = []
    crossings = _shared(lay, out)
    _through_blocks(lay, out)
    _labels(lay, out)
    _dots(lay, out)
    _ends(lay, out)
    _icons(lay, out)
    px, width = min_text_px(lay)
    if px < MIN_TEXT_PX - EPS:
        out.append(f"text: at {BOOK_PX:.0f} px the smallest text is {px:.1f} px (the "
                   f"picture is {width:.0f} px wide); split the model into subsystems "
                   f"or draw it taller")
    return LintReport(list(dict.fromkeys(out)), crossings, px, width, _notes(lay))


def check_strict(report: LintReport, title: str) -> None:
    """Raise :class:`DiagramError` for a failed lint when :data:`STRICT` is on."""
    if STRICT and not report.ok:
        listed = "\n  ".join(report.problems)
        raise DiagramError(f"diagram {title!r} fails the layout lint "
                           f"({len(report.problems)} problem(s)); change its at= hints "
                           f"(or split it into subsystems) until none is left:\n  "
                           f"{listed}")
