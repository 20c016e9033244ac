"""Compiling a diagram: the right-hand side ``f(t, x)`` its blocks stand for.

The Integrators (and the states of Transfer Fcn and State-Space blocks) are the state
vector; every other block is evaluated in dependency order (what each one computes is
its block type's ``output``, :mod:`ch6.diagram.blocktypes`), subsystems flattened. The
Derivative block is exact: it differentiates a known function of time (a signal built
from blocks with a ``derivative``: sources, Gain, Sum, subsystem ports).
"""

from __future__ import annotations

import json
import os
from dataclasses import replace
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from ..lti import StateSpace
from .base import DiagramError, Wire
from .blocktypes import Block

Port = tuple[str, int]


def _inputs(flat: dict[str, Block], wires: list[Wire]) -> dict[str, list[Port]]:
    """For each block, the output port feeding each of its input ports (all wired)."""
    feeds: dict[Port, Port] = {}
    for w in wires:
        key = (w.dst, w.dst_port)
        if key in feeds:
            raise DiagramError(f"input port {w.dst}:{w.dst_port} has two wires (from "
                               f"{feeds[key][0]}:{feeds[key][1]} and "
                               f"{w.src}:{w.src_port})")
        feeds[key] = (w.src, w.src_port)

    def n_in(b: Block) -> int:      # Inport/Outport pass a subsystem's signal through
        return 1 if b.type in ("Inport", "Outport") else b.n_in
    for name, b in flat.items():
        for k in range(1, n_in(b) + 1):
            if (name, k) not in feeds:
                where = (" (an Inport of the top-level diagram is fed by nothing)"
                         if b.type == "Inport" else "")
                raise DiagramError(f"input port {k} of {b.type} block {name!r} is not "
                                   f"connected{where}")
    return {n: [feeds[(n, k)] for k in range(1, n_in(b) + 1)] for n, b in flat.items()}


def _plain(b: Block) -> Block:
    """The block with plain floats for parameters held as a float subclass (a page's
    :class:`ch6.params.Value`, which records its expression at every operation): the
    compiled model evaluates its blocks at every step, where that would only cost."""
    held = [k for k, v in b.params.items() if isinstance(v, float) and type(v) is not float]
    if not held:
        return b
    return replace(b, params={**b.params, **{k: float(b.params[k]) for k in held}})


def _linear(b: Block) -> StateSpace:
    p = b.params
    if b.type == "Transfer Fcn":
        return StateSpace.from_tf(p["numerator"], p["denominator"])
    return StateSpace(p["A"], p["B"], p["C"], p["D"])


def _slots(flat: dict[str, Block], ss: dict[str, StateSpace]) -> list[tuple]:
    """(block, state name, initial value) of every state, in the order of the blocks."""
    slots: list[tuple[str, str, float]] = []
    for name, b in flat.items():
        if b.type == "Integrator":
            ic = np.atleast_1d(np.asarray(b.params["initial_condition"], dtype=float))
            base = b.params["state"] or name
            names = [base] if ic.size == 1 else [f"{base}[{i}]" for i in range(ic.size)]
            slots += [(name, nm, v) for nm, v in zip(names, ic)]
        elif name in ss:
            given = b.params.get("initial_conditions")
            n = ss[name].n_states
            ic = (np.zeros(n) if given is None
                  else np.asarray(given, dtype=float).ravel())
            if ic.size != n:
                raise DiagramError(f"{b.type} {name!r}: {ic.size} initial conditions "
                                   f"for {n} states")
            slots += [(name, f"{name}[{i}]", v) for i, v in enumerate(ic)]
    return slots


def _order(deps: dict[str, set[str]]) -> list[str]:
    """The blocks in an order where each comes after those it depends on."""
    order: list[str] = []
    done: set[str] = set()
    pending = dict(deps)
    while pending:
        ready = [n for n, d in pending.items() if d <= done]
        if not ready:
            raise DiagramError("algebraic loop: these blocks feed each other with no "
                               "Integrator (or other state) between them: "
                               f"{', '.join(sorted(pending))}")
        for n in ready:
            order.append(n)
            done.add(n)
            del pending[n]
    return order


