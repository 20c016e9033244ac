"""The book's generated pages: status, claims index, and the Simulink and MATLAB index.

They are computed at every book build from the *stored* problem notebooks
(``book/problems/p6_NN_<slug>.ipynb``) and written to ``book/generated/`` (not under
version control), before Sphinx reads any source:

* ``claims.md``: every claim of every problem, read from the output metadata key
  ``ch6.claims`` that a displayed :class:`ch6.claims.Claims` table stores. A stored claim
  that failed, a problem notebook without a claims record, or a malformed record stops
  the build with :class:`GenerationError`.
* ``blocks.md``: every Simulink block type of the problems' diagrams (output metadata key
  ``ch6.diagram``, stored by ``display(diagram)``) and every MATLAB command of their
  fenced ``matlab`` code blocks, each with its Python equivalent (the tables
  :data:`SIMULINK_BLOCKS` and :data:`MATLAB_COMMANDS` below) and the problems that use
  it. A block type or a MATLAB name missing from those tables stops the build too, so
  the index never silently leaves something out.
* ``status.md``: per problem, the execution time of the notebook measured by the test
  run or ``make execute`` (``_build/timings.json``), the claims that hold out of those
  stated, and the package versions of the environment that built the book.

Run it by hand with ``python book/_ext/ch6_pages.py`` (from the repository root); the
book's Sphinx extension ``ch6_book`` calls :func:`write_pages` at the start of a build.
"""

from __future__ import annotations

import json
import os
import platform
import re
import sys
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any, Iterable, Iterator

from ch6_notebooks import CLAIMS_KEY, DIAGRAM_KEY, heading, load, outputs, source

from ch6.diagram import BLOCK_TYPES
from ch6.diagram.xcos import xcos_block

__all__ = [
    "GenerationError", "Problem", "read_problem", "read_problems", "toc_problems",
    "toc_notebooks", "read_timings",
    "claims_page", "blocks_page", "status_page", "write_pages", "matlab_names",
    "SIMULINK_BLOCKS", "MATLAB_COMMANDS", "GENERATED", "PAGES",
]

PROBLEMS = Path("book/problems")
GENERATED = Path("book/generated")
TIMINGS = Path("_build/timings.json")
#: The generated pages (file names in ``book/generated``), as listed in ``_toc.yml``.
PAGES = ("status.md", "claims.md", "blocks.md")
_PROBLEM_FILE = re.compile(r"^p(\d+)_(\d+)_\w+\.ipynb$")
_LINK = "../problems/"  # from book/generated/ to book/problems/


class GenerationError(RuntimeError):
    """A generated page cannot be made truthfully (a failed claim, a missing record, ...)."""


# ------------------------------------------------------------------ Python equivalents
#: Simulink block type -> its Python equivalent, in MyST markdown (each block type says
#: it: ``book`` of :data:`ch6.diagram.BLOCK_TYPES`), in the order of the palettes.
SIMULINK_BLOCKS: dict[str, str] = {name: t.book for name, t in BLOCK_TYPES.items()}

