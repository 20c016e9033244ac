"""Signal labels: each placed by its wire where it overlaps nothing.

A signal (one output port and every wire it feeds) is named once: by the label given
to one of its wires, or, leaving a Subsystem unlabelled, by the label of the wire into
the subsystem's Outport. Candidate places run along every segment of the signal's
wires, above and below a horizontal one, left and right of a vertical one; the first
that overlaps no block, text, wire or other label and is nearer its own wire than any
other wins (above a horizontal segment, near its middle, is preferred).
"""

from __future__ import annotations

from .geometry import FONT_LABEL, LABEL_COLOR, BlockLayout, Text, WireLayout, text

GAP = 0.07            # between a label and its wire
STEP = 0.125          # between candidate places along a segment


def signal_names(diagram) -> dict[str, list[str]]:
    """The label(s) of each signal ``"block:port"`` of ``diagram``."""
    names: dict[str, list[str]] = {}
    for w in diagram._wires:
        sig = f"{w.src}:{w.src_port}"
        if w.label and w.label not in names.get(sig, []):
            names.setdefault(sig, []).append(w.label)
    for w in diagram._wires:
        sig = f"{w.src}:{w.src_port}"
        b = diagram._blocks[w.src]
        if sig in names or b.type != "Subsystem":
            continue
        inner = b.params["diagram"]
        outport = next(ib.name for ib in inner._blocks.values()
                       if ib.type == "Outport" and ib.params["port"] == w.src_port)
        feed = [(iw.src, iw.src_port) for iw in inner._wires if iw.dst == outport]
        inner_labels = [iw.label for iw in inner._wires
                        if (iw.src, iw.src_port) in feed and iw.label]
        if inner_labels:
            names[sig] = inner_labels[:1]
    return names


def _hits(box, other) -> bool:
    return (box[0] < other[2] and box[2] > other[0] and box[1] < other[3]
            and box[3] > other[1])


def _seg_box(a, b, pad: float = 0.0):
    return (min(a[0], b[0]) - pad, min(a[1], b[1]) - pad,
            max(a[0], b[0]) + pad, max(a[1], b[1]) + pad)


def _candidates(t: Text, segments):
    """(penalty, x, y) of the places by the given segments, best first."""
    out = []
    for a, b in segments:
        horizontal = abs(a[1] - b[1]) < 1e-9
        lo, hi = (min(a[0], b[0]), max(a[0], b[0])) if horizontal else \
            (min(a[1], b[1]), max(a[1], b[1]))
        half = (t.w if horizontal else t.h) / 2
        mid = (lo + hi) / 2
        n = max(0, int((hi - lo - 2 * half - 0.1) / (2 * STEP)))
        for k in range(-n, n + 1):
            c = mid + k * STEP
            dist = abs(k) * STEP * 0.2
            if horizontal:
                out.append((dist - 0.01 * (hi - lo), c, a[1] + GAP + t.h / 2))
                out.append((dist + 0.5, c, a[1] - GAP - t.h / 2))
            else:
                out.append((dist + 1.0, a[0] + GAP + t.w / 2, c))
                out.append((dist + 1.2, a[0] - GAP - t.w / 2, c))
    return sorted(out)


def place_labels(diagram, blocks: dict[str, BlockLayout],
                 wires: list[WireLayout]) -> list[Text]:
    obstacles = [b.box for b in blocks.values()]
    obstacles += [t.box for b in blocks.values() for t in b.texts + b.captions]
    segs = [(w.signal, a, b) for w in wires for a, b in zip(w.points, w.points[1:])]
    placed: list[Text] = []
    for sig, labels in signal_names(diagram).items():
        own = [(a, b) for s, a, b in segs if s == sig]
        for label in labels:
            mine = [w for w in wires
                    if w.signal == sig and _labelled(diagram, w, label)]
            pts = [(a, b) for w in mine for a, b in zip(w.points, w.points[1:])] or own
            t = text(0.0, 0.0, label, FONT_LABEL, LABEL_COLOR, sig)
            best = None
            for penalty, x, y in _candidates(t, pts):
                t.x, t.y = x, y
                bad = sum(_hits(t.box, o) for o in obstacles + [p.box for p in placed])
                bad += sum(_hits(t.box, _seg_box(a, b)) for _, a, b in segs)
                bad += sum(_hits(t.box, _seg_box(a, b, GAP + 0.02))
                           for s, a, b in segs if s != sig)
                score = 100 * bad + penalty
                if best is None or score < best[0]:
                    best = (score, x, y)
                if bad == 0:
                    break
            if best is not None:
                t.x, t.y = best[1], best[2]
                placed.append(t)
    return placed


def _labelled(diagram, w: WireLayout, label: str) -> bool:
    return any(dw.src == w.src and dw.src_port == w.src_port and dw.dst == w.dst
               and dw.dst_port == w.dst_port and dw.label == label
               for dw in diagram._wires)
