"""The bottom layer of ``ch6.diagram``: the error, a wire, and what a model holds.

Nothing here imports another module of the package. :class:`Model` is the part of a
:class:`~ch6.diagram.Diagram` the lower layers read (its title, blocks and wires), so
that a block type can check that a Subsystem holds a model without importing the
:class:`~ch6.diagram.Diagram` that sits on top of them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


class DiagramError(ValueError):
    """A diagram that cannot be compiled or drawn, with the reason."""


REQUIRED = object()  # marks a required parameter


@dataclass(frozen=True)
class Wire:
    src: str
    src_port: int
    dst: str
    dst_port: int
    label: str | None = None


def parse_end(end: str, what: str) -> tuple[str, int]:
    """``"block"`` -> ``("block", 1)``, ``"block:k"`` -> ``("block", k)``."""
    if not isinstance(end, str) or not end:
        raise DiagramError(f"wire {what} must be 'block' or 'block:port', got {end!r}")
    name, _, port = end.rpartition(":") if ":" in end else (end, "", "1")
    if not port.isdigit() or int(port) < 1:
        raise DiagramError(f"wire {what} {end!r}: the port must be a whole number >= 1")
    return name, int(port)


class Model:
    """A model's title, its blocks (by name, in the order added) and its wires."""

    def __init__(self, title: str = "") -> None:
        self.title = title
        self._blocks: dict[str, Any] = {}
        self._wires: list[Wire] = []

    def _n_ports(self, kind: str) -> int:
        """The number of ``kind`` ("Inport" or "Outport") blocks, numbered 1..n."""
        ports = sorted(b.params["port"] for b in self._blocks.values()
                       if b.type == kind)
        if ports != list(range(1, len(ports) + 1)):
            raise DiagramError(f"subsystem {self.title!r}: {kind} ports must be "
                               f"numbered 1..n, got {ports}")
        return len(ports)

    def port_names(self, kind: str) -> list[str]:
        """The shown names of the ``kind`` ("Inport" or "Outport") blocks, by port."""
        ports = sorted((b for b in self._blocks.values() if b.type == kind),
                       key=lambda b: b.params["port"])
        return [b.shown_name for b in ports]
