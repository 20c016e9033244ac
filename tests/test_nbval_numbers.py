"""Stored numbers are compared as numbers (tools/nbval_ch6.py, issue 21).

A fresh value passes if it is within ``RELATIVE_TOLERANCE`` of the stored one or within
one unit of the last printed digit; the text around the numbers must not change. The
end-to-end run through nbval is in ``test_nbval_figures.py``.
"""

from __future__ import annotations

import copy

import pytest
from nbformat import from_dict

import nbval_ch6
from nbval_ch6 import compare_numbers, compare_text, harmonise


@pytest.mark.parametrize("stored, computed", [
    ("80.49", "80.50"),                    # one unit in the last digit
    ("80.49", "80.48"),
    ("650", "651"),
    ("6.330959898e-08", "6.330959967e-08"),  # 1e-8 relative
    ("2223.819329", "2223.819361"),        # 1.4e-8 relative
    ("7,991,062.803", "7,991,062.804"),
    ("-0.00", "0.00"),
    ("\u22121.5", "-1.5"),                 # U+2212 minus as the book prints it
    ("1e-04", "0.0001"),
])
def test_agreeing_numbers_pass(stored, computed):
    assert compare_numbers(stored, computed) is None


@pytest.mark.parametrize("stored, computed", [
    ("80.49", "80.60"),                    # eleven units in the last digit
    ("650", "660"),                        # the 6.13 chatter count of issue 21
    ("2223.819329", "2224.041711"),        # 1e-4 relative
    ("1.0000", "1.0100"),
    ("3", "-3"),
])
def test_numbers_beyond_the_tolerance_fail(stored, computed):
    why = compare_numbers(stored, computed)
    assert why and f"{stored} became {computed}" in why and "tolerance" in why


def test_the_tolerance_is_relative_for_many_digits():
    x = 2223.819329
    assert compare_numbers(f"{x:.6f}", f"{x * (1 + 0.9e-6):.6f}") is None
    assert compare_numbers(f"{x:.6f}", f"{x * (1 + 1.1e-6):.6f}") is not None
    assert nbval_ch6.RELATIVE_TOLERANCE == 1e-6


def test_the_text_around_numbers_must_be_identical():
    assert compare_text("err 1.25 m in 3 s", "err 1.25 m in 3 s") == []
    assert compare_text("err 1.25 m in 3 s", "err 1.26 m in 3 s") == []
    assert compare_text("speed 24.44 m/s", "speeds 24.44 m/s") is None
    assert compare_text("a 1 b 2", "a 1 b") is None          # a number went missing
    assert compare_text("x1 = 2", "x2 = 2") is None          # digits inside names are text
    assert compare_text("p6_27", "p6_28") is None
    assert compare_text("width 12px", "width 13px") is None  # a number touching a unit
    bad = compare_text("<td>80.49</td><td>3.99</td>", "<td>80.49</td><td>4.99</td>")
    assert bad == ["3.99 became 4.99 (a difference of 1; tolerance 0.01)"]


def _stream(text):
    return from_dict({"output_type": "stream", "name": "stdout", "text": text})


def _display(plain, html=None, metadata=None):
    data = {"text/plain": plain}
    if html is not None:
        data["text/html"] = html
    return from_dict({"output_type": "display_data", "data": data,
                      "metadata": metadata or {}})


def test_harmonise_takes_the_stored_text_where_numbers_agree():
    stored = [_stream("err 6.330959898e-08\n"), _display("80.49", "<td>80.49</td>")]
    fresh = [_stream("err 6.330959967e-08\n"), _display("80.50", "<td>80.50</td>")]
    out, problems = harmonise(copy.deepcopy(fresh), stored)
    assert problems == []
    assert out[0]["text"] == stored[0]["text"]
    assert out[1]["data"] == stored[1]["data"]
    assert fresh[0]["text"] == "err 6.330959967e-08\n"   # the input is not changed


def test_harmonise_keeps_what_differs_and_says_which_number():
    stored = [_stream("count 650\n")]
    fresh = [_stream("count 660\n")]
    out, problems = harmonise(fresh, stored)
    assert out[0]["text"] == "count 660\n"
    assert problems == ["stdout: 650 became 660 (a difference of 10; tolerance 1)"]
    # a different number of outputs is left to nbval's own report
    assert harmonise(fresh + fresh, stored) == (fresh + fresh, [])


def test_metadata_numbers_are_compared_as_numbers():
    rec = {"ch6.claims": {"claims": [{"computed": "7991062.803", "passed": True}]}}
    near = copy.deepcopy(rec)
    near["ch6.claims"]["claims"][0]["computed"] = "7991062.804"
    far = copy.deepcopy(rec)
    far["ch6.claims"]["claims"][0]["computed"] = "7991162.803"
    flipped = copy.deepcopy(rec)
    flipped["ch6.claims"]["claims"][0]["passed"] = False
    stored = [_display("t", metadata=rec)]
    assert nbval_ch6.compare_extras([_display("t", metadata=near)], stored) == []
    for other in (far, flipped):
        assert any("'ch6.claims' differs" in p
                   for p in nbval_ch6.compare_extras([_display("t", metadata=other)], stored))
