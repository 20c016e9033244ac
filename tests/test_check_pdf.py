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
    assert "12 pages, 2 problem titles in order, 4 graphics (4 figure outputs)" in out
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
