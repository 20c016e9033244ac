"""Check the PDF of the book (``make pdf``), as an instructor who prints it would.

Usage: python tools/check_pdf.py [--latex _build/latex] [--html _build/html]

* every problem is in it, in order: the 28 titles "Problem 6.N: ..." of the problem
  notebooks appear in the text (``pdftotext``) one after the other;
* no reference is left unresolved: no "??" anywhere in the text;
* nothing runs off the page: no overfull box in the LaTeX log wider than
  ``MAX_OVERFULL_PT`` (the page margin is about 70 pt);
* no character is printed as a gap: the LaTeX log reports no "Missing character" (a
  glyph the font lacks, e.g. a Unicode Greek letter in math);
* every figure and diagram is in it: the LaTeX source includes as many graphics as the
  notebooks have figure outputs;
* tables print as tables: no table in its text form (columns under a rule of dashes)
  is printed as code (a ``sphinxVerbatim`` block) too wide for the line, which wraps
  its rows with continuation marks;
* it is a book: every problem is a chapter (``\\chapter`` in the table of contents,
  ``.toc``), never a section of another chapter, and every figure, table and equation
  of a problem page is numbered as the HTML numbers it, "6.N.k" in order (``.aux``);
* every reference resolves: the LaTeX log of the last run reports no undefined
  reference;
* no identifier is hyphenated: no name that the book prints as code, nor MATLAB or
  Simulink, is broken over two lines with a hyphen ("xla-" / "bel");
* no table header is hyphenated: no word of a table's header row is broken over two
  lines beside the other headers of its row ("prob-" / "lem" in the claims index);
* it prints the page count, and copies the PDF into the HTML book (under
  ``_downloads/ch6/``), where the "Get the code" page links it.

Exit status 1 with the failures listed, 0 when all hold.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PDF_NAME = "ch6-book.pdf"
MAX_OVERFULL_PT = 30.0
_OVERFULL = re.compile(r"Overfull \\hbox \(([0-9.]+)pt too wide\) (.*)")
FIGURE_MIMES = ("image/png", "image/svg+xml", "image/jpeg")


def problem_titles(root: Path = ROOT) -> list[str]:
    titles = []
    for nb in sorted((root / "book" / "problems").glob("p6_*.ipynb")):
        first = json.loads(nb.read_text(encoding="utf-8"))["cells"][0]
        heading = "".join(first["source"]).splitlines()[0]
        titles.append(heading.lstrip("# ").strip())
    return titles


def figure_outputs(root: Path = ROOT) -> int:
    n = 0
    for nb in sorted((root / "book").rglob("*.ipynb")):
        if "_build" in nb.parts or ".ipynb_checkpoints" in nb.parts:
            continue
        for cell in json.loads(nb.read_text(encoding="utf-8"))["cells"]:
            for out in cell.get("outputs", []):
                if any(m in out.get("data", {}) for m in FIGURE_MIMES):
                    n += 1
    return n


#: A rule under the header of a ch6 text table (``ch6._text.text_table``): 2+ columns.
_TEXT_TABLE_RULE = re.compile(r"^-{2,}(?: {2}-+)+\s*$", re.M)
_VERBATIM = re.compile(r"\\begin\{sphinxVerbatim\}(.*?)\\end\{sphinxVerbatim\}", re.S)


#: Characters of a code line that fit the text width (FreeMono, \\small): a longer line
#: wraps, with a continuation mark, as measured in the book's PDF (86 fit, 87 wrap).
VERBATIM_COLUMNS = 86


def verbatim_tables(tex: str) -> list[str]:
    """The tables printed as code and wrapped: the header line of each ``sphinxVerbatim``
    block that holds a text table (a header over a rule of dashes) with a line longer
    than :data:`VERBATIM_COLUMNS`."""
    found = []
    for m in _VERBATIM.finditer(tex):
        body = re.sub(r"\\PYG[A-Za-z]+\{\}", lambda e: "-" if e.group(0) == "\\PYGZhy{}"
                      else "x", m.group(1))
        rule = _TEXT_TABLE_RULE.search(body)
        if rule and max(len(line) for line in body.splitlines()) > VERBATIM_COLUMNS:
            lines = body[:rule.start()].rstrip("\n").splitlines()
            found.append(re.sub(r"\s+", " ", lines[-1] if lines else "").strip()[:60])
    return found


_CONTENTSLINE = re.compile(r"\\contentsline \{(part|chapter|section|subsection)\}\{(.*?)\}\{")
_PROBLEM_NUMBER = re.compile(r"^Problem (\d+\.\d+)\b")


def problem_levels(toc: str, titles: list[str]) -> list[str]:
    """Problems that are not chapters of the book, from the LaTeX table of contents."""
    levels: dict[str, str] = {}
    for level, entry in _CONTENTSLINE.findall(toc):
        m = _PROBLEM_NUMBER.match(re.sub(r"\\numberline\s*\{[^}]*\}", "", entry).strip())
        if m:
            levels.setdefault(m.group(1), level)
    bad = []
    for title in titles:
        m = _PROBLEM_NUMBER.match(title)
        level = levels.get(m.group(1)) if m else None
        if level != "chapter":
            bad.append(f"{title[:40]} ({'absent' if level is None else level})")
    return bad


_NEWLABEL = re.compile(r"\\newlabel\{(?:(?:equation|figure|table):)?"
                       r"([^{}]*?)p(\d+)_(\d+)_[^:{}]*:[^{}]*\}"
                       r"\{\{([^{}]*)\}\{[^{}]*\}\{[^{}]*\}\{(figure|table|equation)[.][^{}]*\}")


def misnumbered(aux: str) -> list[str]:
    """Figures, tables and equations of problem pages not numbered "6.N.k" in order
    (as the HTML numbers them), from the LaTeX ``.aux`` file."""
    bad, last = [], {}
    for m in _NEWLABEL.finditer(aux):
        chapter, problem, number, kind = m.group(2), m.group(3), m.group(4), m.group(5)
        prefix = f"{int(chapter)}.{int(problem)}."
        key = (prefix, kind)
        k = number[len(prefix):]
        if not number.startswith(prefix) or not k.isdigit() or int(k) <= last.get(key, 0):
            bad.append(f"{kind} {number} of Problem {prefix[:-1]}")
        else:
            last[key] = int(k)
    return bad


_UNDEFINED = re.compile(r"LaTeX Warning: (?:Hyper )?[Rr]eference `(.+?)' on\s+page", re.S)


def undefined_references(log: str) -> list[str]:
    """The references the LaTeX log reports undefined (its lines wrap at 79 columns)."""
    found = [re.sub(r"\s*\n\s*", "", m.group(1)) for m in _UNDEFINED.finditer(log)]
    if not found and "There were undefined references" in log:
        found = ["(unnamed)"]
    return list(dict.fromkeys(found))


_MISSING = re.compile(r"Missing character: There is no (.+?) in font ([^\n!]+)")


def missing_characters(log: str) -> list[str]:
    """The characters a font of the PDF has no glyph for (XeLaTeX leaves a gap there and
    says so in its log): each as "char (U+XXXX) in font", once."""
    found = []
    for m in _MISSING.finditer(log):
        char = m.group(1).split(" ")[0]
        code = f"U+{ord(char):04X}" if len(char) == 1 else char
        found.append(f"{char} ({code}) in {m.group(2).strip()}")
    return list(dict.fromkeys(found))


_CODE = re.compile(r"\\sphinxupquote\{((?:[^{}]|\{[^{}]*\})*)\}")
_NAMES = ("MATLAB", "Simulink")
_BROKEN = re.compile(r"(?<![\w.-])([A-Za-z_][A-Za-z0-9_]*)-\n\s*([A-Za-z0-9_]+)")


def identifiers(tex: str) -> set[str]:
    """The names the book prints as code (4 characters or more) and never as a word of its
    prose (so "figure" is not one, ``xlabel`` is), and MATLAB, Simulink."""
    names = set()
    for m in _CODE.finditer(tex):
        code = re.sub(r"\\(?:sphinxhyphen|textunderscore)\{\}", "_", m.group(1))
        names.update(re.findall(r"[A-Za-z_][A-Za-z0-9_]{3,}", code.replace("\\_", "_")))
    prose = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]{3,}", _CODE.sub(" ", _VERBATIM.sub(" ", tex))))
    return (names - prose) | set(_NAMES)


def hyphenated_identifiers(text: str, names: set[str]) -> list[str]:
    """Names broken at a line's end with a hyphen ("xla-" / "bel" of ``xlabel``), in the
    text in reading order (``pdftotext -raw``, which keeps the hyphens). A break at a
    hyphen of the text's own ("State-Space", written so elsewhere) is not one."""
    found = []
    for m in _BROKEN.finditer(text):
        whole, written = m.group(1) + m.group(2), f"{m.group(1)}-{m.group(2)}"
        if whole in names and written not in text:
            found.append(written)
    return list(dict.fromkeys(found))


