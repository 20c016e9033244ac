"""The book's local Sphinx extension (enabled in ``_config.yml`` under ``local_extensions``).

It does ten things:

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
   test reads too) into ``_downloads/xcos/`` of the HTML output (a subsystem shown on
   its own with its inputs as sources, so that every file runs: ``xcos_files``), with
   ``ch6_scopes.sce``, the script that labels their Scope windows, and each problem
   page's Block diagram section offers its models and that script for download, below
   the heading, with how to run them and read their results (``xcos_paragraph``).
   The export runs in a forked worker process, started when the builder is ready and
   collected at the first page written, so that it takes the second core while Sphinx
   reads the pages; its error still stops the build, naming the page.
9. **MATLAB listings.** Every fenced ``matlab`` block of a problem page is shipped as an
   M-file: the committed file of ``book/matlab/`` (the one ``tests/test_octave.py`` runs
   in GNU Octave) is copied into ``_downloads/matlab/`` of the HTML output, and the
   page's Block diagram section links it, after the Xcos paragraph. A listing that
   differs from its file, or a file no page shows, stops the build.
10. **The PDF.** For the LaTeX builder (module ``ch6_latex``): the book as parts and
   chapters (each problem a chapter) numbered as the HTML numbers them, and the ``ch6``
   tables' ``text/latex`` passed to LaTeX as tables.
"""

from __future__ import annotations

import re
import shutil
import sys
from dataclasses import dataclass, field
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
    try:  # the theme's repository button only where _config.yml names the repository
        ch6_downloads.configure_repository(config, root)
    except ch6_downloads.DownloadError as exc:
        raise ExtensionError(f"ch6_book: {exc}") from exc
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


@dataclass
class XcosFile:
    """One shipped .zcos: its name, title, what it is if a subsystem shown on its own
    (else ""), its To Workspace variables, final time and step."""

    name: str
    title: str
    note: str = ""
    variables: tuple[str, ...] = ()
    t_end: float = 0.0
    h: float = 0.0
    data: bytes = field(default=b"", repr=False)


def xcos_files(problems: Path, pages: Any = None) -> dict[str, list[XcosFile]]:
    """Every stored diagram (of the notebooks ``pages``, default all) as the book
    ships it (page -> files, with their .zcos bytes in ``.data``): a subsystem shown
    on its own with its inputs as sources (``xcos.runnable``), so that every file
    runs in Xcos."""
    import ch6_stored as stored
    from ch6.diagram import DiagramError, xcos

    every = [s for s in stored.read_all(problems) if pages is None or s.notebook in pages]
    out: dict[str, list[XcosFile]] = {}
    for s in every:
        models = []
        for f in every:
            if f.notebook == s.notebook and f is not s:
                try:
                    f.diagram.compile()
                    models.append(f.diagram)
                except DiagramError:
                    pass
        try:
            d, note = xcos.runnable(s.diagram, models)
            data, taps = xcos.zcos_and_taps(d, s.t_end, s.h,
                                            xcos.scope_ranges(d, s.t_end, s.h))
            variables = tuple(v for v, _, _ in taps)
        except xcos.XcosError as exc:
            raise ExtensionError(f"ch6_book: {s.notebook}: {exc}") from exc
        out.setdefault(s.notebook, []).append(
            XcosFile(s.name, s.diagram.title, note, variables, s.t_end, s.h, data))
    return out


def _write_xcos(app: Sphinx) -> None:
    """Start the Xcos export (:func:`xcos_files`) of every stored diagram in a forked
    worker process, so that it runs on another core while Sphinx reads the pages
    (one core); :func:`_collect_xcos` waits for it where its files are first needed (the
    first page written, or the end of the build)."""
    app.ch6_xcos = {}
    app.ch6_xcos_job = None
    if app.builder.format != "html":
        return
    import multiprocessing
    problems = Path(app.srcdir) / "book" / "problems"
    if "fork" not in multiprocessing.get_all_start_methods():    # pragma: no cover
        app.ch6_xcos_job = _XcosJob(None, None, problems)
        return
    ctx = multiprocessing.get_context("fork")
    here, there = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_xcos_worker, args=(problems, there), daemon=True,
                       name="ch6 xcos export")
    proc.start()
    there.close()
    app.ch6_xcos_job = _XcosJob(proc, here, problems)


@dataclass
class _XcosJob:
    proc: Any              # the worker process (None: export here, when collected)
    conn: Any              # the end of the pipe the worker's result comes through
    problems: Path


