"""The nbval run compares numbers as numbers, figures and ch6 metadata
(tools/nbval_ch6.py), and ``make execute`` saves byte-stable notebooks
(tools/execute_notebooks.py).

Issue 6, items 1 and 3. The end-to-end test builds a tiny notebook that imports ch6 and
draws figures, saves it with the execute tool (twice: the bytes must not change), makes a
mutated copy (an edited figure, broken PNG bytes, two figures swapped, a figure deleted,
claims metadata changed, a printed and a glued number moved by 1e-4 of their size, a
word changed, a table's last digit flipped) and runs ``pytest --nbval`` on both copies
in a subprocess under pytest-xdist (``-n 1 --dist loadfile``: the cells run in a worker,
so the plugin must be loaded there, not only in the controller; a second worker would
only cost its start-up): the unchanged copy must pass and every mutated cell must fail,
but the one whose last digit flipped.
"""

from __future__ import annotations

import base64
import copy
import io
import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import nbformat
import numpy as np

import ch6_timings
import execute_notebooks
import nbval_ch6

ROOT = Path(__file__).resolve().parents[1]

STORED = ROOT / "book" / "problems" / "p6_03_mass_damper_pulse.ipynb"


def _stored_pngs(path: Path = STORED) -> list[str]:
    nb = json.loads(path.read_text(encoding="utf-8"))
    return [o["data"]["image/png"] for c in nb["cells"] for o in c.get("outputs", [])
            if "image/png" in o.get("data", {})]


def _encode(pixels: np.ndarray) -> str:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(pixels.astype(np.uint8), "RGBA").save(buf, format="PNG")
    return base64.b64encode(buf.getvalue()).decode()


