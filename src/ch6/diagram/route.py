"""Routing: every wire an orthogonal path on the layout grid, found by A* search.

Ports are fixed by the placed blocks. A wire leaves its output port along a short stub
and reaches its input port along another (which carries the arrowhead). Between them
the search, on the grid of spacing ``GRID``,

* never enters a block, its name or its parameters (with a margin);
* never runs along a grid edge another signal uses, never turns on a point another
  signal uses, and crosses another signal only straight across (both wires straight),
  at a cost, so that it takes a detour of a few grid steps rather than cross;
* pays for each bend, and a little for running right beside another signal;
* for the second and later wires of one signal, starts anywhere on that signal's tree
  (but not within two steps of an arrowhead, nor one step from another branch point),
  so a signal is one tree; its branch points get a dot.

Wires are routed shortest first. If no path obeys the rules, the rules become costs
(the lint then reports what is wrong).
"""

from __future__ import annotations

import heapq
import math
from collections import defaultdict

from .geometry import GRID, BlockLayout, WireLayout

DIRS = ((1, 0), (0, 1), (-1, 0), (0, -1))      # E N W S
STUB_OUT, STUB_IN = 0.2, 0.35                   # least stub lengths (drawing units)
PAD_BLOCK, PAD_TEXT = 0.2, 0.04                  # margins kept free around them
BEND, CROSS, BESIDE, RELAXED = 3.0, 8.0, 0.4, 60.0
Node = tuple[int, int]


def _gi(v: float) -> int:
    return round(v / GRID)


def _access(port, outward: float) -> Node:
    """The grid point a wire reaches first from a port (at least ``outward`` away)."""
    dx, dy = {"W": (-1, 0), "E": (1, 0), "N": (0, 1), "S": (0, -1)}[port.side]
    if dx:
        edge = (port.x + dx * outward) / GRID
        return (math.floor(edge + 1e-9) if dx < 0 else math.ceil(edge - 1e-9),
                _gi(port.y))
    edge = (port.y + dy * outward) / GRID
    return (_gi(port.x), math.floor(edge + 1e-9) if dy < 0 else math.ceil(edge - 1e-9))


class _Grid:
    def __init__(self, blocks: dict[str, BlockLayout], n_wires: int) -> None:
        xs = [v for b in blocks.values() for v in (b.box[0], b.box[2])]
        ys = [v for b in blocks.values() for v in (b.box[1], b.box[3])]
        ys += [t.box[1] for b in blocks.values() for t in b.captions]
        m = 6 + n_wires
        self.lo = (_gi(min(xs)) - m, _gi(min(ys)) - m)
        self.hi = (_gi(max(xs)) + m, _gi(max(ys)) + m)
        self.blocked: set[Node] = set()
        for b in blocks.values():
            self._block(b.box, PAD_BLOCK)
            for t in b.captions + b.texts:
                self._block(t.box, PAD_TEXT)
        self.edge: dict[tuple[int, int, int], str] = {}   # (x, y, axis) -> signal
        self.node: dict[Node, str] = {}
        self.ends: set[Node] = set()         # stub ends and dots: nobody else passes
        self.tree: dict[str, dict[Node, Node | None]] = defaultdict(dict)
        self.no_branch: set[Node] = set()

    def _block(self, box, pad: float) -> None:
        x0, y0 = math.ceil((box[0] - pad) / GRID), math.ceil((box[1] - pad) / GRID)
        x1, y1 = math.floor((box[2] + pad) / GRID), math.floor((box[3] + pad) / GRID)
        for i in range(x0, x1 + 1):
            for j in range(y0, y1 + 1):
                self.blocked.add((i, j))

    def inside(self, n: Node) -> bool:
        return self.lo[0] <= n[0] <= self.hi[0] and self.lo[1] <= n[1] <= self.hi[1]

    @staticmethod
    def edge_key(a: Node, b: Node) -> tuple[int, int, int]:
        return (min(a[0], b[0]), min(a[1], b[1]), 0 if a[1] == b[1] else 1)

    def straight_across(self, n: Node, axis: int, sig: str) -> bool:
        """Whether another signal runs straight through ``n`` across ``axis``."""
        other = 1 - axis
        d = DIRS[0] if other == 0 else DIRS[1]
        a = self.edge.get(self.edge_key(n, (n[0] - d[0], n[1] - d[1])))
        b = self.edge.get(self.edge_key(n, (n[0] + d[0], n[1] + d[1])))
        mine = DIRS[0] if axis == 0 else DIRS[1]
        along = [self.edge.get(self.edge_key(n, (n[0] + s * mine[0],
                                                 n[1] + s * mine[1])))
                 for s in (-1, 1)]
        return a is not None and a == b and a != sig and not any(along)

    def beside(self, a: Node, b: Node, sig: str) -> bool:
        axis = 0 if a[1] == b[1] else 1
        off = (0, 1) if axis == 0 else (1, 0)
        for s in (-1, 1):
            k = self.edge_key((a[0] + s * off[0], a[1] + s * off[1]),
                              (b[0] + s * off[0], b[1] + s * off[1]))
            if self.edge.get(k, sig) != sig:
                return True
        return False


