"""Xcos export of the book's diagrams (ch6.diagram.xcos), checked in Scilab itself.

The unit tests need no Scilab. ``test_every_diagram_runs_in_scilab`` exports every
diagram of the stored problem notebooks, opens each ``.zcos`` in one Scilab process
(``importXcosDiagram``), simulates it headless (``scicos_simulate(scs_m, list(),
"nw")``) and compares the To Workspace signals with the page's own run of the same
diagram: the compiled right-hand side under ODE4 at the same step, sampled where the
``SampleCLK`` of each To Workspace fires (t = 0, h, 2h, ..., before t_end). Without
Scilab (``scilab``, ``xvfb-run``) it skips and says so; in CI (``CI`` set) it fails.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import threading
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ch6 import ODE4
from ch6.diagram import Diagram, DiagramError
from ch6.diagram import xcos
import ch6_stored as stored    # book/_ext, on sys.path by conftest.py

ROOT = Path(__file__).resolve().parents[2]
STORED = stored.read_all(ROOT / "book" / "problems")

#: Largest difference allowed between Scilab's and the page's run, relative to the
#: signal's largest magnitude, per diagram (default DEFAULT_TOL), and why it is larger.
DEFAULT_TOL = 1e-6
TOLERANCES: dict[str, tuple[float, str]] = {
    "p6_07": (1e-5, "its step h = pi/1000 is not a binary fraction: SampleCLK's period "
                    "goes through Scilab's rational clock arithmetic, so the samples "
                    "are off by up to 2e-9 s, and where a sample interval comes out a "
                    "hair longer than the maximum step h Xcos's RK4 splits it into two "
                    "half steps. Xcos's run is then the more accurate one (7.6e-9 from "
                    "a DOP853 reference, against ODE4's 1.2e-7): the difference is "
                    "ODE4's own truncation error"),
    "p6_13": (1e-5, "while the mass sticks (from 0.64 s) its velocity chatters about "
                    "zero and the Fcn's sign(u) flips with it; Xcos's EXPRESSION and "
                    "numpy differ in the last bit, and each flip amplifies that: the "
                    "runs agree to 1e-17 until the stick phase, to 1.6e-6 of the "
                    "largest displacement after it"),
    "p6_14": (5e-3, "the Derivative block: Xcos's DERIV is a difference quotient of "
                    "the last two solver points, ch6's the exact derivative of the "
                    "road profile"),
    "p6_15": (5e-3, "the Derivative block: Xcos's DERIV is a difference quotient of "
                    "the last two solver points, ch6's the exact derivative of the "
                    "road profile"),
}

#: Diagrams displayed on their own that are a subsystem (free Inports): exported and
#: opened in Scilab, not simulated (the full model they belong to is).
def _runnable(s) -> bool:
    try:
        s.diagram.compile()
    except DiagramError:
        return False
    return True


# -- without Scilab ------------------------------------------------------------------------
def test_every_stored_diagram_exports():
    assert len(STORED) == 34
    assert len({s.notebook for s in STORED}) == 24
    for s in STORED:
        data = xcos.zcos_bytes(s.diagram, s.t_end, s.h)
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            assert z.namelist()[0] == "mimetype"
            assert z.read("mimetype") == b"application/x-scilab-xcos"
            xml = z.read("content.xml").decode()
        assert f'finalIntegrationTime="{s.t_end!r}"' in xml
        assert 'solver="6.0"' in xml and f'maximumStepSize="{s.h!r}"' in xml
        assert data == xcos.zcos_bytes(s.diagram, s.t_end, s.h)   # same bytes


def test_from_description_round_trip():
    for s in STORED:
        d2 = Diagram.from_description(s.diagram.describe())
        assert d2.describe() == s.diagram.describe()
        if _runnable(s):
            a, b = s.diagram.compile(), d2.compile()
            x = a.x0 + 0.1
            assert np.allclose(a.rhs(0.3, x), b.rhs(0.3, x), rtol=0, atol=0)


def test_layout_hints_read_from_the_notebook():
    s = next(s for s in STORED if s.notebook.startswith("p6_01"))
    lay = s.diagram.layout()
    assert lay.blocks["Gain"].flip        # d.add("Gain", ..., at=(1, 1), flip=True)
    assert lay.blocks["Gain"].y < lay.blocks["Integrator"].y


def test_unmapped_block_type_is_a_clear_error(monkeypatch):
    d = Diagram("t")
    d.add("c", "Constant", value=1.0).add("s", "Scope").connect("c", "s")
    monkeypatch.delitem(xcos.XCOS_BLOCKS, "Constant")
    with pytest.raises(xcos.XcosError, match="no Xcos mapping for the block type "
                                             "'Constant'"):
        xcos.zcos_bytes(d, 1.0, 0.1)


def test_every_block_type_exports(every_block):
    with zipfile.ZipFile(io.BytesIO(xcos.zcos_bytes(every_block, 1.0, 0.1))) as z:
        xml = z.read("content.xml").decode()
    for name in ("CONST_m", "PULSE_SC", "CLSS", "DERIV", "SUPER_f", "TOWS_c"):
        assert f'interfaceFunctionName="{name}"' in xml


def test_scope_ranges_set_the_scopes_y_axes():
    s = next(s for s in STORED if s.name == "p6_01")
    r = xcos.scope_ranges(s.diagram, s.t_end, s.h)
    lo, hi = r["Scope:3"]                      # the lost energy: 0 to 400 J
    assert lo < 0 < 390 < hi < 430
    xml = xcos.content_xml(s.diagram, s.t_end, s.h, r)
    assert "CMSCOPE" in xml and f' {hi:.4g}"/>' in xml     # the last Ymax
    assert xcos.scope_ranges(next(s for s in STORED if not _runnable(s)).diagram,
                             1.0, 0.1) == {}


def test_expressions():
    assert xcos.fcn_expression("f", "97.3*u^3 + 4.2*u") == "97.3*u1^3 + 4.2*u1"
    assert xcos.poly([1.0, 12.0, 1000.0]) == "s^2+12*s+1000"
    assert xcos.poly([0.02, 0.0]) == "0.02*s"
    assert xcos.num(float("inf")) == "%inf"
    assert (xcos.fcn_expression("f", "4500*u/sqrt(u^2 + 1^2)")
            == "4500*u1/(u1^2 + 1^2)^0.5")
    assert xcos.variable_name(r"$\dot\theta$", "x") == "theta_dot"


# -- in Scilab -----------------------------------------------------------------------------
def _scilab() -> list[str] | None:
    if shutil.which("scilab") and shutil.which("xvfb-run"):
        return ["xvfb-run", "-a", "scilab", "-nw", "-nb", "-quit", "-f"]
    return None


_SCRIPT = """
loadXcosLibs(); loadScicos();
function run_one(f, out, vars)
  mputl("started", out + ".status");
  try
    ok = importXcosDiagram(f);
  catch
    mputl("import failed: " + strcat(lasterror(), " "), out + ".status"); return;
  end
  if ~ok then mputl("import failed: importXcosDiagram returned %f", out + ".status"); return; end
  if vars == [] then mputl("imported", out + ".status"); return; end
  try
    Info = scicos_simulate(scs_m, list(), "nw");
  catch
    mputl("simulation failed: " + strcat(lasterror(), " "), out + ".status"); return;
  end
  for v = vars
    if ~isdef(v) then mputl("no To Workspace variable " + v, out + ".status"); return; end
    execstr("s = " + v + ";");
    fprintfMat(out + "." + v + ".txt", [s.time, s.values], "%.17g");
  end
  mputl("ok", out + ".status");
