"""pytest plugin for the book's nbval run: numbers compared as numbers, figures and ch6
metadata compared too.

nbval compares a fresh run's outputs with the stored ones character by character, and it
skips ``image/png`` (unless nbdime is used) and every output's ``metadata``. This plugin
(loaded by the root ``conftest.py``; elsewhere ``-p nbval_ch6`` with ``tools/`` on
``sys.path``) changes nbval's comparison of each cell:

* **Numbers.** In every text an output stores (stdout, ``text/plain``, ``text/html``
  tables, ``text/latex``, SVG, glue records, the ch6 metadata) each number is compared
  with its fresh value as a number (:func:`compare_text`): it passes when the two differ
  by at most ``RELATIVE_TOLERANCE`` of their size or by one unit in the last digit either
  one prints, whichever is larger (80.49 against 80.50 passes, against 80.60 fails). The
  text around the numbers must be identical. The last digits of a float differ between
  machines (BLAS kernels, numpy's SIMD paths), so a character-by-character comparison
  would fail on a machine other than the one that stored the notebook; a number that
  moves by more than this is not reproducible and must not be printed at that precision
  (``tools/check_portable.py`` finds such numbers).

* **Figures.** The ``image/png`` outputs of the cell are compared in order: a stored figure
  that is missing, extra, edited or swapped with another fails the cell. Identical bytes
  pass at once; otherwise both PNGs are decoded and compared pixel by pixel, allowing a
  small tolerance (root-mean-square difference at most ``RMS_TOLERANCE`` on the 0-255
  scale, and at most ``STRONG_FRACTION`` of the pixels differing by more than
  ``STRONG_LEVEL``), so that a rendering difference of a few anti-aliased pixels on
  another machine does not fail, but any changed curve, label or layout does.
* **Metadata.** The output-metadata keys in ``METADATA_KEYS`` (the claims records of
  ``ch6.claims`` and the diagram description of ``ch6.diagram``) must equal the stored
  ones, output by output.
* **Timings.** The wall time of each notebook of the book that ran completely (kernel
  start to shutdown) is merged into ``_build/timings.json`` (see ``ch6_timings``).

It works under pytest-xdist (``-n 2 --dist loadfile``: each notebook runs in one worker,
cells in order), since every worker loads it.
"""

from __future__ import annotations

import base64
import copy
import io
import json
import re
import time
from collections import defaultdict
from decimal import Decimal, InvalidOperation
from pathlib import Path

import numpy as np
import pytest

from ch6.claims import METADATA_KEY as CLAIMS_KEY
from ch6.diagram import METADATA_KEY as DIAGRAM_KEY
from ch6.params import METADATA_KEY as PARAMETERS_KEY
from ch6_timings import ROOT, record_timings

#: A stored number passes if the fresh one is within this fraction of its size (or within
#: one unit of the last printed digit, if that is larger): see :func:`compare_numbers`.
RELATIVE_TOLERANCE = 1e-6
#: Output-metadata keys that must match the stored notebook (nbval skips all metadata): the
#: claims, diagram and parameter records as the package names them, and "scrapbook", the
#: name under which ch6.prose.glue (as myst-nb's glue) stores a number for the prose.
METADATA_KEYS = (CLAIMS_KEY, DIAGRAM_KEY, PARAMETERS_KEY, "scrapbook")
#: Largest root-mean-square pixel difference (0-255 scale, over RGBA) that still passes.
RMS_TOLERANCE = 1.0
#: A pixel differs strongly if some channel differs by more than this (0-255) ...
STRONG_LEVEL = 64
#: ... and at most this fraction of the pixels may differ strongly.
STRONG_FRACTION = 1e-4


def _b64(value) -> str:
    text = "".join(value) if isinstance(value, list) else str(value)
    return "".join(text.split())


def decode_png(value) -> np.ndarray:
    """The pixels (height, width, 4) of a base64 PNG as stored in a notebook."""
    from PIL import Image

    raw = base64.b64decode(_b64(value), validate=True)
    with Image.open(io.BytesIO(raw)) as img:
        if img.format != "PNG":
            raise ValueError(f"not a PNG but {img.format}")
        return np.asarray(img.convert("RGBA"), dtype=np.int16)


