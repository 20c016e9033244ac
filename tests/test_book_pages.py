"""The book's generated pages (book/_ext/ch6_pages.py) and numbering (book/_ext/ch6_book.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import ch6_book
import ch6_pages
from ch6_pages import GenerationError

ROOT = Path(__file__).resolve().parents[1]


def claim(text: str, passed: bool = True, problem: str = "6.1", source: str = "text",
          rests_on: str = "") -> dict:
    return {"problem": problem, "claim": text, "stated": "400 J", "computed": "400.0000 J",
            "tolerance": "± 0.5", "passed": passed, "kind": "numeric", "source": source,
            "rests_on": rests_on}


def notebook(path: Path, title: str, claims: list[dict] | None = None, diagram: dict | None = None,
             markdown: str = "") -> Path:
    cells = [{"cell_type": "markdown", "metadata": {}, "source": f"# {title}\n\nSummary.\n"}]
    if markdown:
        cells.append({"cell_type": "markdown", "metadata": {}, "source": markdown})
    outputs = []
    if claims is not None:
        outputs.append({"output_type": "display_data", "data": {"text/plain": "table"},
                        "metadata": {"ch6.claims": {"claims": claims}}})
    if diagram is not None:
        outputs.append({"output_type": "display_data", "data": {"text/plain": "diagram"},
                        "metadata": {"ch6.diagram": diagram}})
    cells.append({"cell_type": "code", "metadata": {}, "source": "display(x)", "outputs": outputs,
                  "execution_count": 1})
    path.write_text(json.dumps({"cells": cells, "metadata": {}, "nbformat": 4,
                                "nbformat_minor": 5}), encoding="utf-8")
    return path


@pytest.fixture
def book(tmp_path: Path) -> Path:
    """A minimal book: two problems listed in _toc.yml, one more not listed."""
    probs = tmp_path / "book" / "problems"
    probs.mkdir(parents=True)
    notebook(probs / "p6_01_disk.ipynb", "Problem 6.1: A disk",
             [claim("initial energy $\\tfrac12 J\\dot\\theta_0^2$", source="built-in",
                    rests_on="J"), claim("lost | stored_energy")],
             markdown="```matlab\nsys = ss(A,B,C,D);   % model\n[y,t] = lsim(sys,u,t,x0);\n```\n")
    diagram = {"title": "d", "blocks": [
        {"name": "src", "type": "Step", "params": {}},
        {"name": "sub", "type": "Subsystem", "params": {}},
        {"name": "scope", "type": "Scope", "params": {}}],
        "subsystems": {"sub": {"blocks": [{"name": "g", "type": "Gain", "params": {"gain": 2}},
                                          {"name": "in", "type": "Inport", "params": {}}]}}}
    notebook(probs / "p6_10_rl.ipynb", "Problem 6.10: An RL circuit",
             [claim("current", problem="6.10", source="own")], diagram=diagram)
    notebook(probs / "p6_11_draft.ipynb", "Problem 6.11: Work in progress",
             [claim("x", False, "6.11")])
    notebook(tmp_path / "book" / "solvers.ipynb", "The solvers", None)
    (tmp_path / "_toc.yml").write_text(
        "format: jb-book\nroot: book/intro\nparts:\n  - caption: Background\n    chapters:\n"
        "      - file: book/solvers\n  - caption: Problems\n    chapters:\n"
        "      - file: book/problems/p6_01_disk\n      - file: book/problems/p6_10_rl.ipynb\n",
        encoding="utf-8")
    return tmp_path


def test_pages_from_listed_problems(book: Path) -> None:
    changed = ch6_pages.write_pages(book)
    assert sorted(p.name for p in changed) == sorted(ch6_pages.PAGES)
    claims = (book / "book/generated/claims.md").read_text(encoding="utf-8")
    assert ("**3 claims in 2 problems, all hold: 1 statements of the text tested, "
            "1 hold by construction, 1 findings of our own.**") in claims
    assert "| built-in (J) |" in claims and "| own |" in claims
    assert "[6.1](../problems/p6_01_disk.ipynb)" in claims
    assert "6.11" not in claims                          # not in _toc.yml: not in the book
    assert "$\\tfrac12 J\\dot\\theta_0^2$" in claims     # math stays math
    assert "lost \\| stored\\_energy" in claims          # Markdown is escaped
    status = (book / "book/generated/status.md").read_text(encoding="utf-8")
    assert "not measured in this build; run `make test`" in status
    assert ("| [6.10](../problems/p6_10_rl.ipynb) | An RL circuit | – | 0 | 0 | 1 | 1/1 "
            "| yes |") in status
    assert "| **1** | **1** | **1** | **3/3** |" in status
    assert "**3 claims: 1 statements of the text tested, 1 hold by construction" in status
    # unchanged sources: nothing is rewritten (Sphinx does not re-read the pages)
    assert ch6_pages.write_pages(book) == []


def test_status_reads_timings(book: Path) -> None:
    (book / "_build").mkdir()
    (book / "_build/timings.json").write_text(json.dumps(
        {"book/problems/p6_01_disk.ipynb": 5.54, "book/solvers.ipynb": 12.0}), encoding="utf-8")
    ch6_pages.write_pages(book)
    status = (book / "book/generated/status.md").read_text(encoding="utf-8")
    assert ("| [6.1](../problems/p6_01_disk.ipynb) | A disk | 5.5 | 1 | 1 | 0 | 2/2 | yes |"
            in status)
    assert ("| [6.10](../problems/p6_10_rl.ipynb) | An RL circuit | – | 0 | 0 | 1 | 1/1 "
            "| yes |") in status
    assert "(1 of 2 notebooks measured" in status
    assert "| [The solvers](../solvers.ipynb) | 12.0 |" in status   # other notebooks, timed too


def test_failing_claim_stops_the_build(book: Path) -> None:
    path = book / "book/problems/p6_10_rl.ipynb"
    notebook(path, "Problem 6.10: An RL circuit", [claim("current", True, "6.10"),
                                                   claim("peak current", False, "6.10")])
    with pytest.raises(GenerationError,
                       match=r"1 stored claim\(s\) FAIL:\n.*Problem 6.10.*peak current"):
        ch6_pages.write_pages(book)


def test_missing_claims_record_stops_the_build(book: Path) -> None:
    notebook(book / "book/problems/p6_10_rl.ipynb", "Problem 6.10: An RL circuit", None)
    with pytest.raises(GenerationError, match=r"no claims table .* p6_10_rl.ipynb"):
        ch6_pages.write_pages(book)


def test_malformed_or_misplaced_claims_stop_the_build(book: Path) -> None:
    path = book / "book/problems/p6_10_rl.ipynb"
    bad = claim("current", problem="6.10")
    del bad["passed"]
    notebook(path, "Problem 6.10: An RL circuit", [bad])
    with pytest.raises(GenerationError, match="no bool field 'passed'"):
        ch6_pages.write_pages(book)
    notebook(path, "Problem 6.10: An RL circuit", [claim("current", problem="6.1")])
    with pytest.raises(GenerationError, match="belongs to problem '6.1'"):
        ch6_pages.write_pages(book)
    notebook(path, "Problem 6.10: An RL circuit", [claim("current", problem="6.10",
                                                         source="tested")])
    with pytest.raises(GenerationError, match="source 'tested', not one of text"):
        ch6_pages.write_pages(book)
    unsourced = claim("current", problem="6.10")
    del unsourced["source"]
    notebook(path, "Problem 6.10: An RL circuit", [unsourced])
    with pytest.raises(GenerationError, match="no str field 'source'"):
        ch6_pages.write_pages(book)
    notebook(path, "Problem 6.01: An RL circuit", [claim("current", problem="6.10")])
    with pytest.raises(GenerationError, match="first heading must read '# Problem 6.10:"):
        ch6_pages.write_pages(book)


def test_toc_listing_a_missing_notebook(book: Path) -> None:
    (book / "book/problems/p6_10_rl.ipynb").unlink()
    with pytest.raises(GenerationError, match="_toc.yml lists book/problems/p6_10_rl"):
        ch6_pages.write_pages(book)


def test_blocks_index(book: Path) -> None:
    ch6_pages.write_pages(book)
    page = (book / "book/generated/blocks.md").read_text(encoding="utf-8")
    link10 = "[6.10](../problems/p6_10_rl.ipynb)"
    for block in ("Step", "Subsystem", "Scope", "Gain", "Inport"):  # incl. inside the subsystem
        row = next(line for line in page.splitlines() if line.startswith(f"| {block} |"))
        assert row.endswith(f"| {link10} |"), row
    assert "5 block types in the diagrams of 1 problem." in page
    assert (f"| `lsim` | {ch6_pages.MATLAB_COMMANDS['lsim']} "
            f"| [6.1](../problems/p6_01_disk.ipynb) |") in page
    assert "| `ss` |" in page
    assert "`sys`" not in page and "`model`" not in page  # variables and comments are no commands


def test_unknown_block_type_stops_the_build(book: Path) -> None:
    notebook(book / "book/problems/p6_10_rl.ipynb", "Problem 6.10: An RL circuit",
             [claim("current", problem="6.10")],
             diagram={"blocks": [{"name": "x", "type": "Lookup Table", "params": {}}]})
    with pytest.raises(GenerationError, match="'Lookup Table' \\(in p6_10_rl.ipynb\\)"):
        ch6_pages.write_pages(book)


def test_matlab_names() -> None:
    code = """
    % run_Prob6_7.m  --  runs the model
    w = 1:1:100;                      % input frequency vector, rad/s
    for i = 1:100
        clear t x x_in                % clear old values
        tstop = 10*2*pi/w(i);
        sim('Prob6_6')                % returns t, x_in, x
        x_end = x(670:1001);
        AR(i) = max(x_end)/max(x_in)';
    end
    figure(1)
    plot(w,AR), grid
    xlabel('Input frequency, rad/s'); hold on
    """
    assert ch6_pages.matlab_names(code) == {"clear", "sim", "max", "figure", "plot", "grid",
                                            "xlabel", "hold"}
    with pytest.raises(GenerationError, match="MATLAB name\\(s\\) frobnicate are neither"):
        ch6_pages.matlab_names("y = frobnicate(2);")


def test_block_twins_cover_ch6_diagram() -> None:
    diagram = pytest.importorskip("ch6.diagram")
    assert set(ch6_pages.SIMULINK_BLOCKS) == set(diagram.BLOCK_TYPES)


def test_md_cell() -> None:
    assert ch6_pages.md_cell("a*b_c [x] <y> $|G(j\\omega)|$ 5 $") == (
        "a\\*b\\_c \\[x\\] \\<y\\> $\\vert G(j\\omega)\\vert $ 5 \\$")


def test_per_problem_numbering() -> None:
    fig = {"book/problems/p6_14_quarter_car": {"figure": {"fig-a": (7,), "fig-b": (9,)},
                                               "displaymath": {"eq-x": (21,), "eq-w": (20,)}},
           "book/solvers": {"figure": {"fig-s": (3,)}},
           "book/intro": {}}
    changed = ch6_book.renumber(fig)
    assert fig["book/problems/p6_14_quarter_car"] == {
        "figure": {"fig-a": (6, 14, 1), "fig-b": (6, 14, 2)},
        "displaymath": {"eq-w": (6, 14, 1), "eq-x": (6, 14, 2)}}
    assert fig["book/solvers"] == {"figure": {"fig-s": (1,)}}
    assert sorted(changed) == ["book/problems/p6_14_quarter_car", "book/solvers"]
    assert ch6_book.renumber(fig) == []


def test_svg_diagrams_link_to_their_file() -> None:
    body = ('<p><img alt="diagram" src="../../_images/a1.svg" /></p>'
            '<a class="reference internal" href="x.svg"><img src="x.svg" /></a>'
            '<img alt="plot" src="../../_images/p.png" />')
    out = ch6_book.link_svg_images(body)
    assert out.count('class="reference internal image-reference ch6-diagram"') == 1
    assert '<a class="reference internal image-reference ch6-diagram" ' \
           'href="../../_images/a1.svg"' in out
    assert ch6_book.link_svg_images(out) == out          # already linked: unchanged
    assert '<img alt="plot" src="../../_images/p.png" />' in out


def test_the_version_is_one_number_everywhere() -> None:
    import re

    import ch6

    version = ch6_pages.project_version(ROOT)
    citation = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert re.search(rf'^version: "{re.escape(version)}"$', citation, re.M), \
        "CITATION.cff's version differs from pyproject.toml's"
    assert ch6.__version__ == version, "src/ch6/__init__.py's __version__ differs"
    assert "{{ ch6_version }}" in (ROOT / "book" / "intro.md").read_text(encoding="utf-8")


def test_a_long_formula_in_an_index_cell_may_break_at_its_relations_and_rows() -> None:
    """An unbreakable formula made the claims index too wide for the page (check_site)."""
    assert ch6_pages.md_cell("$G(s) = Z(s)/F_a(s) = 1/(ms^2 + k)$, from") == (
        "$G(s)$ $= Z(s)/F_a(s)$ $= 1/(ms^2 + k)$, from")
    assert ch6_pages.md_cell("$C = [0, 1; 1, 0]$") == "$C$ $= [0, 1;$ $1, 0]$"
    # not inside braces or parentheses, nor a formula with \left or an environment
    for whole in ("$x_{i=1}$", "$f(a = b)$", r"$\left( a = b \right)$",
                  r"$\frac{a = b}{c}$"):
        assert ch6_pages.md_cell(whole) == whole