endfunction
"""

#: At most this many samples of each signal are compared (evenly spread over the run:
#: the page's run is the full ODE4 run at h, only its evaluation is thinned).
MAX_SAMPLES = 1500


@dataclass
class Case:
    """One model for Scilab: its file, its To Workspace taps, the run it must match."""

    name: str
    zcos: bytes
    taps: list                      # (variable, sink block, input port); [] = import only
    reference: Any = None           # a StoredDiagram-like (diagram, t_end, h)
    tol: float = DEFAULT_TOL
    why: str = ""


def _reference(s, tap_list):
    """The page's run of the diagram: ODE4 at h, the signals at the TOWS_c samples."""
    cd = s.diagram.compile()
    sol = solve_ivp(cd.rhs, (0.0, s.t_end), cd.x0, method=ODE4, dt=s.h)
    n = int(np.sum(sol.t < s.t_end - 1e-9 * s.h))     # SampleCLK: t = kh < t_end
    idx = np.unique(np.linspace(0, n - 1, min(n, MAX_SAMPLES)).round().astype(int))
    t, y = sol.t[idx], sol.y[:, idx]
    return n, idx, t, {var: cd.signal(src, t, y, port) for var, src, port in tap_list}


def _page_case(s) -> Case:
    tol, why = TOLERANCES.get(s.name, (DEFAULT_TOL, ""))
    taps = xcos.taps(s.diagram, s.t_end, s.h) if _runnable(s) else []
    ranges = xcos.scope_ranges(s.diagram, s.t_end, s.h)       # as the book's files
    return Case(s.name, xcos.zcos_bytes(s.diagram, s.t_end, s.h, ranges), taps, s, tol,
                why)


