"""No ASCII pseudo-math in what the book typesets (issue 24).

A claims table (:class:`ch6.claims.Claims`), a result table (:class:`ch6.tables.Table`)
and a figure's labels are read in the book, where ``$...$`` is typeset (MathJax in the
HTML, LaTeX in the PDF, mathtext in a figure). So a symbol in them is written as math,
not as ASCII stand-ins for it: ``sqrt(``, ``x_dot``/``xdot``, a Greek letter spelled out
(``omega1``, ``zeta``), ``*`` for a product, ``^`` for a power, a subscript written with
an underscore or glued digit (``T_p``, ``F0``). What is inside ``$...$`` and a code
identifier in backticks are not read; Unicode (``ż``, ``√``, ``²``) is fine.

The stored notebooks are read as JSON (nothing is executed): the HTML of every claims
and result table, and the labels in the plotting code of every cell with a figure.
"""

from __future__ import annotations

import ast
import copy
import html
import json
import re
from pathlib import Path

import pytest

import notebook_checks as nc

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = nc.notebooks()
REFERENCE = ROOT / "book" / "problems" / "p6_19_wind_turbine.ipynb"

_GREEK = ("alpha|beta|gamma|delta|epsilon|zeta|eta|theta|lambda|mu|xi|rho|sigma|tau|phi|"
          "omega|pi")
#: ASCII stand-ins for math, each with what it is.
PSEUDO = {
    "sqrt(": re.compile(r"\bsqrt\("),
    "a dot written out (x_dot, xdot)": re.compile(r"\w_dot\b|\bdot_\w|\b[a-z]dot\b"),
    "a Greek letter spelled out": re.compile(rf"\b(?:{_GREEK})(?:\d+|_\w+)?(?!\w)"),
    "* for a product": re.compile(r"[\w)]\*[\w(]|[\w)] \* [\w(]"),
    "^ for a power": re.compile(r"[\w)]\^[\w({]"),
    "a starred symbol (x*)": re.compile(r"\b[A-Za-z](?:\d|_\w+)?\*(?=[\s,;:)=/]|$)"),
    "a subscript written with _": re.compile(r"\b[A-Za-z]+_[A-Za-z0-9]+"),
    "a subscript written as a glued digit (F0, x1)": re.compile(r"\b[A-Za-z]\d\b"),
}
_MATH = re.compile(r"\\\(.*?\\\)|\$[^$]*\$|<code>.*?</code>|`[^`]*`", re.S)
_CELL = re.compile(r"<t[dh][^>]*>(.*?)</t[dh]>", re.S)


def pseudo_math(text: str) -> list[str]:
    """What in ``text`` (outside math and code) is ASCII pseudo-math, as ``"what: 'match'"``."""
    bare = _MATH.sub(" ", text)
    return [f"{what}: {m.group(0)!r}" for what, pat in PSEUDO.items()
            for m in pat.finditer(bare)]


def table_texts(nb: dict) -> list[tuple[str, str]]:
    """``(cell id, text)`` of every cell of every stored claims and result table."""
    out = []
    for cell in nb["cells"]:
        for o in cell.get("outputs", []):
            page = "".join(o.get("data", {}).get("text/html", ""))
            if 'class="ch6-claims' in page or 'class="ch6-table' in page:
                page = page.split('<p class="ch6-claims-legend">')[0]
                out += [(cell.get("id", "?"), html.unescape(t)) for t in _CELL.findall(page)]
    return out


_LABEL_KEYWORDS = {"label", "xlabel", "ylabel", "title"}
_LABEL_METHODS = {"set_xlabel", "set_ylabel", "set_title", "suptitle", "text", "annotate",
                  "legend", "set_label", "set_yticklabels", "set_xticklabels"}


def _strings(node: ast.AST) -> list[str]:
    """The string literals in an expression (an f-string's fields as ``{}``)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, ast.JoinedStr):
        return ["".join(v.value if isinstance(v, ast.Constant) else "{}" for v in node.values)]
    if isinstance(node, (ast.List, ast.Tuple)):
        return [s for e in node.elts for s in _strings(e)]
    return []


def _scope_keys(node: ast.AST) -> list[str]:
    """The axis and curve labels of a ``scope(t, {...})`` call (nested dict keys)."""
    if not isinstance(node, ast.Dict):
        return []
    return [s for k in node.keys if k is not None for s in _strings(k)] + [
        s for v in node.values for s in _scope_keys(v)]


def plot_labels(source: str) -> list[str]:
    """The label strings in plotting code: ``label=``, axis labels, texts, scope's keys."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return []
    out = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        out += [s for kw in node.keywords if kw.arg in _LABEL_KEYWORDS
                for s in _strings(kw.value)]
        name = getattr(node.func, "attr", getattr(node.func, "id", ""))
        if name in _LABEL_METHODS:
            out += [s for a in node.args for s in _strings(a)]
        if name == "scope" and len(node.args) > 1:
            out += _scope_keys(node.args[1])
    return out


