"""The claims table: what the worked solution says, beside what the notebook computed.

A notebook states every numeric or qualitative claim of the solutions text with
:meth:`Claims.number` or :meth:`Claims.fact`, shows the table, and calls
:meth:`Claims.check`, which raises :class:`ClaimError` listing every claim that does not
hold. The table is shown as HTML in the book, as LaTeX in its PDF and as fixed-precision
text (which nbval compares), and it carries a machine-readable copy of itself in the
output's metadata (key ``ch6.claims``), which a summary page collects from the stored
notebooks with :func:`collect`.

Every claim says what it rests on, its ``source``:

``"text"``
    The solutions text states it, and the computation could contradict it: a test of
    the model. Its "Stated" value is the text's own number or statement.
``"built-in"``
    The text states it, but a parameter of the page was derived, fitted or tuned from
    that very statement, or the statement holds by construction of the page's diagram,
    model or a law whatever the model's numbers (``rests_on`` names the parameter, or
    the diagram, model or law), so the claim can only fail through rounding or
    integration error: it checks consistency, not the model.
``"own"``
    A finding of the page, not a statement of the text. It has no "Stated" value (the
    table shows "—"); a numeric finding is compared with an independent reference
    (:meth:`Claims.finding`), a qualitative one carries its evidence.
"""

from __future__ import annotations

import html
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Iterable

from ._text import text_table
from .tables import html_cell, latex_cell, latex_escape, latex_table

__all__ = ["Claim", "Claims", "ClaimError", "collect", "METADATA_KEY", "SOURCES", "LEGEND"]

#: The output-metadata key under which a claims table stores its records in a notebook.
METADATA_KEY = "ch6.claims"

#: What a claim can rest on (see the module docstring).
SOURCES = ("text", "built-in", "own")

#: What the three sources mean, in the words the book shows under each table.
LEGEND = {
    "text": "the solutions text states it, and the run could contradict it",
    "built-in": "the text states it, but the named parameter was derived or tuned from "
                "it, or it holds by the named diagram, model or law, so it checks "
                "consistency and rounding only",
    "own": "a finding of this page, not stated by the text (no stated value)",
}

#: What the "Stated" column shows for a finding of the page's own.
NO_STATED = "—"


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
    source: str  # "text", "built-in" or "own" (see the module docstring)
    rests_on: str = ""  # built-in: the parameter derived or tuned from the claim

    @property
    def source_text(self) -> str:
        """The source as the table shows it: ``text``, ``built-in (K_q)``, ``own``."""
        return f"built-in ({self.rests_on})" if self.source == "built-in" else self.source