# MATLAB command -> its Python equivalent, in MyST markdown.
MATLAB_COMMANDS: dict[str, str] = {
    "tf": "`StateSpace.from_tf(num, den)` ({py:meth}`ch6.lti.StateSpace.from_tf`)",
    "ss": "`StateSpace(A, B, C, D)` ({py:class}`ch6.lti.StateSpace`)",
    "lsim": "`lsim(sys, u, t, x0, hold=...)`, the hold stated ({py:func}`ch6.lti.lsim`)",
    "c2d": "`lsim(sys, u, t, x0, hold=\"zoh\")`: the hold stated in the twin, no separate "
           "discrete model ({py:func}`ch6.lti.lsim`)",
    "sim": "`solve_ivp(f, (0, t_stop), x0, method=ODE4, dt=dt)` "
           "with {py:class}`ch6.solvers.ODE4`",
    "ode45": "`solve_ivp(f, t_span, x0, method=\"RK45\")`",
    "step": "`scipy.signal.step`",
    "impulse": "`scipy.signal.impulse`",
    "bode": "`scipy.signal.bode`",
    "eig": "`np.linalg.eigvals`",
    "roots": "`np.roots`",
    "zeros": "`np.zeros(n)`, `np.zeros_like(t)`",
    "ones": "`np.ones(n)`, `np.ones_like(t)`",
    "size": "`np.shape(t)`",
    "length": "`len(t)`",
    "numel": "`np.size(t)`",
    "linspace": "`np.linspace`",
    "max": "`np.max`",
    "min": "`np.min`",
    "abs": "`np.abs`",
    "sqrt": "`np.sqrt`",
    "exp": "`np.exp`",
    "log": "`np.log`",
    "sin": "`np.sin`",
    "cos": "`np.cos`",
    "tan": "`np.tan`",
    "atan": "`np.arctan`",
    "atan2": "`np.arctan2`",
    "tanh": "`np.tanh`",
    "sign": "`np.sign` ({py:func}`ch6.blocks.sign`)",
    "sum": "`np.sum`",
    "cumsum": "`np.cumsum`",
    "diff": "`np.diff`",
    "mean": "`np.mean`",
    "find": "`np.flatnonzero`",
    "interp1": "`np.interp`",
    "round": "`np.round`",
    "floor": "`np.floor`",
    "ceil": "`np.ceil`",
    "disp": "`print`",
    "fprintf": "`print(f\"...\")`",
    "plot": "`ax.plot(t, y)` (matplotlib; {py:func}`ch6.plotting.scope`)",
    "figure": "`fig, ax = plt.subplots()`",
    "subplot": "`fig, axes = plt.subplots(rows, 1)`",
    "hold": "nothing: matplotlib keeps drawing on the same axes",
    "grid": "`ax.grid(True)`",
    "xlabel": "`ax.set_xlabel(...)`",
    "ylabel": "`ax.set_ylabel(...)`",
    "title": "`ax.set_title(...)` (the book puts titles in captions)",
    "legend": "`ax.legend()`",
    "axis": "`ax.set_xlim(...)`, `ax.set_ylim(...)`",
    "clear": "nothing: a Python name is simply bound again",
    "close": "`plt.close(fig)`",
}

_MATLAB_KEYWORDS = {"for", "end", "if", "elseif", "else", "while", "switch", "case",
                    "otherwise", "function", "return", "break", "continue", "global"}
_MATLAB_CONSTANTS = {"pi", "eps", "Inf", "inf", "NaN", "nan", "true", "false"}


# --------------------------------------------------------------------------- reading
@dataclass
class Problem:
    """What the generated pages need from one stored problem notebook."""

    path: Path
    number: str                      # "6.14"
    key: tuple[int, int]             # (6, 14), for sorting
    title: str                       # the system, from the notebook's "# Problem 6.N: ..."
    claims: list[dict] = field(default_factory=list)
    has_claims_record: bool = False
    diagrams: list[dict] = field(default_factory=list)
    matlab: list[str] = field(default_factory=list)  # fenced matlab code blocks

    @property
    def link(self) -> str:
        """A MyST link to the problem page, from a page in ``book/generated``."""
        return f"[{self.number}]({_LINK}{self.path.name})"

    @property
    def block_types(self) -> set[str]:
        return {b["type"] for d in self.diagrams for b in _walk_blocks(d, self.path)}

    @property
    def matlab_commands(self) -> set[str]:
        return matlab_names("\n".join(self.matlab), where=self.path.name)


_FENCE = re.compile(r"^(?P<ind> {0,3})(?P<fence>`{3,}|~{3,})\s*(?P<info>[^\n]*)\n"
                    r"(?P<body>.*?)^(?P=ind)(?P=fence)[`~]*[ \t]*$", re.M | re.S)


def _matlab_blocks(markdown: str) -> list[str]:
    out = []
    for m in _FENCE.finditer(markdown):
        info = m["info"].strip().lower()
        if info == "matlab" or re.fullmatch(r"\{code(-block)?\}\s+matlab", info):
            out.append(m["body"])
    return out


