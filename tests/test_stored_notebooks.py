"""The stored notebooks of the book, read as JSON (nothing is executed).

* Claims are gated here, not by each notebook's own ``claims.check()``: every problem
  notebook must store a claims record (output metadata ``ch6.claims``) and every stored
  claim must have passed (issue 6, item 2).
* No notebook stores wall times, or stream output split into chunks (issue 6, item 3).
* Every code line and shown printed line is at most 88 columns; no notebook stores
  stderr, an error or a machine path (issue 7, item 6).
* Every claim says what it rests on (``source``: text, built-in, own), and no computed
  number is typed into the prose, a caption or an alt text: it is glued (issue 14).

The mutation tests build broken copies of a stored notebook and expect each check to
fail, so the checks are known to be able to fail.
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import pytest

import notebook_checks as nc

ROOT = Path(__file__).resolve().parents[1]

NOTEBOOKS = nc.notebooks()
PROBLEMS = nc.problem_notebooks()
REFERENCE = ROOT / "book" / "problems" / "p6_03_mass_damper_pulse.ipynb"
PAGES = sorted((ROOT / "book").glob("*.md"))
#: What a page that reports on the problems may quote: their parameters and the text's
#: stated values.
REPORTED = set().union(*(set().union(*nc.allowed_numbers(p)) for p in PROBLEMS))


def _id(path: Path) -> str:
    return path.relative_to(ROOT / "book").as_posix()


def test_the_book_has_problem_notebooks():
    assert len(PROBLEMS) >= 9 and REFERENCE in PROBLEMS


@pytest.mark.parametrize("path", PROBLEMS, ids=_id)
def test_stored_claims_hold(path):
    problems = nc.claims_problems(path)
    assert not problems, f"{_id(path)}:\n" + "\n".join(problems)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_id)
def test_lines_fit_88_columns(path):
    problems = nc.width_problems(path)
    assert not problems, f"{_id(path)}: {len(problems)} line(s) wider than 88:\n" + "\n".join(
        problems[:20])


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_id)
def test_no_stderr_errors_or_machine_paths(path):
    problems = nc.hygiene_problems(path)
    assert not problems, f"{_id(path)}:\n" + "\n".join(problems)


@pytest.mark.parametrize("path", NOTEBOOKS + PAGES, ids=_id)
def test_computed_numbers_in_prose_are_glued(path):
    extra = set() if path in PROBLEMS else REPORTED
    problems = nc.typed_number_problems(path, extra)
    assert not problems, f"{_id(path)}: {len(problems)} typed number(s):\n" + "\n".join(
        problems)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_id)
def test_no_timings_and_no_split_streams_are_stored(path):
    nb = json.loads(path.read_text(encoding="utf-8"))
    assert "execution_seconds" not in nb["metadata"].get("ch6", {}), \
        "wall times belong in _build/timings.json, not in the notebook"
    for i, cell in enumerate(nb["cells"]):
        outs = cell.get("outputs", [])
        for a, b in zip(outs, outs[1:]):
            assert not (a["output_type"] == b["output_type"] == "stream"
                        and a["name"] == b["name"]), \
                f"cell {i}: consecutive {a['name']} chunks (save with make execute)"


# --- mutation tests: the checks above can fail ---------------------------------------------

@pytest.fixture
def reference() -> dict:
    return json.loads(REFERENCE.read_text(encoding="utf-8"))


def _write(tmp_path: Path, nb: dict) -> Path:
    # keep the problem number in the name: the records must belong to it
    path = tmp_path / REFERENCE.name
    path.write_text(json.dumps(nb, ensure_ascii=False, indent=1), encoding="utf-8")
    return path


def _claims_outputs(nb: dict) -> list[dict]:
    return [o for c in nb["cells"] for o in c.get("outputs", [])
            if nc.CLAIMS_KEY in o.get("metadata", {})]


def test_mutation_unchanged_copy_passes(tmp_path, reference):
    assert nc.claims_problems(_write(tmp_path, reference)) == []


def test_mutation_a_failed_claim_is_caught(tmp_path, reference):
    nb = copy.deepcopy(reference)
    rec = _claims_outputs(nb)[0]["metadata"][nc.CLAIMS_KEY]["claims"][1]
    rec["passed"] = False
    problems = nc.claims_problems(_write(tmp_path, nb))
    assert any("FAILED" in p and rec["claim"] in p for p in problems), problems


def test_mutation_a_fail_shown_in_the_table_is_caught(tmp_path, reference):
    nb = copy.deepcopy(reference)
    out = _claims_outputs(nb)[0]
    text = nc._text(out["data"]["text/plain"])
    out["data"]["text/plain"] = text.replace(" pass", " FAIL", 1)
    problems = nc.claims_problems(_write(tmp_path, nb))
    assert any("shows a FAIL" in p for p in problems), problems


def test_mutation_a_pass_that_does_not_hold_is_caught(tmp_path, reference):
    nb = copy.deepcopy(reference)
    recs = _claims_outputs(nb)[0]["metadata"][nc.CLAIMS_KEY]["claims"]
    rec = next(r for r in recs if r["kind"] == "numeric")
    value, _ = nc._number(rec["computed"])
    rec["computed"] = rec["computed"].replace(rec["computed"].split()[0], f"{value + 1:.4f}", 1)
    problems = nc.claims_problems(_write(tmp_path, nb))
    assert any("exceeds its tolerance" in p for p in problems), problems


def test_mutation_a_notebook_without_claims_is_caught(tmp_path, reference):
    nb = copy.deepcopy(reference)
    for out in _claims_outputs(nb):
        del out["metadata"][nc.CLAIMS_KEY]
    problems = nc.claims_problems(_write(tmp_path, nb))
    assert any("no claims record" in p for p in problems), problems


def test_mutation_claims_of_another_problem_are_caught(tmp_path, reference):
    nb = copy.deepcopy(reference)
    for rec in _claims_outputs(nb)[0]["metadata"][nc.CLAIMS_KEY]["claims"]:
        rec["problem"] = "6.99"
    problems = nc.claims_problems(_write(tmp_path, nb))
    assert any("belongs to problem '6.99'" in p for p in problems), problems


def test_mutation_wide_lines_stderr_errors_and_paths_are_caught(tmp_path, reference):
    nb = copy.deepcopy(reference)
    code = next(c for c in nb["cells"] if c["cell_type"] == "code")
    code["source"] = nc._text(code["source"]) + "\nx = 1  # " + "w" * 80
    code["outputs"] = code.get("outputs", []) + [
        {"output_type": "stream", "name": "stdout", "text": "y" * 89 + "\n"},
        {"output_type": "stream", "name": "stderr", "text": "UserWarning: careful\n"},
        {"output_type": "error", "ename": "ValueError", "evalue": "bad", "traceback": []},
        {"output_type": "stream", "name": "stdout",
         "text": "saved to /work/main/book/problems/out.csv\n"},
    ]
    path = _write(tmp_path, nb)
    width = nc.width_problems(path)
    assert any("code line" in p and "89 columns" in p for p in width), width
    assert any("output line 1: 89 columns" in p for p in width), width
    hygiene = nc.hygiene_problems(path)
    assert any("stored stderr" in p for p in hygiene), hygiene
    assert any("stored error" in p for p in hygiene), hygiene
    assert any("machine path" in p for p in hygiene), hygiene


def test_plain_text_behind_html_may_be_wide(tmp_path, reference):
    # a ch6.tables.Table shows HTML in the book; its fixed-width text is only for nbval
    nb = copy.deepcopy(reference)
    code = next(c for c in nb["cells"] if c["cell_type"] == "code")
    code["outputs"] = [{"output_type": "display_data", "metadata": {},
                        "data": {"text/plain": "z" * 120, "text/html": "<table></table>"}}]
    assert nc.width_problems(_write(tmp_path, nb)) == []


@pytest.mark.parametrize("stated, computed, tolerance, flagged", [
    ("1.46758e+07", "14675760.0000", "± 14.7", False),   # "g" rounded the stated value
    ("43 rad/s", "43.09 rad/s", "± 0.5", False),
    ("43 rad/s", "44.00 rad/s", "± 0.5", True),
    ("0.1 N·s", "0.1000 N·s", "± 1e-09", False),
    ("2.7", "2.7600", "± 0.05", True),
    ("−1.5", "-1.5000", "± 0.01", False),
])
def test_numeric_recheck_allows_only_the_rounding_of_the_shown_digits(
        stated, computed, tolerance, flagged):
    rec = {"claim": "c", "stated": stated, "computed": computed, "tolerance": tolerance,
           "passed": True, "kind": "numeric"}
    assert (nc._recheck_numeric(rec) is not None) == flagged


def test_mutation_a_claim_without_a_source_is_caught(tmp_path, reference):
    nb = copy.deepcopy(reference)
    recs = _claims_outputs(nb)[0]["metadata"][nc.CLAIMS_KEY]["claims"]
    del recs[0]["source"]
    own = dict(recs[1], source="own", stated="0.1 N·s")
    builtin = dict(recs[1], source="built-in", rests_on="")
    text = dict(recs[1], source="text", stated="(computed fact)")
    recs.extend([own, builtin, text])
    problems = "\n".join(nc.claims_problems(_write(tmp_path, nb)))
    assert "has no source" in problems
    assert "finding of the page's own but shows a stated value" in problems
    assert "does not name the parameter" in problems
    assert "has no value of the text in its Stated column" in problems


def _with_markdown(nb: dict, text: str, caption: str = "", alt: str = "") -> dict:
    nb = copy.deepcopy(nb)
    nb["cells"].append({"cell_type": "markdown", "metadata": {}, "source": text})
    if caption or alt:
        nb["cells"].append({"cell_type": "code", "metadata": {"mystnb": {
            "figure": {"caption": caption, "name": "fig-x"}, "image": {"alt": alt}}},
            "source": "", "outputs": [], "execution_count": None})
    return nb


@pytest.mark.parametrize("text, typed", [
    ("The peak is 0.18853 m/s.", ["0.18853"]),
    ("The split is 8,509 Pa and the peak 7.99e6 Pa.", ["8,509", "7.99e6"]),
    ("It settles after $2.465\\times10^{-3}$ s.", ["2.465e-3"]),
    ("The peak is {glue:text}`peak:.4f` m/s.", []),               # glued
    ("See [Problem 6.27](p6_27_x.ipynb), Fig. 6.27.1 and {eq}`eq-p6-1.234`.", []),
    ("About 40 % of it, 2.5 s, h = 1e-4 s.", []),                # under 3 digits
    ("The step is `dt = 0.000125`.", []),                       # code
    ("Copyright 2015.", []),                                     # a year
])
def test_mutation_typed_numbers_in_prose_are_caught(tmp_path, reference, text, typed):
    before = nc.typed_number_problems(_write(tmp_path, reference))
    after = nc.typed_number_problems(_write(tmp_path, _with_markdown(reference, text)))
    new = [p for p in after if p not in before]
    assert [p.split("'")[1] for p in new] == typed, new


def test_mutation_captions_and_alt_texts_are_prose(tmp_path, reference):
    nb = _with_markdown(reference, "", caption="It peaks at 0.18853 m/s.",
                        alt="A curve that rises to 0.18853 m/s.")
    problems = nc.typed_number_problems(_write(tmp_path, nb))
    assert any("caption: '0.18853'" in p for p in problems), problems
    assert any("alt text: '0.18853'" in p for p in problems), problems


def test_parameters_and_the_texts_numbers_may_be_typed(tmp_path, reference):
    own, text = nc.allowed_numbers(REFERENCE)
    assert {0.5, 3.0} <= text, text                     # 6.3's stated G(s) = 1/(0.5s + 3)
    assert any(abs(v - 1 / 6) < 1e-9 for v in own), own  # its derived tau = m/b
    nb = copy.deepcopy(reference)
    nb.setdefault("metadata", {}).setdefault("ch6", {})["text_numbers"] = ["123.456"]
    nb = _with_markdown(nb, "The time constant is 0.166667 s (166.667 ms); the text "
                            "prints 123.456, which is 123456 in thousandths.")
    assert nc.typed_number_problems(_write(tmp_path, nb)) == \
        nc.typed_number_problems(_write(tmp_path, reference))
    # the same numbers without the metadata are typed in
    nb["metadata"]["ch6"]["text_numbers"] = []
    assert len(nc.typed_number_problems(_write(tmp_path, nb))) == \
        len(nc.typed_number_problems(_write(tmp_path, reference))) + 2


# --- glued numbers: the prose shows no digit the stored value does not have (issue 21) ----

_GLUE_ROLE = re.compile(r"\{glue:text\}`(?:(?P<doc>[^`:]+\.ipynb)::)?(?P<key>[\w-]+)"
                        r":(?P<fmt>[^`]*)`")


def _significant(text: str) -> int:
    """Significant digits of a number as printed ("0.5000" 4, "8,509" 4, "6.5e+02" 2;
    "650" 2: trailing zeros of a number without a decimal point are not significant)."""
    mantissa = re.split(r"[eE]", text.strip().lstrip("+-\u2212"))[0]
    digits = re.sub(r"\D", "", mantissa).lstrip("0")
    return len(digits if "." in mantissa else digits.rstrip("0"))


def glued_texts(path: Path) -> dict[str, str]:
    """name -> the stored text of every number glued in a notebook."""
    found = {}
    for _, out in nc._outputs(nc._load(path)):
        meta = (out.get("metadata") or {}).get("scrapbook")
        if meta:
            found[meta["name"]] = nc._text(out["data"][meta["mime_prefix"] + "text/plain"])
    return found


def glue_precision_problems(path: Path) -> list[str]:
    """Every ``{glue:text}`` whose format shows more significant digits than the glued
    value stores (the prose would print digits that were rounded away)."""
    from myst_nb.core.variables import format_plain_text

    cache: dict[Path, dict[str, str]] = {}
    problems = []
    for where, text in nc.prose_of(path):
        for m in _GLUE_ROLE.finditer(text):
            source = (path.parent / m["doc"]).resolve() if m["doc"] else path
            if source not in cache:
                cache[source] = glued_texts(source) if source.suffix == ".ipynb" else {}
            stored = cache[source].get(m["key"])
            if stored is None:
                problems.append(f"{where}: {m[0]} names nothing glued in {source.name}")
                continue
            if re.fullmatch(r"[-+]?\d+", stored) or stored.startswith(("'", '"')):
                continue  # an int is exact; a string is shown as it is
            shown = format_plain_text(stored, m["fmt"]).rstrip("%")
            if _significant(shown) > _significant(stored):
                problems.append(
                    f"{where}: {m[0]} shows {shown!r} ({_significant(shown)} significant "
                    f"digits) of a value stored as {stored!r} ({_significant(stored)}): "
                    "glue it with more digits (significant=) if they hold on every "
                    "machine (tools/check_portable.py), or show fewer")
    return problems


@pytest.mark.parametrize("path", NOTEBOOKS + PAGES, ids=_id)
def test_prose_shows_only_digits_the_glued_value_has(path):
    problems = glue_precision_problems(path)
    assert not problems, f"{_id(path)}:\n" + "\n".join(problems)


def test_glue_precision_check_can_fail(tmp_path):
    nb = nc._load(REFERENCE)
    prefix = "application/papermill.record/"
    nb["cells"] += [
        {"cell_type": "code", "metadata": {}, "execution_count": None, "source": "",
         "outputs": [{"output_type": "display_data",
                      "data": {prefix + "text/plain": "6.5e+02"},   # 2 significant digits
                      "metadata": {"scrapbook": {"name": "rate", "mime_prefix": prefix}}}]},
        {"cell_type": "markdown", "metadata": {},
         "source": "About {glue:text}`rate:.1f` per second, or {glue:text}`rate:.2g`, "
                   "or {glue:text}`gone:.1f`."}]
    broken = tmp_path / REFERENCE.name
    broken.write_text(json.dumps(nb), encoding="utf-8")
    problems = [p for p in glue_precision_problems(broken) if "`rate:" in p or "`gone:" in p]
    assert len(problems) == 2, problems   # rate:.2g shows the two digits it has: fine
    assert "'650.0' (4 significant digits)" in problems[0] and "show fewer" in problems[0]
    assert "names nothing glued" in problems[1]
    assert _significant("0.5000") == 4 and _significant("8,509") == 4
    assert _significant("-1.20e-05") == 3 and _significant("0.0000") == 0
    assert _significant("650") == 2 and _significant("7,991,062") == 7


# --- outputs measured on one machine, out of the comparison (issue 21) -------------------

#: Cells whose outputs nbval does not compare (tag ``nbval-ignore-output``), each with the
#: reason. Nothing else may be left out: print what holds on every machine instead.
MEASURED_ON_ONE_MACHINE = {
    ("stiffness_627.ipynb", 'ADAPTIVE = ("Radau", "BDF", "LSODA")'):
        "the steps, calls and errors of scipy's adaptive solvers branch on round-off",
}


def test_only_the_listed_cells_are_out_of_the_comparison():
    found = set()
    for path in NOTEBOOKS:
        for cell in nc._load(path)["cells"]:
            if "nbval-ignore-output" in (cell.get("metadata") or {}).get("tags", []):
                code = [line for line in nc._text(cell["source"]).splitlines()
                        if line and not line.startswith("#")]
                found.add((_id(path), code[0] if code else ""))
    assert found == set(MEASURED_ON_ONE_MACHINE), (
        "cells tagged nbval-ignore-output must be listed, with the reason, in "
        f"MEASURED_ON_ONE_MACHINE: found {sorted(found)}")


# --- mechanical checks of the second reading (issue 22) -----------------------------------

_SYMBOL_CALL = re.compile(r"\b(Symbol|symbols)\(\s*(r?[\"'].*?[\"'])\s*[,)]")


def _badly_split(tex: str) -> str | None:
    """A sub- or superscript group of sympy's LaTeX that holds a parenthesis or a space:
    the name was split at the wrong place (``G_2(s)`` prints as ``G_{2(s)}``)."""
    for m in re.finditer(r"[_^]\{", tex):
        depth, i = 1, m.end()
        while i < len(tex) and depth:
            depth += {"{": 1, "}": -1}.get(tex[i], 0)
            i += 1
        group = re.sub(r"\\[A-Za-z]+\s?", "", tex[m.end():i - 1])
        if re.search(r"[() ]", group):
            return tex[m.start():i]
    return None


def symbol_problems(path: Path) -> list[str]:
    """Every sympy symbol of a notebook whose name sympy typesets wrongly (a name with
    parentheses or spaces becomes one subscript). Names that write their own braces are
    typeset as written and are left alone."""
    import ast

    import sympy as sp

    problems = []
    for i, cell in enumerate(nc._load(path)["cells"]):
        if cell.get("cell_type") != "code":
            continue
        for kind, literal in _SYMBOL_CALL.findall(nc._text(cell["source"])):
            try:
                text = ast.literal_eval(literal)
            except (ValueError, SyntaxError):
                continue
            names = re.split(r"[,\s]+", text.strip()) if kind == "symbols" else [text]
            for name in filter(None, names):
                if "{" in name:
                    continue
                bad = _badly_split(sp.latex(sp.Symbol(name)))
                if bad:
                    problems.append(f"cell {i}: {kind}({name!r}) is typeset {bad!r}: brace "
                                    "the subscript (r'G_{2}(s)') or name it without "
                                    "parentheses and spaces")
    return problems


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_id)
def test_sympy_symbols_are_typeset_as_named(path):
    problems = symbol_problems(path)
    assert not problems, f"{_id(path)}:\n" + "\n".join(problems)


def repeated_claim_problems(path: Path) -> list[str]:
    """Numeric claims of one page with the same stated and the same computed value: one
    claim counted twice (merge them)."""
    seen: dict[tuple[str, str], str] = {}
    problems = []
    for _, out in nc._outputs(nc._load(path)):
        for rec in ((out.get("metadata") or {}).get("ch6.claims") or {}).get("claims", []):
            if rec.get("kind") != "numeric":
                continue
            key = (rec.get("stated", ""), rec.get("computed", ""))
            if key in seen:
                problems.append(f"claims {seen[key]!r} and {rec.get('claim')!r} state and "
                                f"compute the same ({key[0]} / {key[1]}): merge them")
            else:
                seen[key] = rec.get("claim", "?")
    return problems


@pytest.mark.parametrize("path", PROBLEMS, ids=_id)
def test_no_claim_is_counted_twice(path):
    problems = repeated_claim_problems(path)
    assert not problems, f"{_id(path)}:\n" + "\n".join(problems)


def test_the_second_reading_checks_can_fail(tmp_path):
    nb = nc._load(REFERENCE)
    nb["cells"].append({"cell_type": "code", "metadata": {}, "execution_count": None,
                        "source": 'G2 = sp.Symbol("G_2(s)")\nok = sp.Symbol(r"G_{2}(s)")\n'
                                  'a, b = sp.symbols("x_1 z_1 - z_2")', "outputs": []})
    claims = next(o for _, o in nc._outputs(nb) if "ch6.claims" in (o.get("metadata") or {}))
    records = claims["metadata"]["ch6.claims"]["claims"]
    numeric = next(r for r in records if r.get("kind") == "numeric")
    records.append(dict(numeric, claim="the same claim again"))
    broken = tmp_path / REFERENCE.name
    broken.write_text(json.dumps(nb), encoding="utf-8")
    symbols = symbol_problems(broken)
    assert len(symbols) == 1 and "'G_2(s)'" in symbols[0], symbols
    repeated = repeated_claim_problems(broken)
    assert len(repeated) == 1 and "the same claim again" in repeated[0], repeated


# ----------------------------------------------------------------------------------------
# Diagram captions agree with their diagrams (issue 24): a block type or a block's name
# that a caption gives must be in the diagram the figure shows.

#: Simulink's library names of blocks that are another block type with a setting: a
#: Product block with inputs "*/" is the library's Divide block. A block named so is
#: shown, and must be called, by that name.
LIBRARY_NAMES = {"Divide": "Product"}
_WORD_AFTER = re.compile(r"\s+(\$[^$]+\$|[A-Za-z][A-Za-z0-9_*']*)")


def _diagram_blocks(desc: dict) -> list[dict]:
    """Every block of a stored diagram description, those of its subsystems too."""
    blocks = list(desc.get("blocks", []))
    for sub in (desc.get("subsystems") or {}).values():
        blocks += _diagram_blocks(sub)
    return blocks


def _norm(tex: str) -> str:
    return re.sub(r"\s+", "", tex or "")


_GLUE_MD = re.compile(r"\{glue:md\}`(?P<key>[\w-]+)(?::\w+)?`")


def glued_markdown(nb: dict) -> dict[str, str]:
    """name -> the Markdown glued in a notebook (``ch6.prose.glue_markdown``)."""
    found = {}
    for _, out in nc._outputs(nb):
        meta = (out.get("metadata") or {}).get("scrapbook")
        if meta and meta["mime_prefix"] + "text/markdown" in out.get("data", {}):
            found[meta["name"]] = nc._text(out["data"][meta["mime_prefix"] + "text/markdown"])
    return found


def caption_block_problems(path: Path) -> list[str]:
    """What a diagram's caption says about its blocks that the stored diagram lacks
    (with the Markdown it glues, ``{glue:md}``, put in, so a glued phrase is checked too):
    a block type (a Simulink name such as "Math Function", or a plural "Integrators")
    with no block of that type; a block type followed by a name ("Gain b", "Gain $b$")
    that no block of that type has (its name, or the TeX of its shown name); a block
    type where every block of it is shown under a library name ("Product" for a block
    named Divide)."""
    from ch6.diagram.blocktypes import BLOCK_TYPES

    nb = json.loads(path.read_text(encoding="utf-8"))
    glued = glued_markdown(nb)
    problems = []
    for cell in nb["cells"]:
        caption = cell.get("metadata", {}).get("mystnb", {}).get("figure", {}).get("caption")
        descs = [o["metadata"]["ch6.diagram"] for o in cell.get("outputs", [])
                 if "ch6.diagram" in o.get("metadata", {})]
        if not caption or not descs:
            continue
        blocks = _diagram_blocks(descs[0])
        where = f"{path.name} {cell['id']}"
        for key in [m["key"] for m in _GLUE_MD.finditer(caption) if m["key"] not in glued]:
            problems.append(f"{where}: the caption glues {key!r}, which the notebook does "
                            f"not glue as Markdown (ch6.prose.glue_markdown)")
        caption = _GLUE_MD.sub(lambda m: glued.get(m["key"], ""), caption)
        text = caption  # each match is blanked out, so "Transfer Fcn" is not also "Fcn"
        for kind in sorted(set(BLOCK_TYPES) | set(LIBRARY_NAMES), key=len, reverse=True):
            of_kind = [b for b in blocks if b["type"] == kind] if kind in BLOCK_TYPES else \
                [b for b in blocks if b["name"] == kind and b["type"] == LIBRARY_NAMES[kind]]
            for m in list(re.finditer(rf"(?<![\w$\\-]){re.escape(kind)}s?\b", text)):
                text = text[:m.start()] + "\0" * len(m.group(0)) + text[m.end():]
                if caption[:m.start()].count("$") % 2:
                    continue  # inside math
                if not of_kind:
                    problems.append(f"{where}: the caption names a {kind} block, the "
                                    f"diagram has none: ...{caption[m.start():m.end() + 30]}")
                    continue
                if kind in BLOCK_TYPES and all(b["name"] in LIBRARY_NAMES for b in of_kind):
                    problems.append(f"{where}: the caption calls a block {kind}, the "
                                    f"diagram shows it as {of_kind[0]['name']}")
                after = _WORD_AFTER.match(caption, m.end())
                if not after or m.group(0).endswith("s") and kind[-1] != "s":
                    continue
                word = after.group(1)
                shown = {_norm(b.get("display_name")) for b in of_kind} - {""}
                if word.startswith("$"):
                    if shown and _norm(word) not in shown:
                        problems.append(f"{where}: the caption's {kind} {word} is none of "
                                        f"the diagram's {kind} blocks ({sorted(shown)})")
                elif (len(word) == 1 or "_" in word or any(c.isdigit() for c in word)) \
                        and word not in {b["name"] for b in of_kind}:
                    problems.append(f"{where}: the caption's {kind} {word} is not the name "
                                    f"of a {kind} block of the diagram "
                                    f"({sorted(b['name'] for b in of_kind)})")
    return problems


@pytest.mark.parametrize("path", PROBLEMS, ids=_id)
def test_diagram_captions_name_the_diagrams_blocks(path):
    assert not caption_block_problems(path), "\n".join(caption_block_problems(path))


def test_the_caption_check_can_fail(tmp_path):
    path = ROOT / "book" / "problems" / "p6_27_hydraulic_damper_compressible.ipynb"
    nb = json.loads(path.read_text(encoding="utf-8"))
    assert not caption_block_problems(path)
    glued = glued_markdown(nb)
    assert glued["words_divide"] == "Divide block"     # what the caption of cell-16 glues
    for where, old, new, says in [
            ("words_divide", "Divide block", "Product block", "shows it as Divide"),
            ("words_two_over_rho", "Gain $2/\\rho$", "Gain $2\\rho$",
             "none of the diagram's Gain"),
            ("cell-15", "a `sqrt` Math Function", "a `sqrt` Saturation",
             "names a Saturation block"),
            ("words_inv_m", "Gain $1/m$", "Gain m", "not the name of a Gain block"),
            ("cell-17", "{glue:md}`words_inv_m:myst`", "{glue:md}`words_1_m:myst`",
             "glues 'words_1_m', which the notebook does not glue")]:
        broken = copy.deepcopy(nb)
        if where.startswith("cell-"):       # the caption's own words
            cell = next(c for c in broken["cells"] if c["id"] == where)
            figure = cell["metadata"]["mystnb"]["figure"]
            assert old in figure["caption"], (where, old)
            figure["caption"] = figure["caption"].replace(old, new)
        else:                               # the words a cell glues into its caption
            out = next(o for c in broken["cells"] for o in c.get("outputs", [])
                       if o.get("metadata", {}).get("scrapbook", {}).get("name") == where)
            key = next(k for k in out["data"] if k.endswith("text/markdown"))
            assert out["data"][key] == old, (where, out["data"][key])
            out["data"][key] = new
        copy_path = tmp_path / path.name
        copy_path.write_text(json.dumps(broken), encoding="utf-8")
        found = caption_block_problems(copy_path)
        assert len(found) == 1 and says in found[0], (new, found)
