"""Ports & subsystems: Subsystem, Inport, Outport.

A Subsystem holds a model (:class:`~ch6.diagram.base.Model`, in practice a
:class:`~ch6.diagram.Diagram`) whose Inport and Outport blocks are its ports; compiling
flattens it, so Inport and Outport pass their signal through.
"""

from __future__ import annotations

from ..base import REQUIRED, DiagramError, Model
from ._spec import SOURCE, BlockType, const, whole


def _check_subsystem(b) -> None:
    if not isinstance(b.params["diagram"], Model):
        raise DiagramError(f"Subsystem {b.name!r}: diagram must be a ch6.diagram.Diagram")


def _check_port(b) -> None:
    if not whole(b.params["port"]):
        raise DiagramError(f"{b.type} {b.name!r}: port must be a whole number >= 1, got "
                           f"{b.params['port']!r}")


def _through(b, t, u) -> list:
    return [u[0]]


def _d_through(p, t, d_in, n):
    return d_in(0)


def _port_glyph(p: dict) -> tuple[str, str]:
    return str(p["port"]), ""


TYPES = [
    BlockType(
        "Subsystem", "subsystems", {"diagram": REQUIRED}, "a Python function",
        "a Python function of the subsystem's inputs",
        n_in=lambda p: p["diagram"]._n_ports("Inport"),
        n_out=lambda p: p["diagram"]._n_ports("Outport"), check=_check_subsystem,
        glyph=lambda p: (p["diagram"].title or "Subsystem", "")),
    BlockType(
        "Inport", "subsystems", {"port": 1}, "a function argument",
        "an argument of that function", **SOURCE, check=_check_port, output=_through,
        derivative=_d_through, glyph=_port_glyph),
    BlockType(
        "Outport", "subsystems", {"port": 1}, "a return value",
        "a return value of that function", n_out=const(0), check=_check_port,
        output=_through, derivative=_d_through, glyph=_port_glyph),
]