def read_problem(path: Path) -> Problem:
    """Read the claims, diagrams and MATLAB code of one stored problem notebook."""
    m = _PROBLEM_FILE.match(path.name)
    if not m:
        raise GenerationError(f"{path}: not a problem notebook name (p6_NN_<slug>.ipynb)")
    key = (int(m[1]), int(m[2]))
    number = f"{key[0]}.{key[1]}"
    nb = _load(path)
    title = heading(nb) or ""
    prefix = f"Problem {number}:"
    if not title.startswith(prefix):
        raise GenerationError(f"{path}: the first heading must read '# {prefix} <the system>', "
                              f"found {title!r}")
    prob = Problem(path, number, key, title[len(prefix):].strip())
    for cell in nb.get("cells", []):
        if cell.get("cell_type") == "markdown":
            prob.matlab.extend(_matlab_blocks(source(cell)))
    for _, _, out in outputs(nb):
        meta = out.get("metadata") or {}
        if CLAIMS_KEY in meta:
            prob.has_claims_record = True
            claims = meta[CLAIMS_KEY]
            records = claims.get("claims") if isinstance(claims, dict) else None
            if not isinstance(records, list):
                raise GenerationError(f"{path}: output metadata {CLAIMS_KEY!r} has no "
                                      f"list 'claims'")
            prob.claims.extend(_check_claim(r, path, number) for r in records)
        if DIAGRAM_KEY in meta:
            if not isinstance(meta[DIAGRAM_KEY], dict):
                raise GenerationError(f"{path}: output metadata {DIAGRAM_KEY!r} is not a "
                                      f"dict")
            prob.diagrams.append(meta[DIAGRAM_KEY])
    return prob


def _load(path: Path) -> dict:
    try:
        return load(path)
    except (OSError, ValueError) as exc:
        raise GenerationError(f"{path}: cannot read the notebook: {exc}") from exc


_CLAIM_FIELDS = {"claim": str, "stated": str, "computed": str, "tolerance": str, "passed": bool,
                 "problem": str, "source": str}
#: What a claim rests on, in the order and words the indexes use.
SOURCES = {"text": "statements of the text tested",
           "built-in": "hold by construction",
           "own": "findings of our own"}


def _check_claim(record: Any, path: Path, number: str) -> dict:
    if not isinstance(record, dict):
        raise GenerationError(f"{path}: a claims record is not a dict: {record!r}")
    for name, typ in _CLAIM_FIELDS.items():
        if not isinstance(record.get(name), typ):
            raise GenerationError(f"{path}: claim {record.get('claim')!r} has no {typ.__name__} "
                                  f"field {name!r}")
    if record["problem"] != number:
        raise GenerationError(f"{path}: claim {record['claim']!r} belongs to problem "
                              f"{record['problem']!r}, but the notebook is problem {number}")
    if record["source"] not in SOURCES:
        raise GenerationError(f"{path}: claim {record['claim']!r} has source "
                              f"{record['source']!r}, not one of {', '.join(SOURCES)}")
    return record


def source_counts(claims: Iterable[dict]) -> dict[str, int]:
    """How many claims rest on each source."""
    claims = list(claims)
    return {s: sum(c["source"] == s for c in claims) for s in SOURCES}


def source_summary(claims: Iterable[dict]) -> str:
    """"N statements of the text tested, M hold by construction, K findings of our own"."""
    counts = source_counts(claims)
    return ", ".join(f"{counts[s]} {words}" for s, words in SOURCES.items())


def _source_cell(c: dict) -> str:
    return f"built-in ({md_cell(c['rests_on'])})" if c["source"] == "built-in" else c["source"]


def _walk_blocks(diagram: dict, path: Path) -> Iterator[dict]:
    """Every block of a stored diagram, including those inside subsystems."""
    blocks = diagram.get("blocks")
    if not isinstance(blocks, list):
        raise GenerationError(f"{path}: a stored diagram ({DIAGRAM_KEY}) has no list 'blocks'")
    for b in blocks:
        if not isinstance(b, dict) or not isinstance(b.get("type"), str):
            raise GenerationError(f"{path}: a diagram block has no 'type': {b!r}")
        yield b
        inner = b.get("diagram") or (b.get("params") or {}).get("diagram")
        if isinstance(inner, dict):
            yield from _walk_blocks(inner, path)
    subs = diagram.get("subsystems") or []
    for sub in subs.values() if isinstance(subs, dict) else subs:
        if not isinstance(sub, dict):
            raise GenerationError(f"{path}: a stored subsystem is not a dict: {sub!r}")
        yield from _walk_blocks(sub, path)


