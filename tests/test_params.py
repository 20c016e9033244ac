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
