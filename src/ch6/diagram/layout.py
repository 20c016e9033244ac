"""Layout: where every block, port, wire and label of a diagram goes, as plain data.

:func:`layout` places the blocks on the grid their ``at=(col, row)`` hints give (the
hints order the columns and rows; their spacing follows from what is in them: the
widest block of a column, the text under a block, the channels for the wires between
columns), then routes the wires (:mod:`ch6.diagram.route`) and places the signal
labels (:mod:`ch6.diagram.labels`); where swapping two inputs of a Sum (with their
signs) or of a Mux into a Scope leaves fewer crossing wires, it makes the swap in the
diagram and lays it out again (:func:`reorder_sums`). The result, a :class:`Layout`,
holds only numbers and strings (drawing units, y up), so that the renderer, the lint
and an exporter read the same geometry (:mod:`ch6.diagram.geometry`, whose names are
also importable from here).
"""

from __future__ import annotations

import json
from collections import OrderedDict
from copy import deepcopy
from dataclasses import dataclass, replace
from itertools import combinations
from typing import Any

import numpy as np


from .blocktypes import DiagramError, glyph
from .geometry import (FONT_ICON, FONT_NAME, FONT_PORT, GRID, NAME_COLOR, PARAM_COLOR,
                       PORT_PITCH, R_SUM, BlockLayout, Layout, Port, Text, WireLayout,
                       crossing_points, measure, snap, text, up)
from .icons import decorate
from .labels import place_labels
from .route import route

__all__ = ["layout", "SIZES", "Layout", "BlockLayout", "WireLayout", "Text", "Port",
           "measure", "text", "snap", "GRID", "reorder_sums"]

RECT_SUM = 0.75                # width of a rectangular Sum (inputs on one side)
CHANNEL = 1.5                  # least space between the blocks of neighbouring columns
ROW_PITCH = 2.0                # least distance between rows one hint apart
ROW_GAP = 0.75                 # least space between blocks stacked in one column
GAIN_MAX_W = 2.5               # widest Gain triangle; a longer value is drawn as -K-


# -- block sizes -----------------------------------------------------------------------
@dataclass
class _Size:
    w: float
    h: float
    shape: str
    icon: str
    caption: str
    below: float = 0.0        # height of the captions under the block
    half_w: float = 0.0       # half the width taken, captions included


def _gain_size(icon: str, tw: float, th: float) -> _Size:
    """A Gain's triangle: its value fits where the triangle is still th/2 + 0.04 high
    each side."""
    h = up(max(1.0, th + 0.5), 2 * GRID)
    return _Size(up(max(1.0, (0.1 + tw) / (1 - (th + 0.1) / h)), GRID), h,
                 "triangle", icon, "")


def _rect_sum(n_in: int) -> _Size:
    return _Size(RECT_SUM, up(max(1.0, n_in * PORT_PITCH), 2 * GRID), "box", "", "")


# Each sizing function: (block, icon, caption, icon text width and height, height of
# the ports) -> (size, caption).
def _sum(b, icon, caption, tw, th, ports_h):
    if b.n_in > 3:
        return _rect_sum(b.n_in), caption
    return _Size(2 * R_SUM, 2 * R_SUM, "circle", "", ""), caption


def _bar(b, icon, caption, tw, th, ports_h):
    return _Size(0.15, up(max(1.0, ports_h), 2 * GRID), "bar", "", ""), caption


def _port(b, icon, caption, tw, th, ports_h):
    return _Size(0.75, 0.5, "round", icon, ""), caption


def _gain(b, icon, caption, tw, th, ports_h):
    s = _gain_size(icon, tw, th)
    if s.w > GAIN_MAX_W:
        # Simulink's -K-: the value does not fit a triangle of the usual size, so
        # the triangle says -K- and the value is written under the block
        caption = "K = " + icon.strip("$").replace("{-}", "-").replace("-", "\u2212")
        s = _gain_size("-K-", *measure("-K-", FONT_ICON))
    return s, caption


def _subsystem(b, icon, caption, tw, th, ports_h):
    inner = b.params["diagram"]
    side = [measure(x, FONT_PORT)[0] for x in inner.port_names("Inport")] or [0.0]
    out = [measure(x, FONT_PORT)[0] for x in inner.port_names("Outport")] or [0.0]
    w = up(max(2.0, tw + max(side) + max(out) + 0.7), GRID)
    return _Size(w, up(max(1.0, ports_h, th + 0.4), 2 * GRID), "box", icon, ""), caption


def _box(b, icon, caption, tw, th, ports_h, w=None):
    """A rectangle around its icon text (a Divide's a little wider, for its x and
    ÷ marks), or ``w`` wide."""
    extra = 0.3 if b.type == "Product" and "/" in b.params["inputs"] else 0.0
    w = max(1.0, tw + 0.5 + extra) if w is None else w
    return _Size(up(w, GRID), up(max(1.0, ports_h, th + 0.4), 2 * GRID), "box", icon,
                 caption), caption