def compare_png(stored, computed) -> str | None:
    """None if the two base64 PNGs show the same picture (within tolerance), else why not."""
    if _b64(stored) == _b64(computed):
        return None
    try:
        ref = decode_png(stored)
    except Exception as exc:  # PIL raises SyntaxError for a bad checksum, among others
        return f"the stored image is not a valid PNG ({type(exc).__name__}: {exc})"
    try:
        new = decode_png(computed)
    except Exception as exc:  # pragma: no cover - a kernel that sends broken PNGs
        return f"the computed image is not a valid PNG ({type(exc).__name__}: {exc})"
    if ref.shape != new.shape:
        return (f"the image size differs: stored {ref.shape[1]}x{ref.shape[0]} px, "
                f"computed {new.shape[1]}x{new.shape[0]} px")
    diff = np.abs(ref - new)
    rms = float(np.sqrt(np.mean(diff.astype(float) ** 2)))
    strong = float(np.mean(diff.max(axis=-1) > STRONG_LEVEL))
    if rms > RMS_TOLERANCE or strong > STRONG_FRACTION:
        return (f"the pictures differ: RMS pixel difference {rms:.2f} (tolerance "
                f"{RMS_TOLERANCE}), {strong:.3%} of pixels differ by more than "
                f"{STRONG_LEVEL} levels (tolerance {STRONG_FRACTION:.3%})")
    return None


# --- numbers in text ------------------------------------------------------------------------

#: A number as printed: optional sign (ASCII or U+2212), digits with optional thousands
#: commas, optional decimals and exponent. It must not touch a letter, digit, "_" or "."
#: on either side, so names such as ``x1``, ``p6_27`` or ``12px`` stay text.
NUMBER = re.compile(
    r"(?<![\w.])[-+\u2212]?"
    r"(?:(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d*)?|\.\d+)"
    r"(?:[eE][-+]?\d+)?"
    r"(?![\w])")


def _decimal(token: str) -> Decimal:
    return Decimal(token.replace(",", "").replace("\u2212", "-"))


def compare_numbers(stored: str, computed: str) -> str | None:
    """None if two printed numbers agree, else why not.

    They agree if they differ by at most ``RELATIVE_TOLERANCE`` times the larger of the
    two, or by at most one unit in the last digit that either one prints (``80.49``:
    0.01; ``1.2e-08``: 1e-09; ``650``: 1), whichever is larger. Decimal arithmetic, so
    the unit itself is exact.

    >>> compare_numbers("80.49", "80.50") is None, compare_numbers("80.49", "80.60")
    (True, '80.49 became 80.60 (a difference of 0.11; tolerance 0.01)')
    >>> compare_numbers("6.330959898e-08", "6.330959967e-08") is None
    True
    """
    try:
        a, b = _decimal(stored), _decimal(computed)
    except InvalidOperation:  # pragma: no cover - NUMBER only matches valid numbers
        return None if stored == computed else f"{stored} became {computed}"
    unit = max(Decimal(1).scaleb(a.as_tuple().exponent),
               Decimal(1).scaleb(b.as_tuple().exponent))
    tol = max(Decimal(repr(RELATIVE_TOLERANCE)) * max(abs(a), abs(b)), unit)
    diff = abs(a - b)
    if diff <= tol:
        return None
    return (f"{stored} became {computed} (a difference of {float(diff):.3g}; "
            f"tolerance {float(tol):.3g})")


def compare_text(stored: str, computed: str) -> list[str] | None:
    """Compare two texts with their numbers as numbers (see :func:`compare_numbers`).

    Returns None if the text between the numbers differs (the caller reports the texts
    themselves), else the list of numbers that differ beyond the tolerance (empty: the
    texts agree).

    >>> compare_text("err 1.25 m in 3 s", "err 1.26 m in 3 s")
    []
    >>> compare_text("err 1.25 m", "err 1.25 mm") is None
    True
    >>> compare_text("P = 7,991,062.803 Pa", "P = 7,991,080.000 Pa")
    ['7,991,062.803 became 7,991,080.000 (a difference of 17.2; tolerance 7.99)']
    """
    if stored == computed:
        return []
    old, new = NUMBER.split(stored), NUMBER.split(computed)
    old_nums, new_nums = NUMBER.findall(stored), NUMBER.findall(computed)
    if old != new or len(old_nums) != len(new_nums):
        return None
    return [why for a, b in zip(old_nums, new_nums) if (why := compare_numbers(a, b))]


def _joined(value):
    return "".join(value) if isinstance(value, list) else value


def harmonise(computed: list, stored: list) -> tuple[list, list[str]]:
    """The computed outputs with every text that agrees with the stored one as numbers
    replaced by the stored text (so nbval's exact comparison then passes it), and the
    numbers that differ beyond the tolerance (for the failure message).

    Images are left to :func:`compare_extras`; outputs are paired in order, and nothing is
    replaced where the number or kinds of outputs differ (nbval then reports that).
    """
    if len(computed) != len(stored):
        return computed, []
    out, problems = [], []
    for new, ref in zip(computed, stored):
        new = copy.deepcopy(new)
        if new.get("output_type") != ref.get("output_type"):
            out.append(new)
            continue
        fields = []
        if new.get("output_type") == "stream" and new.get("name") == ref.get("name"):
            fields.append((new, ref, "text", new.get("name")))
        for key in set(new.get("data", {})) & set(ref.get("data", {})):
            if not key.startswith("image/") or key == "image/svg+xml":
                fields.append((new["data"], ref["data"], key, key))
        for target, source, key, label in fields:
            a, b = _joined(source[key]), _joined(target[key])
            if not (isinstance(a, str) and isinstance(b, str)):
                continue
            found = compare_text(a, b)
            if found == []:
                target[key] = source[key]
            elif found:
                problems.extend(f"{label}: {why}" for why in found)
        out.append(new)
    return out, problems