def variants_diagram() -> Diagram:
    """The block types and parameter variants no page uses, in one diagram Scilab runs
    (every block type with its defaults is ``every_block``, exported above)."""
    d = Diagram("every other block")
    d.add("clock", "Clock", at=(0, 0))
    d.add("step", "Step", step_time=0.5, initial_value=1.0, final_value=-1.0, at=(0, 1))
    d.add("sine", "Sine Wave", amplitude=1.0, frequency=3.0, phase=0.2, bias=0.5,
          at=(0, 2))
    d.add("dz", "Dead Zone", start=-0.25, end=0.5, at=(1, 2))
    d.add("sum", "Sum", signs="+-+-", at=(2, 0))
    d.add("int", "Integrator", initial_condition=1.0, state="x", at=(3, 0))
    d.add("cvf", "Coulomb & Viscous Friction", offset=0.3, gain=2.0, at=(3, 1),
          flip=True)
    d.add("exp", "Math Function", function="exp", at=(1, 3))
    d.add("rec", "Math Function", function="reciprocal", at=(2, 3))
    d.add("mux", "Mux", inputs=2, at=(4, 2))
    d.add("M", "Gain", gain=[[1.0, 2.0], [0.0, -1.0]], at=(5, 2))
    d.add("demux", "Demux", outputs=2, at=(6, 2))
    d.add("scope", "Scope", inputs=3, at=(7, 1))
    d.connect("clock", "sum:1").connect("step", "sum:2").connect("dz", "sum:3")
    d.connect("sine", "dz").connect("cvf", "sum:4").connect("sum", "int")
    d.connect("int", "cvf", label="$x$").connect("sine", "exp").connect("exp", "rec")
    d.connect("int", "mux:1").connect("rec", "mux:2").connect("mux", "M")
    d.connect("M", "demux").connect("demux:1", "scope:1", label="$y_1$")
    d.connect("demux:2", "scope:2", label="$y_2$").connect("int", "scope:3")
    return d


@dataclass
class _Run:
    diagram: Diagram
    t_end: float
    h: float