class Claims:
    """The claims of one problem.

    Parameters
    ----------
    problem : str
        The problem number, e.g. ``"6.1"``.

    Examples
    --------
    >>> c = Claims("6.1")
    >>> c.number("lost energy", stated=400, computed=399.9999, unit="J", atol=0.5,
    ...          source="text")
    >>> c.number("initial energy", stated=400, computed=400.0, unit="J", atol=0.5,
    ...          source="built-in", rests_on="J, omega0")
    >>> c.finding("energy still stored at 30 s", computed=2.4e-5, unit="J",
    ...           expected=0.0, against="closed form", atol=1e-3)
    >>> c.fact("the disk comes to rest", holds=True, evidence="speed 1e-4 rad/s at 30 s",
    ...        source="own")
    >>> c.check()
    """

    def __init__(self, problem: str) -> None:
        self.problem = problem
        self._items: list[Claim] = []

    @staticmethod
    def _source(claim: str, source: str, rests_on: str | None, allowed: tuple) -> str:
        if source not in SOURCES:
            raise ValueError(f"claim {claim!r}: source={source!r}; give one of "
                             f"{', '.join(map(repr, SOURCES))} (see ch6.claims)")
        if source not in allowed:
            hint = ("use Claims.finding(..., expected=..., against=...) for a numeric "
                    "finding of the page's own" if source == "own"
                    else f"allowed here: {', '.join(allowed)}")
            raise ValueError(f"claim {claim!r}: source={source!r} is not allowed here; {hint}")
        if source == "built-in":
            if not (isinstance(rests_on, str) and rests_on.strip()):
                raise ValueError(f"claim {claim!r}: a built-in claim names what it rests "
                                 "on, the parameter derived or tuned from it or the "
                                 "diagram, model or law it holds by: give rests_on='K_q'")
            return rests_on.strip()
        if rests_on:
            raise ValueError(f"claim {claim!r}: rests_on= is only for source='built-in'")
        return ""

    @staticmethod
    def _tolerance(claim: str, reference: float, atol: float | None,
                   rtol: float | None) -> tuple[float, str]:
        if atol is None and rtol is None:
            raise ValueError(f"claim {claim!r}: give atol= or rtol= (the rounding the text "
                             "allows, or the agreement the reference warrants)")
        tol = atol if atol is not None else rtol * abs(reference)
        text = f"± {tol:.3g}" + (f" ({rtol:.3g} rel.)" if rtol is not None and atol is None
                                 else "")
        return tol, text

    def number(self, claim: str, stated: float, computed: float, unit: str = "", *,
               source: str, rests_on: str | None = None, atol: float | None = None,
               rtol: float | None = None, digits: int = 4) -> None:
        """A number the text states: ``|computed - stated| <= atol`` or ``<= rtol*|stated|``.

        Give the tolerance the text's own rounding allows (a value printed as 24.44 holds
        if the computed one rounds to it: ``atol=0.005``). ``digits`` is the number of
        decimals the computed value is shown with. ``source`` is ``"text"`` or
        ``"built-in"`` (then ``rests_on`` names the parameter derived from the claim); a
        number of the page's own is a :meth:`finding`.
        """
        rests = self._source(claim, source, rests_on, ("text", "built-in"))
        stated_f, computed_f = float(stated), float(computed)
        tol, tol_text = self._tolerance(claim, stated_f, atol, rtol)
        ok = math.isfinite(computed_f) and abs(computed_f - stated_f) <= tol
        sfx = f" {unit}" if unit else ""
        self._items.append(Claim(self.problem, claim, f"{_number_text(stated_f)}{sfx}",
                                 f"{computed_f:.{digits}f}{sfx}", tol_text, bool(ok),
                                 "numeric", source, rests))

    def finding(self, claim: str, computed: float, unit: str = "", *, expected: float,
                against: str, atol: float | None = None, rtol: float | None = None,
                digits: int = 4) -> None:
        """A number of the page's own (``source="own"``), checked against an independent
        reference: ``expected`` is what ``against`` (a closed form, a tight-tolerance
        solver, a conservation law) gives. The "Stated" column stays empty ("—"); the
        computed column shows both numbers.
        """
        if not (isinstance(against, str) and against.strip()):
            raise ValueError(f"claim {claim!r}: say what the expected value comes from "
                             "(against='closed form')")
        computed_f, expected_f = float(computed), float(expected)
        tol, tol_text = self._tolerance(claim, expected_f, atol, rtol)
        ok = (math.isfinite(computed_f) and math.isfinite(expected_f)
              and abs(computed_f - expected_f) <= tol)
        sfx = f" {unit}" if unit else ""
        shown = (f"{computed_f:.{digits}f}{sfx} vs {expected_f:.{digits}f}{sfx} "
                 f"({against.strip()})")
        self._items.append(Claim(self.problem, claim, NO_STATED, shown, tol_text, bool(ok),
                                 "numeric", "own"))

    def fact(self, claim: str, holds: bool, evidence: str, stated: str | None = None, *,
             source: str, rests_on: str | None = None) -> None:
        """A qualitative claim (``holds`` computed from the results) with the evidence.

        ``source`` is ``"text"`` (``stated`` defaults to "yes": the text says so),
        ``"built-in"`` (name the parameter in ``rests_on``) or ``"own"`` (a finding of
        the page: no ``stated``, the table shows "—").

        Any text of a claim may hold inline math as ``$...$`` (``"$G(s) = 1/(2s^2 + 5)$"``);
        the book typesets it, the plain text keeps it as written.
        """
        rests = self._source(claim, source, rests_on, SOURCES)
        if source == "own":
            if stated is not None:
                raise ValueError(f"claim {claim!r}: a finding of the page's own has no "
                                 f"stated value (got stated={stated!r}); drop it")
            stated = NO_STATED
        self._items.append(Claim(self.problem, claim, "yes" if stated is None else stated,
                                 evidence, "", bool(holds), "qualitative", source, rests))

    @property
    def records(self) -> list[dict]:
        """The claims as a list of plain dicts (machine-readable)."""
        return [asdict(c) for c in self._items]

    @property
    def all_pass(self) -> bool:
        return all(c.passed for c in self._items)

    def __len__(self) -> int:
        return len(self._items)

    def counts(self) -> dict[str, int]:
        """How many claims rest on each source."""
        return {s: sum(c.source == s for c in self._items) for s in SOURCES}

    def _rows(self) -> list[list[str]]:
        return [[c.claim, c.source_text, c.stated, c.computed, c.tolerance,
                 "pass" if c.passed else "FAIL"] for c in self._items]

    def __str__(self) -> str:
        return text_table(["claim", "source", "stated", "computed", "tolerance", "result"],
                          self._rows())

    def __repr__(self) -> str:
        return str(self)

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{h}</th>" for h in
                       ("Claim", "Source", "Stated", "Computed", "Tolerance", "Result"))
        body = []
        for r, c in zip(self._rows(), self._items):
            cls = "ch6-pass" if c.passed else "ch6-fail"
            src = (f'<td class="ch6-source ch6-source-{c.source}" '
                   f'title="{html.escape(LEGEND[c.source])}">{html_cell(r[1])}</td>')
            cells = (f"<td>{html_cell(r[0])}</td>{src}"
                     + "".join(f"<td>{html_cell(x)}</td>" for x in r[2:5]))
            verdict = "✔ pass" if c.passed else "✘ FAIL"
            body.append(f'<tr class="{cls}">{cells}<td>{verdict}</td></tr>')
        used = [s for s in SOURCES if any(c.source == s for c in self._items)]
        legend = "; ".join(f"<em>{s}</em>: {html.escape(LEGEND[s])}" for s in used)
        return (f'<table class="ch6-claims mathjax_process"><thead><tr>{head}</tr></thead>'
                f'<tbody>{"".join(body)}</tbody></table>'
                f'<p class="ch6-claims-legend">Source: {legend}.</p>')

    def _repr_latex_(self) -> str:
        """The table as LaTeX (the book's PDF): math typeset, the legend under it."""
        rows = [[latex_cell(x) for x in r[:5]] + ["pass" if c.passed else r"\textbf{FAIL}"]
                for r, c in zip(self._rows(), self._items)]
        used = [s for s in SOURCES if any(c.source == s for c in self._items)]
        legend = "; ".join(rf"\emph{{{s}}}: {latex_escape(LEGEND[s])}" for s in used)
        return latex_table(["Claim", "Source", "Stated", "Computed", "Tolerance", "Result"],
                           rows, "llllll", after=f"Source: {legend}.")

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> tuple[dict, dict]:
        data = {"text/plain": str(self), "text/html": self._repr_html_(),
                "text/latex": self._repr_latex_()}
        return data, {METADATA_KEY: {"claims": self.records}}

    def check(self) -> None:
        """Raise :class:`ClaimError` naming every claim that fails (and if there are none)."""
        if not self._items:
            raise ClaimError(f"Problem {self.problem}: no claims were stated")
        bad = [c for c in self._items if not c.passed]
        if bad:
            lines = "\n".join(f"  - {c.claim} [{c.source_text}]: stated {c.stated}, "
                              f"computed {c.computed} ({c.tolerance})" for c in bad)
            raise ClaimError(f"Problem {self.problem}: {len(bad)} of {len(self._items)} claims "
                             f"fail:\n{lines}")


def collect(notebooks: Iterable[str | Path]) -> list[dict]:
    """Gather the claims records stored in executed notebooks (for a summary page)."""
    out: list[dict] = []
    for path in notebooks:
        nb = json.loads(Path(path).read_text(encoding="utf-8"))
        for cell in nb.get("cells", []):
            for o in cell.get("outputs", []):
                meta = o.get("metadata", {})
                if METADATA_KEY in meta:
                    out.extend(dict(r, notebook=Path(path).name)
                               for r in meta[METADATA_KEY]["claims"])
    return out
