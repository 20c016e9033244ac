"""Check the built book in headless Chromium, page by page, as a reader's browser shows it.

Usage: python tools/check_site.py [--html _build/html] [--screenshots _build/screenshots]
                                  [--require] [--timings]

Every HTML page of the built book is served from a local server on 127.0.0.1 and opened
in headless Chromium (Debian's ``chromium`` package, driven by Playwright, which uses the
system browser and downloads nothing). With all folded cells opened, each page is
checked for:

* math: every ``.math`` element typeset by MathJax, no MathJax error, no raw TeX left in
  the text (``\\(``, ``\\[``, ``$...$``, ``\\frac`` ... outside code);
* images: every ``<img>`` loaded (complete, with a non-zero natural width) and has an
  alt text in words (not empty, not a file name);
* console: no console error and no uncaught exception;
* requests: none leaves the book's own files (any other host is blocked and reported),
  and none fails or answers with an HTTP error;
* links: every internal link points to a built file, and its ``#anchor`` exists there;
* nothing cut off: no code block, output or table is wider than its box (scrollWidth >
  clientWidth), at a 1440 x 900 window (the theme's widest content: 89 columns of code);
* equations that fit: no display equation (MathJax's output, in the text or in a cell's
  output) is wider than its column, less its equation number, at a 1280-px window (the
  column a reader of a laptop screen has: 672 px); see :func:`equations_too_wide`;
* contrast, in the light and in the dark theme: every visible piece of text of the page's
  content (math included) has a contrast ratio of at least 4.5:1 with the background it
  is drawn on (3:1 for large text), WCAG 2 AA, computed from the page's computed styles
  (the colours, their opacity, and the backgrounds of the element and its ancestors).

The pages are checked side by side in ``JOBS`` browsers (one per core, at most 2;
``CH6_SITE_JOBS=1`` checks them one after another), the links between them once all are
done. ``--timings`` prints where the time went (per phase: page load, waiting for MathJax,
each probe, the contrast in both themes, screenshots; and the slowest pages). A few
screenshots go to ``_build/screenshots/``. Exit status 1 if any check fails, with
the failures listed per page. Without Chromium (or Playwright) the check is skipped with
a loud message and exit status 0, unless ``--require`` is given or ``CI`` is set.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import os
import queue
import re
import shutil
import socket
import sys
import threading
import time
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import unquote, urldefrag, urlsplit

ROOT = Path(__file__).resolve().parents[1]
VIEWPORT = {"width": 1440, "height": 900}  # the theme's full content width: 89 columns of code
SCREENSHOTS = ("book/intro.html", "book/problems/p6_03_mass_damper_pulse.html",
               "book/problems/p6_27_hydraulic_damper_compressible.html", "book/solvers.html",
               "book/generated/claims.html", "book/generated/blocks.html",
               "book/generated/status.html", "book/reference.html")
DARK_SCREENSHOTS = ("book/problems/p6_03_mass_damper_pulse.html", "book/generated/claims.html")
#: The theme's two colour modes; the contrast of every page is checked in both.
MODES = ("light", "dark")
CHROMIUM_CANDIDATES = ("/usr/lib/chromium/chromium", "/usr/bin/chromium", "chromium",
                       "chromium-browser")
MAX_LISTED = 8  # failures listed per page and check
_ALT_IN_WORDS = re.compile(r"[A-Za-z]{3,}(\W+[A-Za-z]{2,}){2,}")  # a few words at least
_ALT_IS_PATH = re.compile(r"\.(png|svg|jpe?g|gif)\b|^\S*/\S*$|^[0-9a-f]{16,}", re.I)

# Runs in the page after MathJax is done; returns what the checks need.
PAGE_PROBE = r"""
() => {
  const out = {};
  const visible = (e) => !!(e.offsetWidth || e.offsetHeight || e.getClientRects().length);
  out.ids = [...document.querySelectorAll('[id]')].map(e => e.id)
    .concat([...document.querySelectorAll('a[name]')].map(e => e.getAttribute('name')));
  out.links = [...document.querySelectorAll('a[href]')].map(a => a.href);
  out.images = [...document.querySelectorAll('img')].map(i => ({
    src: i.currentSrc || i.src, ok: i.complete && i.naturalWidth > 0, alt: i.alt}));
  const maths = [...document.querySelectorAll('.math')];
  out.math = maths.length;
  out.untypeset = maths.filter(m => !m.querySelector('mjx-container'))
    .map(m => m.textContent.trim().slice(0, 80));
  out.mathErrors = [...document.querySelectorAll('mjx-merror, [data-mjx-error]')]
    .map(e => (e.getAttribute('data-mjx-error') || e.textContent).slice(0, 80));
  // Raw TeX: text outside code, scripts and typeset math.
  const main = document.querySelector('main') || document.body;
  const walker = document.createTreeWalker(main, NodeFilter.SHOW_TEXT, {
    acceptNode: (n) => n.parentElement.closest(
      'pre, code, script, style, mjx-container, .MathJax, textarea, .highlight, kbd, samp')
      ? NodeFilter.FILTER_REJECT : NodeFilter.FILTER_ACCEPT});
  const raw = [];
  const tex = /\\\(|\\\[|\\(frac|dot|ddot|omega|theta|mathrm|left|right|tfrac|sqrt|cdot|alpha|lambda|tau|text)\b|\$[^$\s][^$]*\$|\$\$/;
  while (walker.nextNode()) {
    const t = walker.currentNode.textContent;
    if (tex.test(t)) raw.push(t.trim().slice(0, 100));
  }
  out.rawTex = raw;
  // Code and output boxes whose content is wider than the box.
  const boxes = [...document.querySelectorAll(
    'div.highlight pre, .cell_output pre, .output pre, pre.literal-block, ' +
    'div.output_area pre, .cell_output .output')];
  out.boxes = boxes.filter(visible).length;
  out.cut = boxes.filter(b => visible(b) && b.scrollWidth > b.clientWidth + 1).map(b => {
    const lines = b.textContent.split('\n');
    const longest = lines.reduce((a, l) => l.length > a.length ? l : a, '');
    return {width: b.clientWidth, content: b.scrollWidth, chars: longest.length,
            line: longest.trim().slice(0, 90)};
  });
  // Tables wider than the page (the theme makes them scroll sideways).
  const tables = [...document.querySelectorAll(
    '.pst-scrollable-table-container, .cell_output .output')];
  out.wideTables = tables.filter(t => visible(t) && t.querySelector('table')
      && t.scrollWidth > t.clientWidth + 1)
    .map(t => `box ${t.clientWidth} px < ${t.scrollWidth} px: ` +
         t.querySelector('table').textContent.trim().replace(/\s+/g, ' ').slice(0, 70));
  return out;
}
"""  # noqa: E501 (the regular expression `tex` above cannot be wrapped)


# Switches the theme (the pydata theme reads data-theme / data-mode on <html>) and ends the
# colour transitions the switch started (so what is measured or shot is the theme's own
# colours, not a colour half way between the two themes).
SWITCH_THEME = r"""
  const switchTheme = (mode) => {
    document.documentElement.dataset.theme = mode;
    document.documentElement.dataset.mode = mode;
    getComputedStyle(document.documentElement).color;           // style the new theme now
    for (const a of document.getAnimations()) {
      if (a instanceof CSSTransition) a.finish();
    }
    return document.documentElement.dataset.theme;
  };
"""
SET_THEME = "async (mode) => {" + SWITCH_THEME + r"""
  const theme = switchTheme(mode);
  await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  return theme;
}
"""

# WCAG 2 contrast of every visible text of the content against its background, in each of
# the given theme modes in turn (the page left in the last one).
CONTRAST_PROBE = "(modes) => {" + SWITCH_THEME + r"""
  const parse = (c) => {
    const m = c.match(/rgba?\(([^)]+)\)/);
    if (!m) return null;
    const v = m[1].split(/[ ,\/]+/).filter(Boolean).map(Number);
    return [v[0], v[1], v[2], v.length > 3 ? v[3] : 1];
  };
  const over = (top, under) => {            // top (with alpha) composited on opaque under
    const a = top[3];
    return [0, 1, 2].map(i => top[i] * a + under[i] * (1 - a)).concat([1]);
  };
  const lum = (c) => {
    const f = (x) => { x /= 255; return x <= 0.03928 ? x / 12.92 : ((x + 0.055) / 1.055) ** 2.4; };
    return 0.2126 * f(c[0]) + 0.7152 * f(c[1]) + 0.0722 * f(c[2]);
  };
  const CANVAS = [255, 255, 255, 1];
  const root = document.querySelector('main') || document.body;
  // The elements whose text is checked: the parents of the content's texts, and the typeset
  // math; found once (the theme changes styles, not the document).
  const candidates = new Set();
  const walker = document.createTreeWalker(root, NodeFilter.SHOW_TEXT);
  while (walker.nextNode()) {
    const n = walker.currentNode;
    if (n.textContent.trim() && n.parentElement) candidates.add(n.parentElement);
  }
  root.querySelectorAll('mjx-container').forEach(e => candidates.add(e));
  const elements = [...candidates].filter(el =>
    !el.closest('svg, script, style, noscript, [hidden], .visually-hidden, .sr-only')
    && (el.tagName === 'MJX-CONTAINER' || !el.closest('mjx-container')));
  const result = {};
  for (const mode of modes) {
    switchTheme(mode);
    // The background an element's text is drawn on: its own background colour composited
    // on its parent's (the canvas under the root), each element's computed once.
    const backgrounds = new Map();
    const background = (el, s) => {
      if (!el) return CANVAS;
      let c = backgrounds.get(el);
      if (c) return c;
      const bg = parse((s || getComputedStyle(el)).backgroundColor);
      if (bg && bg[3] >= 1) c = over(bg, CANVAS);
      else if (bg && bg[3] > 0) c = over(bg, background(el.parentElement));
      else c = background(el.parentElement);
      backgrounds.set(el, c);
      return c;
    };
    const seen = new Map();
    let checked = 0;
    for (const el of elements) {
      const s = getComputedStyle(el);
      if (s.visibility !== 'visible' || s.display === 'none'
          || parseFloat(s.opacity) === 0) continue;
      const r = el.getBoundingClientRect();
      if (r.width === 0 || r.height === 0) continue;
      const fg0 = parse(s.color);
      if (!fg0) continue;
      const bg = background(el, s);
      const fg = over(fg0, bg);
      const l1 = lum(fg), l2 = lum(bg);
      const ratio = (Math.max(l1, l2) + 0.05) / (Math.min(l1, l2) + 0.05);
      const size = parseFloat(s.fontSize), bold = parseInt(s.fontWeight) >= 700;
      const need = (size >= 24 || (bold && size >= 18.66)) ? 3 : 4.5;
      checked++;
      if (ratio + 1e-9 < need) {
        const cls = (el.className && typeof el.className === 'string')
          ? '.' + el.className.trim().split(/\s+/).slice(0, 2).join('.') : '';
        const rgb = bg.slice(0, 3).map(Math.round).join(', ');
        const key = `${el.tagName.toLowerCase()}${cls} ${s.color} on rgb(${rgb})`;
        if (!seen.has(key)) seen.set(key, `${key}: ${ratio.toFixed(2)}:1 < ${need}:1, e.g. ` +
          JSON.stringify((el.textContent || '').trim().slice(0, 40)));
      }
    }
    result[mode] = {checked, low: [...seen.values()]};
  }
  return result;
}
"""

# Opens every folded cell, then waits (at most 20 s) for MathJax and for every image.
SETTLE = r"""
async () => {
  document.querySelectorAll('details').forEach(d => d.open = true);
  document.querySelectorAll('.toggle-hidden').forEach(e => e.classList.remove('toggle-hidden'));
  const work = (async () => {
    if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
      await MathJax.startup.promise;
      if (MathJax.typesetPromise) await MathJax.typesetPromise();
    }
    await Promise.all([...document.images].map(i => i.decode().catch(() => null)));
    return 'ok';
  })();
  const timeout = new Promise(
    r => setTimeout(() => r('MathJax or images not done in 20 s'), 20000));
  return await Promise.race([work, timeout]);
}
"""


def alt_in_words(src: str, alt: str | None) -> bool:
    """A figure's alt text says what it shows: a few words, not a file name.

    The theme's own icons (under ``_static/``) are exempt.
    """
    if "/_static/" in src:
        return True
    alt = alt or ""
    return bool(_ALT_IN_WORDS.search(alt)) and not _ALT_IS_PATH.search(alt)


def find_chromium() -> str | None:
    env = os.environ.get("CH6_CHROMIUM")
    if env:
        return env if Path(env).exists() else None
    for c in CHROMIUM_CANDIDATES:
        found = c if Path(c).is_absolute() and Path(c).exists() else shutil.which(c)
        if found:
            return found
    return None


def skip(reason: str, required: bool) -> int:
    bar = "!" * 78
    print(f"\n{bar}\n!! BROWSER CHECK {'FAILED' if required else 'SKIPPED'}: {reason}\n"
          f"!! The built site was NOT checked in a browser. Install Debian's chromium\n"
          f"!! (apt-get install -y chromium) and the pinned environment (make env).\n{bar}\n",
          file=sys.stderr)
    return 1 if required else 0


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    """Serves the book's files, which the browser may keep for the check's duration (the
    theme's scripts and MathJax are fetched and compiled once, not once per page); errors
    are not kept, each is answered and reported again."""

    def log_message(self, format: str, *args: object) -> None:  # noqa: A002
        pass

    def send_response(self, code: int, message: str | None = None) -> None:
        super().send_response(code, message)
        if code == 200:
            self.send_header("Cache-Control", "max-age=3600")


class _Server(http.server.ThreadingHTTPServer):
    def handle_error(self, request: object, client_address: object) -> None:
        # the browser dropping a connection it no longer needs (its own /favicon.ico
        # request when the page has moved on) is not a fault of the book
        if not isinstance(sys.exc_info()[1], (BrokenPipeError, ConnectionResetError)):
            super().handle_error(request, client_address)


def serve(directory: Path) -> tuple[http.server.ThreadingHTTPServer, str]:
    handler = functools.partial(_QuietHandler, directory=str(directory))
    server = _Server(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


def pages_of(html: Path) -> list[str]:
    skip_dirs = {"_static", "_sources", "_images"}
    return sorted(p.relative_to(html).as_posix() for p in html.rglob("*.html")
                  if not skip_dirs & set(p.relative_to(html).parts))


def _jobs() -> int:
    """Pages checked at once: one browser per core, at most JOBS (``CH6_SITE_JOBS``
    overrides; 1 checks the pages one after another)."""
    if os.environ.get("CH6_SITE_JOBS"):
        return max(1, int(os.environ["CH6_SITE_JOBS"]))
    return max(1, min(JOBS, os.cpu_count() or 1))


#: At most this many browsers check pages side by side (each page is independent of the
#: others; the links between them are checked once all are done).
JOBS = 2


def _await(path: Path | None, seconds: float) -> None:
    """Wait until ``path`` exists (another process is writing it: ``make test`` builds the
    PDF while the pages are checked), at most ``seconds``; then the links are checked."""
    if path is None or path.exists():
        return
    print(f"check_site: waiting for {path.name} before checking the links", flush=True)
    end = time.monotonic() + seconds
    while not path.exists() and time.monotonic() < end:
        time.sleep(0.5)


def check(html: Path, shots: Path, chromium: str, width: int = VIEWPORT["width"],
          jobs: int | None = None, timings: bool = False, wait_for: Path | None = None,
          wait_seconds: float = 900.0) -> int:
    pages = pages_of(html)
    if not pages:
        print(f"check_site: no HTML pages in {html}; build the book first (make book)",
              file=sys.stderr)
        return 1
    server, base = serve(html)
    refuse = socket.socket()  # bound, never listening: the proxy that refuses every request
    refuse.bind(("127.0.0.1", 0))
    problems: dict[str, dict[str, list[str]]] = defaultdict(lambda: defaultdict(list))
    ids: dict[str, set[str]] = defaultdict(set)
    links: dict[str, list[str]] = {}
    counts = defaultdict(int)
    spent: dict[tuple[str, str, str], float] = defaultdict(float)  # (wall|busy, phase, page)
    shots.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    todo: queue.Queue[str] = queue.Queue()
    for name in pages:
        todo.put(name)
    jobs = max(1, min(jobs or _jobs(), len(pages)))
    try:
        # one Playwright and one browser per thread (Playwright's objects are not
        # thread-safe); each takes the next page from the queue until none is left
        with ThreadPoolExecutor(jobs) as pool:
            done = [pool.submit(_check_pages, todo, html, base, refuse.getsockname()[1],
                                shots, chromium, width, timings)
                    for _ in range(jobs)]
            for future in done:
                p, i, li, c, t = future.result()
                for name, kinds in p.items():
                    for kind, items in kinds.items():
                        problems[name][kind] += items
                for name, found in i.items():
                    ids[name] |= found
                links.update(li)
                for k, v in c.items():
                    counts[k] += v
                for k, v in t.items():
                    spent[k] += v
    finally:
        server.shutdown()
        server.server_close()
        refuse.close()
    # the order of a sequential run: pages, then the totals in the order first seen
    counts = defaultdict(int, {k: counts[k] for k in _COUNT_ORDER if k in counts}
                         | {k: v for k, v in counts.items() if k not in _COUNT_ORDER})

    # Internal links and anchors, now that every page's ids are known.
    _await(wait_for, wait_seconds)
    n_links = 0
    for name, hrefs in links.items():
        for href in hrefs:
            if not href.startswith(base):
                continue  # external links are links, not requests: not followed
            n_links += 1
            target, frag = urldefrag(href[len(base):])
            target = unquote(urlsplit(target).path) or "index.html"
            if target.endswith("/"):
                target += "index.html"
            if not (html / target).is_file():
                problems[name]["broken link"].append(href[len(base):])
            elif frag and target.endswith(".html") and unquote(frag) not in ids.get(target, set()):
                problems[name]["broken anchor"].append(href[len(base):])
    counts["internal links"] = n_links

    seconds = time.perf_counter() - start
    if timings:
        print_timings(spent, jobs)
    failed = {n: {k: v for k, v in d.items() if v} for n, d in problems.items()}
    failed = {n: d for n, d in failed.items() if d}
    for name, d in sorted(failed.items()):
        print(f"\n{name or '(before the first page)'}:")
        for kind, items in d.items():
            print(f"  {kind}: {len(items)}")
            for it in items[:MAX_LISTED]:
                print(f"    - {it}")
            if len(items) > MAX_LISTED:
                print(f"    ... and {len(items) - MAX_LISTED} more")
    summary = ", ".join(f"{v} {k}" for k, v in counts.items())
    print(f"\ncheck_site: {summary} checked in {seconds:.0f} s; screenshots in "
          f"{shots.relative_to(ROOT) if shots.is_relative_to(ROOT) else shots}")
    if failed:
        kinds = defaultdict(int)
        for d in failed.values():
            for k, v in d.items():
                kinds[k] += len(v)
        print("check_site: FAILED on " + f"{len(failed)} of {counts['pages']} pages: "
              + ", ".join(f"{k} ({v})" for k, v in sorted(kinds.items())))
        return 1
    print(f"check_site: all {counts['pages']} pages pass")
    return 0


def print_timings(spent: dict[tuple[str, str, str], float], jobs: int) -> None:
    """Where the time went: each phase's seconds (wall, and the renderer's main thread
    busy) summed over the pages and the ``jobs`` browsers side by side; the slowest pages."""
    phases: dict[tuple[str, str], float] = defaultdict(float)
    pages: dict[tuple[str, str], float] = defaultdict(float)
    for (kind, phase, name), t in spent.items():
        phases[kind, phase] += t
        pages[kind, name] += t
    print(f"\ncheck_site: seconds per phase, summed over the pages ({jobs} browser(s)):"
          "\n     wall     busy  phase")
    for kind, phase in phases:
        if kind == "wall":
            print(f"  {phases['wall', phase]:7.1f}  {phases['busy', phase]:7.1f}  {phase}")
    print("check_site: the slowest pages:")
    slowest = sorted((n for k, n in pages if k == "wall"), key=lambda n: -pages["wall", n])
    for name in slowest[:8]:
        print(f"  {pages['wall', name]:7.1f}  {pages['busy', name]:7.1f}  {name or '(start)'}")


_COUNT_ORDER = ("pages", "math", "images", "code boxes", "texts in light mode",
                "texts in dark mode")


def _check_pages(todo: queue.Queue, html: Path, base: str, refuse: int, shots: Path,
                 chromium: str, width: int, timings: bool = False
                 ) -> tuple[dict, dict, dict, dict, dict]:
    """Check pages from ``todo`` in one browser until the queue is empty: (problems per
    page and kind, ids per page, links per page, counts, seconds per phase and page)."""
    from playwright.sync_api import sync_playwright

    problems: dict[str, dict[str, list[str]]] = defaultdict(lambda: defaultdict(list))
    ids: dict[str, set[str]] = defaultdict(set)
    links: dict[str, list[str]] = {}
    counts: dict[str, int] = defaultdict(int)
    spent: dict[tuple[str, str, str], float] = defaultdict(float)
    with sync_playwright() as pw:
        # Every request goes to the book's server or to a proxy that refuses it (a port
        # bound and never listened on): nothing leaves the machine, and each request
        # leaving the book is reported. (Not Playwright's routing, which disables the
        # browser's cache: every page would fetch and compile the theme and MathJax again.)
        port = urlsplit(base).port
        browser = pw.chromium.launch(executable_path=chromium, args=[
            "--no-sandbox", "--disable-gpu", f"--proxy-server=http://127.0.0.1:{refuse}",
            f"--proxy-bypass-list=<-loopback>;127.0.0.1:{port}"])
        context = browser.new_context(viewport=dict(VIEWPORT, width=width),
                                      service_workers="block")
        current = {"page": ""}

        def request(r):  # every request: the book's own files only
            if not r.url.startswith((base, "data:", "blob:")):
                problems[current["page"]]["request leaving the book"].append(r.url)

        context.on("request", request)
        page = context.new_page()
        # a page of the book loads in a second or two; under a heavy load of other work
        # the slowest (the claims index) can take many times that
        page.set_default_navigation_timeout(120_000)
        # index.html is jupyter-book's redirect to the first page and declares no icon
        # (every page does: _config.yml's favicon), so Chromium may fetch /favicon.ico by
        # itself there; whether its 404 reaches the console before the redirect is a matter
        # of timing (seen once in a clean-clone run). That request is the browser's own.
        browser_icon = base + "favicon.ico"

        def console(m):
            url = m.location.get("url", "")
            if m.type == "error" and url != browser_icon:
                problems[current["page"]]["console error"].append(f"{m.text} ({url})")

        page.on("console", console)
        page.on("pageerror", lambda e: problems[current["page"]]["uncaught exception"]
                .append(str(e)))
        page.on("requestfailed", lambda r: r.url.startswith(base) and problems[
            current["page"]]["request failed"].append(f"{r.url}: {r.failure}"))
        page.on("response", lambda r: r.status >= 400 and problems[current["page"]][
            "HTTP error"].append(f"{r.status} {r.url}"))
        # with timings: the wall time of each phase, and the time the page's renderer was
        # busy in it (its main thread: scripts, style, layout), which other processes
        # competing for the cores do not inflate as much
        cdp = context.new_cdp_session(page) if timings else None
        if cdp:
            cdp.send("Performance.enable")

        def busy() -> float:
            if not cdp:
                return 0.0
            return next(m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]
                        if m["name"] == "TaskDuration")

        clock = [time.perf_counter(), busy()]

        def lap(phase: str) -> None:  # the time since the last lap goes to this phase
            now, task = time.perf_counter(), busy()
            spent["wall", phase, current["page"]] += now - clock[0]
            # (a new document starts its renderer's count again)
            spent["busy", phase, current["page"]] += task - clock[1] if task >= clock[1] else task
            clock[:] = now, task

        while True:
            try:
                name = todo.get_nowait()
            except queue.Empty:
                break
            current["page"] = name
            lap("between pages")
            head = (html / name).read_text(encoding="utf-8")[:2000].lower()
            if 'http-equiv="refresh"' in head:
                # a redirect (index.html): check that it lands on a page of the book
                page.goto(base + name, wait_until="commit")
                page.wait_for_url(lambda u: u != base + name, timeout=10_000)
                page.wait_for_load_state("load")
            else:
                page.goto(base + name, wait_until="load")
            lap("load")
            settled = page.evaluate(SETTLE)
            lap("open folds, wait for MathJax")
            if settled != "ok":
                problems[name]["page did not settle"].append(settled)
            info = page.evaluate(PAGE_PROBE)
            lap("page probe")
            landed = page.url[len(base):] if page.url.startswith(base) else page.url
            ids[urldefrag(landed)[0]] = set(info["ids"])
            ids[name] = ids.get(name, set()) | set(info["ids"])
            links[name] = info["links"]
            counts["pages"] += 1
            counts["math"] += info["math"]
            counts["images"] += len(info["images"])
            counts["code boxes"] += info["boxes"]
            p = problems[name]
            p["math not typeset"] += info["untypeset"]
            p["MathJax error"] += info["mathErrors"]
            p["raw TeX in the text"] += info["rawTex"]
            p["image not loaded"] += [i["src"] for i in info["images"] if not i["ok"]]
            p["image without an alt text in words"] += [
                f"{i['src'].rsplit('/', 1)[-1]}: alt={i['alt']!r}" for i in info["images"]
                if not alt_in_words(i["src"], i["alt"])]
            p["code cut off"] += [f"{c['chars']} chars, box {c['width']} px < "
                                  f"{c['content']} px: {c['line']}" for c in info["cut"]]
            p["table cut off"] += info["wideTables"]
            lap("page probe")
            p["display equation wider than its column"] += equations_too_wide(page)
            lap("equations (1280-px window)")
            # both modes in one go, the page left in the last (dark)
            contrast = page.evaluate(CONTRAST_PROBE, list(MODES))
            for mode in MODES:
                counts[f"texts in {mode} mode"] += contrast[mode]["checked"]
                p[f"low contrast ({mode} mode)"] += contrast[mode]["low"]
            lap("contrast, " + " and ".join(MODES))
            if name in DARK_SCREENSHOTS:
                page.screenshot(path=str(shots / (name.replace("/", "_")
                                .removesuffix(".html") + "_dark.png")))
            if name in SCREENSHOTS:
                page.evaluate(SET_THEME, "light")
                page.evaluate(
                    "document.querySelectorAll('details').forEach(d => d.open = false)")
                out = shots / (name.replace("/", "_").removesuffix(".html") + ".png")
                page.screenshot(path=str(out), full_page=False)
                if name.startswith("book/problems/"):
                    fig = page.query_selector("figure img, .cell_output img")
                    if fig:
                        fig.scroll_into_view_if_needed()
                        page.screenshot(path=str(out.with_name(out.stem + "_figure.png")))
            lap("screenshots")
        browser.close()
    return problems, ids, links, counts, spent


#: The window at which display equations must fit their column (a laptop screen: the
#: content column is 672 px there, against 720 px at the 1440-px window of the other checks).
EQUATION_WINDOW = {"width": 1280, "height": 900}

# Every display equation MathJax typeset, measured against the column it sits in: the
# typeset width (mjx-math's box, whatever the container clips or scrolls) against the
# column's content width less the equation number beside it.
EQUATION_PROBE = r"""
() => {
  const visible = (e) => !!(e.offsetWidth || e.offsetHeight || e.getClientRects().length);
  const items = (window.MathJax && MathJax.startup && MathJax.startup.document)
    ? MathJax.startup.document.getMathItemsWithin(document.body) : [];
  const tex = new Map(items.map(i => [i.typesetRoot, i.math]));
  const out = [];
  for (const c of document.querySelectorAll('mjx-container[display="true"]')) {
    if (!visible(c) || c.closest('[hidden], .visually-hidden')) continue;
    const math = c.querySelector(':scope > mjx-math') || c.querySelector('mjx-math') || c;
    const width = math.getBoundingClientRect().width;
    const box = c.closest('div.math, .cell_output .output, div.output, .output_area')
      || c.parentElement;
    const s = getComputedStyle(box);
    let room = box.clientWidth - parseFloat(s.paddingLeft) - parseFloat(s.paddingRight);
    const eqno = box.querySelector(':scope > .eqno');
    let label = '';
    if (eqno && visible(eqno)) {
      room -= eqno.getBoundingClientRect().width;
      label = eqno.textContent.replace('#', '').trim() + ' ';
    }
    if (width > room + 1) {
      const source = (tex.get(c) || c.textContent || '').replace(/\s+/g, ' ').trim();
      out.push({label, width: Math.round(width), room: Math.round(room),
                tex: source.slice(0, 70)});
    }
  }
  return out;
}
"""


def equations_too_wide(page: object, window: dict[str, int] = EQUATION_WINDOW) -> list[str]:
    """The display equations of the open ``page`` (a Playwright page, MathJax done) that
    are wider than their column at ``window``, each as "(6.13.1) 760 px > 640 px: TeX";
    the page's window is put back as it was."""
    before = page.viewport_size
    page.set_viewport_size(window)
    try:
        page.evaluate("() => new Promise(r => requestAnimationFrame(() => "
                      "requestAnimationFrame(r)))")
        found = page.evaluate(EQUATION_PROBE)
    finally:
        if before:
            page.set_viewport_size(before)
    return [f"{e['label']}{e['width']} px > {e['room']} px (by {e['width'] - e['room']} px) "
            f"at a {window['width']}-px window: {e['tex']}" for e in found]


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--html", type=Path, default=ROOT / "_build" / "html")
    ap.add_argument("--screenshots", type=Path, default=ROOT / "_build" / "screenshots")
    ap.add_argument("--width", type=int, default=VIEWPORT["width"],
                    help="window width in pixels (default %(default)s)")
    ap.add_argument("--timings", action="store_true",
                    help="print the seconds spent per phase of the check and the slowest pages")
    ap.add_argument("--require", action="store_true",
                    help="fail (instead of skipping) when Chromium or Playwright is missing")
    ap.add_argument("--wait-for", type=Path, default=None, metavar="FILE",
                    help="before checking the links, wait (at most --wait-seconds) until "
                         "FILE exists: a file of the book that another process is still "
                         "writing (make test checks the pages while it builds the PDF)")
    ap.add_argument("--wait-seconds", type=float, default=900.0)
    args = ap.parse_args(argv)
    required = args.require or bool(os.environ.get("CI"))
    chromium = find_chromium()
    if chromium is None:
        return skip("no Chromium found (looked for " + ", ".join(CHROMIUM_CANDIDATES) + ")",
                    required)
    try:
        import playwright  # noqa: F401
    except ImportError:
        return skip("the Python package playwright is not installed", required)
    return check(args.html.resolve(), args.screenshots.resolve(), chromium, args.width,
                 timings=args.timings, wait_for=args.wait_for,
                 wait_seconds=args.wait_seconds)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