#: Per direction of DIRS: the step, the key of the grid edge it runs along (offset
#: from the node it leaves, ``_Grid.edge_key``) and the keys of the two edges beside
#: that one (``_Grid.beside``), so that the search computes no keys.
_STEPS = tuple((d, (min(d[0], 0), min(d[1], 0), 0 if d[1] == 0 else 1),
                tuple((min(d[0], 0) + s * (d[1] != 0), min(d[1], 0) + s * (d[0] != 0),
                       0 if d[1] == 0 else 1) for s in (-1, 1)))
               for d in DIRS)


def _search(g: _Grid, starts: dict, goal: Node, sig: str, relaxed: bool):
    """Cheapest path from any start (node -> initial direction or None) to ``goal``.

    The step costs of :func:`_step_cost`, written out in the loop (the same sums in
    the same order: the same paths), as this loop is most of a layout's time."""
    gx, gy = goal
    heap, best, parent, free = [], {}, {}, set()
    for n, d in starts.items():
        for k in range(4) if d is None else [d]:
            best[(n, k)] = 0.0
            heapq.heappush(heap, (abs(n[0] - gx) + abs(n[1] - gy), 0.0, n, k))
            if d is None:                 # a branch may leave the tree any way
                free.add((n, k))
    edge, node, blocked, ends = g.edge, g.node, g.blocked, g.ends
    (lo_x, lo_y), (hi_x, hi_y) = g.lo, g.hi
    pop, push, inf = heapq.heappop, heapq.heappush, math.inf
    while heap:
        _, cost, n, d = pop(heap)
        if n == goal:
            return _unwind(parent, (n, d))
        if cost > best.get((n, d), inf):
            continue
        foreign = node.get(n, sig) != sig
        x, y = n
        for k, ((dx, dy), (ex, ey, axis), ((ax, ay, aa), (bx, by, ba))) in enumerate(_STEPS):
            if (k + 2) % 4 == d or (foreign and k != d):
                continue
            nx, ny = x + dx, y + dy
            if not (lo_x <= nx <= hi_x and lo_y <= ny <= hi_y):
                continue
            nb = (nx, ny)
            step = 1.0
            if nb in blocked and nb != goal:
                if not relaxed:
                    continue
                step += RELAXED
            if (x + ex, y + ey, axis) in edge:      # own edges are start points
                if not relaxed:
                    continue
                step += RELAXED
            holder = node.get(nb)
            if holder is not None and nb != goal:
                if holder == sig or nb in ends or not g.straight_across(nb, k % 2, sig):
                    if not relaxed:
                        continue
                    step += RELAXED
                step += CROSS
            if (edge.get((x + ax, y + ay, aa), sig) != sig
                    or edge.get((x + bx, y + by, ba), sig) != sig):
                step += BESIDE
            c = cost + step + (BEND if k != d and (n, d) not in free else 0.0)
            state = (nb, k)
            if c < best.get(state, inf):
                best[state] = c
                parent[state] = (n, d)
                push(heap, (c + (abs(nx - gx) + abs(ny - gy)), c, nb, k))
    return None


def _search_reference(g: _Grid, starts: dict, goal: Node, sig: str, relaxed: bool):
    """:func:`_search` step by step through :func:`_step_cost` (the tests check that
    both find the same paths)."""
    def h(n: Node) -> float:
        return abs(n[0] - goal[0]) + abs(n[1] - goal[1])
    heap, best, parent, free = [], {}, {}, set()
    for n, d in starts.items():
        for k in range(4) if d is None else [d]:
            best[(n, k)] = 0.0
            heapq.heappush(heap, (h(n), 0.0, n, k))
            if d is None:
                free.add((n, k))
    while heap:
        _, cost, n, d = heapq.heappop(heap)
        if n == goal:
            return _unwind(parent, (n, d))
        if cost > best.get((n, d), math.inf):
            continue
        foreign = g.node.get(n, sig) != sig
        for k, (dx, dy) in enumerate(DIRS):
            if (k + 2) % 4 == d or (foreign and k != d):
                continue
            nb = (n[0] + dx, n[1] + dy)
            step = _step_cost(g, n, nb, k, sig, goal, relaxed)
            if step is None:
                continue
            c = cost + step + (BEND if k != d and (n, d) not in free else 0.0)
            if c < best.get((nb, k), math.inf):
                best[(nb, k)] = c
                parent[(nb, k)] = (n, d)
                heapq.heappush(heap, (c + h(nb), c, nb, k))
    return None


