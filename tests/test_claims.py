"""Tests of ch6.claims: pass/fail logic, rendering, machine-readable copy."""

import json

import pytest

from ch6.claims import METADATA_KEY, ClaimError, Claims, collect


def test_numeric_claims_pass_and_fail():
    c = Claims("6.22")
    c.number("final speed", 24.44, 24.4431, "m/s", atol=0.005, source="text")
    c.number("final speed (wrong)", 24.44, 24.46, "m/s", atol=0.005, source="text")
    c.number("relative", 400, 399.0, "J", rtol=0.01, source="text")
    assert [r["passed"] for r in c.records] == [True, False, True]
    with pytest.raises(ClaimError, match="1 of 3 claims fail") as e:
        c.check()
    assert "final speed (wrong)" in str(e.value)


def test_nan_never_passes():
    c = Claims("x")
    c.number("nan", 1.0, float("nan"), atol=1e9, source="text")
    assert not c.all_pass


def test_tolerance_required_and_empty_table_fails():
    c = Claims("x")
    with pytest.raises(ValueError, match="atol"):
        c.number("no tolerance", 1.0, 1.0, source="text")
    with pytest.raises(ClaimError, match="no claims"):
        c.check()


def test_rendering_is_fixed_precision_and_machine_readable(tmp_path):
    c = Claims("6.1")
    c.number("initial energy", 400, 400.00000001, "J", atol=1e-3, digits=4, source="text")
    c.fact("energy lost equals initial energy", True, "399.9999 J of 400 J", source="text")
    text = str(c)
    assert "400.0000 J" in text and "pass" in text
    data, meta = c._repr_mimebundle_()
    assert set(data) == {"text/plain", "text/html", "text/latex"} and set(meta) == {METADATA_KEY}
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
           evidence="sympy: $1/(2s^2 + 5s + 200)$ <ok>", stated="$1/(2s^2 + 5s + 200)$",
           source="text")
    page = c._repr_html_()
    assert "mathjax_process" in page
    assert r"\(G(s) = 1/(2s^2 + 5s + 200)\)" in page and "$" not in page
    assert "&lt;ok&gt;" in page and "<ok>" not in page
    assert "$1/(2s^2 + 5s + 200)$" in str(c)        # the plain text keeps what was written


def test_stated_whole_numbers_are_shown_in_full():
    c = Claims("6.19")
    c.number("J_c1", stated=14675760, computed=14675760.0, unit="kg·m²", atol=0.5, digits=0,
             source="text")
    c.number("omega_1(0)", stated=1.6824, computed=1.682428, unit="rad/s", atol=5e-5, source="text")
    assert [r["stated"] for r in c.records] == ["14675760 kg·m²", "1.6824 rad/s"]


def test_every_claim_says_what_it_rests_on():
    c = Claims("6.24")
    c.number("pulse duration", 0.107, 0.10695, "s", atol=5e-4, source="built-in",
             rests_on="K_q")
    c.number("peak", 2.47, 2.467, "cm", atol=0.005, source="text")
    c.finding("ODE4 error at h", 1.2e-7, "m", expected=0.0, against="closed form",
              atol=1e-6)
    c.fact("the peak grows with the pulse", True, "101 durations", source="text")
    c.fact("the exhaust unchokes", True, "at 0.35 s", source="own")
    recs = c.records
    assert [r["source"] for r in recs] == ["built-in", "text", "own", "text", "own"]
    assert recs[0]["rests_on"] == "K_q" and recs[1]["rests_on"] == ""
    # a finding of the page's own invents no stated value; its reference is shown
    assert recs[2]["stated"] == recs[4]["stated"] == "—"
    assert "vs 0.0000 m (closed form)" in recs[2]["computed"]
    assert c.counts() == {"text": 2, "built-in": 1, "own": 2}
    text, page = str(c), c._repr_html_()
    assert "built-in (K_q)" in text and "source" in text.splitlines()[0]
    assert 'class="ch6-source ch6-source-built-in"' in page and "ch6-claims-legend" in page
    c.check()


def test_a_source_is_required_and_checked():
    c = Claims("x")
    with pytest.raises(TypeError, match="source"):
        c.number("no source", 1.0, 1.0, atol=0.1)
    with pytest.raises(ValueError, match="give one of"):
        c.fact("bad source", True, "e", source="txt")
    with pytest.raises(ValueError, match="rests_on"):
        c.number("built-in needs its parameter", 1.0, 1.0, atol=0.1, source="built-in")
    with pytest.raises(ValueError, match="only for source='built-in'"):
        c.fact("text with rests_on", True, "e", source="text", rests_on="K_q")
    with pytest.raises(ValueError, match="finding"):
        c.number("own number with a stated value", 1.0, 1.0, atol=0.1, source="own")
    with pytest.raises(ValueError, match="no stated value"):
        c.fact("own fact with a stated value", True, "e", stated="yes", source="own")
    with pytest.raises(ValueError, match="against"):
        c.finding("finding without a reference", 1.0, expected=1.0, against="", atol=0.1)
    assert len(c) == 0


def test_a_finding_fails_when_it_disagrees_with_its_reference():
    c = Claims("x")
    c.finding("far off", 1.1, expected=1.0, against="closed form", atol=0.05)
    c.finding("nan", float("nan"), expected=1.0, against="closed form", atol=1e9)
    assert [r["passed"] for r in c.records] == [False, False]
    with pytest.raises(ClaimError, match=r"far off \[own\]"):
        c.check()
