"""Tests of tools/check_pdf.py: the checks of the book's PDF, on a small fake build.

``pdftotext`` and ``pdfinfo`` are replaced by the text they would print, so the checks'
logic is tested without TeX Live.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

import check_pdf

TITLES = ["Problem 6.1: A disk with viscous friction", "Problem 6.2: A disk with dry friction"]


def _notebook(path: Path, heading: str, figures: int) -> None:
    outputs = [{"output_type": "display_data", "data": {"image/png": "iVBOR"}, "metadata": {}}
               for _ in range(figures)]
    cells = [{"cell_type": "markdown", "metadata": {}, "source": [f"# {heading}\n", "text"]},
             {"cell_type": "code", "metadata": {}, "source": [], "outputs": outputs,
              "execution_count": 1}]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"cells": cells, "metadata": {}, "nbformat": 4,
                                "nbformat_minor": 5}), encoding="utf-8")


@pytest.fixture
def book(tmp_path: Path) -> Path:
    _notebook(tmp_path / "book" / "problems" / "p6_01_disk.ipynb", TITLES[0], 2)
    _notebook(tmp_path / "book" / "problems" / "p6_02_dry.ipynb", TITLES[1], 1)
    _notebook(tmp_path / "book" / "solvers.ipynb", "The solvers", 1)
    _notebook(tmp_path / "book" / "_build" / "copy.ipynb", "Not the book", 5)  # left out
    return tmp_path


def _latex(tmp_path: Path, graphics: int, log: str = "") -> Path:
    latex = tmp_path / "_build" / "latex"
    latex.mkdir(parents=True)
    (latex / "ch6-book.pdf").write_bytes(b"%PDF-1.5 fake")
    (latex / "ch6-book.log").write_text(log, encoding="utf-8")
    (latex / "ch6-book.toc").write_text("".join(                  # every problem a chapter
        f"\\contentsline {{chapter}}{{{t}}}{{3}}{{chapter.1}}%\n" for t in TITLES),
        encoding="utf-8")
    (latex / "ch6-book.tex").write_text("\\sphinxincludegraphics{x}\n" * graphics
                                        + "\\begin{equation}\\end{equation}\n",
                                        encoding="utf-8")
    return latex


def _fake_tools(monkeypatch: pytest.MonkeyPatch, text: str, pages: int = 12) -> None:
    def run(cmd, **kwargs):
        out = text if cmd[0] == "pdftotext" else f"Title: x\nPages:          {pages}\n"
        return subprocess.CompletedProcess(cmd, 0, stdout=out, stderr="")
    monkeypatch.setattr(check_pdf.subprocess, "run", run)


def test_titles_and_figures_are_read_from_the_notebooks(book: Path) -> None:
    assert check_pdf.problem_titles(book) == TITLES
    assert check_pdf.figure_outputs(book) == 4   # 2 + 1 + 1, not the copy under _build


def test_no_pdf_is_a_failure(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert check_pdf.check(tmp_path, None) == 1
    assert "build it with make pdf" in capsys.readouterr().err


def _contents_and_body(titles: list[str]) -> str:
    toc = "Contents\n" + "\n".join(f"{t} . . . 3" for t in TITLES)
    return toc + "\n\f" + "\n\f".join(f"{t}\nSome text of the page." for t in titles)


def test_a_good_pdf_passes_and_is_copied_into_the_html_book(
        book: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    monkeypatch.setattr(check_pdf, "problem_titles", lambda: TITLES)
    monkeypatch.setattr(check_pdf, "figure_outputs", lambda: 4)
    latex = _latex(book, graphics=4, log="Overfull \\hbox (12.5pt too wide) in paragraph\n")
    html = book / "_build" / "html"
    html.mkdir(parents=True)
    _fake_tools(monkeypatch, _contents_and_body(TITLES))
    assert check_pdf.check(latex, html) == 0
    out = capsys.readouterr().out
    assert ("12 pages, 2 problem titles in order, 2 problem chapters, 4 graphics (4 figure "
            "outputs)") in out
    assert "1 overfull boxes (widest 12.5 pt)" in out
    assert (html / "_downloads" / "ch6" / "ch6-book.pdf").read_bytes() == b"%PDF-1.5 fake"


def test_every_fault_is_reported(book: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture) -> None:
    monkeypatch.setattr(check_pdf, "problem_titles", lambda: TITLES)
    monkeypatch.setattr(check_pdf, "figure_outputs", lambda: 4)
    latex = _latex(book, graphics=3, log="Overfull \\hbox (45.0pt too wide) in a table\n")
    # the body lacks Problem 6.2 (only the contents list it) and has an unresolved reference
    _fake_tools(monkeypatch, _contents_and_body(TITLES[:1]) + "\nsee Fig. ?? above")
    html = book / "_build" / "html"
    assert check_pdf.check(latex, html) == 1
    out = capsys.readouterr().out
    assert "1 problem title(s) missing or out of order: Problem 6.2" in out
    assert "1 unresolved reference(s) '??', e.g. see Fig. ?? above" in out
    assert "1 box(es) run off the page (> 30 pt): 45 pt in a table" in out
    assert "the PDF includes 3 graphics, the notebooks have 4 figure outputs" in out
    assert not (html / "_downloads").exists()          # nothing is copied on failure


def test_titles_out_of_order_are_reported(book: Path, monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture) -> None:
    monkeypatch.setattr(check_pdf, "problem_titles", lambda: TITLES)
    monkeypatch.setattr(check_pdf, "figure_outputs", lambda: 0)
    latex = _latex(book, graphics=0)
    _fake_tools(monkeypatch, _contents_and_body(TITLES[::-1]))
    assert check_pdf.check(latex, None) == 1
    assert "out of order: Problem 6.2" in capsys.readouterr().out


def test_main_parses_the_folders(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    seen = {}
    monkeypatch.setattr(check_pdf, "check", lambda latex, html: seen.update(l=latex, h=html) or 0)
    assert check_pdf.main(["--latex", str(tmp_path / "l"), "--html", str(tmp_path / "h")]) == 0
    assert seen == {"l": tmp_path / "l", "h": tmp_path / "h"}


# --- the book's structure, tables, references and hyphenation ---------------------------

_TOC_GOOD = "".join(
    f"\\contentsline {{chapter}}{{{t}}}{{{3 + i}}}{{chapter.{i + 1}}}%\n"
    for i, t in enumerate(TITLES)) + "\\contentsline {section}{Notes}{5}{section*.9}%\n"
_AUX_GOOD = (
    "\\newlabel{book/problems/p6_01_disk:fig-a}{{6.1.1}{3}{}{figure.caption.1}{}}\n"
    "\\newlabel{book/problems/p6_01_disk:fig-b}{{6.1.2}{3}{}{figure.caption.2}{}}\n"
    "\\newlabel{equation:book/problems/p6_01_disk:eq-a}{{6.1.1}{3}{}{equation.6.1.1}{}}\n"
    "\\newlabel{book/problems/p6_02_dry:fig-a}{{6.2.1}{4}{}{figure.caption.3}{}}\n"
    "\\newlabel{book/problems/p6_02_dry:notes}{{6.2.1}{4}{Notes}{section*.9}{}}\n"
    "\\newlabel{book/solvers:fig-a}{{1}{2}{}{figure.caption.0}{}}\n")


def _verbatim_table(width: int) -> str:
    """A text table (ch6._text.text_table) as Sphinx prints it as code, its first column
    ``width`` wide."""
    return ("\\begin{sphinxVerbatim}[commandchars=\\\\\\{\\}]\n"
            + "claim".ljust(width) + "  source\n"
            + "\\PYGZhy{}" * width + "  " + "\\PYGZhy{}" * 6 + "\n"
            + "energy".ljust(width) + "  text\n\\end{sphinxVerbatim}\n")


_VERBATIM_TABLE = _verbatim_table(90)


def _good_build(book: Path, monkeypatch: pytest.MonkeyPatch, **replace: str) -> Path:
    """A fake build that passes every check, with some of its files replaced."""
    monkeypatch.setattr(check_pdf, "problem_titles", lambda: TITLES)
    monkeypatch.setattr(check_pdf, "figure_outputs", lambda: 0)
    latex = _latex(book, graphics=0, log=replace.get("log", ""))
    files = {"toc": _TOC_GOOD, "aux": _AUX_GOOD}
    files.update({k: v for k, v in replace.items() if k in files})
    for ext, text in files.items():
        (latex / f"ch6-book.{ext}").write_text(text, encoding="utf-8")
    tex = latex / "ch6-book.tex"
    tex.write_text(tex.read_text(encoding="utf-8") + replace.get("tex", "")
                   + "\\sphinxcode{\\sphinxupquote{xlabel}}\n", encoding="utf-8")
    _fake_tools(monkeypatch, _contents_and_body(TITLES) + replace.get("text", ""))
    return latex


def test_the_good_fake_build_passes(book: Path, monkeypatch: pytest.MonkeyPatch,
                                    capsys: pytest.CaptureFixture) -> None:
    assert check_pdf.check(_good_build(book, monkeypatch), None) == 0
    out = capsys.readouterr().out
    assert "2 problem chapters" in out and "0 printed as code" in out
    assert "0 undefined references, 0 hyphenated identifiers" in out


def test_a_table_printed_as_wrapped_code_fails(book: Path, monkeypatch: pytest.MonkeyPatch,
                                               capsys: pytest.CaptureFixture) -> None:
    latex = _good_build(book, monkeypatch, tex=_VERBATIM_TABLE)
    assert check_pdf.check(latex, None) == 1
    assert "1 table(s) printed as code (wrapped, not a table): claim source" in \
        capsys.readouterr().out
    # a narrow text table fits the line as code, and code that is no table is no table
    assert check_pdf.verbatim_tables(_verbatim_table(78)) == []        # 86 columns: fits
    assert check_pdf.verbatim_tables(_VERBATIM_TABLE.replace("\\PYGZhy{}", "x")) == []


def test_a_problem_that_is_a_section_fails(book: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture) -> None:
    toc = _TOC_GOOD.replace("{chapter}{Problem 6.2", "{section}{Problem 6.2")
    assert check_pdf.check(_good_build(book, monkeypatch, toc=toc), None) == 1
    assert ("1 problem(s) not a chapter of the book: Problem 6.2: A disk with dry friction "
            "(section)") in capsys.readouterr().out
    assert check_pdf.problem_levels("", TITLES[:1]) == [f"{TITLES[0][:40]} (absent)"]


def test_numbers_unlike_the_html_fail(book: Path, monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture) -> None:
    aux = _AUX_GOOD.replace("{{6.1.2}", "{{2.78}")   # the book-wide number of old
    assert check_pdf.check(_good_build(book, monkeypatch, aux=aux), None) == 1
    assert "1 number(s) differ from the HTML's 6.N.k: figure 2.78 of Problem 6.1" in \
        capsys.readouterr().out
    # out of order within a page, and another problem's prefix
    assert check_pdf.misnumbered(_AUX_GOOD.replace("{{6.1.2}", "{{6.1.1}")) == [
        "figure 6.1.1 of Problem 6.1"]
    assert check_pdf.misnumbered(_AUX_GOOD.replace("{{6.2.1}{4}{}", "{{6.1.3}{4}{}")) == [
        "figure 6.1.3 of Problem 6.2"]


def test_an_undefined_reference_in_the_log_fails(book: Path, monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture) -> None:
    log = ("LaTeX Warning: Hyper reference `exercise:ex-p616-off-grid' on page 224 undefine\n"
           "d on input line 14686.\n\n"
           "LaTeX Warning: Reference `book/problems/p6_16_washout_filter:fig-p616-dec\n"
           "ay' on page 222 undefined on input line 14598.\n")
    assert check_pdf.check(_good_build(book, monkeypatch, log=log), None) == 1
    assert ("2 undefined reference(s) in the LaTeX log: exercise:ex-p616-off-grid; "
            "book/problems/p6_16_washout_filter:fig-p616-decay") in capsys.readouterr().out
    assert check_pdf.undefined_references("LaTeX Warning: There were undefined references.")


def test_a_character_without_a_glyph_fails(book: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture) -> None:
    """XeLaTeX leaves a gap for a character its font lacks (a Unicode gamma in math)."""
    log = ('Missing character: There is no \u03b3 ("3B3) in font cmmi7!\n'
           'Missing character: There is no \u03b3 ("3B3) in font cmmi7!\n'
           "Missing character: There is no \uc6a9 (U+C6A9) in font [FreeMono.otf]/OT:script=latn\n")
    assert check_pdf.check(_good_build(book, monkeypatch, log=log), None) == 1
    assert ("2 character(s) printed as a gap (no glyph in the font): \u03b3 (U+03B3) in "
            "cmmi7; \uc6a9 (U+C6A9) in [FreeMono.otf]/OT:script=latn") in capsys.readouterr().out


def test_a_hyphenated_identifier_fails(book: Path, monkeypatch: pytest.MonkeyPatch,
                                       capsys: pytest.CaptureFixture) -> None:
    text = "\nMAT-\nLAB Python equivalent\nxla-\nbel ax.set_xlabel(...)\n"
    assert check_pdf.check(_good_build(book, monkeypatch, text=text), None) == 1
    assert "2 identifier(s) hyphenated: MAT-LAB; xla-bel" in capsys.readouterr().out
    # an ordinary word, and a break at the text's own hyphen, are not identifiers
    names = {"xlabel", "StateSpace", "MATLAB"}
    assert check_pdf.hyphenated_identifiers("com-\nputed", names | {"computed"} - {"computed"}) \
        == []
    assert check_pdf.hyphenated_identifiers("the State-Space block; a State-\nSpace", names) == []
    assert check_pdf.identifiers("\\sphinxcode{\\sphinxupquote{xlabel}} and figure "
                                 "\\sphinxcode{\\sphinxupquote{figure}}") == {
        "xlabel", "MATLAB", "Simulink"}


_HEADER_TEX = ("\\begin{longtable}{\\Y{0.1}\\Y{0.9}}\n\\sphinxtoprule\n\\sphinxstyletheadfamily \n"
               "\\sphinxAtStartPar\nproblem\n&\\sphinxstyletheadfamily \n\\sphinxAtStartPar\n"
               "claim\n&\\sphinxstyletheadfamily \n\\sphinxAtStartPar\nbuilt\\sphinxhyphen{}in\n"
               "\\\\\n\\sphinxmidrule\n\\endfirsthead\n")


def test_a_hyphenated_table_header_fails(book: Path, tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture) -> None:
    assert check_pdf.table_headers(_HEADER_TEX) == [["problem", "claim", "built-in"]]
    text = "\nTable 1\nprob-\nlem\nclaim built-\nin\n6.1 the energy text\n"
    assert check_pdf.check(_good_build(book, monkeypatch, tex=_HEADER_TEX, text=text),
                           None) == 1
    assert ("1 table header(s) hyphenated: prob-lem (header problem | claim | built-in)"
            in capsys.readouterr().out)
    # the header's own hyphen, and the same word hyphenated in prose, are not failures
    prose = "\nproblem claim built-\nin\n" + "the text of the page " * 10 + "prob-\nlem\n"
    assert check_pdf.check(_good_build(tmp_path / "b", monkeypatch, tex=_HEADER_TEX,
                                       text=prose),
                           None) == 0
    assert "0 hyphenated headers" in capsys.readouterr().out
