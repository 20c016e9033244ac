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

Each returns a list of human-readable problems (empty: fine).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
MAX_COLUMNS = 88
CLAIMS_KEY = "ch6.claims"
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


def _load(path: Path) -> dict:
    return json.loads(Path(path).read_text(encoding="utf-8"))


def _outputs(nb: dict):
    for i, cell in enumerate(nb.get("cells", [])):
        for out in cell.get("outputs", []) if cell.get("cell_type") == "code" else []:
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
    digits = len(re.sub(r"[^0-9]", "", rec["stated"].lower().split("e")[0].split()[0]).lstrip("0"))
    slack = 0.5 * c_unit + (0.5 * s_unit if digits >= 6 else 0.0) + 0.005 * tolerance
    if abs(c - s) > tolerance + slack + 1e-12 * max(abs(s), 1.0):
        return (f"claim {rec.get('claim')!r} is stored as passed, but |computed - stated| = "
                f"|{c:g} - {s:g}| exceeds its tolerance {tolerance:g}")
    return None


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
