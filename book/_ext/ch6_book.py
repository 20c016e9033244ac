"""The book's local Sphinx extension (enabled in ``_config.yml`` under ``local_extensions``).

It does nine things:

1. **Generated pages.** At the start of every build it writes the status page, the claims
   index and the Simulink and MATLAB index into ``book/generated/`` from the stored
   notebooks (module ``ch6_pages``). If a stored claim failed, or a problem notebook has
   no claims record, the build stops with that message.
2. **Per-problem numbering.** Sphinx numbers figures, tables and (with ``math_numfig``)
   display equations through the whole book. After it has done so, each problem page
   ``book/problems/p6_14_<slug>`` is renumbered from 1 with its problem's prefix:
   "Fig. 6.14.2", equation "(6.14.1)". Every other page numbers from 1 within itself.
   ``{numref}`` and ``{eq}`` references read the same numbers, so they follow.
3. **Diagrams open full size.** Every SVG picture of a page (the block diagrams of
   ``ch6.diagram``; plots are PNG) becomes a link to its own file, so a reader can
   open it at full size and zoom; the page shows it at most as wide as the text.
4. **No Thebe.** Nothing in the book runs code in the browser, so sphinx-thebe's script
   (which declares ``THEBE_JS_URL`` and would load Thebe from the network) is taken out.
5. **Version.** The project's version (``pyproject.toml``) is the MyST substitution
   ``{{ ch6_version }}``, which the front page shows; the status page shows it too.
6. **Topics.** The topics page is generated from the topics each problem notebook
   declares, and each problem page gets general-index entries for its topics (module
   ``ch6_topics``).
7. **Downloads.** The "Get the code" page is generated with the others, and at the end
   of an HTML build the files it links (the ``ch6`` wheel, the notebooks' zip, the
   constraints) are written into the site (module ``ch6_downloads``).
8. **Xcos models.** Every diagram of the stored problem notebooks is written as an Xcos
   model (``ch6.diagram.xcos``, read by ``ch6.diagram.stored``, the source the Scilab
   test reads too) into ``_downloads/xcos/`` of the HTML output, and each problem page's
   Block diagram section offers its models for download, below the heading.
9. **The PDF.** For the LaTeX builder (module ``ch6_latex``): the book as parts and
   chapters (each problem a chapter) numbered as the HTML numbers them, and the ``ch6``
   tables' ``text/latex`` passed to LaTeX as tables.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any

from docutils import nodes
from sphinx import addnodes
from sphinx.application import Sphinx
from sphinx.environment import BuildEnvironment
from sphinx.errors import ExtensionError
from sphinx.util import logging

sys.path.insert(0, str(Path(__file__).resolve().parent))
import ch6_downloads  # noqa: E402
import ch6_latex  # noqa: E402
import ch6_topics  # noqa: E402
import ch6_pages  # noqa: E402

logger = logging.getLogger(__name__)

_PROBLEM_DOC = re.compile(r"(?:^|/)p(\d+)_(\d+)_[^/]*$")


def number_prefix(docname: str) -> tuple[int, ...]:
    """The number prefix of a page: ``(6, 14)`` for ``book/problems/p6_14_...``, else ``()``."""
    m = _PROBLEM_DOC.search(docname)
    return (int(m[1]), int(m[2])) if m else ()


def renumber(toc_fignumbers: dict[str, dict[str, dict[str, tuple[int, ...]]]]) -> list[str]:
    """Renumber every page's figures, tables, listings and equations from 1, in place.

    Within each page and each kind (``figure``, ``table``, ``code-block``,
    ``displaymath``) the order Sphinx gave is kept. Returns the pages whose numbers
    changed.
    """
    changed = []
    for docname, kinds in toc_fignumbers.items():
        prefix = number_prefix(docname)
        before = {k: dict(v) for k, v in kinds.items()}
        for kind, numbers in kinds.items():
            ordered = sorted(numbers, key=lambda ident: numbers[ident])
            for k, ident in enumerate(ordered, start=1):
                numbers[ident] = (*prefix, k)
        if kinds != before:
            changed.append(docname)
    return changed


def _renumber_env(app: Sphinx, env: BuildEnvironment) -> list[str]:
    return renumber(env.toc_fignumbers)


def _generate_pages(app: Sphinx, config: Any) -> None:
    try:
        changed = ch6_pages.write_pages(Path(app.srcdir))
    except ch6_pages.GenerationError as exc:
        raise ExtensionError(f"ch6_book: {exc}") from exc
    root = Path(app.srcdir)
    page = ch6_downloads.write_page(root / ch6_pages.GENERATED,
                                    ch6_pages.project_version(root))
    try:
        topics = ch6_topics.write_page(root / ch6_pages.GENERATED,
                                       ch6_pages.toc_problems(root))
    except ch6_topics.TopicError as exc:
        raise ExtensionError(f"ch6_book: {exc}") from exc
    for path in changed + [p for p in (page, topics) if p]:
        logger.info("[ch6_book] generated %s", Path(path).relative_to(app.srcdir))


_SVG_IMG = re.compile(r'<img\b[^>]*\bsrc="([^"]+\.svg)"[^>]*>')
_OPEN_LINK = re.compile(r"<a\b[^>]*>\s*$")


def link_svg_images(body: str) -> str:
    """Each ``<img>`` of an SVG not already in a link, wrapped in a link to the SVG."""
    def wrap(m: re.Match) -> str:
        if _OPEN_LINK.search(body[max(0, m.start() - 300):m.start()]):
            return m.group(0)
        return (f'<a class="reference internal image-reference ch6-diagram" '
                f'href="{m.group(1)}" title="Open the diagram full size">{m.group(0)}</a>')
    return _SVG_IMG.sub(wrap, body)


def _link_diagrams(app: Sphinx, pagename: str, templatename: str, context: dict,
                   doctree: Any) -> None:
    if "body" in context:
        context["body"] = link_svg_images(context["body"])


def _index_topics(app: Sphinx, doctree: nodes.document) -> None:
    """General-index entries for the topics of a problem page, at its top."""
    docname = app.env.docname
    path = Path(app.srcdir) / f"{docname}.ipynb"
    if not number_prefix(docname) or not path.exists():
        return
    section = next(iter(doctree.findall(nodes.section)), None)
    if section is None:
        return
    entries = [("single", e, "ch6-topics", "", None) for e in ch6_topics.index_entries(path)]
    section.insert(1, addnodes.index(entries=entries))
    section.insert(1, nodes.target("", "", ids=["ch6-topics"]))


def _write_downloads(app: Sphinx, exception: Exception | None) -> None:
    if exception is not None or app.builder.format != "html":
        return
    try:
        files = ch6_downloads.build(Path(app.outdir) / ch6_downloads.DOWNLOADS,
                                    ch6_pages.project_version(Path(app.srcdir)),
                                    Path(app.srcdir))
    except ch6_downloads.DownloadError as exc:
        raise ExtensionError(f"ch6_book: {exc}") from exc
    logger.info("[ch6_book] downloads: %s", ", ".join(f.name for f in files.values()))


XCOS_DIR = "_downloads/xcos"
_BLOCK_DIAGRAM = re.compile(r'(<section id="block-diagram[^"]*">\s*<h2>.*?</h2>)', re.S)


def _write_xcos(app: Sphinx) -> None:
    """Every stored diagram as a .zcos under _downloads/xcos (page -> file names)."""
    import ch6_stored as stored
    from ch6.diagram import xcos

    app.ch6_xcos = {}
    if app.builder.format != "html":
        return
    out = Path(app.outdir) / XCOS_DIR
    out.mkdir(parents=True, exist_ok=True)
    for s in stored.read_all(Path(app.srcdir) / "book" / "problems"):
        try:
            data = xcos.zcos_bytes(s.diagram, s.t_end, s.h,
                                   xcos.scope_ranges(s.diagram, s.t_end, s.h))
        except xcos.XcosError as exc:
            raise ExtensionError(f"ch6_book: {s.notebook}: {exc}") from exc
        (out / f"{s.name}.zcos").write_bytes(data)
        app.ch6_xcos.setdefault(s.notebook, []).append((s.name, s.diagram.title))


def xcos_paragraph(files: list[tuple[str, str]], href: Any) -> str:
    """The download paragraph of a problem page's Block diagram section."""
    links = ", ".join(f'<a class="reference download" href="{href(name)}" download>'
                      f'<code>{name}.zcos</code></a> ({_html_escape(title)})'
                      for name, title in files)
    return (f'<p class="ch6-xcos">Xcos model{"s" if len(files) > 1 else ""} of this '
            f'page, to open, run and change in Scilab\'s Xcos (final time and fixed step '
            f'as on this page; each Scope input also goes to a To Workspace block named '
            f'after its signal): {links}.</p>')