def toc_problems(root: Path) -> list[Path]:
    """The problem notebooks that ``_toc.yml`` lists (the book's problems), as paths."""
    return [p for p in toc_notebooks(root)
            if p.parent == Path(root) / PROBLEMS and _PROBLEM_FILE.match(p.name)]


def toc_notebooks(root: Path) -> list[Path]:
    """Every notebook that ``_toc.yml`` lists, in its order, as paths."""
    import yaml  # PyYAML comes with jupyter-book

    toc_path = Path(root) / "_toc.yml"
    try:
        toc = yaml.safe_load(toc_path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise GenerationError(f"{toc_path}: cannot read the table of contents: {exc}") from exc
    files: list[str] = []

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            if isinstance(node.get("file"), str):
                files.append(node["file"])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(toc)
    out = []
    for f in files:
        f = f[:-len(".ipynb")] if f.endswith(".ipynb") else f
        path = Path(root) / (f + ".ipynb")
        if path.exists():
            out.append(path)
        elif path.parent == Path(root) / PROBLEMS and _PROBLEM_FILE.match(path.name):
            raise GenerationError(f"_toc.yml lists {f}, but {path} does not exist")
    return out


def _heading(path: Path) -> str:
    """The first '# ' heading of a notebook (its title), or its file name."""
    return heading(_load(path)) or path.stem


def read_problems(problems_dir: Path, paths: Iterable[Path] | None = None) -> list[Problem]:
    """The problem notebooks ``paths`` (default: all of ``problems_dir``), in problem order."""
    if paths is None:
        paths = sorted(p for p in Path(problems_dir).glob("p*_*.ipynb")
                       if _PROBLEM_FILE.match(p.name))
    paths = list(paths)
    if not paths:
        raise GenerationError(f"no problem notebooks (p6_NN_<slug>.ipynb) in {problems_dir}")
    problems = sorted((read_problem(p) for p in paths), key=lambda p: p.key)
    seen: dict[str, Path] = {}
    for p in problems:
        if p.number in seen:
            raise GenerationError(f"problem {p.number} has two notebooks: {seen[p.number].name} "
                                  f"and {p.path.name}")
        seen[p.number] = p.path
    return problems


def read_timings(path: Path) -> dict[str, float] | None:
    """Seconds per notebook stem from ``_build/timings.json``, or None if there is none.

    Accepted forms: ``{"<path or name>": seconds}`` or ``{"<path>": {"seconds": s, ...}}``,
    optionally inside a top-level ``"notebooks"`` key.
    """
    path = Path(path)
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except ValueError as exc:
        raise GenerationError(f"{path}: not valid JSON ({exc}); delete it or run make "
                              f"test") from exc
    if isinstance(data, dict) and isinstance(data.get("notebooks"), (dict, list)):
        data = data["notebooks"]
    if isinstance(data, list):  # [{"notebook": ..., "seconds": ...}, ...]
        data = {d.get("notebook") or d.get("path"): d for d in data if isinstance(d, dict)}
    if not isinstance(data, dict):
        raise GenerationError(f"{path}: expected a JSON object of seconds per notebook")
    out: dict[str, float] = {}
    for name, val in data.items():
        if isinstance(val, dict):
            val = val.get("seconds", val.get("wall_seconds"))
        if isinstance(name, str) and isinstance(val, (int, float)) and not isinstance(val, bool):
            out[Path(name).stem] = float(val)
    return out


# --------------------------------------------------------------------------- MATLAB
_STRING_OR_COMMENT = re.compile(r"""%.*$|(?<![\w)\]}.'])'(?:[^'\n]|'')*'|"(?:[^"\n]|"")*\"""", re.M)
_IDENT = re.compile(r"[A-Za-z]\w*")
_CALL = re.compile(r"(?<![\w.])([A-Za-z]\w*)\s*\(")  # a name in call (or index) position


def matlab_names(code: str, where: str = "MATLAB code") -> set[str]:
    """The MATLAB functions and commands a piece of MATLAB code calls.

    A command is a name called (``name(...)``) or a statement in command syntax
    (``grid on``). Names assigned to (``x = ...``, ``x(i) = ...``, ``[y, t] = ...``), loop
    variables and the variables named by ``clear`` are variables (``x(i)`` indexes them);
    keywords and constants are skipped. Every other called name must be in
    :data:`MATLAB_COMMANDS`: an unknown one raises :class:`GenerationError`, so the index
    cannot silently miss a command.
    """
    code = re.sub(r"\.\.\..*$", " ", code, flags=re.M)         # continuation
    code = _STRING_OR_COMMENT.sub(" ", code)
    statements = [s.strip() for line in code.splitlines()
                  for s in re.split(r"[;,](?![^\[(]*[\])])", line)]
    statements = [s for s in statements if s]
    variables: set[str] = set()
    for s in statements:
        m = re.match(r"^\[([^\]]*)\]\s*=(?!=)", s)
        if m:
            variables.update(_IDENT.findall(m[1]))
        m = re.match(r"^([A-Za-z]\w*)\s*(\([^=]*\))?\s*=(?!=)", s)
        if m:
            variables.add(m[1])
        m = re.match(r"^for\s+([A-Za-z]\w*)\s*=", s)
        if m:
            variables.add(m[1])
        m = re.match(r"^(clear|global)\s+(.*)$", s)
        if m:
            variables.update(_IDENT.findall(m[2]))
    used: set[str] = set()
    unknown: set[str] = set()
    for s in statements:
        # command syntax: "grid on", "clear t x", "hold on": only the first word is a command
        m = re.match(r"^([A-Za-z]\w*)(\s+[A-Za-z0-9]\w*)*\s*$", s)
        names = [m[1]] if m and m[1] not in variables else _CALL.findall(s)
        for name in names:
            if name in _MATLAB_KEYWORDS or name in _MATLAB_CONSTANTS or name in variables:
                continue
            (used if name in MATLAB_COMMANDS else unknown).add(name)
    if unknown:
        raise GenerationError(
            f"{where}: MATLAB name(s) {', '.join(sorted(unknown))} are neither assigned in the "
            "notebook's matlab code blocks nor in MATLAB_COMMANDS of book/_ext/ch6_pages.py: "
            "add their Python equivalents there")
    return used


# --------------------------------------------------------------------------- markdown
_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>|$&#{}~^])")
_MATH = re.compile(r"(?<![\\$])\$(?!\s)([^$\n]+?)(?<![\s\\])\$(?!\$)")


def breakable_math(math: str) -> list[str]:
    """``math`` cut into pieces a line may break between: before each ``=`` and after each
    ``;`` (a matrix row) that is outside braces and parentheses. A formula with ``\\left``
    or an environment stays whole. In a table of many columns an unbreakable
    ``G(s) = Z(s)/F_a(s) = 1/(ms^2 + bs + k)`` is what makes a column too wide."""
    if "\\left" in math or "\\begin" in math:
        return [math]
    pieces, depth, start = [], 0, 0
    for i, ch in enumerate(math):
        if ch in "{(":
            depth += 1
        elif ch in "})":
            depth -= 1
        elif depth == 0 and ch == "=" and i > start and math[start:i].strip():
            pieces.append(math[start:i].rstrip())
            start = i
        elif depth == 0 and ch == ";" and math[i + 1:].strip():
            pieces.append(math[start:i + 1])
            start = i + 1
    pieces.append(math[start:].strip())
    return [p for p in pieces if p]


def md_cell(text: str) -> str:
    """Text for a Markdown table cell: Markdown is escaped, ``$...$`` stays math, cut
    where a line may break (:func:`breakable_math`)."""
    out, pos = [], 0
    for m in _MATH.finditer(text):
        out.append(_MD_SPECIAL.sub(r"\\\1", text[pos:m.start()]))
        out.append(" ".join("$" + piece.replace("|", r"\vert ") + "$"
                            for piece in breakable_math(m[1])))
        pos = m.end()
    out.append(_MD_SPECIAL.sub(r"\\\1", text[pos:]))
    return "".join(out).replace("\n", " ")


def _latex_columns(*fractions: float) -> str:
    """Column widths of the next table in the PDF (fractions of the line width), so a
    long, wide table wraps its cells instead of running off the page. HTML ignores it.
    A column is at least as wide as its header's longest word (its headers are never
    hyphenated, ``ch6_latex.PREAMBLE``): at the PDF's 10-pt sans serif and 470-pt line,
    about (width of the word + 12 pt) / 470 ("problem" 0.101, "tolerance" 0.111)."""
    return ("```{tabularcolumns} " + "".join(f"\\Y{{{f:g}}}" for f in fractions)
            + "\n```\n\n")


def _table(head: list[str], rows: Iterable[list[str]], align: str | None = None) -> str:
    align = align or "l" * len(head)
    rule = {"l": "---", "r": "---:", "c": ":---:"}
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(rule[a] for a in align) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


_HEADER = "<!-- Generated by book/_ext/ch6_pages.py at book-build time; do not edit. -->\n\n"


# --------------------------------------------------------------------------- pages
def claims_page(problems: list[Problem]) -> str:
    """The claims index. Raises :class:`GenerationError` for a failed or missing claim."""
    missing = [p.path.name for p in problems if not p.has_claims_record]
    empty = [p.path.name for p in problems if p.has_claims_record and not p.claims]
    failed = [(p, c) for p in problems for c in p.claims if not c["passed"]]
    errors = []
    if missing:
        errors.append("no claims table (output metadata 'ch6.claims') in: " + ", ".join(missing)
                      + "; display the Claims table in the Checks section and re-execute")
    if empty:
        errors.append("a claims table with no claims in: " + ", ".join(empty))
    if failed:
        errors.append(f"{len(failed)} stored claim(s) FAIL:\n" + "\n".join(
            f"  - Problem {p.number} ({p.path.name}): {c['claim']}: stated {c['stated']}, "
            f"computed {c['computed']} ({c['tolerance'] or 'qualitative'})" for p, c in failed))
    if errors:
        raise GenerationError("the claims index cannot be built:\n" + "\n".join(errors))
    n = sum(len(p.claims) for p in problems)
    every = [c for p in problems for c in p.claims]
    rows = [[p.link, md_cell(c["claim"]), _source_cell(c), md_cell(c["stated"]),
             md_cell(c["computed"]), md_cell(c["tolerance"]) or "–", "pass"]
            for p in problems for c in p.claims]
    return (_HEADER + "(claims-index)=\n# Claims index\n\n"
            "Every claim of the problem pages, beside the value the problem's notebook "
            "computes. The table is read from the stored notebooks when the book is built; "
            "a claim that does not hold stops the build. Qualitative claims have no "
            "tolerance: their computed column gives the evidence.\n\n"
            "Each claim says what it rests on (the *source* column):\n\n"
            "- **text**: the worked solutions state it, and the computation could "
            "contradict it. These are the tests of the models; the stated column holds "
            "the text's own number or statement, with the tolerance its rounding allows.\n"
            "- **built-in (parameter)**: the text states it, but the named parameter was "
            "derived, fitted or tuned from that very statement (the solutions text does "
            "not give it), so the claim can fail only through rounding or integration "
            "error: it checks consistency, not the model.\n"
            "- **own**: a finding of the page that the text does not state. It has no "
            "stated value (–); a number is compared with an independent reference named "
            "in its computed column.\n\n"
            f"**{n} claims in {len(problems)} problems, all hold: "
            f"{source_summary(every)}.**\n\n"
            + _latex_columns(0.105, 0.21, 0.13, 0.11, 0.25, 0.115, 0.08)
            + _table(["problem", "claim", "source", "stated", "computed", "tolerance",
                      "result"], rows)
            + "\n")


def blocks_page(problems: list[Problem]) -> str:
    """The Simulink and MATLAB index."""
    blocks: dict[str, list[Problem]] = {}
    commands: dict[str, list[Problem]] = {}
    for p in problems:
        for t in p.block_types:
            blocks.setdefault(t, []).append(p)
        for c in p.matlab_commands:
            commands.setdefault(c, []).append(p)
    unknown = sorted(set(blocks) - set(SIMULINK_BLOCKS))
    if unknown:
        where = {t: ", ".join(p.path.name for p in blocks[t]) for t in unknown}
        raise GenerationError("Simulink block type(s) unknown to ch6.diagram (no entry in "
                              "ch6.diagram.BLOCK_TYPES): "
                              + "; ".join(f"{t!r} (in {w})" for t, w in where.items()))
    with_diagram = sum(1 for p in problems if p.diagrams)
    with_matlab = sum(1 for p in problems if p.matlab)

    def used(ps: list[Problem]) -> str:
        return ", ".join(p.link for p in sorted(ps, key=lambda p: p.key))

    order = list(SIMULINK_BLOCKS)
    brows = [[md_cell(t), SIMULINK_BLOCKS[t], md_cell(xcos_block(t)), used(blocks[t])]
             for t in sorted(blocks, key=order.index)]
    crows = [[f"`{c}`", MATLAB_COMMANDS[c], used(commands[c])] for c in sorted(commands)]
    text = (_HEADER + "(blocks-index)=\n# Simulink and MATLAB index\n\n"
            "Every Simulink block and every MATLAB command that the worked solutions use, "
            "with its Python equivalent in this book (the `ch6` package, numpy, scipy, "
            "matplotlib) and the problems that use it. The lists are read from the stored "
            "notebooks when the book is built: the blocks from each problem's block "
            "diagram, the commands from its MATLAB code. Each block's Xcos block is the "
            "block of Scilab's Xcos that the book's Xcos models use for it (each problem "
            "page's Block diagram section offers its models as `.zcos` files).\n\n"
            "(blocks-index-simulink)=\n## Simulink blocks\n\n")
    text += _listing(brows, "block types", "diagrams", with_diagram,
                     ["Simulink block", "Python equivalent", "Xcos block", "used in"],
                     "No problem notebook stores a block diagram yet.") + "\n\n"
    text += "(blocks-index-matlab)=\n## MATLAB commands\n\n"
    text += _listing(crows, "commands", "MATLAB code", with_matlab,
                     ["MATLAB", "Python equivalent", "used in"],
                     "No problem notebook shows MATLAB code.") + "\n"
    return text


def _listing(rows: list, kind: str, source: str, n_problems: int, head: list[str],
             empty: str) -> str:
    """A count line and a table of ``rows``, or ``empty`` when there are none."""
    if not rows:
        return empty
    plural = "s" if n_problems != 1 else ""
    return (f"{len(rows)} {kind} in the {source} of {n_problems} problem{plural}.\n\n"
            + _table(head, rows))


STATUS_PACKAGES = ("ch6", "numpy", "scipy", "sympy", "matplotlib", "jupyter-book",
                   "sphinx", "myst-nb", "nbval", "pytest")


def project_version(root: Path) -> str:
    """The version in the project's ``pyproject.toml`` (what the book is built from);
    "unknown" where there is none (a test's minimal book)."""
    import tomllib

    path = Path(root) / "pyproject.toml"
    if not path.exists():
        return "unknown"
    with open(path, "rb") as f:
        return tomllib.load(f)["project"]["version"]


def _status_rows(problems: list[Problem],
                 timings: dict[str, float] | None) -> tuple[list[list[str]], int]:
    """One row per problem and a total row; how many problems were timed."""
    rows, total_s, measured = [], 0.0, 0
    for p in problems:
        sec = None if timings is None else timings.get(p.path.stem)
        if sec is not None:
            total_s += sec
            measured += 1
        passed = sum(1 for c in p.claims if c["passed"])
        ok = "yes" if p.claims and passed == len(p.claims) else "**no**"
        k = source_counts(p.claims)
        rows.append([p.link, p.title.replace("|", r"\|"),
                     "–" if sec is None else f"{sec:.1f}",
                     str(k["text"]), str(k["built-in"]), str(k["own"]),
                     f"{passed}/{len(p.claims)}", ok])
    n_claims = sum(len(p.claims) for p in problems)
    n_pass = sum(1 for p in problems for c in p.claims if c["passed"])
    k = source_counts([c for p in problems for c in p.claims])
    rows.append(["**all**", "", f"{total_s:.1f}" if measured else "–",
                 f"**{k['text']}**", f"**{k['built-in']}**", f"**{k['own']}**",
                 f"**{n_pass}/{n_claims}**",
                 "yes" if n_pass == n_claims and n_claims else "**no**"])
    return rows, measured


def _timing_note(timings: dict[str, float] | None, measured: int, n: int) -> str:
    if timings is None:
        return ("Execution times: **not measured in this build; run `make test`** (or "
                "`make execute`), which writes `_build/timings.json`, then build the book "
                "again.")
    return (f"Execution times: seconds to run each notebook top to bottom in a fresh "
            f"kernel, as measured by the last test run or `make execute` of this "
            f"checkout ({measured} of {n} notebooks measured; – is not "
            f"measured).")


def _other_notebooks(others: Iterable[tuple[str, str, str]],
                     timings: dict[str, float] | None) -> str:
    other_rows = []
    for link, title, stem in others:
        sec = None if timings is None else timings.get(stem)
        other_rows.append([f"[{title.replace('|', chr(92) + '|')}]({link})",
                           "–" if sec is None else f"{sec:.1f}"])
    if not other_rows:
        return ""
    return ("\n\nThe book's other notebooks, stored executed and tested the same way:\n\n"
            + _table(["notebook", "time (s)"], other_rows, "lr"))


def _versions() -> list[list[str]]:
    versions = [["Python", platform.python_version()]]
    for pkg in STATUS_PACKAGES:
        try:
            versions.append([pkg, version(pkg)])
        except PackageNotFoundError:
            versions.append([pkg, "not installed"])
    return versions


def status_page(problems: list[Problem], timings: dict[str, float] | None,
                others: Iterable[tuple[str, str, str]] = (),
                book_version: str = "unknown") -> str:
    """The status page: time, claims per problem, and the building environment's versions.

    ``others`` are the book's other notebooks as (link, title, stem), timed too.
    """
    rows, measured = _status_rows(problems, timings)
    tnote = _timing_note(timings, measured, len(problems))
    other_text = _other_notebooks(others, timings)
    versions = _versions()
    n_claims = sum(len(p.claims) for p in problems)
    every = [c for p in problems for c in p.claims]
    return (_HEADER + "(status-page)=\n# Status\n\n"
            f"This is version **{book_version}** of the book and of its package `ch6`.\n\n"
            "Every problem notebook is stored executed, and the test suite re-runs each one "
            "and compares every output with the stored one. This page is computed from the "
            "stored notebooks when the book is built: for each problem, how long its "
            "notebook takes to execute and how many of its claims hold, counted by what "
            "they rest on: statements of the solutions text tested (*text*), statements "
            "that hold by construction because a parameter was derived from them "
            "(*built-in*), and findings of our own (*own*); all are listed in the "
            "{ref}`claims index <claims-index>`.\n\n"
            f"**{n_claims} claims: {source_summary(every)}.**\n\n"
            f"{tnote}\n\n"
            + _latex_columns(0.105, 0.375, 0.08, 0.07, 0.095, 0.07, 0.11, 0.095)
            + _table(["problem", "system", "time (s)", "text", "built-in", "own",
                      "claims hold", "all hold"], rows, "llrrrrrc")
            + other_text
            + "\n\n## Environment\n\n"
            "The packages of the environment that built this copy of the book (the "
            "project pins every one of them, so a rebuild uses the same versions).\n\n"
            + _table(["package", "version"], versions) + "\n")


def write_pages(root: Path, out_dir: Path | None = None) -> list[Path]:
    """Write the generated pages under ``root``; returns the files that changed.

    A file whose content is unchanged is not touched, so Sphinx does not re-read it.
    """
    root = Path(root)
    problems = read_problems(root / PROBLEMS, toc_problems(root))
    timings = read_timings(root / TIMINGS)
    out_dir = Path(out_dir) if out_dir is not None else root / GENERATED
    in_problems = {p.path.resolve() for p in problems}
    others = [(Path(os.path.relpath(nb, out_dir)).as_posix(), _heading(nb), nb.stem)
              for nb in toc_notebooks(root) if nb.resolve() not in in_problems]
    pages = {"status.md": status_page(problems, timings, others, project_version(root)),
             "claims.md": claims_page(problems),
             "blocks.md": blocks_page(problems)}
    assert set(pages) == set(PAGES)
    return [t for t in (write_if_changed(out_dir / n, text) for n, text in pages.items()) if t]


def write_if_changed(path: Path, text: str) -> Path | None:
    """Write ``text`` to ``path`` unless it holds it already (so Sphinx does not re-read
    an unchanged page); returns the path if it was written, else None."""
    path = Path(path)
    if path.exists() and path.read_text(encoding="utf-8") == text:
        return None
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def main(argv: list[str]) -> int:
    root = Path(argv[0]) if argv else Path.cwd()
    try:
        changed = write_pages(root)
    except GenerationError as exc:
        print(f"ch6_pages: {exc}", file=sys.stderr)
        return 1
    for p in changed:
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