def _has_figure(cell: dict) -> bool:
    return any("image/png" in o.get("data", {}) or "image/svg+xml" in o.get("data", {})
               for o in cell.get("outputs", []))


def problems(nb: dict) -> list[str]:
    """Every piece of pseudo-math in the tables and figure labels of a notebook."""
    found = [f"{cid} (table): {p} in {text!r}" for cid, text in table_texts(nb)
             for p in pseudo_math(text)]
    for cell in nb["cells"]:
        if cell["cell_type"] == "code" and _has_figure(cell):
            found += [f"{cell.get('id', '?')} (plot label): {p} in {s!r}"
                      for s in plot_labels("".join(cell["source"])) for p in pseudo_math(s)]
    return found


def _id(path: Path) -> str:
    return path.relative_to(ROOT / "book").as_posix()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_id)
def test_tables_and_plot_labels_typeset_their_math(path):
    found = problems(json.loads(path.read_text(encoding="utf-8")))
    assert not found, (f"{_id(path)}: {len(found)} piece(s) of ASCII pseudo-math; write "
                       "them as $...$ (see tests/test_pseudo_math.py):\n" + "\n".join(found))


@pytest.mark.parametrize("text", [
    "sqrt(2k/J)/(2 pi)", "omega1(0) in rpm", "|omega1_dot| < 1e-12", "x_dot(0) ≈ 0",
    "max |xdot| while stuck", "zeta", "G(s) = RC*s/(RC*s + 1)", "a·e^(−6)",
    "built-in (F0, T_p)", "tau* = 0.02 s", "x2(0)", "u* = 1 and x* estimates",
])
def test_pseudo_math_is_found(text):
    assert pseudo_math(text), text


@pytest.mark.parametrize("text", [
    "$\\sqrt{2k/J}/(2\\pi)$ = 31.83 Hz", "$\\omega_1(0)$ in rpm", "the piston picks a pixel",
    "peak $\\dot z$ = 0.639 m/s, ż², √(ż² + v²)", "`max_step` of RK45 and ODE4",
    "\\(T_p\\) from the HTML", "A[2,1] and G(j10), 8E6 Pa, 1e-5 s, 6.14's diagram",
    "5 % of it, a 2 × 3 matrix",
])
def test_math_code_and_words_are_not_pseudo_math(text):
    assert not pseudo_math(text), pseudo_math(text)


def test_plot_labels_are_read_from_calls_and_scope_keys():
    src = ('ax.plot(t, y, label=f"omega1 at {v:.1f}")\nax.set_ylabel("x_dot (m/s)")\n'
           'fig, axes = scope(t, {"theta": {"$\\\\theta$ run": y}}, units={"theta": "rad"})\n'
           'connect("inv_m", "int_v")\n')
    assert plot_labels(src) == ["omega1 at {}", "x_dot (m/s)", "theta", "$\\theta$ run"]


def test_mutation_pseudo_math_in_a_stored_table_and_a_label_is_caught():
    nb = json.loads(REFERENCE.read_text(encoding="utf-8"))
    assert not problems(nb), problems(nb)
    bad = copy.deepcopy(nb)
    for cell in bad["cells"]:
        for o in cell.get("outputs", []):
            page = o.get("data", {}).get("text/html")
            if page and 'class="ch6-claims' in "".join(page):
                o["data"]["text/html"] = "".join(page).replace("<td>", "<td>omega1 ", 1)
    fig = next(c for c in bad["cells"] if c["cell_type"] == "code" and _has_figure(c))
    fig["source"] = ["ax.set_xlabel('sqrt(k/m) (rad/s)')\n"] + fig["source"]
    found = problems(bad)
    assert any("(table)" in p and "omega1" in p for p in found), found
    assert any("(plot label)" in p and "sqrt(" in p for p in found), found
