"""Computed numbers for the prose of a page: glued, never typed.

A sentence that quotes a result ("the split locks at 8,509 Pa") must say what the code
computed, after every re-run. :func:`glue` stores a number under a name in the cell's
output, the way myst-nb's own ``glue`` does, and the prose, a figure caption or the
claims of another page shows it with a format::

    glue("split", p1 - p2)              # in a code cell

    The split locks at {glue:text}`split:,.0f` Pa.      <- in a Markdown cell

The stored text is the number to ``significant`` digits, trailing zeros kept
(``glue("rate", 652.3, significant=2)`` stores ``6.5e+02``): the precision the quantity
has, not a blanket one. The default, 7, is what the book's comparison of stored outputs
holds a number to (a relative 1e-6, ``tools/nbval_ch6.py``); give fewer digits for a
quantity that round-off moves more (an error against a reference, a count of chatter
sign changes, anything downstream of an adaptive solver) and more only for one that
holds them on every machine (``tools/check_portable.py`` tells). The comparison allows
one unit in the last stored digit, so a value next to a rounding boundary still passes
on another CPU. A test checks that no prose format shows more digits than the value
stores. Nothing is displayed in the page (myst-nb's ``display=False``).

Another page quotes it as ``{glue:text}`problems/p6_27_....ipynb::split:,.0f```
(myst-nb's ``path::key``).
"""

from __future__ import annotations

import math
import numbers
from typing import Any

__all__ = ["glue", "glue_markdown", "GLUE_PREFIX", "SIGNIFICANT", "glued_text",
           "glued_value"]

#: The MIME prefix myst-nb gives an output glued with ``display=False``.
GLUE_PREFIX = "application/papermill.record/"

#: The significant digits :func:`glue` stores by default.
SIGNIFICANT = 7


def glued_text(value: Any, significant: int = SIGNIFICANT) -> str:
    """The text :func:`glue` stores: an ``int`` in full, a ``float`` to ``significant``
    digits with its trailing zeros (so the text says its precision), a ``str`` quoted.
    myst-nb reads it back with :func:`ast.literal_eval` before applying the prose's
    format.

    >>> import numpy as np
    >>> glued_text(2 / 3), glued_text(0.5), glued_text(652.3, significant=2)
    ('0.6666667', '0.5000000', '6.5e+02')
    >>> glued_text(np.int64(25000)), glued_text(np.float64(7987596.049), significant=10)
    ('25000', '7987596.049')
    """
    stored = glued_value(value, significant)
    if isinstance(stored, float):
        return f"{stored:#.{significant}g}"
    return repr(stored)


def glued_value(value: Any, significant: int = SIGNIFICANT) -> int | float | str:
    """The value :func:`glue` stores: a Python ``int``, a ``float`` rounded to
    ``significant`` digits, or a ``str`` as it is.

    >>> import numpy as np
    >>> glued_value(2 / 3)
    0.6666667
    >>> glued_value(np.int64(25000)), glued_value(np.float64(7987596.049), 10)
    (25000, 7987596.049)
    """
    if isinstance(value, str):
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"glue a number or a string, not {type(value).__name__} "
                        f"({value!r}); for an array, glue the element you quote")
    if isinstance(value, numbers.Integral):
        return int(value)
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"cannot glue {x!r}: the prose would quote a number that is not "
                         "finite (look at the computation that produced it)")
    if not (isinstance(significant, int) and 1 <= significant <= 17):
        raise ValueError(f"significant={significant!r}: give a whole number from 1 to 17")
    return float(f"{x:.{significant}g}")


def glue(name: str, value: Any, *, significant: int = SIGNIFICANT) -> None:
    """Store ``value`` under ``name`` for ``{glue:text}`name:<format>``` in the prose.

    The output has the form myst-nb's ``glue(name, value, display=False)`` writes (a
    ``text/plain`` under its record prefix and the ``scrapbook`` metadata), with the
    value to its precision by :func:`glued_text`.
    """
    if not (isinstance(name, str) and name and name.replace("_", "").replace("-", "")
            .isalnum()):
        raise ValueError(f"glue name {name!r}: use letters, digits, '_' and '-' only "
                         "(it is written in the prose as {glue:text}`name:.3f`)")
    from IPython.display import display

    display({GLUE_PREFIX + "text/plain": glued_text(value, significant)}, raw=True,
            metadata={"scrapbook": {"name": name, "mime_prefix": GLUE_PREFIX}})


def glue_markdown(name: str, text: str) -> None:
    """Store the Markdown ``text`` under ``name`` for ``{glue:md}`name:myst``` in the
    prose or a figure caption (``:myst``, so that its ``$...$`` is typeset): a phrase
    the code computes, such as what a caption says about a diagram's blocks
    (``ch6.diagram.Diagram.words``).

    The output has the form of myst-nb's ``glue(name, Markdown(text), display=False)``:
    a ``text/markdown`` under its record prefix, and a ``text/plain`` that is the same
    text (myst-nb's is the object's repr).
    """
    if not (isinstance(name, str) and name and name.replace("_", "").replace("-", "")
            .isalnum()):
        raise ValueError(f"glue name {name!r}: use letters, digits, '_' and '-' only "
                         "(it is written in the prose as {glue:md}`name:myst`)")
    if not isinstance(text, str) or not text.strip():
        raise TypeError(f"glue_markdown({name!r}, ...): give the Markdown as a non-empty "
                        f"string, not {text!r}")
    from IPython.display import display

    display({GLUE_PREFIX + "text/markdown": text, GLUE_PREFIX + "text/plain": text},
            raw=True, metadata={"scrapbook": {"name": name, "mime_prefix": GLUE_PREFIX}})
