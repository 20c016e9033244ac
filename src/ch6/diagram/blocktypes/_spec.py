"""What a block type is: :class:`BlockType`, and the helpers the palettes share."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ..base import REQUIRED, DiagramError

__all__ = ["BlockType", "REQUIRED", "const", "by_function", "whole", "SOURCE", "SISO"]


def const(n: int) -> Callable[[dict], int]:
    """A port count that does not depend on the parameters."""
    return lambda p: n


def _no_glyph(p: dict) -> tuple[str, str]:
    return "", ""


@dataclass(frozen=True)
class BlockType:
    """One Simulink block type, everything ``ch6.diagram`` knows about it in one place.

    ``params`` maps each dialog parameter to its default (:data:`REQUIRED` for none);
    ``n_in``/``n_out`` give the number of ports from the parameters; ``feedthrough``
    says whether the output depends on the input at the same instant. ``check`` raises
    :class:`~ch6.diagram.DiagramError` for bad parameters (and prepares the block:
    a Fcn compiles its expression). ``output(b, t, u)`` is the outputs of a stateless
    block (None for the blocks :mod:`ch6.diagram.compile` handles: the states and the
    Derivative); ``derivative(b, t, d_in, n)`` the exact time derivative of its output
    from ``d_in(k)``, the derivative of its input ``k`` of ``n`` (None: a signal through
    it is not a known function of time). ``glyph(params)`` is the text in its icon and
    the text under it. ``python`` says in a few words what it is in the Python code,
    ``book`` the same in MyST markdown for the book's Simulink index.
    """

    name: str
    palette: str
    params: dict
    python: str
    book: str
    n_in: Callable[[dict], int] = const(1)
    n_out: Callable[[dict], int] = const(1)
    feedthrough: bool = True
    stateful: bool = False
    check: Callable[[Any], None] | None = None
    output: Callable[[Any, Any, list], list] | None = None
    derivative: Callable[..., Any] | None = None
    glyph: Callable[[dict], tuple[str, str]] = _no_glyph


SOURCE = dict(n_in=const(0), n_out=const(1))
SISO = dict(n_in=const(1), n_out=const(1))


def by_function(call: Callable[[dict], Any], kind: str = " block") -> Callable[[Any], None]:
    """A check that calls the ``ch6`` function the block maps to (``call(params)``) and
    reports its ValueError or TypeError as a :class:`DiagramError`."""
    def check(b: Any) -> None:
        try:
            call(b.params)
        except (ValueError, TypeError) as exc:
            raise DiagramError(f"{b.type}{kind} {b.name!r}: {exc}") from None
    return check


def whole(v: Any) -> bool:
    """Whether ``v`` is a whole number >= 1 (not a bool)."""
    return isinstance(v, int) and not isinstance(v, bool) and v >= 1
