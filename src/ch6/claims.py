"""The claims table: what the worked solution says, beside what the notebook computed.

A notebook states every numeric or qualitative claim of the solutions text with
:meth:`Claims.number` or :meth:`Claims.fact`, shows the table, and calls
:meth:`Claims.check`, which raises :class:`ClaimError` listing every claim that does not
hold. The table is shown as HTML in the book and as fixed-precision text (which nbval
compares), and it carries a machine-readable copy of itself in the output's metadata
(key ``ch6.claims``), which a summary page collects from the stored notebooks with
:func:`collect`.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Iterable

from ._text import text_table
from .tables import html_cell

__all__ = ["Claim", "Claims", "ClaimError", "collect", "METADATA_KEY"]

#: The output-metadata key under which a claims table stores its records in a notebook.
METADATA_KEY = "ch6.claims"


def _number_text(x: float) -> str:
    """A stated value as the text prints it: whole numbers in full (14675760), others
    to 6 significant digits."""
    if math.isfinite(x) and x == round(x) and abs(x) < 1e15:
        return str(int(round(x)))
    return f"{x:g}"


class ClaimError(AssertionError):
    """Raised by :meth:`Claims.check` when a claim of the solutions does not hold."""


@dataclass(frozen=True)
class Claim:
    """One claim: what the text says, what we computed, and whether they agree."""

    problem: str
    claim: str
    stated: str
    computed: str
    tolerance: str
    passed: bool
    kind: str  # "numeric" or "qualitative"


class Claims:
    """The claims of one problem.

    Parameters
    ----------
    problem : str
        The problem number, e.g. ``"6.1"``.

    Examples
    --------
    >>> c = Claims("6.1")
    >>> c.number("initial energy", stated=400, computed=400.0000001, unit="J", atol=1e-3)
    >>> c.fact("the disk comes to rest", holds=True, evidence="speed 1e-4 rad/s at 30 s")
    >>> c.check()
    """

    def __init__(self, problem: str) -> None:
        self.problem = problem
        self._items: list[Claim] = []

    def number(self, claim: str, stated: float, computed: float, unit: str = "", *,
               atol: float | None = None, rtol: float | None = None, digits: int = 4) -> None:
        """A numeric claim: ``|computed - stated| <= atol`` or ``<= rtol*|stated|``.

        Give the tolerance the text's own rounding allows (a value printed as 24.44 holds
        if the computed one rounds to it: ``atol=0.005``). ``digits`` is the number of
        decimals the computed value is shown with.
        """
        if atol is None and rtol is None:
            raise ValueError(f"claim {claim!r}: give atol= or rtol= (the rounding the text allows)")
        stated_f, computed_f = float(stated), float(computed)
        tol = atol if atol is not None else rtol * abs(stated_f)
        ok = math.isfinite(computed_f) and abs(computed_f - stated_f) <= tol
        tol_text = f"± {tol:.3g}" + (f" ({rtol:.3g} rel.)" if rtol is not None and atol is None else "")
        sfx = f" {unit}" if unit else ""
        self._items.append(Claim(self.problem, claim, f"{_number_text(stated_f)}{sfx}", f"{computed_f:.{digits}f}{sfx}",
                                 tol_text, bool(ok), "numeric"))

    def fact(self, claim: str, holds: bool, evidence: str, stated: str = "yes") -> None:
        """A qualitative claim (``holds`` computed from the results) with the evidence.

        Any text of a claim may hold inline math as ``$...$`` (``"$G(s) = 1/(2s^2 + 5)$"``);
        the book typesets it, the plain text keeps it as written.
        """
        self._items.append(Claim(self.problem, claim, stated, evidence, "", bool(holds), "qualitative"))

    @property
    def records(self) -> list[dict]:
        """The claims as a list of plain dicts (machine-readable)."""
        return [asdict(c) for c in self._items]

    @property
    def all_pass(self) -> bool:
        return all(c.passed for c in self._items)

    def __len__(self) -> int:
        return len(self._items)

    def _rows(self) -> list[list[str]]:
        return [[c.claim, c.stated, c.computed, c.tolerance, "pass" if c.passed else "FAIL"] for c in self._items]

    def __str__(self) -> str:
        return text_table(["claim", "stated", "computed", "tolerance", "result"], self._rows())

    def __repr__(self) -> str:
        return str(self)

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{h}</th>" for h in ("Claim", "Stated", "Computed", "Tolerance", "Result"))
        body = []
        for r, c in zip(self._rows(), self._items):
            cls = "ch6-pass" if c.passed else "ch6-fail"
            cells = "".join(f"<td>{html_cell(x)}</td>" for x in r[:4])
            body.append(f'<tr class="{cls}">{cells}<td>{"✔ pass" if c.passed else "✘ FAIL"}</td></tr>')
        return (f'<table class="ch6-claims mathjax_process"><thead><tr>{head}</tr></thead>'
                f'<tbody>{"".join(body)}</tbody></table>')

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> tuple[dict, dict]:
        data = {"text/plain": str(self), "text/html": self._repr_html_()}
        return data, {METADATA_KEY: {"claims": self.records}}

    def check(self) -> None:
        """Raise :class:`ClaimError` naming every claim that fails (and if there are none)."""
        if not self._items:
            raise ClaimError(f"Problem {self.problem}: no claims were stated")
        bad = [c for c in self._items if not c.passed]
        if bad:
            lines = "\n".join(f"  - {c.claim}: stated {c.stated}, computed {c.computed} ({c.tolerance})" for c in bad)
            raise ClaimError(f"Problem {self.problem}: {len(bad)} of {len(self._items)} claims fail:\n{lines}")


def collect(notebooks: Iterable[str | Path]) -> list[dict]:
    """Gather the claims records stored in executed notebooks (for a summary page)."""
    out: list[dict] = []
    for path in notebooks:
        nb = json.loads(Path(path).read_text(encoding="utf-8"))
        for cell in nb.get("cells", []):
            for o in cell.get("outputs", []):
                meta = o.get("metadata", {})
                if METADATA_KEY in meta:
                    out.extend(dict(r, notebook=Path(path).name) for r in meta[METADATA_KEY]["claims"])
    return out
