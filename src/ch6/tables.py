"""Result tables: an HTML table in the book, fixed-width text for nbval.

A notebook that shows several numbers side by side (a sweep, a comparison of runs)
builds a :class:`Table` of already formatted strings and displays it. The book renders
the HTML (a real table that wraps and never overflows the page); nbval compares the
plain text, so every cell must be formatted at a fixed precision by the notebook.

Cells may hold inline math as ``$...$``; it is typeset in the book.
"""

from __future__ import annotations

import html
import re
from typing import Any, Sequence

from ._text import text_table

__all__ = ["Table", "html_cell"]

_MATH = re.compile(r"\$([^$]+)\$")


def html_cell(text: str) -> str:
    """Escape ``text`` for HTML, turning ``$...$`` into MathJax inline math ``\\(...\\)``."""
    parts = _MATH.split(str(text))
    out = []
    for i, part in enumerate(parts):
        out.append(html.escape(part) if i % 2 == 0 else f"\\({html.escape(part)}\\)")
    return "".join(out)


class Table:
    """A small table of strings.

    Parameters
    ----------
    columns : sequence of str
        Column headers.
    rows : sequence of sequences of str
        The cells, already formatted (``f"{x:.4f}"``); numbers are refused, so that what
        nbval compares is always a fixed format.
    align : str, optional
        One letter per column, ``"l"`` or ``"r"`` (default: right for every column
        whose cells all start like a number, left otherwise).

    Examples
    --------
    >>> t = Table(["h (s)", "error (m)"], [["0.01", "1.2e-08"], ["0.005", "7.5e-10"]])
    >>> print(t)
    h (s)  error (m)
    -----  ---------
    0.01   1.2e-08
    0.005  7.5e-10
    """

    def __init__(self, columns: Sequence[str], rows: Sequence[Sequence[Any]], *,
                 align: str | None = None) -> None:
        self.columns = [str(c) for c in columns]
        self.rows = []
        for i, row in enumerate(rows):
            row = list(row)
            if len(row) != len(self.columns):
                raise ValueError(f"row {i} has {len(row)} cells for {len(self.columns)} columns")
            for cell in row:
                if not isinstance(cell, str):
                    raise TypeError(f"row {i}: cell {cell!r} is a {type(cell).__name__}; format "
                                    f"it as a string at a fixed precision (f'{{x:.4f}}') so "
                                    f"that nbval can compare it")
            self.rows.append(row)
        if align is None:
            align = "".join("r" if self.rows and all(_numeric(r[j]) for r in self.rows) else "l"
                            for j in range(len(self.columns)))
        if len(align) != len(self.columns) or set(align) - {"l", "r"}:
            raise ValueError(f"align needs one of 'l'/'r' per column, got {align!r}")
        self.align = align

    def __str__(self) -> str:
        return text_table(self.columns, self.rows)

    def __repr__(self) -> str:
        return str(self)

    def _repr_html_(self) -> str:
        style = {"l": "left", "r": "right"}
        head = "".join(f'<th style="text-align:{style[a]}">{html_cell(c)}</th>'
                       for c, a in zip(self.columns, self.align))
        body = "".join("<tr>" + "".join(f'<td style="text-align:{style[a]}">{html_cell(c)}</td>'
                                        for c, a in zip(row, self.align)) + "</tr>"
                       for row in self.rows)
        return (f'<table class="ch6-table mathjax_process"><thead><tr>{head}</tr></thead>'
                f"<tbody>{body}</tbody></table>")


def _numeric(cell: str) -> bool:
    return bool(re.match(r"^\s*[-+−]?(\d|\.\d|inf|nan)", cell))