def _extra_cases() -> list[Case]:
    d = variants_diagram()
    ok = Case("blocks", xcos.zcos_bytes(d, 2.0, 1e-3), xcos.taps(d, 2.0, 1e-3),
              _Run(d, 2.0, 1e-3), 1e-6)
    r = Diagram("ramp")
    r.add("ramp", "Ramp", slope=2.0, start_time=0.5, initial_output=1.0)
    r.add("int", "Integrator").add("scope", "Scope")
    r.connect("ramp", "int").connect("int", "scope", label="$x$")
    ramp = Case("ramp", xcos.zcos_bytes(r, 2.0, 1e-3), xcos.taps(r, 2.0, 1e-3),
                _Run(r, 2.0, 1e-3), 3e-4,
                "Xcos's RAMP (Scilab 6.1) under the fixed-step solver: its integral "
                "gains 1.001e-3 in the step after the start time (its zero crossing) "
                "and keeps it, while ODE4 is exact here (a piecewise quadratic, to "
                "1e-15): Xcos's, not the page's; no page uses a Ramp")
    # faults: each must fail with its name and Scilab's message
    good = next(s for s in STORED if s.name == "p6_01")
    raw = xcos.zcos_bytes(good.diagram, good.t_end, good.h)
    buf = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(raw)) as zin, zipfile.ZipFile(buf, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "content.xml":
                data = data[: len(data) // 2]              # cut in the middle
            zout.writestr(item, data)
    broken = Case("fault_import", buf.getvalue(), _page_case(good).taps, good)
    stop = Diagram("log of a negative number")
    stop.add("c", "Constant", value=-1.0).add("ln", "Math Function", function="log")
    stop.add("s", "Scope").connect("c", "ln").connect("ln", "s", label="$y$")
    stops = Case("fault_stop", xcos.zcos_bytes(stop, 1.0, 0.1),
                 xcos.taps(stop, 1.0, 0.1), None)
    other = Diagram.from_description(good.diagram.describe())
    other._blocks["Gain"].params["gain"] *= 1.001           # the page runs another model
    differs = Case("fault_signal", raw, _page_case(good).taps,
                   _Run(other, good.t_end, good.h))
    return [ok, ramp, broken, stops, differs]


SCILAB_TIME: list[float] = []   # wall time of each Scilab process

FAULTS = {"fault_import": "import failed", "fault_stop": "simulation failed",
          "fault_signal": "differs by"}


def _run_scilab(cmd, cases, tmp) -> str:
    """All cases in one Scilab process; after a crash, the rest in a new one."""
    out_all = ""
    todo = list(cases)
    refs_done = False
    refs = {}
    while todo:
        lines = [_SCRIPT]
        for c in todo:
            f = tmp / f"{c.name}.zcos"
            f.write_bytes(c.zcos)
            names = " ".join(f'"{v}"' for v, _, _ in c.taps)
            lines.append(f'run_one("{f}", "{tmp / c.name}", [{names}]);')
        script = tmp / "run.sce"
        script.write_text("\n".join(lines) + "\n")
        log = tmp / "scilab.log"
        t0 = time.perf_counter()
        with open(log, "w") as fh:
            proc = subprocess.Popen(cmd + [str(script)], stdout=fh,
                                    stderr=subprocess.STDOUT, cwd=tmp)
            done = threading.Thread(target=lambda: (proc.wait(), SCILAB_TIME.append(
                time.perf_counter() - t0)))
            done.start()
            if not refs_done:          # the page's runs, while Scilab runs
                for c in cases:
                    if c.taps and c.reference is not None:
                        refs[c.name] = _reference(c.reference, c.taps)
                refs_done = True
            done.join(timeout=600)
            if done.is_alive():
                proc.kill()
                raise RuntimeError(f"Scilab did not finish in 600 s; its log: {log}")
        out = log.read_text(errors="replace")
        out_all += out
        crashed = [c for c in todo
                   if (tmp / f"{c.name}.status").exists()
                   and (tmp / f"{c.name}.status").read_text().strip() == "started"]
        if not crashed:
            break
        (tmp / f"{crashed[0].name}.status").write_text(
            "Scilab crashed: " + _tail(out))
        k = todo.index(crashed[0])
        todo = todo[k + 1:]
    return out_all, refs


@pytest.fixture(scope="module")
def scilab_runs(tmp_path_factory):
    cmd = _scilab()
    if cmd is None:
        msg = ("Scilab is not installed (apt-get install scilab xvfb xauth): the "
               "Xcos models were not checked in Scilab")
        if os.environ.get("CI"):
            pytest.fail("FAILED in CI: " + msg)
        print("\n" + "!" * 88 + "\n" + msg + "\n" + "!" * 88)
        pytest.skip(msg)
    tmp = tmp_path_factory.mktemp("xcos")
    cases = [_page_case(s) for s in STORED] + _extra_cases()
    t0 = time.perf_counter()
    out, refs = _run_scilab(cmd, cases, tmp)
    wall = time.perf_counter() - t0
    results = {c.name: _check(c, tmp, refs.get(c.name), out) for c in cases}
    return cases, results, wall


def _check(c: Case, tmp: Path, ref, out: str) -> tuple[list[str], str]:
    """(problems, report line) of one case."""
    status = tmp / f"{c.name}.status"
    msg = status.read_text().strip() if status.exists() else "not run"
    if not c.taps:
        if msg != "imported":
            return [f"{c.name}: {msg}"], f"{c.name:12s} {msg}"
        return [], f"{c.name:12s} imported (a subsystem on its own, not run)"
    if msg != "ok":
        return [f"{c.name}: {msg}"], f"{c.name:12s} {msg.splitlines()[0]}"
    n, idx, t_ref, yref = ref
    runs = {v: np.loadtxt(tmp / f"{c.name}.{v}.txt", ndmin=2) for v, _, _ in c.taps}
    problems, worst = [], 0.0
    for v, _, _ in c.taps:
        r = runs[v]
        if r.shape[0] != n:
            problems.append(f"{c.name}: Scilab stored {r.shape[0]} samples of {v}, the "
                            f"page's run has {n}")
            continue
        r = r[idx]
        if not np.allclose(r[:, 0], t_ref, rtol=0, atol=1e-8 * c.reference.t_end):
            problems.append(f"{c.name}: {v} sampled at other times than the page's run")
            continue
        yr = np.asarray(yref[v], dtype=float).reshape(-1, idx.size).T
        scale = max(1e-300, float(np.max(np.abs(yr))))
        d = float(np.max(np.abs(r[:, 1:] - yr))) / scale
        worst = max(worst, d)
        if not d <= c.tol:
            problems.append(f"{c.name}: {v} differs by {d:.3g} (relative to its largest "
                            f"value {scale:.4g}); tolerance {c.tol:g} {c.why}".rstrip())
    return problems, (f"{c.name:12s} {n:7d} steps, largest difference {worst:.2e} "
                      f"(tolerance {c.tol:g})")


def test_every_diagram_runs_in_scilab(scilab_runs):
    cases, results, wall = scilab_runs
    problems = []
    for c in cases:
        if c.name in FAULTS:
            continue
        p, line = results[c.name]
        print(line)
        problems += p
    print(f"Scilab test: {len(cases)} models, {wall:.1f} s wall time; Scilab itself "
          f"{' + '.join(f'{t:.1f}' for t in SCILAB_TIME)} s (one process unless one "
          f"crashed), the page's runs computed meanwhile")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("name", sorted(FAULTS))
def test_a_fault_fails_with_the_diagram_and_scilabs_message(scilab_runs, name):
    cases, results, wall = scilab_runs
    problems, line = results[name]
    assert problems, f"{name}: expected a failure"
    text = "\n".join(problems)
    assert text.startswith(name + ":") and FAULTS[name] in text, text
    if name == "fault_stop":       # Scilab's own words
        assert "singularity" in text or "error" in text.lower(), text
    print(f"{name}: {text.splitlines()[0][:200]}")


def _tail(out: str) -> str:
    """Scilab's own last words (a crash prints its stack: the first lines say why)."""
    text = out.replace("\x1b[0m", "")
    lines = [ln for ln in text.splitlines() if "_JAVA_OPTIONS" not in ln]
    keep = [ln for ln in lines if not ln.lstrip()[:3].rstrip(":").isdigit()]
    return "\n".join(keep[-15:])


def test_a_subsystem_shown_alone_is_the_one_the_full_model_runs():
    """The diagrams that show one subsystem on its own (free Inports) are opened in
    Scilab, not simulated alone: each is, block for block, a subsystem of its page's
    full model, which is simulated."""
    def subsystems(desc):
        for sub in (desc.get("subsystems") or {}).values():
            yield sub
            yield from subsystems(sub)
    alone = [s for s in STORED if not _runnable(s)]
    assert len(alone) == 8
    for s in alone:
        full = [f for f in STORED if f.notebook == s.notebook and _runnable(f)]
        inside = [sub for f in full for sub in subsystems(f.diagram.describe())]
        assert s.diagram.describe() in inside, s.name


def test_the_book_links_each_pages_models(tmp_path):
    """book/_ext/ch6_book.py writes the .zcos files and offers them below the Block
    diagram heading of each problem page."""
    import ch6_book

    class App:
        ch6_xcos = {"p6_24_pneumatic_servo": [("p6_24_1", "Problem 6.24"),
                                              ("p6_24_2", "valve & chambers")]}
    body = ('<section id="parameters"><h2>Parameters</h2></section>\n'
            '<section id="block-diagram">\n<h2>Block diagram<a class="headerlink" '
            'href="#block-diagram">#</a></h2>\n<p>The model.</p></section>')
    ctx = {"body": body, "pathto": lambda p, flag: "../../" + p}
    ch6_book._link_xcos(App(), "book/problems/p6_24_pneumatic_servo", "", ctx, None)
    out = ctx["body"]
    assert out.count('class="ch6-xcos"') == 1
    head = out.index("Block diagram<a"), out.index("ch6-xcos"), out.index("The model.")
    assert head[0] < head[1] < head[2]
    assert 'href="../../_downloads/xcos/p6_24_2.zcos"' in out
    assert "valve &amp; chambers" in out
    other = {"body": body, "pathto": ctx["pathto"]}
    ch6_book._link_xcos(App(), "book/problems/p6_01_disk_viscous_friction", "", other,
                        None)
    assert other["body"] == body
