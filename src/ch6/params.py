"""Parameter tables with units and provenance.

The solutions text gives only some numbers; every value a notebook uses is tagged as

* **stated**: written in the solutions text;
* **derived**: computed from stated values (computed in the notebook, never typed);
* **assumed**: chosen because the problem statement is missing (the reason is given).

A notebook builds one :class:`Parameters` object, shows it as a table, and uses the
same object in its code, so the table is what runs. The displayed table also stores its
values in the output metadata (``ch6.parameters``), where the book's check of typed
numbers finds the page's parameters.
"""

from __future__ import annotations

import html
import math
import numbers
from dataclasses import dataclass
from typing import Any, Iterator

from ._text import text_table

__all__ = ["Parameter", "Parameters", "PROVENANCES"]

PROVENANCES = ("stated", "derived", "assumed")

#: The output-metadata key under which a displayed table stores its parameters.
METADATA_KEY = "ch6.parameters"


@dataclass(frozen=True)
class Parameter:
    """One parameter: name (a Python identifier), symbol (LaTeX), value, unit, provenance, note."""

    name: str
    symbol: str
    value: Any
    unit: str
    provenance: str
    note: str = ""

    def value_text(self) -> str:
        v = self.value
        if isinstance(v, float):
            if math.isfinite(v) and v == round(v) and abs(v) < 1e15:  # in full: 14675760
                return str(int(round(v)))
            return f"{v:.6g}"
        return str(v)


class Parameters:
    """An ordered set of named parameters; values are read as attributes (``P.J``).

    Examples
    --------
    >>> P = Parameters("6.1")
    >>> P.add("J", 2.0, "kg·m²", "assumed", symbol="J", note="½Jω0² = 400 J")
    >>> P.add("omega0", 20.0, "rad/s", "assumed", symbol=r"\\omega_0")
    >>> P.derive("E0", 0.5 * P.J * P.omega0**2, "J", symbol="E_0", note="½ J ω0²")
    >>> P.E0
    400.0
    """

    def __init__(self, problem: str) -> None:
        self.problem = problem
        self._p: dict[str, Parameter] = {}

    def add(self, name: str, value: Any, unit: str, provenance: str, *, symbol: str | None = None,
            note: str = "") -> None:
        """Add a parameter. ``provenance`` is "stated", "derived" or "assumed"."""
        if provenance not in PROVENANCES:
            raise ValueError(f"provenance must be one of {PROVENANCES}, got {provenance!r}")
        if not name.isidentifier() or name.startswith("_"):
            raise ValueError(f"parameter name must be a public Python identifier, got {name!r}")
        if name in self._p:
            raise ValueError(f"parameter {name!r} is already defined")
        self._p[name] = Parameter(name, symbol or name, value, unit, provenance, note)

    def derive(self, name: str, value: Any, unit: str, *, symbol: str | None = None,
               note: str = "") -> None:
        """Add a value computed from others (provenance "derived")."""
        self.add(name, value, unit, "derived", symbol=symbol, note=note)

    def __getattr__(self, name: str) -> Any:
        p = self.__dict__.get("_p", {})
        if name in p:
            return p[name].value
        raise AttributeError(f"no parameter {name!r} in problem {self.__dict__.get('problem')}")

    def __getitem__(self, name: str) -> Parameter:
        return self._p[name]

    def __iter__(self) -> Iterator[Parameter]:
        return iter(self._p.values())

    def values(self) -> dict[str, Any]:
        """``{name: value}`` for all parameters."""
        return {k: p.value for k, p in self._p.items()}

    def __str__(self) -> str:
        return text_table(["symbol", "value", "unit", "provenance", "note"],
                          [[p.name, p.value_text(), p.unit, p.provenance, p.note] for p in self])

    def __repr__(self) -> str:
        return str(self)

    def records(self) -> list[dict]:
        """The parameters as plain dicts (the value a float rounded to 12 significant
        digits when it is a real number, else its text), for the output metadata
        ``ch6.parameters`` that the book's checks of typed numbers read."""
        out = []
        for p in self:
            v = p.value
            is_real = isinstance(v, numbers.Real) and not isinstance(v, bool)
            value = float(f"{float(v):.12g}") if is_real and math.isfinite(v) else p.value_text()
            out.append({"name": p.name, "value": value, "unit": p.unit,
                        "provenance": p.provenance})
        return out

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> tuple[dict, dict]:
        data = {"text/plain": str(self), "text/html": self._repr_html_(),
                "text/latex": _latex_table(self)}
        return data, {METADATA_KEY: {"problem": self.problem, "parameters": self.records()}}

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{h}</th>" for h in ("Symbol", "Value", "Unit", "Provenance",
                                                 "Source / reasoning"))
        body = "".join(
            f'<tr><td>\\({p.symbol}\\)</td><td>{html.escape(p.value_text())}</td>'
            f'<td>{html.escape(p.unit)}</td>'
            f'<td class="ch6-{p.provenance}">{p.provenance}</td><td>{html.escape(p.note)}</td></tr>'
            for p in self)
        return (f'<table class="ch6-params mathjax_process"><thead><tr>{head}</tr></thead>'
                f'<tbody>{body}</tbody></table>')


def _latex_table(params: Parameters) -> str:
    """The parameter table as LaTeX (the book's PDF): symbols as math, the rest as text."""
    from .tables import latex_escape, latex_table

    rows = [[f"${p.symbol}$", latex_escape(p.value_text()), latex_escape(p.unit),
             p.provenance, latex_escape(p.note)] for p in params]
    return latex_table(["Symbol", "Value", "Unit", "Provenance", "Source / reasoning"], rows,
                       "lrlll")