def _html_escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _link_xcos(app: Sphinx, pagename: str, templatename: str, context: dict,
               doctree: Any) -> None:
    files = getattr(app, "ch6_xcos", {}).get(Path(pagename).name)
    if not files or "body" not in context:
        return
    para = xcos_paragraph(files, lambda n: context["pathto"](f"{XCOS_DIR}/{n}.zcos", 1))
    context["body"] = _BLOCK_DIAGRAM.sub(lambda m: m.group(1) + para, context["body"],
                                         count=1)


def _set_version(app: Sphinx, config: Any) -> None:
    subs = dict(getattr(config, "myst_substitutions", None) or {})
    subs["ch6_version"] = ch6_pages.project_version(Path(app.srcdir))
    config.myst_substitutions = subs


def _drop_thebe(app: Sphinx) -> None:
    """Disconnect sphinx-thebe (loaded by jupyter-book whether used or not)."""
    for listeners in list(app.events.listeners.values()):
        for listener in list(listeners):
            if getattr(listener.handler, "__module__", "").startswith("sphinx_thebe"):
                app.disconnect(listener.id)
    app.registry.css_files[:] = [(f, a) for f, a in app.registry.css_files
                                 if "thebe" not in str(f)]
    app.registry.js_files[:] = [(f, a) for f, a in app.registry.js_files
                                if "thebe" not in str(f) and "THEBE" not in str(a.get("body", ""))]


def setup(app: Sphinx) -> dict[str, Any]:
    # Before sphinx_external_toc reads _toc.yml (priority 900), so the pages exist.
    app.connect("config-inited", _generate_pages, priority=100)
    app.connect("config-inited", _set_version, priority=100)
    app.connect("build-finished", _write_downloads)
    app.connect("doctree-read", _index_topics)
    # After the TocTreeCollector (priority 500) has assigned the book-wide numbers.
    app.connect("env-get-updated", _renumber_env, priority=900)
    app.connect("html-page-context", _link_diagrams)
    app.connect("builder-inited", _write_xcos)
    app.connect("html-page-context", _link_xcos)
    ch6_latex.setup(app)
    _drop_thebe(app)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
