"""Block types: each Simulink block type as one unit, grouped by palette.

A :class:`BlockType` holds everything the package knows about a type: its dialog
parameters and their defaults, its ports, whether it feeds its input straight through,
the checks of its parameters (by the rules of the ``ch6`` function it maps to, so a bad
parameter fails where it is written, not when the model runs), what it computes
(``output``, and ``derivative`` for a signal of known time dependence), the text of its
icon and what it is in the Python code. One module per palette, as Simulink (and bdsim)
groups them: :mod:`~.sources`, :mod:`~.mathops`, :mod:`~.continuous`,
:mod:`~.discontinuities`, :mod:`~.routing`, :mod:`~.sinks`, :mod:`~.subsystems`.

The stages keep their own views as tables keyed by the type name (the sizes in
:mod:`ch6.diagram.layout`, the icons in :mod:`ch6.diagram.icons`, the Xcos blocks in
:mod:`ch6.diagram.xcos`); a test checks that each table covers :data:`BLOCK_TYPES`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from ..base import REQUIRED, DiagramError, Wire, parse_end
from . import continuous, discontinuities, mathops, routing, sinks, sources, subsystems
from ._spec import BlockType
from .mathops import FCN_FUNCS, compile_fcn

__all__ = ["BLOCK_TYPES", "PALETTES", "BlockType", "Block", "Wire", "DiagramError",
           "REQUIRED", "validate", "glyph", "parse_end", "compile_fcn", "FCN_FUNCS"]

#: The palettes, in the order of the book's Simulink index.
PALETTES = (sources, mathops, continuous, discontinuities, routing, sinks, subsystems)

#: Simulink block type name -> :class:`BlockType`, palette by palette.
BLOCK_TYPES: dict[str, BlockType] = {t.name: t for m in PALETTES for t in m.TYPES}


@dataclass
class Block:
    """One block: its id in the Python code, Simulink type, parameters, layout hints."""

    name: str
    type: str
    params: dict
    at: tuple[float, float] | None = None
    flip: bool = False
    display_name: str | None = None
    fcn: Callable | None = field(default=None, repr=False)

    @property
    def spec(self) -> BlockType:
        return BLOCK_TYPES[self.type]

    @property
    def n_in(self) -> int:
        return self.spec.n_in(self.params)

    @property
    def n_out(self) -> int:
        return self.spec.n_out(self.params)

    @property
    def shown_name(self) -> str:
        """The name drawn under the block (Simulink's), the Python id by default."""
        return self.display_name if self.display_name is not None else self.name


def validate(b: Block) -> None:
    """Check a block's parameters; raise :class:`DiagramError` saying what is wrong."""
    if b.spec.check is not None:
        b.spec.check(b)


def glyph(b: Block) -> tuple[str, str]:
    """(text inside the block's icon, parameter text under it) of a block."""
    return b.spec.glyph(b.params)
