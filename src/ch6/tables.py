"""Result tables: an HTML table in the book, a LaTeX table in its PDF, text for nbval.

A notebook that shows several numbers side by side (a sweep, a comparison of runs)
builds a :class:`Table` of already formatted strings and displays it. The book renders
the HTML (a real table that wraps and never overflows the page), its PDF the LaTeX
(``text/latex``: a ``xltabular`` as wide as the text, breaking across pages); nbval
compares the plain text, so every cell must be formatted at a fixed precision by the
notebook.

Cells may hold inline math as ``$...$``; it is typeset in the book and in the PDF, and
the text around it is escaped; a code name in backticks (```max_step```) is set as code.
``latex_table`` is shared with the parameter and claims tables; its output starts with
``LATEX_TABLE_MARK``, by which the book's extension (``book/_ext/ch6_book.py``) passes it
to LaTeX as it is rather than as math.
"""

from __future__ import annotations

import html
import re
from typing import Any, Sequence

from ._text import text_table

__all__ = ["Table", "html_cell", "latex_cell", "latex_escape", "latex_table", "LATEX_TABLE_MARK"]

_MATH = re.compile(r"\$([^$]+)\$")
_CODE = re.compile(r"`([^`]+)`")


def _html_text(text: str) -> str:
    """Text outside math as HTML: escaped, a name in backticks as ``<code>``."""
    return "".join(html.escape(part) if i % 2 == 0 else f"<code>{html.escape(part)}</code>"
                   for i, part in enumerate(_CODE.split(text)))


def html_cell(text: str) -> str:
    """Escape ``text`` for HTML, turning ``$...$`` into MathJax inline math ``\\(...\\)``
    and a code name in backticks (```max_step```) into ``<code>``."""
    parts = _MATH.split(str(text))
    out = []
    for i, part in enumerate(parts):
        out.append(_html_text(part) if i % 2 == 0 else f"\\({html.escape(part)}\\)")
    return "".join(out)


#: The first line of every LaTeX table of ch6 (a LaTeX comment): the book's extension
#: finds the ``text/latex`` outputs that are tables, not math, by it.
LATEX_TABLE_MARK = "% ch6-table"

_LATEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
                  "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
                  "^": r"\textasciicircum{}", "[": "{[}", "]": "{]}"}
_LATEX_SPECIAL_RE = re.compile("|".join(re.escape(c) for c in _LATEX_SPECIAL))


def latex_escape(text: str) -> str:
    """``text`` as LaTeX text: the characters special to LaTeX escaped."""
    return _LATEX_SPECIAL_RE.sub(lambda m: _LATEX_SPECIAL[m.group(0)], str(text))


def _latex_text(text: str) -> str:
    """Text outside math as LaTeX: escaped, a name in backticks as ``\\texttt``."""
    return "".join(latex_escape(part) if i % 2 == 0 else rf"\texttt{{{latex_escape(part)}}}"
                   for i, part in enumerate(_CODE.split(text)))


def latex_cell(text: str) -> str:
    """A cell as LaTeX: ``$...$`` kept as inline math, a code name in backticks as
    ``\\texttt``, the text around them escaped."""
    parts = _MATH.split(str(text))
    return "".join(_latex_text(part) if i % 2 == 0 else f"${part}$"
                   for i, part in enumerate(parts))


#: Width budget of a table, in characters of its small type at the book's text width.
#: A column whose cells are all at most ``_SHORT`` characters keeps its natural width.
_LINE_CHARS = 96
_SHORT = 14
_CAP = 60


def _visible_length(cell: str) -> int:
    """A rough printed width of a LaTeX cell, in characters (a command prints one glyph)."""
    text = re.sub(r"\\[a-zA-Z]+", "x", cell)
    return len(re.sub(r"[{}$^_]", "", text))


def _longest_word(head: str, rows: Sequence[Sequence[str]], j: int) -> int:
    return max(_visible_length(word) for cell in [head, *(r[j] for r in rows)]
               for word in cell.split() or [""])


