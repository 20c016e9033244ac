"""tools/check_site.py finds what it is for, on a small synthetic site (needs Chromium)."""

from __future__ import annotations

from pathlib import Path

import pytest

import check_site

ROOT = Path(__file__).resolve().parents[1]

CHROMIUM = check_site.find_chromium()
pytestmark = pytest.mark.skipif(CHROMIUM is None,
                                reason="no Chromium: the browser check is skipped")
pytest.importorskip("playwright")

PAGE = """<!DOCTYPE html><html><head><meta charset="utf-8"><title>{title}</title>
<link rel="icon" href="data:,"></head><body><main>{body}</main></body></html>"""

GOOD = PAGE.format(title="good", body="""
<h1 id="top">Good</h1><p>A link to <a href="bad.html#here">a section</a> and
<a href="https://example.org/">an outside page</a> (a link, not a request).</p>
<div class="highlight"><pre style="width: 40em">print("short")</pre></div>""")

BAD = PAGE.format(title="bad", body="""
<h1 id="here">Bad</h1>
<p>Raw TeX left over: $\\omega_n$ and \\(x\\).</p>
<img src="missing.png" alt="missing.png">
<img src="https://example.org/remote.png" alt="a remote figure of the response">
<a href="nowhere.html">a broken link</a> <a href="good.html#no-such-anchor">a broken anchor</a>
<div class="highlight"><pre style="width: 10em; overflow-x: auto">""" + "x" * 120 + """</pre></div>
<script>console.error("boom"); undefined_function();</script>""")


def run(tmp_path: Path, pages: dict[str, str], capsys: pytest.CaptureFixture,
        jobs: int | None = None) -> tuple[int, str]:
    html = tmp_path / "html"
    html.mkdir()
    for name, text in pages.items():
        (html / name).write_text(text, encoding="utf-8")
    code = check_site.check(html, tmp_path / "shots", CHROMIUM, jobs=jobs)
    return code, capsys.readouterr().out


def test_a_clean_site_passes(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    code, out = run(tmp_path, {"good.html": GOOD, "bad.html": PAGE.format(
        title="b", body='<h1 id="here">B</h1><a href="good.html#top">back</a>')}, capsys)
    assert code == 0, out
    assert "check_site: all 2 pages pass" in out


# jobs=2: the two pages in two browsers side by side, so the anchor of bad.html's link
# into good.html is found in the other browser's page
@pytest.mark.parametrize("jobs", [1, 2])
def test_every_kind_of_fault_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture,
                                         jobs: int) -> None:
    code, out = run(tmp_path, {"good.html": GOOD, "bad.html": BAD}, capsys, jobs)
    assert code == 1
    assert "check_site: 2 pages, " in out and "FAILED on 1 of 2 pages" in out, out
    assert "good.html:" not in out, out   # its link to bad.html#here found the anchor
    bad = out.split("bad.html:", 1)[1]
    for kind in ("raw TeX in the text: 1", "image not loaded: 2", "broken link: 1",
                 "image without an alt text in words: 1",
                 "broken anchor: 1", "code cut off: 1", "console error:",
                 "uncaught exception: 1", "request leaving the book: 1"):
        assert kind in bad, (kind, out)
    assert "https://example.org/remote.png" in bad
    assert "good.html:" not in out.split("bad.html:", 1)[0]  # the good page is clean
    assert "FAILED on 1 of 2 pages" in out


def test_alt_text_in_words() -> None:
    ok = check_site.alt_in_words
    assert ok("http://h/_images/a.png", "Velocity of the disk against time, decaying to zero")
    assert not ok("http://h/_images/a.png", "")
    assert not ok("http://h/_images/a.png", "_build/jupyter_execute/4c008c08cc2204eb.png")
    assert not ok("http://h/_images/a.png", "figure")
    assert ok("http://h/_static/minus.png", "-")  # the theme's icons are exempt


CONTRAST = PAGE.format(title="contrast", body="""
<style>
  html[data-theme=dark] body { background: #121212; color: #ddd; }
  .pale { color: #bbb; }                                   /* 1.9:1 on white */
  html[data-theme=dark] .night { color: #333; }            /* 1.5:1 on #121212 */
  .big { color: #888; font-size: 30px; }                   /* 3.5:1: fine for large text */
  .card { background: rgba(0, 0, 0, 0.5); color: #222; }   /* dark on a half-black card */
</style>
<h1 id="c">Contrast</h1><p>Readable body text.</p>
<p class="pale">pale grey on white</p><p class="night">dark grey in the dark</p>
<p class="big">large grey heading text</p><div class="card">text on a translucent card</div>""")


def test_low_contrast_is_reported_in_each_mode(tmp_path: Path,
                                               capsys: pytest.CaptureFixture) -> None:
    code, out = run(tmp_path, {"contrast.html": CONTRAST}, capsys)
    assert code == 1
    light = out.split("low contrast (light mode):", 1)[1].split("low contrast (dark", 1)[0]
    dark = out.split("low contrast (dark mode):", 1)[1]
    assert "pale grey on white" in light and "dark grey in the dark" not in light
    assert "dark grey in the dark" in dark
    assert "translucent card" in light               # composited: #222 on #808080
    assert "large grey heading" not in out           # 3:1 is enough at 30 px
    assert "Readable body text" not in out


def _mathjax_dir() -> Path | None:
    """The MathJax the book ships (sphinx-mathjax-offline's copy in the environment)."""
    import sysconfig

    found = sorted(Path(sysconfig.get_paths()["purelib"]).glob(
        "sphinx-mathjax-offline/static/mathjax/tex-chtml.js"))
    return found[0].parent if found else None


EQUATIONS = """<!DOCTYPE html><html><head><meta charset="utf-8"><title>equations</title>
<link rel="icon" href="data:,">
<script>window.MathJax = {{options: {{processHtmlClass: "math"}}}}</script>
<script defer src="mathjax/tex-chtml.js"></script>
<style>main {{ width: 640px; }} div.math {{ overflow-x: auto; }}
.eqno {{ float: right; }}</style></head><body><main>
<div class="math" id="fits"><span class="eqno">(1.1)</span>\\[ x = a + b \\]</div>
{wide}
</main></body></html>"""

WIDE = ("<div class=\"math\" id=\"wide\"><span class=\"eqno\">(1.2)</span>\\[ y = "
        + " + ".join(f"\\frac{{a_{{{i}}}}}{{b_{{{i}}} + c}}" for i in range(40)) + " \\]</div>")


@pytest.mark.skipif(_mathjax_dir() is None, reason="no sphinx-mathjax-offline MathJax here")
def test_a_display_equation_wider_than_its_column_is_reported(
        tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    html = tmp_path / "html"
    html.mkdir()
    (html / "mathjax").symlink_to(_mathjax_dir())  # served as the book's own files
    (html / "fits.html").write_text(EQUATIONS.format(wide=""), encoding="utf-8")
    (html / "wide.html").write_text(EQUATIONS.format(wide=WIDE), encoding="utf-8")
    code = check_site.check(html, tmp_path / "shots", CHROMIUM)
    out = capsys.readouterr().out
    assert code == 1, out
    assert "fits.html:" not in out, out  # the short equation fits its 640-px column
    wide = out.split("wide.html:", 1)[1]
    assert "display equation wider than its column: 1" in wide, out
    assert "(1.2)" in wide and "at a 1280-px window" in wide and "\\frac{a_{0}}" in wide