def _canonical(value) -> str:
    return json.dumps(value, sort_keys=True, ensure_ascii=False, default=str)


def compare_extras(computed: list, stored: list) -> list[str]:
    """What nbval does not compare: figures and ch6 metadata. Returns the differences."""
    problems = []
    new_png = [o["data"]["image/png"] for o in computed if "image/png" in o.get("data", {})]
    ref_png = [o["data"]["image/png"] for o in stored if "image/png" in o.get("data", {})]
    if len(new_png) != len(ref_png):
        problems.append(f"the stored cell has {len(ref_png)} figure(s) (image/png), the run "
                        f"produced {len(new_png)}: re-execute the notebook (make execute)")
    else:
        for i, (ref, new) in enumerate(zip(ref_png, new_png), start=1):
            why = compare_png(ref, new)
            if why:
                problems.append(f"figure {i} of {len(ref_png)} in this cell: {why}")
    for key in METADATA_KEYS:
        new_md = [_canonical(o["metadata"][key]) for o in computed
                  if key in (o.get("metadata") or {})]
        ref_md = [_canonical(o["metadata"][key]) for o in stored
                  if key in (o.get("metadata") or {})]
        if len(new_md) != len(ref_md) or any(
                compare_text(r, n) != [] for r, n in zip(ref_md, new_md)):
            problems.append(f"output metadata {key!r} differs from the stored notebook:\n"
                            f"  stored:   {_short(ref_md)}\n  computed: {_short(new_md)}")
    return problems


def _short(values: list[str], width: int = 600) -> str:
    text = "[" + ", ".join(values) + "]"
    return text if len(text) <= width else text[:width] + " ..."


def _patch_nbval() -> None:
    try:
        from nbval.plugin import IPyNbCell
    except ImportError:  # pragma: no cover - nbval is in the test extra
        return
    if getattr(IPyNbCell, "_ch6_extras", False):
        return
    original = IPyNbCell.compare_outputs

    def compare_outputs(self, test, ref, skip_compare=None):
        test, numbers = harmonise(test, ref)
        if not original(self, test, ref, skip_compare):
            if numbers:
                self.comparison_traceback.append(
                    "numbers beyond the tolerance (relative "
                    f"{RELATIVE_TOLERANCE:g}, or one unit in the last printed digit):")
                self.comparison_traceback.extend(f"  {n}" for n in numbers)
            return False
        problems = compare_extras(test, ref)
        if problems:
            self.comparison_traceback.extend(problems)
            return False
        return True

    IPyNbCell.compare_outputs = compare_outputs
    IPyNbCell._ch6_extras = True


# --- timings ----------------------------------------------------------------------------

_collected: dict[Path, int] = defaultdict(int)
_ran: dict[Path, int] = defaultdict(int)
_seconds: dict[Path, float] = defaultdict(float)


def _is_cell(item) -> bool:
    return type(item).__name__ == "IPyNbCell" and str(item.path).endswith(".ipynb")


def pytest_configure(config):
    _patch_nbval()


def pytest_collection_modifyitems(session, config, items):
    for item in items:
        if _is_cell(item):
            _collected[Path(item.path)] += 1


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    if not _is_cell(item):
        return (yield)
    start = time.perf_counter()
    try:
        return (yield)
    finally:
        path = Path(item.path)
        _seconds[path] += time.perf_counter() - start
        _ran[path] += 1


def pytest_sessionfinish(session, exitstatus):
    book = (ROOT / "book").resolve()
    done = {p: s for p, s in _seconds.items()
            if _ran[p] == _collected.get(p) and book in p.resolve().parents}
    if done:
        try:
            record_timings(done)
        except OSError:  # a read-only checkout: timings are a convenience
            pass


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    """One line per notebook whose stored outputs no longer match: what to do about it."""
    failed = sorted({Path(rep.fspath) for rep in terminalreporter.stats.get("failed", [])
                     if str(rep.fspath).endswith(".ipynb")})
    if not failed:
        return
    terminalreporter.section("stored notebook outputs differ")
    for path in failed:
        try:
            rel = path.resolve().relative_to(ROOT).as_posix()
        except ValueError:
            rel = str(path)
        terminalreporter.write_line(
            f"{rel}: if you changed it on purpose, re-execute it with `make execute NB={rel}` "
            f"and commit it; otherwise discard your change with `git checkout -- {rel}`.")
