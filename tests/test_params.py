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
