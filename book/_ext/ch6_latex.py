"""The book's PDF (``make pdf``): its structure, numbering and tables (used by ``ch6_book``).

Sphinx's LaTeX builder inlines every page where the front page's toctrees stand, which
is inside the front page's last section: every page of the book would be a section of
its chapter "From Simulink to Python", numbered 2.3 ... 2.38, and every figure "Fig.
2.78". :class:`BookStructure` (a post-transform of the assembled LaTeX document) makes
it a book instead:

* the front page's own sections stay in front, as unnumbered chapters;
* each toctree of the front page (a part of ``_toc.yml``: Background, Problems,
  Reference) becomes a ``\\part`` with its caption, its pages chapters;
* nothing is numbered by section (the HTML numbers no sections), but every chapter
  restarts the numbers of its figures, tables and equations, with the problem's prefix
  on a problem page, as the HTML numbers them (``ch6_book.renumber``): "Fig. 6.27.1",
  "(6.27.1)"; on any other page "Fig. 1", "(1)".

:class:`LatexTables` passes the ``text/latex`` outputs that are tables
(:data:`ch6.tables.LATEX_TABLE_MARK`, written by ``ch6.tables``, ``ch6.claims`` and
``ch6.params``) to LaTeX as they are: myst-nb renders every ``text/latex`` output as
display math, which a table is not.

The LaTeX these rely on (``\\chsixchapter``, the counters' formats, ``xltabular``) is
in :data:`PREAMBLE`, set as ``latex_elements["preamble"]`` by :func:`setup`.
"""

from __future__ import annotations

import re
from typing import Any

from docutils import nodes
from sphinx import addnodes
from sphinx.application import Sphinx
from sphinx.transforms.post_transforms import SphinxPostTransform

from ch6.tables import LATEX_TABLE_MARK

_PROBLEM_DOC = re.compile(r"(?:^|/)p(\d+)_(\d+)_[^/]*$")

#: The LaTeX preamble of the book (after Sphinx's packages).
PREAMBLE = r"""
\usepackage{xltabular}
% A character no font of the book has: the garbled "%" the solutions text prints, quoted
% on the notes page. Its code point, instead of the gap XeLaTeX would leave.
\usepackage{newunicodechar}
\newunicodechar{용}{[U+C6A9]}
\makeatletter
% Numbers as the HTML book gives them: figures, tables, listings and equations restart
% in every chapter, prefixed on a problem page ("6.27." -> Fig. 6.27.1, (6.27.1)).
% \chsixchapter{<prefix>} follows each chapter's heading (ch6_latex.BookStructure).
\gdef\chsix@prefix{}
\newcommand\chsixchapter[1]{\refstepcounter{chapter}\gdef\chsix@prefix{#1}%
  \setcounter{figure}{0}\setcounter{table}{0}\setcounter{equation}{0}}
\AtBeginDocument{%
  \def\thefigure{\chsix@prefix\arabic{figure}}%
  \def\thetable{\chsix@prefix\arabic{table}}%
  \def\theequation{\chsix@prefix\arabic{equation}}%
  \def\theliteralblock{\chsix@prefix\arabic{literalblock}}}
% Running heads: the chapter's title alone (the problem's title says "Problem 6.N").
\def\chaptermark#1{\markboth{#1}{}}
% Identifiers and code are never hyphenated ("xla-bel"), nor are these names.
\DeclareRobustCommand\chsixnohyphen{\hyphenchar\font=-1 }
\let\chsix@sphinxcode\sphinxcode
\renewcommand\sphinxcode[1]{\chsix@sphinxcode{\chsixnohyphen #1}}
\hyphenation{MATLAB Simulink SymPy SciPy NumPy Matplotlib Jupyter}
\makeatother
% Tables of the generated pages (tabulary): no column squeezed below its natural width
% or 48 pt, so short headers ("problem") and names ("xlabel") are not broken or clipped.
\setlength{\tymin}{48pt}
% A table's header is never hyphenated ("prob-lem"): a header line breaks only at its
% spaces (the columns of the generated pages are as wide as their headers' words).
\protected\def\sphinxstyletheadfamily{\sffamily\hyphenpenalty=10000 \exhyphenpenalty=10000 }
% The table of contents is "Contents" (Sphinx names it after the first toctree caption).
\addto\captionsenglish{\renewcommand{\contentsname}{Contents}}
"""