def _wide(w: float):
    return lambda *args: _box(*args, w=w)


#: Block type -> its sizing function (a test checks it covers every block type).
SIZES = {
    "Sum": _sum, "Mux": _bar, "Demux": _bar, "Inport": _port, "Outport": _port,
    "Gain": _gain, "Subsystem": _subsystem, "Manual Switch": _wide(1.25),
    "Scope": _wide(1.5),
    **{t: _box for t in ("Constant", "Clock", "Step", "Pulse Generator", "Sine Wave",
                         "Ramp", "Product", "Fcn", "Math Function", "Sign", "Abs",
                         "Saturation", "Dead Zone", "Coulomb & Viscous Friction",
                         "Integrator", "Transfer Fcn", "State-Space", "Derivative",
                         "To Workspace")},
}


def _size(b) -> _Size:
    icon, caption = glyph(b)
    tw, th = measure(icon, FONT_ICON) if icon else (0.0, 0.0)
    ports_h = max(b.n_in, b.n_out, 1) * PORT_PITCH
    s, caption = SIZES[b.type](b, icon, caption, tw, th, ports_h)
    s.caption = caption
    name_w, name_h = measure(b.shown_name, FONT_NAME) if _named(b) else (0.0, 0.0)
    cap_w, cap_h = measure(caption, FONT_NAME) if caption else (0.0, 0.0)
    s.below = (name_h + cap_h + 0.1) if (name_h or cap_h) else 0.0
    s.half_w = max(s.w, name_w, cap_w) / 2
    return s


def _named(b) -> bool:
    """Simulink shows every block's name; the book leaves out those of Sum, Mux and
    Demux (drawn as bare symbols, their names add nothing)."""
    return b.type not in ("Sum", "Mux", "Demux")


# -- placement -------------------------------------------------------------------------
def _columns(blocks, sizes, hint) -> dict[str, float]:
    """x of each column: each block at least CHANNEL (per hint unit) right of every
    block of an earlier column in its row band (hints less than a row apart), and
    every column right of the one before."""
    cols = sorted({hint[b.name][0] for b in blocks})
    xs: dict[float, float] = {}
    for i, c in enumerate(cols):
        x = xs[cols[i - 1]] + GRID if i else 0.0
        for b in (b for b in blocks if hint[b.name][0] == c):
            for a in blocks:
                ca, ra = hint[a.name]
                if ca < c and abs(ra - hint[b.name][1]) < 1 - 1e-9:
                    x = max(x, xs[ca] + sizes[a.name].half_w + CHANNEL * (c - ca)
                            + sizes[b.name].half_w)
        xs[c] = up(x, GRID)
    return {b.name: xs[hint[b.name][0]] for b in blocks}


def _rows(blocks, sizes, hint, x) -> dict[str, float]:
    """y of each row: at least ROW_PITCH per hint unit below the one above, and lower
    still where a block of the row would come closer than ROW_GAP to one above it."""
    rows = sorted({hint[b.name][1] for b in blocks})
    ys: dict[float, float] = {}
    placed: list = []
    for i, r in enumerate(rows):
        y = 0.0 if i == 0 else ys[rows[i - 1]] - ROW_PITCH * (r - rows[i - 1])
        members = [b for b in blocks if hint[b.name][1] == r]
        for b in members:
            sb = sizes[b.name]
            for a in placed:
                sa = sizes[a.name]
                if abs(x[a.name] - x[b.name]) < sa.half_w + sb.half_w + 0.3:
                    floor = (ys[hint[a.name][1]] - sa.h / 2 - sa.below - ROW_GAP
                             - sb.h / 2)
                    y = min(y, floor)
        ys[r] = -up(-y, GRID)
        placed += members
    return {b.name: ys[hint[b.name][1]] for b in blocks}


def _side_ports(n: int, x: float, y: float, side: str) -> list[Port]:
    return [Port(x, y + PORT_PITCH * ((n - 1) / 2 - k), side) for k in range(n)]


def _sum_sides(b, wires, hint) -> list[str] | None:
    """The side of a round Sum each input enters: input 1 along the flow, the others
    from below or above, where their source is; None for a rectangular Sum."""
    ins = sorted((w for w in wires if w.dst == b.name), key=lambda w: w.dst_port)
    row = hint[b.name][1]
    sides, used = [], set()
    for w in ins:
        r = hint[w.src][1]
        if w.dst_port == 1:
            side = "E" if b.flip else "W"
        elif r > row and "S" not in used:
            side = "S"
        elif r < row and "N" not in used:
            side = "N"
        else:
            return None
        used.add(side)
        sides.append(side)
    return sides


