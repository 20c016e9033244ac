"""The PDF's structure and tables (book/_ext/ch6_latex.py), on a small assembled doctree."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest
from docutils import nodes
from sphinx import addnodes

import ch6_latex
from ch6.tables import Table


def _section(title: str, *children: nodes.Node) -> nodes.section:
    return nodes.section("", nodes.title(title, title), *children)


def _page(docname: str, title: str) -> addnodes.start_of_file:
    return addnodes.start_of_file("", _section(title, nodes.paragraph("", "text")),
                                  docname=docname)


def _assembled() -> nodes.document:
    """The LaTeX builder's tree: every page inlined inside the front page's last section."""
    doc = nodes.document(None, None)
    wrappers = [nodes.compound("", _page("book/solvers", "The solvers"),
                               classes=["toctree-wrapper"]),
                nodes.compound("", _page("book/problems/p6_01_disk", "Problem 6.1: A disk"),
                               _page("book/problems/p6_14_car", "Problem 6.14: A car"),
                               classes=["toctree-wrapper"]),
                nodes.compound("", _page("book/notes", "Notes"), classes=["toctree-wrapper"])]
    doc += _section("The book", nodes.paragraph("", "front"),
                    _section("How to use it"), _section("From Simulink to Python", *wrappers))
    return doc


def _latex(node: nodes.Node) -> list[str]:
    return [n.astext() for n in node.findall(nodes.raw)]


def test_parts_become_parts_and_pages_chapters_numbered_as_the_html():
    doc = _assembled()
    parts = {"book/solvers": "Background", "book/problems/p6_01_disk": "Problems",
             "book/notes": "Reference"}
    chapters = ch6_latex.restructure(doc, parts)
    assert chapters == ["book/solvers", "book/problems/p6_01_disk", "book/problems/p6_14_car",
                        "book/notes"]
    top = next(iter(doc.findall(nodes.section)))
    # the pages are no longer inside the front page's last section, but beside it
    last = [c for c in top.children if isinstance(c, nodes.section)][-1]
    assert not list(last.findall(addnodes.start_of_file))
    assert [type(c).__name__ for c in top.children][-3:] == ["compound"] * 3
    assert _latex(doc) == [
        r"\setcounter{secnumdepth}{-1}",
        r"\part{Background}", r"\chsixchapter{}",
        r"\part{Problems}", r"\chsixchapter{6.1.}", r"\chsixchapter{6.14.}",
        r"\part{Reference}", r"\chsixchapter{}"]
    # each chapter's numbering follows its heading
    sof = next(s for s in doc.findall(addnodes.start_of_file)
               if s["docname"] == "book/problems/p6_14_car")
    section = sof.children[0]
    assert isinstance(section.children[0], nodes.title)
    assert section.children[1].astext() == r"\chsixchapter{6.14.}"


def test_the_prefix_is_the_htmls():
    assert ch6_latex.number_prefix("book/problems/p6_27_hydraulic_damper") == "6.27."
    assert ch6_latex.number_prefix("book/solvers") == ""


def test_only_ch6_tables_are_passed_to_latex_as_tables():
    assert ch6_latex.is_latex_table(Table(["a"], [["1"]])._repr_latex_())
    assert not ch6_latex.is_latex_table(r"\displaystyle G(s) = \frac{1}{s}")


_PASSES_DOC = r"""\documentclass{article}
\usepackage{xcolor}\usepackage{makeidx}\makeindex
\def\PYG#1#2{\textcolor[rgb]{1,0,0}{#2}}
%s
\begin{document}
\makeatletter\typeout{CODE: \ifx\PYG\chsix@plainPYG plain\else coloured\fi}\makeatother
\PYG{k}{def}\index{def}
\printindex
\end{document}
"""


@pytest.mark.skipif(not (shutil.which("xelatex") and shutil.which("makeindex")),
                    reason="needs xelatex and makeindex (TeX Live)")
def test_code_is_coloured_in_the_last_of_latexmks_passes_only(tmp_path):
    """latexmk's passes of a clean build: the first two set plain code, the third colours.

    The third's inputs are the second's outputs (so latexmk stops after it); a build
    that is not clean (its .aux and .ind from a finished build) colours every pass.
    """
    (tmp_path / "t.tex").write_text(_PASSES_DOC % ch6_latex.PASSES, encoding="utf-8")
    (tmp_path / "t.aux").write_text("\\relax \n", encoding="utf-8")   # as latexmk does

    def xelatex() -> str:
        subprocess.run(["xelatex", "-interaction=batchmode", "-halt-on-error", "--no-pdf",
                        "t.tex"], cwd=tmp_path, check=True, capture_output=True)
        log = (tmp_path / "t.log").read_text(encoding="utf-8", errors="replace")
        return re.search(r"CODE: (\w+)", log)[1]

    first = xelatex()
    subprocess.run(["makeindex", "-q", "t.idx"], cwd=tmp_path, check=True)
    second = xelatex()
    aux = (tmp_path / "t.aux").read_text(encoding="utf-8")
    assert [first, second, xelatex()] == ["plain", "plain", "coloured"]
    assert (tmp_path / "t.aux").read_text(encoding="utf-8") == aux
    assert xelatex() == "coloured"