def _xcos_worker(problems: Path, conn: Any) -> None:
    """In the worker: ``("ok", files)`` or ``("error", message)`` through ``conn``."""
    try:
        result: tuple = ("ok", xcos_files(problems))
    except ExtensionError as exc:
        result = ("error", str(exc))
    except BaseException as exc:           # anything else: said as loudly, with its trace
        import traceback
        result = ("error", f"ch6_book: the Xcos export failed: {exc!r}\n"
                           f"{traceback.format_exc()}")
    conn.send(result)
    conn.close()


def _collect_xcos(app: Sphinx) -> None:
    """The worker's files (its error raised here, as an ExtensionError naming the
    page) written under _downloads/xcos, with ``ch6_scopes.sce``; once per build."""
    job = getattr(app, "ch6_xcos_job", None)
    if job is None:
        return
    app.ch6_xcos_job = None
    if job.proc is None:                                          # pragma: no cover
        files = xcos_files(job.problems)
    else:
        try:
            kind, value = job.conn.recv()
        except EOFError:
            job.proc.join()
            raise ExtensionError(f"ch6_book: the Xcos export worker died without a "
                                 f"result (exit code {job.proc.exitcode})") from None
        finally:
            job.conn.close()
        job.proc.join()
        if kind == "error":
            raise ExtensionError(value)
        files = value
    app.ch6_xcos = files
    out = Path(app.outdir) / XCOS_DIR
    out.mkdir(parents=True, exist_ok=True)
    for page in files.values():
        for f in page:
            (out / f"{f.name}.zcos").write_bytes(f.data)
    from ch6.diagram import xcos
    (out / xcos.SCOPES_SCRIPT_NAME).write_text(xcos.SCOPES_SCRIPT, encoding="utf-8")


def _collect_xcos_at_end(app: Sphinx, exception: Exception | None) -> None:
    if exception is None:
        _collect_xcos(app)
    else:                                   # the build failed anyway: stop the worker
        job = getattr(app, "ch6_xcos_job", None)
        if job is not None and job.proc is not None:
            job.proc.terminate()
            job.proc.join()
            app.ch6_xcos_job = None


#: The Scilab release the shipped models are tested with (tests/diagram/test_xcos.py).
SCILAB_TESTED = "6.1.1"


def _g(v: float) -> str:
    return f"{v:.6g}"


