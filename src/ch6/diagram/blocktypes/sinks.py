"""Sinks: Scope, To Workspace."""

from __future__ import annotations

from ._spec import BlockType, const
from .routing import check_inputs

TYPES = [
    BlockType(
        "Scope", "sinks", {"inputs": 1}, "ch6.plotting.scope",
        "{py:func}`ch6.plotting.scope` (or a matplotlib plot of `sol.t`, `sol.y`)",
        n_in=lambda p: int(p["inputs"]), n_out=const(0), check=check_inputs,
        output=lambda b, t, u: [], glyph=lambda p: ("Scope", "")),
    BlockType(
        "To Workspace", "sinks", {"variable_name": "simout"},
        "the arrays of the solve_ivp solution",
        "the arrays `sol.t` and `sol.y` that `solve_ivp` returns", n_out=const(0),
        output=lambda b, t, u: [],
        glyph=lambda p: (p["variable_name"], "To Workspace")),
]
