import re
import shutil
import subprocess

import pytest

from ch6.claims import Claims
from ch6.params import Parameters
from ch6.tables import LATEX_TABLE_MARK, Table, html_cell, latex_cell, latex_escape, latex_table


def test_text_and_html_hold_the_same_cells():
    t = Table(["h (s)", "error"], [["0.01", "1.2e-08"], ["0.005", "7.5e-10"]])
    text = str(t)
    assert text.splitlines()[0].split() == ["h", "(s)", "error"]
    assert "7.5e-10" in text and "7.5e-10" in t._repr_html_()
    assert t.align == "rr"


def test_math_becomes_mathjax_and_text_is_escaped():
    assert html_cell("$x_1 < 2$ & more") == "\\(x_1 &lt; 2\\) &amp; more"
    t = Table(["quantity"], [["$\\omega_n$"]])
    assert "\\(\\omega_n\\)" in t._repr_html_()
    assert t.align == "l"


def test_code_in_backticks_is_set_as_code_in_html_and_latex():
    cell = "RK45, no `max_step` & $x_1$ (`a<b`)"
    assert html_cell(cell) == ("RK45, no <code>max_step</code> &amp; \\(x_1\\) "
                               "(<code>a&lt;b</code>)")
    assert latex_cell(cell) == r"RK45, no \texttt{max\_step} \& $x_1$ (\texttt{a<b})"
    assert latex_cell("a ` alone") == r"a ` alone"               # no pair: left as text
    claims = Claims("6.0")
    claims.fact("`n_on` steps", holds=True, evidence="ok", source="built-in",
                rests_on="`Fa(1:51) = 8`")
    page, tex = claims._repr_html_(), claims._repr_latex_()
    assert "<code>n_on</code> steps" in page and "built-in (<code>Fa(1:51) = 8</code>)" in page
    assert r"\texttt{n\_on} steps" in tex and "`" not in tex
    assert "`n_on` steps" in str(claims)                            # the text keeps them


def test_numbers_are_refused_so_formats_stay_fixed():
    with pytest.raises(TypeError, match="fixed precision"):
        Table(["x"], [[0.1]])


def test_row_length_and_align_are_checked():
    with pytest.raises(ValueError, match="row 0 has 1 cells for 2 columns"):
        Table(["a", "b"], [["1"]])
    with pytest.raises(ValueError, match="align"):
        Table(["a"], [["1"]], align="c")


# --- the LaTeX tables (text/latex: the book's PDF) ---------------------------------------

def _spec(tex: str) -> str:
    """The column specification of a ch6 LaTeX table."""
    m = re.search(r"\\begin\{(?:longtable|xltabular)\}(?:\{\\linewidth\})?\{@\{\}(.*)@\{\}\}\n",
                  tex)
    assert m, tex
    return m.group(1)


def _columns(spec: str) -> list[str]:
    return re.findall(r"(?:>\{[^{}]*(?:\{[^{}]*\}[^{}]*)*\}X|\b[lr]\b)", spec)


def test_latex_escapes_text_and_keeps_math():
    assert latex_escape(r"50% of a_b & #1 {x} ~^ \ [y]") == (
        r"50\% of a\_b \& \#1 \{x\} \textasciitilde{}\textasciicircum{} "
        r"\textbackslash{} {[}y{]}")
    assert latex_cell("$x_1 < 2$ & 5 %") == r"$x_1 < 2$ \& 5 \%"
    assert latex_cell(r"gain $u^*(hK)^2$ of x_dot") == r"gain $u^*(hK)^2$ of x\_dot"


def test_latex_table_has_one_column_per_header_and_is_marked():
    t = Table(["h (s)", "error", "$\\omega_n$ (rad/s)"],
              [["0.01", "1.2e-08", "3.5"], ["0.005", "7.5e-10", "3.6"]])
    tex = t._repr_latex_()
    assert tex.startswith(LATEX_TABLE_MARK + "\n")
    assert _columns(_spec(tex)) == ["r", "r", "r"]
    assert r"\textbf{$\omega_n$ (rad/s)}" in tex
    body = tex.split(r"\endfoot")[1]
    rows = [r for r in body.split("\n") if r.endswith(r"\\")]
    assert [r.count(" & ") + 1 for r in rows] == [3, 3]
    assert "0.005 & 7.5e-10 & 3.6 \\\\" in rows


