"""Tests of ch6.params: provenance, attribute access, rendering, errors."""

import pytest

from ch6.params import Parameters


def test_parameters():
    P = Parameters("6.1")
    P.add("J", 2.0, "kg·m²", "assumed", symbol="J", note="tuned")
    P.add("omega0", 20.0, "rad/s", "assumed", symbol=r"\omega_0")
    P.derive("E0", 0.5 * P.J * P.omega0**2, "J", symbol="E_0")
    assert P.E0 == 400.0 and P["E0"].provenance == "derived"
    assert "derived" in str(P) and r"\(\omega_0\)" in P._repr_html_()
    with pytest.raises(ValueError, match="provenance"):
        P.add("b", 1.0, "", "guessed")
    with pytest.raises(ValueError, match="already"):
        P.add("J", 1.0, "", "stated")
    with pytest.raises(AttributeError, match="no parameter"):
        P.missing


def test_whole_numbers_are_shown_in_full_others_to_six_digits():
    P = Parameters("6.19")
    P.add("J", 14675760.0, "kg·m²", "stated")
    P.add("x", 0.23809523809, "H", "derived")
    P.add("top", float("inf"), "m", "assumed")
    assert [p.value_text() for p in P] == ["14675760", "0.238095", "inf"]


def test_matrix_of_keeps_each_entrys_expression():
    import sympy as sp
    from ch6.params import matrix_of
    P = Parameters("m")
    P.add("m1", 2.0, "kg", "assumed")
    P.add("k", 8.0, "N/m", "assumed")
    P.add("b", 1.0, "N·s/m", "assumed")
    m1, k, b = sp.symbols("m_1 k b", positive=True)
    A = matrix_of(sp.Matrix([[0, 1], [-k / m1, -b / m1]]), {m1: P.m1, k: P.k, b: P.b})
    assert A == [[0.0, 1.0], [-4.0, -0.5]]
    assert [type(x).__name__ for x in A[1]] == ["Value", "Value"]
    assert [A[1][0].expr, A[1][1].expr] == ["-k/m1", "-b/m1"]
    assert type(A[0][0]) is float
    with pytest.raises(ValueError, match=r"entry \(1, 1\) = k has no value for k"):
        matrix_of(sp.Matrix([[k]]), {m1: P.m1})
