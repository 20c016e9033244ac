"""Tests of ch6.claims: pass/fail logic, rendering, machine-readable copy."""

import json

import pytest

from ch6.claims import METADATA_KEY, ClaimError, Claims, collect


def test_numeric_claims_pass_and_fail():
    c = Claims("6.22")
    c.number("final speed", 24.44, 24.4431, "m/s", atol=0.005)
    c.number("final speed (wrong)", 24.44, 24.46, "m/s", atol=0.005)
    c.number("relative", 400, 399.0, "J", rtol=0.01)
    assert [r["passed"] for r in c.records] == [True, False, True]
    with pytest.raises(ClaimError, match="1 of 3 claims fail") as e:
        c.check()
    assert "final speed (wrong)" in str(e.value)


def test_nan_never_passes():
    c = Claims("x")
    c.number("nan", 1.0, float("nan"), atol=1e9)
    assert not c.all_pass


def test_tolerance_required_and_empty_table_fails():
    c = Claims("x")
    with pytest.raises(ValueError, match="atol"):
        c.number("no tolerance", 1.0, 1.0)
    with pytest.raises(ClaimError, match="no claims"):
        c.check()


def test_rendering_is_fixed_precision_and_machine_readable(tmp_path):
    c = Claims("6.1")
    c.number("initial energy", 400, 400.00000001, "J", atol=1e-3, digits=4)
    c.fact("energy lost equals initial energy", True, "399.9999 J of 400 J")
    text = str(c)
    assert "400.0000 J" in text and "pass" in text
    data, meta = c._repr_mimebundle_()
    assert set(data) == {"text/plain", "text/html"} and set(meta) == {METADATA_KEY}
    assert "<table" in data["text/html"]
    nb = {"cells": [{"cell_type": "code", "outputs": [{"output_type": "display_data", "data": data,
                                                        "metadata": meta}]}]}
    p = tmp_path / "p.ipynb"
    p.write_text(json.dumps(nb))
    rows = collect([p])
    assert len(rows) == 2 and rows[0]["problem"] == "6.1" and rows[0]["notebook"] == "p.ipynb"
    c.check()


def test_html_typesets_inline_math_and_escapes_the_rest():
    c = Claims("6.4")
    c.fact("$G(s) = 1/(2s^2 + 5s + 200)$ from the law", holds=True,
           evidence="sympy: $1/(2s^2 + 5s + 200)$ <ok>", stated="$1/(2s^2 + 5s + 200)$")
    page = c._repr_html_()
    assert "mathjax_process" in page
    assert r"\(G(s) = 1/(2s^2 + 5s + 200)\)" in page and "$" not in page
    assert "&lt;ok&gt;" in page and "<ok>" not in page
    assert "$1/(2s^2 + 5s + 200)$" in str(c)        # the plain text keeps what was written


def test_stated_whole_numbers_are_shown_in_full():
    c = Claims("6.19")
    c.number("J_c1", stated=14675760, computed=14675760.0, unit="kg·m²", atol=0.5, digits=0)
    c.number("omega_1(0)", stated=1.6824, computed=1.682428, unit="rad/s", atol=5e-5)
    assert [r["stated"] for r in c.records] == ["14675760 kg·m²", "1.6824 rad/s"]
