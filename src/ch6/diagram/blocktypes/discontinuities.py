"""Discontinuities: Saturation, Dead Zone, Coulomb & Viscous Friction."""

from __future__ import annotations

from ... import blocks as B
from ..glyphs import num
from ._spec import BlockType, by_function

TYPES = [
    BlockType(
        "Saturation", "discontinuities", {"upper_limit": 0.5, "lower_limit": -0.5},
        "ch6.blocks.saturation", "{py:func}`ch6.blocks.saturation`",
        check=by_function(lambda p: B.saturation(0.0, p["upper_limit"],
                                                 p["lower_limit"])),
        output=lambda b, t, u: [B.saturation(u[0], b.params["upper_limit"],
                                             b.params["lower_limit"])],
        glyph=lambda p: ("Saturation",
                         f"$[{num(p['lower_limit'])}, {num(p['upper_limit'])}]$")),
    BlockType(
        "Dead Zone", "discontinuities", {"start": -0.5, "end": 0.5},
        "ch6.blocks.dead_zone", "{py:func}`ch6.blocks.dead_zone`",
        check=by_function(lambda p: B.dead_zone(0.0, p["start"], p["end"])),
        output=lambda b, t, u: [B.dead_zone(u[0], b.params["start"], b.params["end"])],
        glyph=lambda p: ("Dead Zone", f"$[{num(p['start'])}, {num(p['end'])}]$")),
    BlockType(
        "Coulomb & Viscous Friction", "discontinuities", {"offset": 1.0, "gain": 1.0},
        "ch6.blocks.coulomb_viscous_friction",
        "{py:func}`ch6.blocks.coulomb_viscous_friction`",
        check=by_function(lambda p: B.coulomb_viscous_friction(0.0, p["offset"],
                                                               p["gain"])),
        output=lambda b, t, u: [B.coulomb_viscous_friction(u[0], b.params["offset"],
                                                           b.params["gain"])],
        glyph=lambda p: ("Coulomb &\nviscous",
                         f"offset ${num(p['offset'])}$, gain ${num(p['gain'])}$")),
]