#: The code colours of the last pass only (part of :data:`PREAMBLE`).
PASSES = r"""
% make pdf: the passes of a clean build before the last only collect the labels, contents
% and index entries: they set the code without its syntax colours and weights (FreeMono's
% bold and italic are as wide: the same lines and pages), about a quarter of a pass. Of
% latexmk's three passes, the first (no .aux of a pass yet; latexmk writes a one-line
% .aux before it) and the second (the first with the index, so the first whose contents
% list the index: the third is run for that line) are these; the third, the PDF, has the
% colours. Each pass writes into its .aux what it read: \chsix@coloured (an .aux of a
% pass), \chsix@indexed (an index). A pass colours when its .aux says so for both (or
% there is no index); a build that is not clean colours every pass.
\makeatletter
\protected\def\chsix@plainPYG#1#2{{#2}}
\AtBeginDocument{%
  \IfFileExists{\jobname.ind}{\immediate\write\@mainaux{\gdef\string\chsix@indexed{}}}%
    {\gdef\chsix@indexed{}}%
  \ifdefined\chsix@coloured\ifdefined\chsix@indexed\else\let\PYG\chsix@plainPYG\fi
  \else\let\PYG\chsix@plainPYG\fi
  \immediate\write\@mainaux{\gdef\string\chsix@coloured{}}}
\makeatother
"""
PREAMBLE += PASSES


def number_prefix(docname: str) -> str:
    """The prefix of a page's figure numbers: ``"6.14."`` on a problem page, else ``""``."""
    m = _PROBLEM_DOC.search(docname)
    return f"{int(m[1])}.{int(m[2])}." if m else ""


def _raw(tex: str) -> nodes.raw:
    return nodes.raw("", tex, format="latex")


def _toctree_parts(env: Any, root: str) -> dict[str, str]:
    """The first page of each captioned toctree of the front page -> its caption."""
    parts = {}
    for toc in env.get_doctree(root).findall(addnodes.toctree):
        files = [str(f) for f in toc.get("includefiles", [])]
        if files and toc.get("caption"):
            parts[files[0]] = toc["caption"]
    return parts


def restructure(document: nodes.document, parts: dict[str, str]) -> list[str]:
    """Lift the front page's toctrees out of its last section; parts and numbering.

    ``document`` is the LaTeX builder's assembled document (the front page with every
    page inlined as ``start_of_file``); ``parts`` maps the first page of each part to
    the part's title. Returns the pages made chapters, in order.
    """
    top = next(iter(document.findall(nodes.section)), None)
    if top is None:
        return []
    wrappers = [n for n in top.findall(nodes.compound) if "toctree-wrapper" in n["classes"]
                and any(isinstance(c, addnodes.start_of_file) for c in n.children)]
    # only the front page's own toctrees (not those of an inlined page)
    wrappers = [w for w in wrappers
                if not any(isinstance(a, addnodes.start_of_file) for a in _ancestors(w))]
    chapters = []
    for wrapper in wrappers:
        wrapper.parent.remove(wrapper)
        top.append(wrapper)
        for sof in [c for c in wrapper.children if isinstance(c, addnodes.start_of_file)]:
            docname = sof["docname"]
            if docname in parts:
                wrapper.insert(wrapper.index(sof), _raw(f"\\part{{{parts[docname]}}}"))
            section = next((c for c in sof.children if isinstance(c, nodes.section)), None)
            if section is None:
                continue
            title = next((i for i, c in enumerate(section.children)
                          if isinstance(c, nodes.title)), -1)
            section.insert(title + 1, _raw(f"\\chsixchapter{{{number_prefix(docname)}}}"))
            chapters.append(docname)
    # nothing numbered by section (the HTML numbers none); the chapter sets the numbers
    document.insert(0, _raw("\\setcounter{secnumdepth}{-1}"))
    return chapters


def _ancestors(node: nodes.Node):
    node = node.parent
    while node is not None:
        yield node
        node = node.parent


class BookStructure(SphinxPostTransform):
    """The assembled LaTeX document made a book (see the module docstring)."""

    default_priority = 900
    builders = ("latex",)

    def run(self, **kwargs: Any) -> None:
        if not any(True for _ in self.document.findall(addnodes.start_of_file)):
            return   # a single page, not the assembled book
        root = self.config.root_doc
        restructure(self.document, _toctree_parts(self.env, root))


def is_latex_table(text: str) -> bool:
    """Whether a ``text/latex`` output is one of ch6's tables (not math)."""
    return text.lstrip().startswith(LATEX_TABLE_MARK)


class LatexTables(SphinxPostTransform):
    """ch6's ``text/latex`` tables as raw LaTeX rather than display math."""

    default_priority = 100   # after myst-nb has selected the output's MIME type (4)
    builders = ("latex",)

    def run(self, **kwargs: Any) -> None:
        for node in list(self.document.findall(nodes.math_block)):
            if "text_latex" in node.get("classes", []) and is_latex_table(node.astext()):
                node.replace_self(_raw(node.astext()))


def setup(app: Sphinx) -> None:
    """Register the transforms and the preamble (called by ``ch6_book.setup``)."""
    app.add_post_transform(LatexTables)
    app.add_post_transform(BookStructure)
    app.connect("config-inited", _set_preamble)


def _set_preamble(app: Sphinx, config: Any) -> None:
    elements = dict(config.latex_elements or {})
    elements["preamble"] = elements.get("preamble", "") + PREAMBLE
    config.latex_elements = elements