def _block(b, s: _Size, cx: float, cy: float, sides: list[str] | None) -> BlockLayout:
    left, right = cx - s.w / 2, cx + s.w / 2
    in_x, out_x = (right, left) if b.flip else (left, right)
    in_side, out_side = ("E", "W") if b.flip else ("W", "E")
    ins = _side_ports(b.n_in, in_x, cy, in_side)
    if s.shape == "circle":
        at = {"W": (left, cy), "E": (right, cy), "N": (cx, cy + R_SUM),
              "S": (cx, cy - R_SUM)}
        ins = [Port(*at[side], side) for side in sides]
    bl = BlockLayout(b.name, b.type, cx, cy, s.w, s.h, s.shape, b.flip, ins,
                     _side_ports(b.n_out, out_x, cy, out_side))
    decorate(bl, b, s.icon)
    y = cy - s.h / 2 - 0.05
    for line, color in ((b.shown_name if _named(b) else "", NAME_COLOR),
                        (s.caption, PARAM_COLOR)):
        if line:
            t = text(cx, 0.0, line, FONT_NAME, color, b.name)
            t.y = y - t.h / 2
            y -= t.h
            bl.captions.append(t)
    return bl


def layout(diagram) -> Layout:
    """Place, route and label ``diagram`` (see the module docstring), with the inputs
    of its Sums in the order that crosses fewest wires (:func:`reorder_sums`).

    A diagram laid out before, or one with the same content (:func:`content_key`),
    gets a copy of the layout computed then (:func:`_layout_cached`)."""
    shared = _layout_cached(diagram)
    lay = reorder_sums(diagram, shared)
    return deepcopy(shared) if lay is shared else lay


#: The most layouts :func:`_layout_cached` keeps.
CACHE_SIZE = 512
_CACHE: OrderedDict[str, Layout] = OrderedDict()


def _layout_cached(diagram) -> Layout:
    """:func:`_layout` of ``diagram``, computed once per content (:func:`content_key`:
    any change of a block, parameter, hint, wire or label, in a subsystem too, is
    another key). The Layout returned is shared: read it, or copy it to change it."""
    key = content_key(diagram)
    lay = _CACHE.get(key)
    if lay is None:
        lay = _CACHE[key] = _layout(diagram)
        if len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return lay


def content_key(diagram) -> str:
    """Everything :func:`_layout` reads of ``diagram``, as one string: its title; each
    block's name, type, parameters (a subsystem's diagram by its own key; a parameter
    that remembers its expression, with the expression), ``at``, ``flip`` and shown
    name, in order; each wire's ends and label, in order."""
    return json.dumps(_key_of(diagram), separators=(",", ":"))


def _key_of(diagram) -> list:
    return [diagram.title,
            [[b.name, b.type, {k: _key_value(v) for k, v in b.params.items()},
              _key_value(b.at), bool(b.flip), b.display_name]
             for b in diagram._blocks.values()],
            [[w.src, w.src_port, w.dst, w.dst_port, w.label] for w in diagram._wires]]


def _key_value(v: Any) -> Any:
    """A parameter as JSON data that tells apart every value the layout could draw
    differently (type and exact value; a float by its hex digits)."""
    if v is None or isinstance(v, (str, bool)):
        return v
    if type(v) is int:
        return ["int", v]
    if type(v) is float:
        return ["float", v.hex()]
    if isinstance(v, (list, tuple)):
        return [type(v).__name__, [_key_value(x) for x in v]]
    if isinstance(v, dict):
        return ["dict", [[_key_value(k), _key_value(x)] for k, x in v.items()]]
    if isinstance(v, np.ndarray):
        return ["ndarray", v.dtype.str, list(v.shape), _key_value(v.ravel().tolist())]
    if hasattr(v, "_blocks") and hasattr(v, "_wires"):       # a subsystem's diagram
        return ["diagram", _key_of(v)]
    if isinstance(v, float):                # a float that remembers its expression
        return [type(v).__qualname__, float(v).hex(), str(getattr(v, "expr", ""))]
    return [type(v).__qualname__, repr(v)]


def _swappable(diagram, b) -> bool:
    """A Sum, or a Mux that feeds only Scopes: its order is the order of the traces,
    no equation reads it (a Mux into any other block is not swapped: the blocks after
    it read its vector by position)."""
    if b.type == "Sum":
        return True
    return b.type == "Mux" and all(diagram._blocks[w.dst].type == "Scope"
                                   for w in diagram._wires if w.src == b.name)


