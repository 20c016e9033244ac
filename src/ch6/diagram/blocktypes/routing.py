"""Signal routing: Manual Switch, Mux, Demux."""

from __future__ import annotations

import numpy as np

from ..base import DiagramError
from ._spec import BlockType, const, whole


def _check_switch(b) -> None:
    if b.params["position"] not in (1, 2):
        raise DiagramError(f"Manual Switch {b.name!r}: position must be 1 or 2, got "
                           f"{b.params['position']!r}")


def check_inputs(b) -> None:
    """``inputs`` a whole number >= 1 (Mux, Scope)."""
    ins = b.params.get("inputs")
    if not whole(ins):
        raise DiagramError(f"{b.type} block {b.name!r}: inputs must be a whole number "
                           f">= 1, got {ins!r}")


def _check_demux(b) -> None:
    if not whole(b.params["outputs"]):
        raise DiagramError(f"Demux block {b.name!r}: outputs must be a whole number "
                           f">= 1, got {b.params['outputs']!r}")


def _demux(b, t, u) -> list:
    parts = np.array_split(np.atleast_1d(np.asarray(u[0], dtype=float)),
                           b.params["outputs"])
    return [q[0] if q.size == 1 else q for q in parts]


TYPES = [
    BlockType(
        "Manual Switch", "routing", {"position": 1}, "an if in f(t, x)",
        "a Python `if` (or a parameter) choosing one of the two inputs", n_in=const(2),
        check=_check_switch, output=lambda b, t, u: [u[b.params["position"] - 1]]),
    BlockType(
        "Mux", "routing", {"inputs": 2}, "np.array([...])", "a list of signals `[u1, u2]`",
        n_in=lambda p: int(p["inputs"]), check=check_inputs,
        output=lambda b, t, u: [np.concatenate([np.atleast_1d(np.asarray(v, dtype=float))
                                                for v in u])]),
    BlockType(
        "Demux", "routing", {"outputs": 2}, "indexing", "indexing: `u[0]`, `u[1]`",
        n_out=lambda p: int(p["outputs"]), check=_check_demux, output=_demux),
]
