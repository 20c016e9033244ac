"""Block icons as Simulink draws them: what is written and drawn inside each block.

:func:`decorate` fills a placed block's ``texts``, ``lines`` and ``marks`` (its icon);
the renderer draws them as they are and the lint checks them.
"""

from __future__ import annotations

import math

from .geometry import FONT_ICON, FONT_PORT, R_SUM, BlockLayout, measure, text


def _gain(bl: BlockLayout, icon: str) -> None:
    tw, _ = measure(icon, FONT_ICON)
    base = bl.x + bl.w / 2 if bl.flip else bl.x - bl.w / 2
    sign = -1.0 if bl.flip else 1.0
    bl.texts.append(text(base + sign * (0.06 + tw / 2), bl.y, icon, FONT_ICON,
                         owner=bl.name))


def _sum_signs(bl: BlockLayout, signs: str) -> None:
    """Each input's sign outside the circle, beside its wire (above a horizontal one,
    left of a vertical one), or inside a rectangular Sum by its port."""
    for port, s in zip(bl.inputs, signs.replace("|", "")):
        mark = "$+$" if s == "+" else "$-$"
        if bl.shape != "circle":
            t = text(0.0, port.y, mark, FONT_ICON, owner=bl.name)
            t.x = port.x + (-1 if port.side == "E" else 1) * (0.1 + t.w / 2)
            bl.texts.append(t)
            continue
        dx, dy = {"W": (-1, 0), "E": (1, 0), "N": (0, 1), "S": (0, -1)}[port.side]
        t = text(0.0, 0.0, mark, FONT_ICON, owner=bl.name)
        if dy == 0:     # above the wire, just outside the circle
            t.x = bl.x + dx * (R_SUM + t.w / 2 + 0.02)
            t.y = bl.y + 0.05 + t.h / 2
        else:           # left of the wire, just outside the circle
            t.x = bl.x - 0.05 - t.w / 2
            t.y = bl.y + dy * (R_SUM + t.h / 2 + 0.0)
        bl.texts.append(t)


def _product(bl: BlockLayout, ops: str, icon: str) -> None:
    if icon:                       # all inputs multiply: one x in the middle
        bl.texts.append(text(bl.x, bl.y, icon, FONT_ICON + 2, owner=bl.name))
        return
    for port, op in zip(bl.inputs, ops):          # Simulink's Divide: x and ÷ by port
        mark = r"$\times$" if op == "*" else r"$\div$"
        x = port.x + (-0.2 if port.side == "E" else 0.2)
        bl.texts.append(text(x, port.y, mark, FONT_ICON, owner=bl.name))


def _switch(bl: BlockLayout, position: int) -> None:
    """Two contacts, the pivot and the lever on the contact of the current position."""
    inward = -1.0 if bl.flip else 1.0
    contacts = [(p.x + inward * 0.35, p.y) for p in bl.inputs]
    out = bl.outputs[0]
    pivot = (out.x - inward * 0.35, out.y)
    for p, c in zip(bl.inputs, contacts):
        bl.lines.append([(p.x, p.y), c])
    bl.lines.append([pivot, (out.x, out.y)])
    bl.lines.append([pivot, contacts[position - 1]])
    bl.marks += contacts + [pivot]


def _scope(bl: BlockLayout) -> None:
    """A screen with a trace."""
    x0, x1 = bl.x - 0.35, bl.x + 0.35
    y0, y1 = bl.y - 0.25, bl.y + 0.25
    bl.lines.append([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)])
    bl.lines.append([(x0 + 0.05 + 0.6 * k / 24,
                      bl.y + 0.15 * math.sin(2 * math.pi * k / 12)) for k in range(25)])


def _subsystem(bl: BlockLayout, b, icon: str) -> None:
    """The title in the middle, each port's name inside the box by its port."""
    bl.texts.append(text(bl.x, bl.y, icon, FONT_ICON, owner=bl.name))
    for ports, kind in ((bl.inputs, "Inport"), (bl.outputs, "Outport")):
        for port, name in zip(ports, b.params["diagram"].port_names(kind)):
            t = text(0.0, port.y, name, FONT_PORT, "#333333", bl.name)
            inward = -1.0 if port.side == "E" else 1.0
            t.x = port.x + inward * (0.08 + t.w / 2)
            bl.texts.append(t)


def _written(bl: BlockLayout, b, icon: str) -> None:
    """The icon text in the middle (a fraction a little larger)."""
    if icon:
        size = FONT_ICON + (2 if "frac" in icon else 0)
        bl.texts.append(text(bl.x, bl.y, icon, size, owner=bl.name))


def _drawn(bl: BlockLayout, b, icon: str) -> None:
    """Nothing written: the shape is the icon (Mux, Demux)."""


#: Block type -> the function filling its icon, ``(placed block, block, icon text)``
#: (a test checks it covers every block type).
ICONS = {
    "Gain": lambda bl, b, icon: _gain(bl, icon),
    "Sum": lambda bl, b, icon: _sum_signs(bl, b.params["signs"]),
    "Product": lambda bl, b, icon: _product(bl, b.params["inputs"], icon),
    "Manual Switch": lambda bl, b, icon: _switch(bl, b.params["position"]),
    "Scope": lambda bl, b, icon: _scope(bl),
    "Subsystem": _subsystem, "Mux": _drawn, "Demux": _drawn,
    **{t: _written for t in ("Constant", "Clock", "Step", "Pulse Generator",
                             "Sine Wave", "Ramp", "Fcn", "Math Function", "Sign", "Abs",
                             "Saturation", "Dead Zone", "Coulomb & Viscous Friction",
                             "Integrator", "Transfer Fcn", "State-Space", "Derivative",
                             "To Workspace", "Inport", "Outport")},
}


def decorate(bl: BlockLayout, b, icon: str) -> None:
    """Fill the icon of block ``b`` placed as ``bl``."""
    ICONS[b.type](bl, b, icon)