_HEAD_ROW = re.compile(r"\\sphinxtoprule(.*?)\\sphinxmidrule", re.S)
_HEAD_MARKUP = re.compile(r"\\(?:sphinxstyletheadfamily|sphinxAtStartPar)\b")


def table_headers(tex: str) -> list[list[str]]:
    """The header rows of the LaTeX document's tables (each row once), as the texts of
    their cells: ``["problem", "claim", ...]``."""
    rows = []
    for m in _HEAD_ROW.finditer(tex):
        body = _HEAD_MARKUP.sub(" ", m.group(1)).strip()
        body = re.sub(r"\\\\\s*$", "", body)
        body = re.sub(r"\\sphinxhyphen\{\}", "-", body)
        body = re.sub(r"\\sphinx(?:code|upquote)\{", "", body).replace("}", "")
        cells = [" ".join(c.split()) for c in re.split(r"(?<!\\)&", body)]
        if cells not in rows:
            rows.append(cells)
    return rows


def hyphenated_headers(text: str, rows: list[list[str]]) -> list[str]:
    """Header words broken at a line's end with a hyphen ("prob-" / "lem"), in the text
    in reading order (``pdftotext -raw``): a break of a word of a header row that has two
    other cells of that row within 100 characters, their own line breaks undone (so a
    word of the prose, hyphenated where prose may be, is not one). A break at the
    header's own hyphen ("built-in") is not one either."""
    found = []
    for m in _BROKEN.finditer(text):
        whole, written = m.group(1) + m.group(2), f"{m.group(1)}-{m.group(2)}"
        near = _words(text[max(0, m.start() - 100):m.end() + 100])
        for row in rows:
            words = {w for cell in row for w in re.findall(r"[A-Za-z]+", cell)}
            others = [c for c in row if c and whole not in c and c in near]
            if whole in words and len(others) >= 2 and not any(written in c for c in row):
                found.append(f"{written} (header {' | '.join(row)})")
                break
    return list(dict.fromkeys(found))


