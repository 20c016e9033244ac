"""Checks of the *stored* notebooks of the book, used by tests/test_stored_notebooks.py.

They read the notebooks' JSON only (nothing is executed), so they hold whatever each
notebook remembers to call:

* :func:`claims_problems` - every problem notebook stores a claims record (output
  metadata ``ch6.claims``, see :func:`ch6.claims.collect`), and every stored claim passed;
  a numeric record that says "pass" is re-checked against its own stated value, computed
  value and tolerance (allowing for the rounding of the shown digits).
* :func:`width_problems` - every code line, and every printed line the book shows (stream
  output, and ``text/plain`` when it is the output's only rendering), is at most
  ``MAX_COLUMNS`` wide.
* :func:`hygiene_problems` - no stored stderr, error output or machine path.
* :func:`typed_number_problems` - no computed number is typed into the prose: every
  number of three or more significant digits in a Markdown cell, a figure caption or an
  alt text is glued (``{glue:text}``), or is the solutions text's (a stated value of a
  ``text`` or ``built-in`` claim, or listed in the notebook metadata
  ``ch6.text_numbers``), or a parameter of the page (the ``ch6.parameters`` table, or a
  literal in the page's code).

Each returns a list of human-readable problems (empty: fine).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
if str(BOOK / "_ext") not in sys.path:          # the book's one notebook reader
    sys.path.insert(0, str(BOOK / "_ext"))

from ch6_notebooks import CLAIMS_KEY, PARAMETERS_KEY, load  # noqa: E402
from ch6_notebooks import outputs as _cell_outputs  # noqa: E402

from ch6.claims import SOURCES  # noqa: E402

MAX_COLUMNS = 88
NO_STATED = "—"
#: Output types richer than plain text: when one is present the book shows it instead.
RICH = ("text/html", "text/markdown", "text/latex", "image/png", "image/jpeg", "image/svg+xml")
#: What a path of the machine that ran the notebook looks like.
MACHINE_PATH = re.compile(
    r"(?<![\w.])(/work/|/home/|/root/|/tmp/|/Users/|/opt/|/usr/lib|/usr/local/|"
    r"[A-Za-z]:\\\\|site-packages|dist-packages|\.venv/)")


def notebooks(folder: Path = BOOK) -> list[Path]:
    """Every notebook of the book (not checkpoints, not build output)."""
    return sorted(p for p in Path(folder).rglob("*.ipynb")
                  if ".ipynb_checkpoints" not in p.parts and "_build" not in p.parts)


def problem_notebooks(folder: Path = BOOK) -> list[Path]:
    return sorted((Path(folder) / "problems").glob("p6_*.ipynb"))


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else str(value)


_load = load


def _outputs(nb: dict):
    for i, _, out in _cell_outputs(nb):
        yield i, out


def _problem_number(path: Path) -> str | None:
    m = re.match(r"p(\d+)_(\d+)_", Path(path).name)
    return f"{int(m.group(1))}.{int(m.group(2))}" if m else None


_NUMBER = re.compile(r"^\s*([-+−]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)")


def _number(text: str) -> tuple[float, float] | None:
    """The leading number of a claims cell and the unit of its last shown digit, or None.

    ``"0.1000 N"`` -> (0.1, 1e-4); ``"1.46758e+07"`` -> (14675800.0, 100.0).
    """
    m = _NUMBER.match(text.replace("−", "-"))
    if not m:
        return None
    s = m.group(1)
    mantissa, _, exponent = s.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return float(s), 10.0 ** (int(exponent or 0) - decimals)


def _recheck_numeric(rec: dict) -> str | None:
    """A numeric record that says pass: do its own numbers agree? (None: yes or unknown)"""
    stated, computed = _number(rec.get("stated", "")), _number(rec.get("computed", ""))
    if rec.get("stated") == NO_STATED and " vs " in rec.get("computed", ""):
        # a finding of the page's own: "computed vs expected (reference)"
        stated = _number(rec["computed"].split(" vs ", 1)[1])
    tol = re.match(r"^±\s*([0-9.eE+-]+)", rec.get("tolerance", ""))
    if stated is None or computed is None or tol is None:
        return None  # a format this check does not know: nothing to say
    try:
        tolerance = float(tol.group(1))
    except ValueError:
        return None
    (s, s_unit), (c, c_unit) = stated, computed
    # The computed value is shown rounded (half a unit of its last digit); the stated one
    # with format "g", exact unless it needed all 6 significant digits; the tolerance
    # with 3 significant digits.
    shown = rec["stated"] if rec["stated"] != NO_STATED else rec["computed"].split(" vs ")[1]
    digits = len(re.sub(r"[^0-9]", "", shown.lower().split("e")[0].split()[0]).lstrip("0"))
    slack = 0.5 * c_unit + (0.5 * s_unit if digits >= 6 else 0.0) + 0.005 * tolerance
    if abs(c - s) > tolerance + slack + 1e-12 * max(abs(s), 1.0):
        return (f"claim {rec.get('claim')!r} is stored as passed, but |computed - stated| = "
                f"|{c:g} - {s:g}| exceeds its tolerance {tolerance:g}")
    return None


def _source_problems(rec: dict) -> list[str]:
    """What is wrong with the ``source`` of a claims record (empty: nothing)."""
    name, source, stated = rec.get("claim", "?"), rec.get("source"), rec.get("stated", "")
    if source not in SOURCES:
        return [f"claim {name!r} has no source (one of {', '.join(SOURCES)}): say what it "
                f"rests on (ch6.claims)"]
    if source == "built-in" and not str(rec.get("rests_on", "")).strip():
        return [f"built-in claim {name!r} does not name the parameter derived from it"]
    if source == "own" and stated != NO_STATED:
        return [f"claim {name!r} is a finding of the page's own but shows a stated value "
                f"{stated!r}"]
    if source != "own" and (stated in ("", NO_STATED) or re.fullmatch(r"\(.*\)", stated)):
        return [f"claim {name!r} (source {source}) has no value of the text in its Stated "
                f"column ({stated!r}); a finding of the page's own is source 'own'"]
    return []


def claims_problems(path: Path) -> list[str]:
    """Why the stored claims of a problem notebook are not all good (empty: they are)."""
    nb = _load(path)
    problems: list[str] = []
    records = 0
    number = _problem_number(path)
    for i, out in _outputs(nb):
        meta = out.get("metadata") or {}
        if CLAIMS_KEY not in meta:
            continue
        recs = (meta[CLAIMS_KEY] or {}).get("claims")
        if not isinstance(recs, list) or not recs:
            problems.append(f"cell {i}: the claims record {CLAIMS_KEY!r} holds no claims")
            continue
        records += len(recs)
        for rec in recs:
            name = rec.get("claim", "?")
            if rec.get("passed") is not True:
                problems.append(f"cell {i}: claim {name!r} FAILED: stated {rec.get('stated')}, "
                                f"computed {rec.get('computed')} ({rec.get('tolerance')})")
            elif rec.get("kind") == "numeric":
                why = _recheck_numeric(rec)
                if why:
                    problems.append(f"cell {i}: {why}")
            problems.extend(f"cell {i}: {why}" for why in _source_problems(rec))
            if number and rec.get("problem") != number:
                problems.append(f"cell {i}: claim {name!r} belongs to problem "
                                f"{rec.get('problem')!r}, not {number}")
        data = out.get("data") or {}
        shown = _text(data.get("text/plain", "")) + _text(data.get("text/html", ""))
        if re.search(r"\bFAIL\b|ch6-fail", shown):
            problems.append(f"cell {i}: the stored claims table shows a FAIL")
    if records == 0:
        problems.append(f"no claims record: no output carries {CLAIMS_KEY!r} metadata "
                        f"(display the notebook's ch6.claims.Claims table)")
    return problems


def _visible_text(out: dict) -> str | None:
    """The text the book shows for an output (None if it shows something richer)."""
    if out.get("output_type") == "stream":
        return _text(out.get("text", ""))
    data = out.get("data") or {}
    if "text/plain" in data and not any(k in data for k in RICH):
        return _text(data["text/plain"])
    return None


def width_problems(path: Path, limit: int = MAX_COLUMNS) -> list[str]:
    """Code lines and shown printed lines wider than ``limit`` columns."""
    nb = _load(path)
    problems = []
    for i, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") != "code":
            continue
        for n, line in enumerate(_text(cell.get("source", "")).splitlines(), start=1):
            if len(line) > limit:
                problems.append(f"cell {i} code line {n}: {len(line)} columns: {line[:60]}...")
    for i, out in _outputs(nb):
        text = _visible_text(out)
        for n, line in enumerate((text or "").splitlines(), start=1):
            if len(line) > limit:
                problems.append(f"cell {i} output line {n}: {len(line)} columns: "
                                f"{line[:60]}...")
    return problems


def hygiene_problems(path: Path) -> list[str]:
    """Stored stderr, error outputs and machine paths."""
    nb = _load(path)
    problems = []
    for i, out in _outputs(nb):
        kind = out.get("output_type")
        if kind == "error":
            problems.append(f"cell {i}: a stored error ({out.get('ename')}: "
                            f"{out.get('evalue')})")
        elif kind == "stream" and out.get("name") != "stdout":
            problems.append(f"cell {i}: stored {out.get('name')} output: "
                            f"{_text(out.get('text', ''))[:80]!r}")
        texts = [_text(out.get("text", ""))] + [
            _text(v) for k, v in (out.get("data") or {}).items() if not k.startswith("image/")]
        texts.append(json.dumps(out.get("metadata") or {}, ensure_ascii=False))
        for text in texts:
            m = MACHINE_PATH.search(text)
            if m:
                start = max(m.start() - 30, 0)
                problems.append(f"cell {i}: a machine path in an output: "
                                f"...{text[start:m.end() + 30]!r}...")
                break
    m = MACHINE_PATH.search(json.dumps(nb.get("metadata", {}), ensure_ascii=False))
    if m:
        problems.append(f"notebook metadata holds a machine path ({m.group(0)!r})")
    return problems


# --- Numbers typed into the prose -------------------------------------------------------

#: A number as prose writes it: 24.44, 14,675,760, 7.991E6, 1e-4, −0.0011.
_PROSE_NUMBER = re.compile(
    r"(?<![\w.\\])[-−+]?(\d{1,3}(?:,\d{3})+|\d+)(?:\.(\d+))?(?:[eE]([-+−]?\d+))?(?![\d])"
    r"(?!\.\d)")
#: What is not prose in Markdown: glue and reference roles, code, link targets, labels.
_NOT_PROSE = [
    re.compile(r"\{glue(?::\w+)?\}`[^`]*`"),                     # glued: fine
    re.compile(r"\{(?:ref|numref|eq|doc|download|cite(?::\w+)?|prf:ref)\}`[^`]*`"),
    re.compile(r"^(`{3,}|~{3,})(?!\{(?:admonition|note|exercise|solution|warning|tip|"
               r"dropdown|important|figure|glossary|seealso|hint))[^\n]*\n.*?^\1\s*$",
               re.S | re.M),                                      # fenced code
    re.compile(r"`[^`\n]*`"),                                     # inline code
    re.compile(r"\]\([^)\s]*\)"),                                 # link targets
    re.compile(r"^\([\w-]+\)=\s*$", re.M),                        # MyST labels
    re.compile(r"<!--.*?-->", re.S),
    re.compile(r"\b[Pp]roblems?\s+\d+\.\d+"),                     # Problem 5.11
    re.compile(r"(?<![\d.])6\.(?:2[0-8]|1\d|[1-9])(?:\.\d+)?(?![\d])"),  # 6.27, 6.27.1
    re.compile(r"\b(?:[Nn]otes?|Exercise|Eq\.?|Fig\.?|Figure|Section)\s+\d+(?:\.\d+)*"),
]
_LATEX_POWER = re.compile(r"(\d+(?:\.\d+)?)\s*\\(?:times|cdot)\s*10\^\{?([-−]?\d+)\}?")
_SCALES = (1.0, 1e3, 1e-3, 1e6, 1e-6, 1e9, 1e-9, 100.0, 1e-2)


def _prose_numbers(text: str) -> list[tuple[str, float, float, int]]:
    """(as written, value, unit of the last digit, significant digits) of each number."""
    text = _LATEX_POWER.sub(lambda m: f"{m.group(1)}e{m.group(2)}", text)
    text = re.sub(r"(?<=\d)\\,(?=\d{3})", ",", text)            # 14\,675\,760
    out = []
    for m in _PROSE_NUMBER.finditer(text):
        whole, frac, exp = m.group(1).replace(",", ""), m.group(2) or "", m.group(3)
        e = int((exp or "0").replace("−", "-"))
        if frac:
            digits = len((whole + frac).lstrip("0"))
            unit = 10.0 ** (e - len(frac))
        else:
            if not exp and 1900 <= int(whole) <= 2100:          # a year
                continue
            digits = len(whole.strip("0"))
            unit = 10.0 ** (e + len(whole) - len(whole.rstrip("0")))
        value = float(f"{whole}.{frac or 0}e{e}")
        out.append((m.group(0), value, unit, digits))
    return out


def _strip_non_prose(text: str) -> str:
    for pattern in _NOT_PROSE:
        text = pattern.sub(" ", text)
    return text


def _code_literals(source: str) -> list[float]:
    """The numeric literals of a code cell, comments left out."""
    code = "\n".join(line.split("#", 1)[0] for line in source.splitlines())
    return [v for _, v, _, _ in _prose_numbers(code)]


def _numbers_in(text: str) -> list[float]:
    return [v for _, v, _, _ in _prose_numbers(text)]


def allowed_numbers(path: Path) -> tuple[set[float], set[float]]:
    """The numbers a page may write by hand, as two sets: those of the page itself (its
    parameters and code literals) and those of the solutions text it reports (stated
    values of ``text`` and ``built-in`` claims, metadata ``ch6.text_numbers``)."""
    nb = _load(path)
    own: set[float] = set()
    text: set[float] = set()
    for cell in nb.get("cells", []):
        if cell.get("cell_type") == "code":
            own.update(_code_literals(_text(cell.get("source", ""))))
    for _, out in _outputs(nb):
        meta = out.get("metadata") or {}
        for p in (meta.get(PARAMETERS_KEY) or {}).get("parameters", []):
            if isinstance(p.get("value"), (int, float)):
                own.add(float(p["value"]))
            else:
                own.update(_numbers_in(str(p.get("value", ""))))
        for rec in (meta.get(CLAIMS_KEY) or {}).get("claims", []):
            if rec.get("source") in ("text", "built-in"):
                text.update(_numbers_in(rec.get("stated", "")))
    for v in (nb.get("metadata", {}).get("ch6", {}) or {}).get("text_numbers", []):
        text.update(_numbers_in(str(v)))
    return own, text


def _matches(value: float, unit: float, allowed: set[float]) -> bool:
    v = abs(value)
    slack = 0.5 * unit * (1 + 1e-9) + 1e-12 * v
    return any(abs(v - abs(a) * s) <= slack for a in allowed for s in _SCALES)


def prose_of(path: Path) -> list[tuple[str, str]]:
    """(where, text) of every piece of prose of a page: Markdown cells, figure captions,
    alt texts; for a Markdown page, the page."""
    path = Path(path)
    if path.suffix == ".md":
        return [("page", path.read_text(encoding="utf-8"))]
    pieces = []
    for i, cell in enumerate(_load(path).get("cells", [])):
        if cell.get("cell_type") == "markdown":
            pieces.append((f"cell {i}", _text(cell.get("source", ""))))
        mystnb = (cell.get("metadata") or {}).get("mystnb") or {}
        caption = (mystnb.get("figure") or {}).get("caption")
        alt = (mystnb.get("image") or {}).get("alt")
        if caption:
            pieces.append((f"cell {i} caption", caption))
        if alt:
            pieces.append((f"cell {i} alt text", alt))
    return pieces


def typed_number_problems(path: Path, also_allowed: set[float] = frozenset()) -> list[str]:
    """Numbers of 3+ significant digits typed into the prose that are neither glued, nor
    the text's, nor a parameter of the page. ``also_allowed``: numbers a page that reports
    on other pages may quote (their parameters and stated values)."""
    allowed: set[float] = set(also_allowed)
    if Path(path).suffix == ".ipynb":
        own, text = allowed_numbers(path)
        allowed |= own | text
    problems = []
    for where, raw in prose_of(path):
        for written, value, unit, digits in _prose_numbers(_strip_non_prose(raw)):
            if digits >= 3 and not _matches(value, unit, allowed):
                problems.append(f"{where}: {written!r} is typed in: glue it "
                                f"({{glue:text}}`name:fmt`), or, if the solutions text "
                                f"states it, list it in the notebook metadata "
                                f"ch6.text_numbers")
    return problems