def _shares(lengths: list[int], words: list[int], room: int) -> list[float]:
    """The ``\\hsize`` factors of the ``X`` columns (they sum to their number).

    Widths go in proportion to each column's longest cell (capped), but no column is
    narrower than its longest word, so a header or a number is never squeezed off.
    """
    if not lengths:
        return []
    room = max(room, sum(words) + len(words))
    need = [1.2 * w + 2 for w in words]   # bold headers are wider than the average
    width = [room * min(n, _CAP) / sum(min(m, _CAP) for m in lengths) for n in lengths]
    for _ in range(len(width)):
        short = [i for i, (w, m) in enumerate(zip(width, need)) if w < m]
        if not short:
            break
        fixed = sum(need[i] for i in short)
        free = [i for i in range(len(width)) if i not in short]
        rest = sum(width[i] for i in free)
        for i in short:
            width[i] = need[i]
        for i in free:
            width[i] *= (room - fixed) / rest if rest else 0
    return [len(width) * w / sum(width) for w in width]


def latex_table(columns: Sequence[str], rows: Sequence[Sequence[str]], align: str, *,
                after: str = "") -> str:
    r"""A LaTeX table no wider than the text, from cells that are already LaTeX.

    A table whose cells fit the line keeps its columns' natural widths (a ``longtable``).
    Otherwise the columns whose cells are all short keep theirs (``l``/``r``) and the
    others share what is left of ``\linewidth`` in proportion to their longest cell
    (ragged ``X`` columns of an ``xltabular``), so long text wraps inside its cell. Both
    break across pages and repeat the header. ``after`` is LaTeX set in small type under
    the table (a legend). The book's LaTeX preamble loads ``xltabular`` (``_config.yml``).
    """
    if len(align) != len(columns) or set(align) - {"l", "r"}:
        raise ValueError(f"align needs one of 'l'/'r' per column, got {align!r}")
    for i, row in enumerate(rows):
        if len(row) != len(columns):
            raise ValueError(f"row {i} has {len(row)} cells for {len(columns)} columns")
    lengths = [max(_visible_length(c) for c in [head, *(r[j] for r in rows)])
               for j, head in enumerate(columns)]
    budget = _LINE_CHARS - 2 * len(columns)
    if sum(lengths) <= budget:
        wide = [False] * len(columns)
    else:
        wide = [n > _SHORT for n in lengths]
        if sum(n for n, w in zip(lengths, wide) if not w) > budget // 2:
            wide = [True] * len(columns)
    ragged = {"l": r"\raggedright", "r": r"\raggedleft"}
    shares = iter(_shares([n for n, w in zip(lengths, wide) if w],
                          [_longest_word(columns[j], rows, j) for j, w in enumerate(wide) if w],
                          budget - sum(n for n, w in zip(lengths, wide) if not w)))
    spec = []
    for w, a in zip(wide, align):
        if w:
            spec.append(f">{{\\hsize={next(shares):.3f}\\hsize{ragged[a]}\\arraybackslash}}X")
        else:
            spec.append(a)
    head = " & ".join(rf"\textbf{{{c}}}" for c in columns) + r" \\"
    body = "\n".join(" & ".join(r) + r" \\" for r in rows)
    env, width = ("xltabular", r"{\linewidth}") if any(wide) else ("longtable", "")
    lines = [LATEX_TABLE_MARK,
             r"\begingroup\small\setlength{\LTpre}{4pt}\setlength{\LTpost}{4pt}",
             rf"\begin{{{env}}}{width}{{@{{}}{' '.join(spec)}@{{}}}}",
             r"\hline", head, r"\hline", r"\endfirsthead",
             r"\hline", head, r"\hline", r"\endhead",
             r"\hline", r"\endfoot", body, rf"\end{{{env}}}"]
    if after:
        lines.append(rf"\par\noindent{{\footnotesize {after}\par}}")
    lines.append(r"\endgroup")
    return "\n".join(lines)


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

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> dict:
        return {"text/plain": str(self), "text/html": self._repr_html_(),
                "text/latex": self._repr_latex_()}

    def _repr_latex_(self) -> str:
        return latex_table([latex_cell(c) for c in self.columns],
                           [[latex_cell(c) for c in row] for row in self.rows], self.align)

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