def test_a_long_table_wraps_its_long_columns_within_the_line():
    long = "a sentence of prose that is far too long to sit in one line of a table " * 2
    t = Table(["case", "what happens", "x (m)"], [["1", long, "0.25"], ["2", "short", "1.5"]])
    cols = _columns(_spec(t._repr_latex_()))
    assert len(cols) == 3 and cols[0] == "r" and cols[2] == "r"
    assert cols[1].endswith("X") and r"\raggedright" in cols[1]
    assert r"\begin{xltabular}{\linewidth}" in t._repr_latex_()
    # several long columns share the width: their \hsize factors sum to their count
    t2 = Table(["a", "b"], [[long, long[:30]]])
    shares = [float(s) for s in re.findall(r"\\hsize=([0-9.]+)\\hsize", t2._repr_latex_())]
    assert len(shares) == 2 and abs(sum(shares) - 2) < 1e-3 and shares[0] > shares[1]


def test_latex_table_refuses_a_row_of_the_wrong_length():
    with pytest.raises(ValueError, match="row 0 has 1 cells for 2 columns"):
        latex_table(["a", "b"], [["1"]], "ll")
    with pytest.raises(ValueError, match="align"):
        latex_table(["a"], [["1"]], "c")


def test_claims_and_parameters_carry_a_latex_table():
    c = Claims("6.4")
    c.fact("$G(s) = 1/(2s^2 + 5s + 200)$ & 50 % of it", holds=True,
           evidence="sympy: $1/(2s^2 + 5s + 200)$", stated="$1/(2s^2 + 5s + 200)$",
           source="text")
    tex = c._repr_mimebundle_()[0]["text/latex"]
    assert tex.startswith(LATEX_TABLE_MARK)
    assert r"$G(s) = 1/(2s^2 + 5s + 200)$ \& 50 \% of it" in tex
    assert len(_columns(_spec(tex))) == 6 and r"\emph{text}:" in tex
    P = Parameters("6.1")
    P.add("omega0", 20.0, "rad/s", "assumed", symbol=r"\omega_0", note="50% of E_0")
    ptex = P._repr_mimebundle_()[0]["text/latex"]
    assert r"$\omega_0$ & 20 & rad/s & assumed & 50\% of E\_0 \\" in ptex
    assert len(_columns(_spec(ptex))) == 5


@pytest.mark.skipif(shutil.which("xelatex") is None, reason="needs TeX Live's xelatex")
def test_the_latex_tables_compile_and_fit_the_line(tmp_path):
    long = "prose that wraps inside its cell rather than running off the page " * 3
    c = Claims("6.4")
    c.number("the settling time $t_s$ of the step response", 1.2, 1.2004, "s", rtol=1e-3,
             digits=4, source="text")
    c.fact(long, holds=True, evidence=long, source="own")
    P = Parameters("6.1")
    P.add("J", 2.0, "kg·m²", "assumed", symbol="J", note=long)
    tables = [Table(["h (s)", "note"], [["0.01", long], ["0.02", "$\\dot x$ & 5 %"]]),
              c._repr_mimebundle_()[0]["text/latex"], P._repr_mimebundle_()[0]["text/latex"]]
    body = "\n\n".join(t if isinstance(t, str) else t._repr_latex_() for t in tables)
    (tmp_path / "t.tex").write_text(
        "\\documentclass{report}\\usepackage{fontspec}\\setmainfont{FreeSerif}"
        "\\usepackage[letterpaper,margin=1in]{geometry}"  # the text width of make pdf
        "\\usepackage{amsmath,amssymb,booktabs,xltabular}\\begin{document}\n"
        + body + "\n\\end{document}\n", encoding="utf-8")
    run = subprocess.run(["xelatex", "-interaction=nonstopmode", "-halt-on-error", "t.tex"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    log = (tmp_path / "t.log").read_text(encoding="utf-8", errors="replace")
    assert run.returncode == 0, log[-2000:]
    assert "Overfull \\hbox" not in log, log