def reorder_sums(diagram, lay: Layout) -> Layout:
    """Swap two inputs of a Sum, with their signs (the same sum: the equations do not
    change), or of a Mux that feeds only Scopes (:func:`_swappable`), where that leaves
    fewer crossing wires without lengthening the wires by more than ``CROSS_COST`` per
    crossing saved; the best swap first, repeated until none helps.

    A swap changes ``diagram`` itself (the wires' input ports and a Sum's
    ``signs``), so that its listing, its description, its compiled right-hand side and
    its Xcos export show the ports the picture shows; the Block and the wire list are
    replaced, not changed in place (a diagram compiled before keeps its own). A second
    layout finds nothing to swap: the result is the same on every run.
    """
    given = lay
    best = _cost(lay)
    while best[0] > 0:
        found = None
        for b in [b for b in diagram._blocks.values() if _swappable(diagram, b)]:
            fed = {w.dst_port for w in diagram._wires if w.dst == b.name}
            for i, j in combinations(sorted(fed), 2):
                undo = _swap_inputs(diagram, b.name, i, j)
                trial = _layout_cached(diagram)
                cost = _cost(trial)
                if cost[0] < best[0] and cost[1] < best[1] - 1e-9 and (
                        found is None or cost[1] < found[0][1] - 1e-9):
                    found = (cost, trial, (b.name, i, j))
                undo()
        if found is None:
            break
        best, lay, (name, i, j) = found
        _swap_inputs(diagram, name, i, j)
    return lay if lay is given else deepcopy(lay)    # a trial is shared (cached)


#: What a crossing costs against the length of the wires (drawing units).
CROSS_COST = 3.0


def _cost(lay: Layout) -> tuple[int, float]:
    """(crossings, crossings x CROSS_COST + the wires' length + a quarter per bend)."""
    n = len(crossing_points(lay))
    length = sum(abs(a[0] - b[0]) + abs(a[1] - b[1]) for w in lay.wires
                 for a, b in zip(w.points, w.points[1:]))
    bends = sum(len(w.points) - 2 for w in lay.wires)
    return n, CROSS_COST * n + length + 0.25 * bends


def _swap_inputs(diagram, name: str, i: int, j: int):
    """Swap inputs ``i`` and ``j`` of Sum or Mux ``name`` (wires, and a Sum's signs);
    returns the undo."""
    old_block, old_wires = diagram._blocks[name], diagram._wires
    if old_block.type == "Sum":
        signs = old_block.params["signs"]
        at = [k for k, c in enumerate(signs) if c != "|"]
        chars = list(signs)
        chars[at[i - 1]], chars[at[j - 1]] = chars[at[j - 1]], chars[at[i - 1]]
        diagram._blocks[name] = replace(
            old_block, params={**old_block.params, "signs": "".join(chars)})
    port = {i: j, j: i}
    diagram._wires = [replace(w, dst_port=port.get(w.dst_port, w.dst_port))
                      if w.dst == name else w for w in old_wires]

    def undo() -> None:
        diagram._blocks[name], diagram._wires = old_block, old_wires
    return undo


def _layout(diagram) -> Layout:
    blocks = list(diagram._blocks.values())
    if not blocks:
        raise DiagramError("an empty diagram cannot be drawn: add blocks first")
    hint = {b.name: (tuple(b.at) if b.at is not None else (i, 0))
            for i, b in enumerate(blocks)}
    sizes = {b.name: _size(b) for b in blocks}
    sides = {}
    for b in blocks:
        if sizes[b.name].shape == "circle":
            sides[b.name] = _sum_sides(b, diagram._wires, hint)
            if sides[b.name] is None:        # Simulink's rectangular Sum
                sizes[b.name] = _rect_sum(b.n_in)
    x = _columns(blocks, sizes, hint)
    y = _rows(blocks, sizes, hint, x)
    placed = {b.name: _block(b, sizes[b.name], x[b.name], y[b.name], sides.get(b.name))
              for b in blocks}
    wires, dots = route(placed, diagram._wires)
    labels = place_labels(diagram, placed, wires)
    lay = Layout(diagram.title, placed, wires, dots, labels)
    lay.bounds = _bounds(lay)
    return lay


def _bounds(lay: Layout) -> tuple[float, float, float, float]:
    boxes = [b.box for b in lay.blocks.values()]
    boxes += [t.box for b in lay.blocks.values() for t in b.captions + b.texts]
    boxes += [t.box for t in lay.labels]
    pts = [p for w in lay.wires for p in w.points]
    x0 = min([bx[0] for bx in boxes] + [p[0] for p in pts])
    y0 = min([bx[1] for bx in boxes] + [p[1] for p in pts])
    x1 = max([bx[2] for bx in boxes] + [p[0] for p in pts])
    y1 = max([bx[3] for bx in boxes] + [p[1] for p in pts])
    pad = 0.15
    return (x0 - pad, y0 - pad, x1 + pad, y1 + pad)
