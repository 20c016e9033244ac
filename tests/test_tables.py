import pytest

from ch6.tables import Table, html_cell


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


def test_numbers_are_refused_so_formats_stay_fixed():
    with pytest.raises(TypeError, match="fixed precision"):
        Table(["x"], [[0.1]])


def test_row_length_and_align_are_checked():
    with pytest.raises(ValueError, match="row 0 has 1 cells for 2 columns"):
        Table(["a", "b"], [["1"]])
    with pytest.raises(ValueError, match="align"):
        Table(["a"], [["1"]], align="c")