def _edited(b64: str, box: int = 12) -> str:
    px = nbval_ch6.decode_png(b64).copy()
    h, w = px.shape[:2]
    px[h // 2:h // 2 + box, w // 2:w // 2 + box, :3] = 0  # a small black square
    return _encode(px)


def _broken(b64: str) -> str:
    raw = bytearray(base64.b64decode(nbval_ch6._b64(b64)))
    for i in range(len(raw) // 2, len(raw) // 2 + 8):
        raw[i] ^= 0x5A
    return base64.b64encode(bytes(raw)).decode()


# --- the comparison itself, on the stored figures of a real notebook -----------------------

def test_a_stored_figure_equals_itself_and_its_re_encoding():
    png = _stored_pngs()[0]
    assert nbval_ch6.compare_png(png, png) is None
    assert nbval_ch6.compare_png(png, _encode(nbval_ch6.decode_png(png))) is None


def test_swapped_stored_figures_differ():
    a, b = _stored_pngs()[:2]
    assert nbval_ch6.compare_png(a, b) is not None


def test_an_edited_figure_differs():
    png = _stored_pngs()[0]
    why = nbval_ch6.compare_png(png, _edited(png))
    assert why and "pictures differ" in why


def test_broken_png_bytes_are_reported():
    png = _stored_pngs()[0]
    why = nbval_ch6.compare_png(_broken(png), png)
    assert why and ("not a valid PNG" in why or "pictures differ" in why)


def test_anti_aliasing_noise_is_tolerated():
    png = _stored_pngs()[0]
    px = nbval_ch6.decode_png(png).copy()
    rng = np.random.default_rng(0)
    idx = rng.choice(px.shape[0] * px.shape[1], size=40, replace=False)
    flat = px.reshape(-1, 4)
    flat[idx, :3] = np.clip(flat[idx, :3] + 20, 0, 255)   # 40 pixels, 20 levels lighter
    assert nbval_ch6.compare_png(png, _encode(px)) is None


def test_missing_and_extra_figures_and_metadata_are_reported():
    png = _stored_pngs()[0]
    fig = {"output_type": "display_data", "metadata": {},
           "data": {"image/png": png, "text/plain": "<Figure size 700x440 with 1 Axes>"}}
    bare = copy.deepcopy(fig)
    del bare["data"]["image/png"]
    assert nbval_ch6.compare_extras([fig], [fig]) == []
    # compare_extras(computed, stored): a stored figure deleted, or one that is extra
    assert any("has 0 figure(s)" in p for p in nbval_ch6.compare_extras([fig], [bare]))
    assert any("has 1 figure(s)" in p and "produced 0" in p
               for p in nbval_ch6.compare_extras([bare], [fig]))
    claims = {"output_type": "display_data", "data": {"text/plain": "t"},
              "metadata": {"ch6.claims": {"claims": [{"computed": "1.0000"}]}}}
    other = copy.deepcopy(claims)
    other["metadata"]["ch6.claims"]["claims"][0]["computed"] = "1.0100"  # 1 % off
    assert any("'ch6.claims' differs" in p for p in nbval_ch6.compare_extras([claims], [other]))
    diagram = {"output_type": "display_data", "data": {"text/plain": "d"},
               "metadata": {"ch6.diagram": {"blocks": ["Gain"]}}}
    assert any("'ch6.diagram' differs" in p
               for p in nbval_ch6.compare_extras([claims], [claims, diagram]))


# --- timings and stream normalisation --------------------------------------------------------

def test_timings_are_merged_into_one_json_object(tmp_path):
    file = tmp_path / "_build" / "timings.json"
    a = ROOT / "book" / "problems" / "p6_01_disk_viscous_friction.ipynb"
    b = ROOT / "book" / "problems" / "p6_03_mass_damper_pulse.ipynb"
    ch6_timings.record_timings({a: 1.234}, file)
    ch6_timings.record_timings({b: 2.0}, file)
    ch6_timings.record_timings({a: 3.0}, file)
    assert json.loads(file.read_text()) == {
        "book/problems/p6_01_disk_viscous_friction.ipynb": 3.0,
        "book/problems/p6_03_mass_damper_pulse.ipynb": 2.0}
    # a notebook that no longer exists is dropped at the next merge
    file.write_text(json.dumps({"book/problems/p6_99_gone.ipynb": 1.0}))
    ch6_timings.record_timings({a: 1.0}, file)
    assert json.loads(file.read_text()) == {
        "book/problems/p6_01_disk_viscous_friction.ipynb": 1.0}


def test_consecutive_streams_of_one_name_are_merged():
    outs = [{"output_type": "stream", "name": "stdout", "text": "a\n"},
            {"output_type": "stream", "name": "stdout", "text": ["b\n", "c"]},
            {"output_type": "stream", "name": "stderr", "text": "w\n"},
            {"output_type": "display_data", "data": {}, "metadata": {}},
            {"output_type": "stream", "name": "stdout", "text": "d\n"}]
    merged = execute_notebooks.normalise_streams(copy.deepcopy(outs))
    assert [o.get("text") for o in merged] == ["a\nb\nc", "w\n", None, "d\n"]


# --- end to end: execute twice, mutate, run nbval under xdist --------------------------------

CELLS = [
    "import time\nimport matplotlib.pyplot as plt\nimport numpy as np\n"
    "from ch6.claims import Claims",
    *[f"fig, ax = plt.subplots(figsize=(2.4, 1.6), dpi=50)\n"
      f"ax.plot(np.linspace(0, 1, 40), {expr})\nplt.show()"
      for expr in ("np.sin(6 * np.linspace(0, 1, 40))", "np.linspace(0, 1, 40) ** 2",
                   "np.cos(6 * np.linspace(0, 1, 40))", "-np.linspace(0, 1, 40)",
                   "np.abs(np.linspace(-1, 1, 40))")],
    'c = Claims("6.0")\nc.number("one", stated=1, computed=1.0, atol=0.1, source="text")\n'
    'display(c)',
    "for i in range(3):\n    print(i, flush=True)\n    time.sleep(0.05)",
    'print(f"P1 = {7991062.803:,.3f} Pa after {1.0:.2f} s")',
    'print(f"speed {24.44:.2f} m/s")',
    'from ch6.prose import glue\nglue("split", 2223.819329)',
    'from ch6.tables import Table\ndisplay(Table(["h (s)", "t (s)"], [["0.01", "80.49"]]))',
]
# cell index -> how the mutant breaks it (cells 0, 7 and 11 must pass: 11's mutant only
# flips the last printed digit, which is within the tolerance)
MUTATIONS = {1: "edited pixels", 2: "broken bytes", 3: "swapped with 4", 4: "swapped with 3",
             5: "figure deleted", 6: "claims metadata edited", 8: "a number moved by 1e-4",
             9: "a word changed", 10: "a glued number moved by 1e-4"}


def _mutant(nb: dict) -> dict:
    nb = copy.deepcopy(nb)
    out = [c["outputs"] for c in nb["cells"]]
    png = {i: next(o for o in out[i] if "image/png" in o.get("data", {})) for i in range(1, 6)}
    png[1]["data"]["image/png"] = _edited(png[1]["data"]["image/png"])
    png[2]["data"]["image/png"] = _broken(png[2]["data"]["image/png"])
    png[3]["data"]["image/png"], png[4]["data"]["image/png"] = (
        png[4]["data"]["image/png"], png[3]["data"]["image/png"])
    del png[5]["data"]["image/png"]          # published as "<Figure size ...>" only
    claims = next(o for o in out[6] if "ch6.claims" in o.get("metadata", {}))
    claims["metadata"]["ch6.claims"]["claims"][0]["computed"] = "1.0100"
    printed = out[8][0]
    printed["text"] = "".join(printed["text"]).replace("7,991,062.803", "7,991,861.909")
    word = out[9][0]
    word["text"] = "".join(word["text"]).replace("speed", "speeds")
    record = next(o for o in out[10] if "scrapbook" in o.get("metadata", {}))
    (key,) = record["data"]
    record["data"][key] = repr(2223.819329 * (1 + 1e-4))
    for data in (o["data"] for o in out[11] if "data" in o):
        for kind in ("text/plain", "text/html"):
            data[kind] = "".join(data[kind]).replace("80.49", "80.50")
    return nb


def test_execute_is_byte_stable_and_nbval_catches_every_mutation(tmp_path):
    ref = tmp_path / "reference.ipynb"
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(s) for s in CELLS])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nbformat.write(nb, ref)
    execute_notebooks.execute(ref)
    first = ref.read_bytes()
    execute_notebooks.execute(ref)
    assert ref.read_bytes() == first, "re-executing an unchanged notebook changed it"
    stored = json.loads(first)
    assert "execution_seconds" not in json.dumps(stored["metadata"])
    assert "version" not in stored["metadata"]["language_info"]  # same file on any Python
    streams = [o for o in stored["cells"][7]["outputs"] if o["output_type"] == "stream"]
    assert len(streams) == 1 and "".join(streams[0]["text"]) == "0\n1\n2\n"

    (tmp_path / "mutant.ipynb").write_text(json.dumps(_mutant(stored)), encoding="utf-8")
    (tmp_path / "pytest.ini").write_text("[pytest]\n", encoding="utf-8")  # not the repo's
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT / "tools")] + ([os.environ["PYTHONPATH"]] if "PYTHONPATH" in os.environ
                                 else [])),
        # only the plugins the run needs (the others, hypothesis among them, would be
        # imported by the controller and the worker for nothing)
        PYTEST_DISABLE_PLUGIN_AUTOLOAD="1")
    cmd = [sys.executable, "-m", "pytest", "-p", "xdist.plugin", "-p", "nbval.plugin",
           "-p", "nbval_ch6", "-p", "no:cacheprovider",
           "--nbval", "--nbval-current-env", "-n", "1", "--dist", "loadfile",
           "--junitxml", str(tmp_path / "report.xml"), "reference.ipynb", "mutant.ipynb"]
    run = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=300)
    failed, passed = {}, set()
    for case in ET.parse(tmp_path / "report.xml").iter("testcase"):
        name = f"{Path(case.get('file') or case.get('classname')).stem}::{case.get('name')}"
        bad = case.find("failure")
        if bad is None:
            bad = case.find("error")
        if bad is None:
            passed.add(name)
        else:
            failed[name] = (bad.get("message") or "") + (bad.text or "")
    log = run.stdout[-3000:] + run.stderr[-2000:]
    assert run.returncode == 1, log
    assert f"1 worker [{2 * len(CELLS)} items]" in run.stdout, log  # cells ran in a worker
    assert {n for n in passed if n.startswith("reference")} == {
        f"reference::Cell {i}" for i in range(len(CELLS))}, log
    assert "mutant::Cell 11" in passed, log  # a last-digit flip in a table passes
    assert set(failed) == {f"mutant::Cell {i}" for i in MUTATIONS}, (failed.keys(), log)
    assert "pictures differ" in failed["mutant::Cell 1"]
    assert "not a valid PNG" in failed["mutant::Cell 2"] or \
        "pictures differ" in failed["mutant::Cell 2"]
    for i in (3, 4):  # the swapped ones (bbox_inches="tight" sizes each to its labels)
        assert "pictures differ" in failed[f"mutant::Cell {i}"] or \
            "size differs" in failed[f"mutant::Cell {i}"]
    assert "has 0 figure(s)" in failed["mutant::Cell 5"]
    assert "'ch6.claims' differs" in failed["mutant::Cell 6"]
    assert "numbers beyond the tolerance" in failed["mutant::Cell 8"]
    # (the mutant's stored value "became" the fresh run's)
    assert "7,991,861.909 became 7,991,062.803" in failed["mutant::Cell 8"]
    assert "speeds" in failed["mutant::Cell 9"]
    assert "became 2223.819 " in failed["mutant::Cell 10"]   # glued to 7 digits
    # ... and the run says in one line what to do about the mutated notebook
    assert "re-execute it with `make execute NB=" in run.stdout and \
        "git checkout -- " in run.stdout and "mutant.ipynb" in run.stdout, log