def _words(text: str) -> str:
    return re.sub(r"\s+", " ", text.replace("\u00ad", "").replace("-\n", "-"))


def check(latex: Path, html: Path | None) -> int:
    pdf = latex / PDF_NAME
    if not pdf.is_file():
        print(f"check_pdf: no {pdf}; build it with make pdf", file=sys.stderr)
        return 1
    failures: list[str] = []
    text, reading, info = _read_pdf(pdf)
    pages = int(re.search(r"^Pages:\s+(\d+)", info, re.M).group(1))
    flat = _words(text)
    # the titles, in order, after the table of contents (which lists them too)
    titles = problem_titles()
    start = flat.find(titles[0][:40])
    at = flat.find(titles[0][:40], start + 1) if start >= 0 else -1
    missing = []
    for title in titles:
        key = title[:40]
        found = flat.find(key, max(at, 0))
        if found < 0:
            missing.append(title)
        else:
            at = found
    if missing:
        failures.append(f"{len(missing)} problem title(s) missing or out of order: "
                        + "; ".join(missing[:5]))
    unresolved = text.count("??")
    if unresolved:
        where = [line.strip()[:90] for line in text.splitlines() if "??" in line][:5]
        failures.append(f"{unresolved} unresolved reference(s) '??', e.g. " + " | ".join(where))
    log = (latex / PDF_NAME.replace(".pdf", ".log")).read_text(encoding="utf-8",
                                                               errors="replace")
    over = [(float(m.group(1)), m.group(2)) for m in _OVERFULL.finditer(log)]
    wide = [o for o in over if o[0] > MAX_OVERFULL_PT]
    if wide:
        failures.append(f"{len(wide)} box(es) run off the page (> {MAX_OVERFULL_PT:g} pt): "
                        + "; ".join(f"{w:.0f} pt {where}" for w, where in wide[:5]))
    tex = (latex / PDF_NAME.replace(".pdf", ".tex")).read_text(encoding="utf-8")
    graphics = tex.count("\\sphinxincludegraphics")
    figures = figure_outputs()
    if graphics < figures:
        failures.append(f"the PDF includes {graphics} graphics, the notebooks have "
                        f"{figures} figure outputs")
    verbatim = verbatim_tables(tex)
    if verbatim:
        failures.append(f"{len(verbatim)} table(s) printed as code (wrapped, not a table): "
                        + "; ".join(verbatim[:5]))
    toc = _read(latex / PDF_NAME.replace(".pdf", ".toc"))
    not_chapters = problem_levels(toc, titles)
    if not_chapters:
        failures.append(f"{len(not_chapters)} problem(s) not a chapter of the book: "
                        + "; ".join(not_chapters[:5]))
    wrong = misnumbered(_read(latex / PDF_NAME.replace(".pdf", ".aux")))
    if wrong:
        failures.append(f"{len(wrong)} number(s) differ from the HTML's 6.N.k: "
                        + "; ".join(wrong[:5]))
    undefined = undefined_references(log)
    if undefined:
        failures.append(f"{len(undefined)} undefined reference(s) in the LaTeX log: "
                        + "; ".join(undefined[:5]))
    gaps = missing_characters(log)
    if gaps:
        failures.append(f"{len(gaps)} character(s) printed as a gap (no glyph in the font): "
                        + "; ".join(gaps[:5]))
    hyphenated = hyphenated_identifiers(reading, identifiers(tex))
    if hyphenated:
        failures.append(f"{len(hyphenated)} identifier(s) hyphenated: "
                        + "; ".join(hyphenated[:8]))
    headers = hyphenated_headers(reading, table_headers(tex))
    if headers:
        failures.append(f"{len(headers)} table header(s) hyphenated: " + "; ".join(headers[:8]))
    tables = sum(tex.count(f"\\begin{{{env}}}")
                 for env in ("longtable", "xltabular", "tabulary", "tabular"))
    equations = tex.count("\\begin{equation") + tex.count("\\begin{align")
    print(f"check_pdf: {pdf.name}: {pages} pages, {len(titles) - len(missing)} "
          f"problem titles in order, {len(titles) - len(not_chapters)} problem chapters, "
          f"{graphics} graphics ({figures} figure outputs), "
          f"{tables} tables ({len(verbatim)} printed as code), {equations} display "
          f"equations, {unresolved} '??', {len(undefined)} undefined references, "
          f"{len(hyphenated)} hyphenated identifiers, {len(headers)} hyphenated headers, "
          f"{len(over)} overfull boxes (widest {max([0.0] + [o[0] for o in over]):.1f} pt)")
    if failures:
        for f in failures:
            print(f"check_pdf: FAILED: {f}")
        return 1
    if html is not None and html.is_dir():
        dest = html / "_downloads" / "ch6" / PDF_NAME
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(pdf, dest)
        print(f"check_pdf: copied into the HTML book as {dest.relative_to(html)}")
    return 0


def _read_pdf(pdf: Path) -> tuple[str, str, str]:
    """The PDF's text in its layout (``pdftotext -layout``), in reading order
    (``pdftotext -raw``), and its ``pdfinfo``: the three tools run side by side (each
    reads the whole book; together they took as long as the other checks)."""
    commands = (["pdftotext", "-layout", str(pdf), "-"], ["pdftotext", "-raw", str(pdf), "-"],
                ["pdfinfo", str(pdf)])
    with ThreadPoolExecutor(max_workers=len(commands)) as pool:
        runs = [pool.submit(subprocess.run, cmd, capture_output=True, text=True, check=True)
                for cmd in commands]
        layout, raw, info = (run.result().stdout for run in runs)
    return layout, raw, info


def _read(path: Path) -> str:
    return path.read_text(encoding="utf-8", errors="replace") if path.is_file() else ""


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--latex", type=Path, default=ROOT / "_build" / "latex")
    ap.add_argument("--html", type=Path, default=ROOT / "_build" / "html")
    args = ap.parse_args(argv)
    return check(args.latex, args.html)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