def _step_cost(g: _Grid, n: Node, nb: Node, k: int, sig: str, goal: Node,
               relaxed: bool) -> float | None:
    if not g.inside(nb):
        return None
    cost = 1.0
    if nb in g.blocked and nb != goal:
        if not relaxed:
            return None
        cost += RELAXED
    owner = g.edge.get(g.edge_key(n, nb))
    if owner is not None:                      # own edges are start points, not paths
        if not relaxed:
            return None
        cost += RELAXED
    holder = g.node.get(nb)
    if holder is not None and nb != goal:
        if holder == sig or nb in g.ends or not g.straight_across(nb, k % 2, sig):
            if not relaxed:
                return None
            cost += RELAXED
        cost += CROSS
    if g.beside(n, nb, sig):
        cost += BESIDE
    return cost


def _unwind(parent, state) -> list[Node]:
    path = [state[0]]
    while state in parent:
        state = parent[state]
        path.append(state[0])
    return path[::-1]


def _corners(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out = [points[0]]
    for i in range(1, len(points) - 1):
        a, b, c = out[-1], points[i], points[i + 1]
        if abs((b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])) > 1e-12:
            out.append(b)
    out.append(points[-1])
    return out


def route(blocks: dict[str, BlockLayout], wires) -> tuple[list[WireLayout], list]:
    """Paths for ``wires`` (the diagram's) between the placed ``blocks``; returns the
    wire layouts, in the order of ``wires``, and the branch points."""
    g = _Grid(blocks, len(wires))
    ends = {}
    for i, w in enumerate(wires):
        src = blocks[w.src].outputs[w.src_port - 1]
        dst = blocks[w.dst].inputs[w.dst_port - 1]
        sig = f"{w.src}:{w.src_port}"
        a, b = _access(src, STUB_OUT), _access(dst, STUB_IN)
        ends[i] = (src, dst, a, b, sig)
        for n in (a, b):
            g.node[n] = sig
            g.ends.add(n)
            g.blocked.discard(n)
        g.no_branch.add(b)
    order = sorted(ends, key=lambda i: abs(ends[i][2][0] - ends[i][3][0])
                   + abs(ends[i][2][1] - ends[i][3][1]))
    paths: dict[int, list[Node]] = {}
    for i in order:
        src, dst, a, b, sig = ends[i]
        tree = g.tree[sig]
        branch = bool(tree)
        if not tree:
            starts = {a: {"E": 0, "N": 1, "W": 2, "S": 3}[src.side]}
        else:
            starts = {n: None for n in tree if n not in g.no_branch}
        path = _search(g, starts, b, sig, False) or _search(g, starts, b, sig, True)
        if path is None:                                  # pragma: no cover
            path = [a, b]
        head = _to_source(tree, path[0]) if tree else []
        for p, q in zip(path, path[1:]):
            g.edge[g.edge_key(p, q)] = sig
        for n in path:
            g.node.setdefault(n, sig)
        for p, q in zip([None] + path, path):
            tree.setdefault(q, p if p is not None else (tree.get(q)))
        for n in _near_end(path):
            g.no_branch.add(n)
        if branch and len(path) > 1:
            # a branch point: no other branch one step from it (two dots a grid step
            # apart read as one smudge); the same point may branch again
            p0 = path[0]
            for dx, dy in DIRS:
                g.no_branch.add((p0[0] + dx, p0[1] + dy))
        paths[i] = head + path
    out = []
    for i, w in enumerate(wires):
        src, dst, *_ = ends[i]
        pts = [(src.x, src.y)] + [(n[0] * GRID, n[1] * GRID) for n in paths[i]]
        pts.append((dst.x, dst.y))
        out.append(WireLayout(w.src, w.src_port, w.dst, w.dst_port, _corners(pts)))
    return out, _dots(g, ends)


def _to_source(tree: dict[Node, Node | None], n: Node) -> list[Node]:
    """The nodes from the signal's output stub to ``n`` (excluded)."""
    chain = []
    p = tree.get(n)
    while p is not None:
        chain.append(p)
        p = tree.get(p)
    return chain[::-1]


def _near_end(path: list[Node]) -> list[Node]:
    """The last nodes before an input port: no branch may leave from there (its dot
    would sit on the arrowhead)."""
    return path[-3:]


def _dots(g: _Grid, ends) -> list[tuple[float, float]]:
    """Branch points: where a signal's tree (stubs included) meets three or more
    ways."""
    degree: dict[tuple[str, Node], int] = defaultdict(int)
    for (x, y, axis), sig in g.edge.items():
        degree[(sig, (x, y))] += 1
        degree[(sig, (x + (axis == 0), y + (axis == 1)))] += 1
    for _, _, a, b, sig in ends.values():
        degree[(sig, b)] += 1
    for sig, a in {(e[4], e[2]) for e in ends.values()}:
        degree[(sig, a)] += 1
    return sorted((n[0] * GRID, n[1] * GRID) for (_, n), k in degree.items() if k >= 3)
