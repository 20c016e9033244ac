"""Tests of ch6.prose: numbers glued for the prose, stable and in myst-nb's format."""

import numpy as np
import pytest
from IPython.core.displaypub import DisplayPublisher
from IPython.core.interactiveshell import InteractiveShell
from myst_nb import glue as myst_glue
from myst_nb.core.variables import format_plain_text

from ch6.prose import GLUE_PREFIX, glue, glued_text, glued_value


@pytest.fixture
def published():
    shell = InteractiveShell.instance()
    seen = []

    class Capture(DisplayPublisher):
        def publish(self, data, metadata=None, **kwargs):
            seen.append((data, metadata))

    old, shell.display_pub = shell.display_pub, Capture()
    yield seen
    shell.display_pub = old


def test_glue_writes_what_myst_nb_writes(published):
    myst_glue("split", 8509.25, display=False)
    glue("split", 8509.25)
    (theirs, their_meta), (ours, meta) = published
    assert meta == their_meta == {"scrapbook": {"name": "split", "mime_prefix": GLUE_PREFIX}}
    assert list(ours) == list(theirs) == [GLUE_PREFIX + "text/plain"]
    # the same number, written to its precision (7 significant digits by default) ...
    assert theirs[GLUE_PREFIX + "text/plain"] == "8509.25"
    assert ours[GLUE_PREFIX + "text/plain"] == "8509.250"
    # ... which the role {glue:text}`split:,.0f` formats as it formats myst-nb's
    for fmt, shown in ((",.0f", "8,509"), (".2f", "8509.25"), (".3g", "8.51e+03")):
        assert format_plain_text(ours[GLUE_PREFIX + "text/plain"], fmt) == shown


def test_stored_value_is_stable_against_round_off(published):
    a = 0.1 + 0.2             # 0.30000000000000004
    b = 0.3
    assert glued_value(a) == glued_value(b) == 0.3
    glue("x", np.float64(a))
    glue("n", np.int64(25000))
    assert published[0][0][GLUE_PREFIX + "text/plain"] == "0.3000000"  # not np.float64(...)
    assert published[1][0][GLUE_PREFIX + "text/plain"] == "25000"
    assert glued_value(7987596.04912345, significant=7) == 7987596.0
    # a coarse quantity says its precision, so the comparison allows a unit of its last
    # digit: 650 and 660 sign changes per second both pass against a stored 6.5e+02
    assert glued_text(652.3, significant=2) == "6.5e+02"
    assert format_plain_text("6.5e+02", ".0f") == "650"
    assert glued_text(1e-12, significant=3) == "1.00e-12"
    assert glued_value("P1 = 7.99 MPa") == "P1 = 7.99 MPa"


@pytest.mark.parametrize("bad, error, match", [
    (float("nan"), ValueError, "not finite"),
    (np.inf, ValueError, "not finite"),
    (True, TypeError, "a number or a string"),
    (np.array([1.0, 2.0]), TypeError, "for an array"),
    (None, TypeError, "a number or a string"),
])
def test_bad_values_are_refused(bad, error, match):
    with pytest.raises(error, match=match):
        glued_value(bad)


def test_bad_names_and_digits_are_refused():
    with pytest.raises(ValueError, match="letters, digits"):
        glue("two words", 1.0)
    with pytest.raises(ValueError, match="significant"):
        glued_value(1.0, significant=0)


def test_glue_markdown_writes_what_the_md_role_reads(published):
    from ch6.prose import glue_markdown

    glue_markdown("blk", "Gain $1/m$")
    (data, meta), = published
    assert meta == {"scrapbook": {"name": "blk", "mime_prefix": GLUE_PREFIX}}
    assert data == {GLUE_PREFIX + "text/markdown": "Gain $1/m$",
                    GLUE_PREFIX + "text/plain": "Gain $1/m$"}
    with pytest.raises(ValueError, match="letters, digits"):
        glue_markdown("a b", "x")
    with pytest.raises(TypeError, match="non-empty string"):
        glue_markdown("blk", 3.0)
