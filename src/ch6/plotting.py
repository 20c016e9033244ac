"""One figure style for the book, and a Simulink-Scope-like helper.

:func:`use_style` sets white backgrounds, a light grid, readable sizes and a fixed colour
cycle. :func:`scope` draws several signals on stacked axes that share the time axis, as
a Scope block with several inputs does, each with its label and unit.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

__all__ = ["STYLE", "use_style", "scope", "label"]

#: rcParams of the book's figures.
STYLE: dict[str, Any] = {
    "figure.facecolor": "white",
    "axes.facecolor": "white",
    "savefig.facecolor": "white",
    "figure.figsize": (7.0, 3.6),
    "figure.dpi": 100,
    "figure.constrained_layout.use": True,
    "axes.grid": True,
    "grid.color": "0.85",
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "legend.frameon": False,
    "lines.linewidth": 1.6,
    "axes.prop_cycle": mpl.cycler(color=["#1f5fa8", "#d1495b", "#2e8b57", "#edae49", "#6a4c93",
                                         "#555555"]),
    "svg.hashsalt": "ch6",
}


def use_style() -> None:
    """Apply the book's figure style (call once at the top of a notebook)."""
    mpl.rcParams.update(STYLE)


def label(name: str, unit: str | None = None) -> str:
    """An axis label ``"name (unit)"`` (just ``name`` for a dimensionless quantity)."""
    return f"{name} ({unit})" if unit else name


def scope(t: np.ndarray, signals: Mapping[str, Any], *, units: Mapping[str, str] | None = None,
          time_unit: str = "s", height: float = 1.9, legend: bool = True,
          figsize: Sequence[float] | None = None) -> tuple[plt.Figure, np.ndarray]:
    """Plot signals on stacked axes sharing the time axis (a multi-input Scope block).

    Parameters
    ----------
    t : array_like
        Common time vector.
    signals : mapping
        ``{axis label: y}`` where ``y`` is an array, or a mapping ``{curve label: y}`` to
        overlay several curves on one axis (each curve may also be ``(t_i, y_i)`` with
        its own time vector, or ``(t_i, y_i, style_dict)``).
    units : mapping, optional
        ``{axis label: unit}`` for the y labels.
    time_unit : str
        Unit of the time axis.

    Returns
    -------
    fig, axes
    """
    units = dict(units or {})
    n = len(signals)
    fig, axes = plt.subplots(n, 1, sharex=True, squeeze=False,
                             figsize=figsize or (7.0, max(2.4, height * n + 0.6)))
    axes = axes[:, 0]
    for ax, (name, y) in zip(axes, signals.items()):
        curves = y if isinstance(y, Mapping) else {name: y}
        for lab, c in curves.items():
            style: dict = {}
            if isinstance(c, tuple):
                tc, yc, *rest = c
                style = rest[0] if rest else {}
            else:
                tc, yc = t, c
            ax.plot(tc, yc, label=lab, **style)
        ax.set_ylabel(label(name, units.get(name)))
        if legend and (isinstance(y, Mapping) and len(y) > 1):
            ax.legend(loc="best")
    axes[-1].set_xlabel(label("Time", time_unit))
    return fig, axes