def _inline(b: Block) -> Callable[[str, list[str]], str] | None:
    """For a scalar Gain or a Sum, the code of its output list (gain constant, input
    expressions -> code) with the arithmetic of its ``output`` (``g * u`` for
    :func:`~ch6.diagram.blocktypes.mathops._gain`; ``0.0 + u1 - u2 ...`` left to right
    for :func:`~ch6.diagram.blocktypes.mathops.signed_sum`): the same operations in
    the same order, so the same numbers bit for bit; None for any other block."""
    if b.type == "Gain" and np.ndim(b.params["gain"]) == 0:
        return lambda g, u: f"[{g} * {u[0]}]"
    if b.type == "Sum":
        signs = b.params["signs"].replace("|", "")

        def code(g: str, u: list[str]) -> str:
            total = "0.0"
            for sign, v in zip(signs, u):
                total = f"({total} {'+' if sign == '+' else '-'} {v})"
            return f"[{total}]"
        return code
    return None


def _vector(u: Any) -> np.ndarray:
    return np.atleast_1d(np.asarray(u, dtype=float))


class CompiledDiagram:
    """A diagram compiled to ``f(t, x)``: the Integrators' (and linear blocks') states.

    Attributes
    ----------
    state_names : list of str
        The name of each state (an Integrator's ``state`` or its block name; a Transfer
        Fcn or State-Space block's states are ``name[0]``, ``name[1]``, ...).
    x0 : ndarray
        The initial state from the blocks' initial conditions.
    order : list of str
        The blocks in the order they are evaluated.
    """

    def __init__(self, flat: dict[str, Block], wires: list[Wire],
                 states: Sequence[str] | None) -> None:
        flat = {n: _plain(b) for n, b in flat.items()}
        self._blocks = flat
        self._inputs = _inputs(flat, wires)
        self._ss = {n: _linear(b) for n, b in flat.items()
                    if b.type in ("Transfer Fcn", "State-Space")}
        slots = _slots(flat, self._ss)
        all_names = [s[1] for s in slots]
        if len(set(all_names)) != len(all_names):
            raise DiagramError(f"two states share a name: {all_names}")
        if states is not None and sorted(states) != sorted(all_names):
            raise DiagramError(f"states= must list every state once: the diagram has "
                               f"{all_names}, got {list(states)}")
        pos = {nm: i for i, nm in enumerate(all_names if states is None else states)}
        self.state_names = [None] * len(all_names)
        self.x0 = np.zeros(len(all_names))
        self._index: dict[str, list[int]] = {}
        for blk, nm, v in slots:
            i = pos[nm]
            self.state_names[i] = nm
            self.x0[i] = v
            self._index.setdefault(blk, []).append(i)

        # Evaluation order: a block waits for the blocks feeding it directly.
        def direct(name: str) -> bool:
            if name in self._ss:
                return bool(np.any(self._ss[name].D != 0))
            return flat[name].spec.feedthrough
        self._direct = {n for n in flat if direct(n)}
        self.order = _order({n: ({src for src, _ in self._inputs[n]}
                                 if n in self._direct else set()) for n in flat})
        for n in self.order:
            if flat[n].type == "Derivative":
                self._check_time_only(*self._inputs[n][0], path=n)

    def _check_time_only(self, name: str, port: int, path: str) -> None:
        b = self._blocks[name]
        if b.spec.derivative is not None:
            for src, sp_ in self._inputs[name]:
                self._check_time_only(src, sp_, path)
            return
        raise DiagramError(f"Derivative block {path!r}: its input depends on {b.type} "
                           f"{name!r}. Here the Derivative is exact and accepts only a "
                           f"known function of time (sources, Gain, Sum); "
                           f"differentiate the model instead")

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    def _evaluate(self, t: Any, x: np.ndarray) -> dict[Port, Any]:
        sig: dict[Port, Any] = {}
        for n in self.order:
            b = self._blocks[n]
            u = [sig[s] for s in self._inputs[n]] if n in self._direct else []
            if b.spec.stateful:
                ys = [self._state_output(n, x, u)]
            elif b.type == "Derivative":
                ys = [self._derivative(*self._inputs[n][0], t)]
            else:
                ys = b.spec.output(b, t, u)
            for k, y in enumerate(ys, start=1):
                sig[(n, k)] = y
        return sig

    def _derivative(self, name: str, port: int, t: Any) -> Any:
        """The exact time derivative of output ``port`` of block ``name`` (a function of
        time: checked when compiling)."""
        b = self._blocks[name]

        def d_in(k: int) -> Any:
            return self._derivative(*self._inputs[name][k], t)
        return b.spec.derivative(b.params, t, d_in, len(self._inputs[name]))

    def _state_output(self, n: str, x: np.ndarray, u: list) -> Any:
        idx = self._index[n]
        if n not in self._ss:                     # an Integrator
            return x[idx[0]] if len(idx) == 1 else x[idx]
        ss = self._ss[n]
        y = ss.C @ x[idx] + (ss.D @ np.atleast_1d(u[0]) if u else 0.0)
        return y[0] if y.size == 1 else y

    def rhs(self, t: Any, x: Any) -> np.ndarray:
        """``dx/dt`` at time ``t`` and state ``x`` (use with ``solve_ivp``)."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_states,):
            raise DiagramError(f"state has shape {x.shape}; this diagram has "
                               f"{self.n_states} states {self.state_names}")
        fast = self.__dict__.get("_fast")
        if fast is None:
            fast = self._fast = self._straight_line()
        return fast(t, x)

    def _rhs_reference(self, t: Any, x: Any) -> np.ndarray:
        """``rhs`` block by block through :meth:`_evaluate` (what :meth:`_straight_line`
        unrolls; the tests compare the two bit for bit)."""
        x = np.asarray(x, dtype=float)
        sig = self._evaluate(t, x)
        dx = np.zeros(self.n_states)
        for n, idx in self._index.items():
            u = sig[self._inputs[n][0]]
            if n not in self._ss:
                dx[idx] = u
            else:
                ss = self._ss[n]
                u = np.atleast_1d(np.asarray(u, dtype=float))
                dx[idx] = ss.A @ x[idx] + ss.B @ u
        return dx

    def _straight_line(self) -> Callable[[Any, np.ndarray], np.ndarray]:
        """``f(t, x)`` as one generated Python function: the same calls as
        :meth:`_rhs_reference` (each block's ``output`` with the same arguments, in
        the same order, so the same numbers bit for bit), without its per-block
        look-ups (dicts keyed by port, the block type's spec, the branches on the
        block kind), which cost more than most blocks' arithmetic in an ODE4 run."""
        env: dict[str, Any] = {"_zeros": np.zeros, "_n": self.n_states,
                               "_vec": _vector, "_atl": np.atleast_1d}
        slot: dict[Port, str] = {}
        lines: list[str] = []

        def const(name: str, value: Any) -> str:
            env[name] = value
            return name

        def state(j: int, idx: list[int]) -> str:
            """The states ``idx`` as ``x[...]`` reads them (a list index: a copy)."""
            return f"x[{idx[0]}]" if len(idx) == 1 else f"x[{const(f'_q{j}', idx)}]"

        for j, n in enumerate(self.order):
            b = self._blocks[n]
            u = "[" + ", ".join(slot[s] for s in self._inputs[n]) + "]" \
                if n in self._direct else "[]"
            if b.spec.stateful and n not in self._ss:         # an Integrator
                lines.append(f"s{j}_1 = {state(j, self._index[n])}")
                slot[(n, 1)] = f"s{j}_1"
                continue
            if b.spec.stateful:           # Transfer Fcn, State-Space: _state_output
                ss = self._ss[n]
                y = (f"{const(f'_C{j}', ss.C)} @ x[{const(f'_i{j}', self._index[n])}] + "
                     + (f"{const(f'_D{j}', ss.D)} @ _atl({slot[self._inputs[n][0]]})"
                        if n in self._direct else "0.0"))
                lines.append(f"y{j} = {y}")
                call = f"[y{j}[0] if y{j}.size == 1 else y{j}]"
            elif b.type == "Derivative":
                call = (f"[{const(f'_d{j}', self._derivative)}"
                        f"(*{const(f'_p{j}', self._inputs[n][0])}, t)]")
            elif _inline(b) is not None:
                call = _inline(b)(const(f"_k{j}", b.params.get("gain")),
                                  [slot[s] for s in self._inputs[n]])
            else:
                call = f"{const(f'_f{j}', b.spec.output)}({const(f'_b{j}', b)}, t, {u})"
            ports = sorted({k for (src, k) in self._all_sources() if src == n})
            if not ports:
                lines.append(call)
                continue
            lines.append(f"y{j} = {call}")
            for k in ports:
                lines.append(f"s{j}_{k} = y{j}[{k - 1}]")
                slot[(n, k)] = f"s{j}_{k}"
        lines.append("dx = _zeros(_n)")
        for j, (n, idx) in enumerate(self._index.items()):
            u = slot[self._inputs[n][0]]
            if n not in self._ss:
                if idx == list(range(idx[0], idx[0] + len(idx))):
                    lines.append(f"dx[{idx[0]}:{idx[0] + len(idx)}] = {u}")
                else:
                    lines.append(f"dx[{const(f'_x{j}', idx)}] = {u}")
            else:
                ss = self._ss[n]
                lines.append(f"dx[{const(f'_x{j}', idx)}] = {const(f'_A{j}', ss.A)} @ "
                             f"x[_x{j}] + {const(f'_B{j}', ss.B)} @ _vec({u})")
        lines.append("return dx")
        code = "def _rhs(t, x):\n" + "".join(f"    {ln}\n" for ln in lines)
        exec(compile(code, f"<ch6 diagram rhs {id(self):x}>", "exec"), env)
        return env["_rhs"]

    def _all_sources(self) -> set[Port]:
        """Every output port some block reads."""
        got = self.__dict__.get("_sources")
        if got is None:
            got = self._sources = {s for srcs in self._inputs.values() for s in srcs}
        return got

    __call__ = rhs

    def signal(self, block: str, t: Any, y: Any, port: int = 1) -> np.ndarray:
        """Output ``port`` of ``block`` along a run: times ``t`` (N,), states ``y``
        (n, N).

        For a sink (Scope, To Workspace), the signal feeding its input ``port``.
        Subsystem blocks are named ``"subsystem/block"``.
        """
        if block not in self._blocks:
            raise DiagramError(f"no block {block!r}; blocks: "
                               f"{', '.join(sorted(self._blocks))}")
        sink = self._blocks[block].n_out == 0
        key = self._inputs[block][port - 1] if sink else (block, port)
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        ys = np.asarray(y, dtype=float).reshape(self.n_states, ts.size)
        fast = self._signal_vectorised(key, ts, ys)
        if fast is not None:
            return fast
        vals = [self._evaluate(float(tk), ys[:, k])[key] for k, tk in enumerate(ts)]
        return np.array(vals, dtype=float).T

    def _signal_vectorised(self, key: Port, ts: np.ndarray, ys: np.ndarray
                           ) -> np.ndarray | None:
        """The signal ``key`` along a run in one pass over the blocks with whole arrays
        (the blocks are numpy-vectorised), or None where that does not work: a block
        that takes only scalars, or a result that differs from the point-by-point
        evaluation at the first, middle and last sample (checked every time)."""
        n = ts.size
        if n < 4:
            return None
        try:
            with np.errstate(all="ignore"):
                v = np.asarray(self._evaluate(ts, ys)[key], dtype=float)
            v = np.broadcast_to(v, v.shape[:-1] + (n,) if v.ndim else (n,))
        except (TypeError, ValueError, IndexError, DiagramError):
            return None
        for k in (0, n // 2, n - 1):
            ref = np.asarray(self._evaluate(float(ts[k]), ys[:, k])[key], dtype=float)
            got = v[..., k]
            if ref.shape != got.shape or not np.array_equal(ref, got):
                if not (ref.shape == got.shape
                        and np.allclose(got, ref, rtol=4 * np.finfo(float).eps, atol=0)):
                    return None
        return np.array(v, dtype=float)

    def max_difference(self, f: Callable[[float, np.ndarray], Any],
                       samples: Iterable[tuple[float, Any]]) -> float:
        """Largest ``|rhs(t, x) - f(t, x)| / (1 + |f(t, x)|)`` over ``samples`` of
        ``(t, x)``.

        Raises :class:`DiagramError` when ``f`` returns a different number of
        derivatives. With the environment variable ``CH6_DIAGRAM_LOG`` set to a file
        name, each result is also appended to that file (one JSON line), so a test run
        can report the largest difference over all notebooks.
        """
        worst = 0.0
        count = 0
        for t, x in samples:
            a = self.rhs(t, x)
            b = np.asarray(f(t, np.asarray(x, dtype=float)), dtype=float).ravel()
            if b.shape != a.shape:
                raise DiagramError(f"the model returns {b.size} derivatives, the "
                                   f"diagram {a.size}")
            worst = max(worst, float(np.max(np.abs(a - b) / (1.0 + np.abs(b)))))
            count += 1
        if count == 0:
            raise DiagramError("max_difference needs at least one (t, x) sample")
        log = os.environ.get("CH6_DIAGRAM_LOG")   # maintainers: a run's differences
        if log:
            with open(log, "a", encoding="utf-8") as fh:
                fh.write(json.dumps({"states": self.state_names, "samples": count,
                                     "max": worst}) + "\n")
        return worst