def xcos_paragraph(files: list, href: Any) -> str:
    """The download paragraph of a problem page's Block diagram section, with how to
    run the models and read their results (``href(file)``: the link of a file of
    ``_downloads/xcos``)."""
    from ch6.diagram import xcos
    files = [f if isinstance(f, XcosFile) else XcosFile(*f) for f in files]
    script = xcos.SCOPES_SCRIPT_NAME
    links = ", ".join(f'<a class="reference download" href="{href(f.name + ".zcos")}" '
                      f'download>'
                      f'<code>{f.name}.zcos</code></a> ({_html_escape(f.title)})'
                      for f in files)
    first = files[0].name
    items = [
        f"Tested with Scilab {SCILAB_TESTED}. Open a model with File › Open in Xcos, "
        f"or type <code>xcos(\"{first}.zcos\")</code> in the Scilab console, and press "
        f"▷ Start. Final time and step are the page's, under Xcos's fixed-step "
        f"Runge-Kutta 4(5) solver (the classical RK4, Simulink's ode4).",
        "Xcos's Scope windows label their axes only \"t\" and \"y\". "
        f"Download <a class=\"reference download\" href=\"{href(script)}\" "
        f"download><code>{script}</code></a> next to the models and type "
        f"<code>exec(\"{script}\", -1)</code> once per Scilab session, before "
        f"▷ Start: after every run it labels each Scope window's time axis, each "
        f"plot's y axis with its signals and their units, and adds a legend, one "
        f"entry per signal.",
        "Each Scope input also goes to a To Workspace block; a run leaves one variable "
        "per signal in the Scilab workspace, a struct with the sample times in "
        "<code>.time</code> and the values in <code>.values</code> (one row per "
        "sample): e.g. <code>plot(x.time, x.values)</code>, or "
        "<code>x.values($)</code> for the last sample. A variable is named after its "
        "signal's label in the diagram, spelled in ASCII (a dot accent becomes "
        "<code>_dot</code>, a one-character subscript follows its letter, an operator "
        "becomes a word: ż₁ − ż₂ is <code>z1_dot_minus_z2_dot</code>), else after "
        "the block the signal comes from. The Scope windows are titled with the same "
        "names, top plot first.",
    ]
    made = "; ".join(f"<code>{f.name}.zcos</code>: " + ", ".join(
        f"<code>{v}</code>" for v in f.variables) for f in files if f.variables)
    if made:
        items.append(f"The variables a run creates: {made}.")
    for t_end, h in dict.fromkeys((f.t_end, f.h) for f in files):
        which = ("" if len({(f.t_end, f.h) for f in files}) == 1 else " of " + ", ".join(
            f"<code>{f.name}.zcos</code>" for f in files if (f.t_end, f.h) == (t_end, h)))
        items.append(f"The samples{which} are at t = 0, h, 2h, … before the final time: "
                     f"the last one is at t_end − h = {_g(t_end)} − {_g(h)} = "
                     f"{_g(t_end - h)} s, one step before a value the page gives at "
                     f"t_end.")
    alone = [f for f in files if f.note]
    if alone:
        full = next((f.name for f in files if not f.note), files[0].name)
        names = ", ".join(f"<code>{f.name}.zcos</code>" for f in alone)
        one = len(alone) == 1
        items.append(f"{names} {'is a subsystem' if one else 'are subsystems'} of "
                     f"<code>{full}.zcos</code> shown on {'its' if one else 'their'} "
                     f"own: {'its' if one else 'their'} inputs are constants at the "
                     f"values the full model feeds {'it' if one else 'them'} at t = 0, "
                     f"so that {'it runs' if one else 'each runs'} alone.")
    items.append("Blank plot windows on Linux with Mesa graphics: start Scilab as "
                 "<code>MESA_GL_VERSION_OVERRIDE=3.0 scilab</code>.")
    lis = "".join(f"<li>{i}</li>" for i in items)
    return (f'<div class="ch6-xcos"><p>Xcos model{"s" if len(files) > 1 else ""} of '
            f'this page, to open, run and change in Scilab\'s Xcos: {links}.</p>'
            f'<ul>{lis}</ul></div>')


def _html_escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _link_xcos(app: Sphinx, pagename: str, templatename: str, context: dict,
               doctree: Any) -> None:
    _collect_xcos(app)
    _insert_paragraph(app, "ch6_xcos", pagename, context, _BLOCK_DIAGRAM,
                      lambda files, href: xcos_paragraph(
                          files, lambda n: href(f"{XCOS_DIR}/{n}")))


def _insert_paragraph(app: Sphinx, attr: str, pagename: str, context: dict,
                      where: re.Pattern, paragraph: Any) -> None:
    """Put ``paragraph(files, href)`` after the first match of ``where`` in the page's
    body, for the download files ``getattr(app, attr)`` holds for this page."""
    files = getattr(app, attr, {}).get(Path(pagename).name)
    if not files or "body" not in context:
        return
    para = paragraph(files, lambda path: context["pathto"](path, 1))
    context["body"] = where.sub(lambda m: m.group(1) + para, context["body"], count=1)


MATLAB_DIR = "_downloads/matlab"
MATLAB_SOURCES = Path("book") / "matlab"
_MFILE_NAME = re.compile(r"%\s*([A-Za-z]\w*\.m)\b")
#: The Block diagram heading and, if there is one, the Xcos paragraph (or block) after it.
_XCOS_AFTER_HEADING = re.compile(r'(<section id="block-diagram[^"]*">\s*<h2>.*?</h2>'
                                 r'(?:\s*<(p|div) class="ch6-xcos"[^>]*>.*?</\2>)?)', re.S)


def matlab_listings(problems: Path) -> list[tuple[str, str, str, str]]:
    """(notebook stem, cell id, file name, code) of every fenced ``matlab`` block of the
    Markdown cells of the problem notebooks in ``problems``, in page order.

    A listing whose first line is a comment starting with a file name
    (``% Prob6.m  --  ...``) is that file; any other is named after its page:
    ``p6_04.m``, or ``p6_04_1.m``, ``p6_04_2.m``, ... when a page has several unnamed ones.
    """
    from ch6_notebooks import load, source

    out = []
    for path in sorted(Path(problems).glob("p6_*.ipynb")):
        found = []
        for cell in load(path).get("cells", []):
            if cell.get("cell_type") == "markdown":
                found += [(cell.get("id", ""), code)
                          for code in ch6_pages._matlab_blocks(source(cell))]
        unnamed = [code for _, code in found if not _MFILE_NAME.match(code)]
        k = 0
        for cell_id, code in found:
            m = _MFILE_NAME.match(code)
            if m:
                name = m[1]
            else:
                k += 1
                name = f"{path.stem[:5]}{f'_{k}' if len(unnamed) > 1 else ''}.m"
            out.append((path.stem, cell_id, name, code))
    return out


def check_matlab_files(root: Path) -> list[tuple[str, str, Path]]:
    """(notebook stem, file name, committed file) of every listing, after checking that
    each listing is, character for character, its file in ``book/matlab`` and that every
    file there is some page's listing. Raises ExtensionError saying which differs."""
    listings = matlab_listings(root / "book" / "problems")
    files = {}
    for stem, cell_id, name, code in listings:
        f = root / MATLAB_SOURCES / name
        if name in files:
            raise ExtensionError(f"ch6_book: {stem} (cell {cell_id}): a second MATLAB "
                                 f"listing named {name}; name it by its first line "
                                 f"('% other_name.m  --  ...')")
        files[name] = f
        if not f.is_file():
            raise ExtensionError(f"ch6_book: {stem} (cell {cell_id}) shows a MATLAB "
                                 f"listing with no file {MATLAB_SOURCES / name}: save the "
                                 f"listing there (tests/test_octave.py runs it)")
        if f.read_text(encoding="utf-8") != code:
            raise ExtensionError(f"ch6_book: {stem} (cell {cell_id}): the MATLAB listing "
                                 f"differs from {MATLAB_SOURCES / name}; the page and the "
                                 f"file must be the same text: change both")
    extra = sorted(p.name for p in (root / MATLAB_SOURCES).glob("*.m")
                   if p.name not in files)
    if extra:
        raise ExtensionError(f"ch6_book: {MATLAB_SOURCES}/{', '.join(extra)}: no page "
                             f"shows this M-file as a fenced matlab block")
    return [(stem, name, files[name]) for stem, _, name, _ in listings]


def _write_matlab(app: Sphinx) -> None:
    """Every page's MATLAB listing as its M-file under _downloads/matlab (checked
    against the pages by every builder, written by the HTML one)."""
    app.ch6_matlab = {}
    shipped = check_matlab_files(Path(app.srcdir))
    if app.builder.format != "html":
        return
    out = Path(app.outdir) / MATLAB_DIR
    out.mkdir(parents=True, exist_ok=True)
    for stem, name, f in shipped:
        shutil.copyfile(f, out / name)
        app.ch6_matlab.setdefault(stem, []).append((name, f.read_text(encoding="utf-8")))


def matlab_paragraph(files: list[tuple[str, str]], href: Any) -> str:
    """The M-file paragraph of a problem page's Block diagram section."""
    def note(code: str) -> str:
        if re.search(r"(?<![\w.])sim\s*\(", re.sub(r"%.*", "", code)):   # not comments
            return (" (it runs the Simulink model; GNU Octave has no Simulink, and the "
                    "test gives it a stand-in for <code>sim</code>)")
        return ""
    links = ", ".join(f'<a class="reference download" href="{href(name)}" download>'
                      f'<code>{name}</code></a>{note(code)}' for name, code in files)
    one = len(files) == 1
    return (f'<p class="ch6-matlab">The MATLAB listing{"" if one else "s"} of this page '
            f'as {"an M-file" if one else "M-files"}, for MATLAB or GNU Octave with its '
            f'control package (<code>pkg load control</code>); the book\'s tests run '
            f'{"it" if one else "each"} in Octave and compare the results with this '
            f'page\'s Python runs: {links}.</p>')


def _link_matlab(app: Sphinx, pagename: str, templatename: str, context: dict,
                 doctree: Any) -> None:
    _insert_paragraph(app, "ch6_matlab", pagename, context, _XCOS_AFTER_HEADING,
                      lambda files, href: matlab_paragraph(
                          files, lambda n: href(f"{MATLAB_DIR}/{n}")))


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
    app.connect("build-finished", _collect_xcos_at_end)
    app.connect("builder-inited", _write_matlab)
    # after _link_xcos, so the M-files follow the Xcos paragraph
    app.connect("html-page-context", _link_matlab, priority=600)
    ch6_latex.setup(app)
    _drop_thebe(app)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
