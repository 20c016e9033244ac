"""Xcos export of the book's diagrams (ch6.diagram.xcos), checked in Scilab itself.

The unit tests need no Scilab. ``test_every_diagram_runs_in_scilab`` exports every
diagram of the stored problem notebooks as the book ships it (a subsystem shown on its
own with its inputs held as sources), opens each ``.zcos`` in one Scilab process
(``importXcosDiagram``), simulates it headless (``scicos_simulate(scs_m, list(),
"nw")``) and compares the To Workspace signals with the page's own run of the same
diagram: the compiled right-hand side under ODE4 at the same step, sampled where the
``SampleCLK`` of each To Workspace fires (t = 0, h, 2h, ..., before t_end). Each file
has its own time limit: a file Scilab hangs on fails with its name, and the rest run
in a new Scilab process. The same process then runs the Scope-labels check
(``ch6_scopes.sce``, with graphics) and, last, ``fault_hang``. Without Scilab
(``scilab``, ``xvfb-run``) these tests skip and say so; in CI (``CI`` set) they fail.

The page's runs are long (10^5 RK4 steps for 6.27), so their states at the compared
samples are stored in ``tests/data/xcos_reference.npz`` (``python
tests/diagram/test_xcos.py --refresh`` rewrites it, a few minutes). The test checks
that the stored run is still the page's: it re-integrates, with ODE4 from the stored
states, several stretches spread over the run (the first and the last among them)
and requires the stored states at their ends; a model changed since fails there,
with the command to run.
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import signal
import shutil
import subprocess
import sys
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
REFERENCE = ROOT / "tests" / "data" / "xcos_reference.npz"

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
#: The environment of Scilab, beyond the tests' own: graphics under xvfb (the Scope
#: labels); Java's fast JIT tier only and one GC thread (Java does the file import
#: only, never the numbers; with these Scilab's CPU for this file went from 61 to 44 s).
SCILAB_ENV = {"MESA_GL_VERSION_OVERRIDE": "3.0",
              "_JAVA_OPTIONS": "-XX:TieredStopAtLevel=1 -XX:+UseSerialGC"}


def _scilab() -> list[str] | None:
    if shutil.which("scilab") and shutil.which("xvfb-run"):
        return ["xvfb-run", "-a", "scilab", "-nw", "-nb", "-quit", "-f"]
    return None


_SCRIPT = """
loadXcosLibs(); loadScicos();
function run_one(f, out, vars, rows)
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
    n = size(s.time, 1); r = rows(rows <= n); m = size(s.values, 2);
    fprintfMat(out + "." + v + ".txt", [n, zeros(1, m); s.time(r), s.values(r, :)], "%.17g");
  end
  mputl("ok", out + ".status");
endfunction
// the Scope-labels check (_SCOPES): the axes' labels and legends of every window
function out = labels(tag)
  out = [];
  for i = winsid()
    f = findobj("figure_id", i);
    ax = f.children(f.children.type == "Axes");
    for a = ax'
      b = a.axes_bounds;
      lg = a.children(a.children.type == "Legend");
      t = ""; c = "";
      if lg <> [] then
        t = strcat(lg.text, "|"); c = strcat(string(lg.links.foreground), " ");
      end
      out = [out; strcat([tag, string(b(2)), a.x_label.text, a.y_label.text, t, c], "~")];
    end
  end
  xdel(winsid());
endfunction
"""

#: At most this many samples of each signal are compared (evenly spread over the run,
#: the last sample among them: the page's run is the full ODE4 run at h, only the
#: comparison is thinned); their states are what REFERENCE stores.
MAX_SAMPLES = 400
#: Stretches of the stored run re-integrated by the test (the first and the last
#: among them), each between two stored samples.
SEGMENTS = 6
#: Seconds a file may take in Scilab (import and run) beyond FILE_SECONDS_PER_STEP per
#: RK4 step, before it counts as hung.
FILE_SECONDS = 40.0
FILE_SECONDS_PER_STEP = 1e-3
#: Seconds fault_hang (a file Scilab never returns from) is given before it counts as
#: hung: its import takes about 1 s.
HANG_SECONDS = 5.0


@dataclass
class Case:
    """One model for Scilab: its file, its To Workspace taps, the run it must match."""

    name: str
    zcos: bytes
    taps: list                      # (variable, sink block, input port); [] = import only
    reference: Any = None           # a StoredDiagram-like (diagram, t_end, h)
    tol: float = DEFAULT_TOL
    why: str = ""
    seconds: float = 0.0            # the time limit in Scilab (0: from the steps)
    script: str = ""                # Scilab lines run instead of run_one (their own
                                    # check reads what they write)

    def limit(self) -> float:
        if self.seconds:
            return self.seconds
        steps = 0 if self.reference is None else self.reference.t_end / self.reference.h
        return FILE_SECONDS + FILE_SECONDS_PER_STEP * steps


def _samples(n: int) -> np.ndarray:
    """The compared samples of a run of n samples: every stride-th, and the last."""
    stride = max(1, math.ceil((n - 1) / (MAX_SAMPLES - 1)))
    return np.unique(np.r_[np.arange(0, n, stride), n - 1])


def _n_samples(t_end: float, h: float) -> int:
    """How many samples a SampleCLK at h writes before t_end (t = kh < t_end)."""
    return int(np.sum(np.arange(int(round(t_end / h)) + 2) * h < t_end - 1e-9 * h))


def _key(cd, t_end: float, h: float) -> str:
    return json.dumps({"states": cd.state_names, "x0": cd.x0.tolist(), "t_end": t_end,
                       "h": h})


def _full_run(run) -> tuple[int, np.ndarray, np.ndarray]:
    """The page's run of a diagram: ODE4 at h from 0 to t_end; (samples, their
    indices, the states there)."""
    cd = run.diagram.compile()
    n = _n_samples(run.t_end, run.h)
    idx = _samples(n)
    if cd.n_states == 0:                   # a subsystem of sources and functions
        return n, idx, np.zeros((0, idx.size))
    sol = solve_ivp(cd.rhs, (0.0, run.t_end), cd.x0, method=ODE4, dt=run.h)
    return n, idx, sol.y[:, idx]


def _stored_run(name: str, run, store) -> tuple[int, np.ndarray, np.ndarray]:
    """The stored states of ``name``'s run, checked against ODE4 on SEGMENTS stretches
    (raises AssertionError saying how to refresh the file)."""
    cd = run.diagram.compile()
    redo = ("; if the model changed on purpose, rewrite the stored runs: python "
            "tests/diagram/test_xcos.py --refresh")
    if f"{name}.meta" not in store:
        raise AssertionError(f"{name}: no stored run in {REFERENCE.name}{redo}")
    meta = json.loads(str(store[f"{name}.meta"]))
    if meta["key"] != _key(cd, run.t_end, run.h):
        raise AssertionError(f"{name}: the stored run has other states, initial values or "
                             f"run settings ({meta['key']}){redo}")
    n, X = meta["n"], store[f"{name}.x"]
    idx = _samples(n)
    scale = np.maximum(np.max(np.abs(X), axis=1, initial=0.0), 1e-300)
    segments = np.linspace(0, idx.size - 2, SEGMENTS).round().astype(int)
    for j in np.unique(segments) if cd.n_states else []:
        k0, k1 = int(idx[j]), int(idx[j + 1])
        sol = solve_ivp(cd.rhs, (k0 * run.h, k1 * run.h), X[:, j], method=ODE4, dt=run.h)
        d = float(np.max(np.abs(sol.y[:, -1] - X[:, j + 1]) / scale))
        if not d <= 1e-9:
            raise AssertionError(f"{name}: ODE4 from the stored state at t = "
                                 f"{k0 * run.h:g} s does not reach the stored one at "
                                 f"{k1 * run.h:g} s (off by {d:.2g} of the largest "
                                 f"state){redo}")
    return n, idx, X


def _reference(c: Case, store):
    """(samples, indices, times, {variable: signal}) of the page's run of case c."""
    n, idx, X = _stored_run(c.name, c.reference, store)
    cd = c.reference.diagram.compile()
    t = idx * c.reference.h
    return n, idx, t, {var: cd.signal(src, t, X, port) for var, src, port in c.taps}


def _models(s) -> list:
    """The page's models that run (the ones a subsystem shown on its own is part of)."""
    return [f.diagram for f in STORED if f.notebook == s.notebook and _runnable(f)]


def _shipped(s) -> Any:
    """The diagram the book writes for a stored one (xcos.runnable)."""
    return xcos.runnable(s.diagram, _models(s))[0]


def _page_case(s) -> Case:
    tol, why = TOLERANCES.get(s.name, (DEFAULT_TOL, ""))
    d = _shipped(s)
    # as the book's files, but for the Scopes' y ranges (xcos.scope_ranges, an ODE4 run
    # each: not what is compared, and the Scopes are off in a "nw" run)
    data, taps = xcos.zcos_and_taps(d, s.t_end, s.h)
    return Case(s.name, data, taps, _Run(d, s.t_end, s.h), tol, why)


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


def ramp_diagram() -> Diagram:
    r = Diagram("ramp")
    r.add("ramp", "Ramp", slope=2.0, start_time=0.5, initial_output=1.0)
    r.add("int", "Integrator").add("scope", "Scope")
    r.connect("ramp", "int").connect("int", "scope", label="$x$")
    return r


@dataclass
class _Run:
    diagram: Diagram
    t_end: float
    h: float


#: The extra models (name -> (diagram, t_end, h)) whose runs REFERENCE stores too.
def _extra_runs() -> dict[str, _Run]:
    good = next(s for s in STORED if s.name == "p6_01")
    other = Diagram.from_description(good.diagram.describe())
    other._blocks["Gain"].params["gain"] *= 1.001           # the page runs another model
    return {"blocks": _Run(variants_diagram(), 2.0, 1e-3),
            "ramp": _Run(ramp_diagram(), 2.0, 1e-3),
            "fault_signal": _Run(other, good.t_end, good.h)}


def _extra_cases() -> list[Case]:
    runs = _extra_runs()
    b, r = runs["blocks"], runs["ramp"]
    ok = Case("blocks", xcos.zcos_bytes(b.diagram, 2.0, 1e-3),
              xcos.taps(b.diagram, 2.0, 1e-3), b, 1e-6)
    ramp = Case("ramp", xcos.zcos_bytes(r.diagram, 2.0, 1e-3),
                xcos.taps(r.diagram, 2.0, 1e-3), r, 3e-4,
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
    taps = xcos.taps(good.diagram, good.t_end, good.h)
    broken = Case("fault_import", buf.getvalue(), taps, _Run(good.diagram, good.t_end,
                                                             good.h))
    stop = Diagram("log of a negative number")
    stop.add("c", "Constant", value=-1.0).add("ln", "Math Function", function="log")
    stop.add("s", "Scope").connect("c", "ln").connect("ln", "s", label="$y$")
    stops = Case("fault_stop", xcos.zcos_bytes(stop, 1.0, 0.1),
                 xcos.taps(stop, 1.0, 0.1), None)
    differs = Case("fault_signal", raw, taps, runs["fault_signal"])
    # the subsystem 6.27 shows on its own, with free Inports, as the book once shipped
    # it: Scilab 6.1 never returns from simulating it (last: no restart after it)
    alone = next(s for s in STORED if s.name == "p6_27_2")
    hangs = Case("fault_hang", xcos.zcos_bytes(alone.diagram, alone.t_end, alone.h),
                 [("Q", "Q", 1)], None, seconds=HANG_SECONDS)
    return [ok, ramp, broken, stops, differs, hangs]


def _all_runs() -> dict[str, _Run]:
    """Every run REFERENCE stores: the shipped page models and the extra ones."""
    runs = {s.name: _Run(_shipped(s), s.t_end, s.h) for s in STORED}
    runs.update(_extra_runs())
    return runs


def _refresh_one(name: str) -> tuple[str, dict, str]:
    run = _all_runs()[name]
    t0 = time.perf_counter()
    n, idx, X = _full_run(run)
    meta = json.dumps({"n": n, "key": _key(run.diagram.compile(), run.t_end, run.h)})
    return name, {f"{name}.x": X, f"{name}.meta": np.array(meta)}, (
        f"{name:12s} {n:7d} samples, {time.perf_counter() - t0:6.1f} s")


def refresh(path: Path = REFERENCE, processes: int = 2) -> None:
    """Rewrite the stored runs (the page's ODE4 runs at the compared samples)."""
    from multiprocessing import Pool
    arrays = {}
    runs = _all_runs()
    names = sorted(runs, key=lambda k: -runs[k].t_end / runs[k].h)     # longest first
    with Pool(processes) as pool:
        for name, arr, line in pool.imap_unordered(_refresh_one, names):
            arrays.update(arr)
            print(line, flush=True)
    np.savez_compressed(path, **dict(sorted(arrays.items())))
    print(f"wrote {path} ({path.stat().st_size / 1e3:.0f} kB)")


SCILAB_TIME: list[float] = []   # wall time of each Scilab process

FAULTS = {"fault_import": "import failed", "fault_stop": "simulation failed",
          "fault_signal": "differs by", "fault_hang": "no answer from Scilab"}


def _status(tmp: Path, c: Case) -> str:
    f = tmp / f"{c.name}.status"
    return f.read_text().strip() if f.exists() else ""


def _run_scilab(cmd, cases, tmp, work=None) -> str:
    """All cases in one Scilab process, each under its own time limit (Case.limit);
    after a crash or a hang, the rest in a new process. ``work()`` (the page's runs)
    is done meanwhile."""
    out_all = ""
    todo = list(cases)
    while todo:
        lines = [_SCRIPT]
        for c in todo:
            if c.script:
                status = f'"{tmp / c.name}.status"'
                lines.append(f'mputl("started", {status});\ntry\n{c.script}\n'
                             f'  mputl("ok", {status});\ncatch\n'
                             f'  mputl("failed: " + strcat(lasterror(), " "), {status});\n'
                             'end')
                continue
            f = tmp / f"{c.name}.zcos"
            f.write_bytes(c.zcos)
            names = " ".join(f'"{v}"' for v, _, _ in c.taps)
            rows = "[]"
            if c.reference is not None:
                rows = "[" + " ".join(str(i + 1) for i in _samples(
                    _n_samples(c.reference.t_end, c.reference.h))) + "]"
            lines.append(f'run_one("{f}", "{tmp / c.name}", [{names}], {rows});')
        script = tmp / "run.sce"
        script.write_text("\n".join(lines) + "\n")
        log = tmp / "scilab.log"
        t0 = time.perf_counter()
        with open(log, "w") as fh:
            proc = subprocess.Popen(cmd + [str(script)], stdout=fh,
                                    stderr=subprocess.STDOUT, cwd=tmp,
                                    start_new_session=True,
                                    env=dict(os.environ, **SCILAB_ENV))
        if work is not None:
            work()
            work = None
        hung = None
        while proc.poll() is None:
            started = [c for c in todo if _status(tmp, c) == "started"]
            if started:
                c = started[-1]
                age = time.time() - (tmp / f"{c.name}.status").stat().st_mtime
                if age > c.limit():
                    hung = c
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
                    break
            time.sleep(0.2)
        SCILAB_TIME.append(time.perf_counter() - t0)
        out = log.read_text(errors="replace")
        out_all += out
        stuck = [c for c in todo if _status(tmp, c) == "started"]
        if not stuck:
            break
        c = stuck[0]
        (tmp / f"{c.name}.status").write_text(
            f"no answer from Scilab in {c.limit():.0f} s (stopped)" if c is hung
            else "Scilab crashed: " + _tail(out))
        todo = todo[todo.index(c) + 1:]
    return out_all


@pytest.fixture(scope="module")
def scilab_runs(tmp_path_factory):
    cmd = _scilab()
    if cmd is None:
        msg = ("Scilab is not installed (apt-get install scilab xvfb xauth): the "
               "Xcos models and the Scope labels were not checked in Scilab")
        if os.environ.get("CI"):
            pytest.fail("FAILED in CI: " + msg)
        print("\n" + "!" * 88 + "\n" + msg + "\n" + "!" * 88)
        pytest.skip(msg)
    tmp = tmp_path_factory.mktemp("xcos")
    t0 = time.perf_counter()
    extra = _extra_cases()             # the last, fault_hang, ends the process
    cases = [_page_case(s) for s in STORED] + extra[:-1] + [_scopes_case(tmp)] + extra[-1:]
    refs: dict[str, Any] = {}

    def work():                 # the page's runs, while Scilab runs
        store = np.load(REFERENCE) if REFERENCE.exists() else {}
        for c in cases:
            if c.taps and c.reference is not None:
                try:
                    refs[c.name] = _reference(c, store)
                except AssertionError as exc:
                    refs[c.name] = str(exc)
    out = _run_scilab(cmd, cases, tmp, work)
    wall = time.perf_counter() - t0
    results = {c.name: _check(c, tmp, refs.get(c.name), out) for c in cases}
    return cases, results, wall, tmp


def _check(c: Case, tmp: Path, ref, out: str) -> tuple[list[str], str]:
    """(problems, report line) of one case."""
    msg = _status(tmp, c) or "not run"
    if c.script:
        return ([] if msg == "ok" else [f"{c.name}: {msg}"]), f"{c.name:12s} {msg}"
    if not c.taps:
        if msg != "imported":
            return [f"{c.name}: {msg}"], f"{c.name:12s} {msg}"
        return [], f"{c.name:12s} imported"
    if msg != "ok":
        return [f"{c.name}: {msg}"], f"{c.name:12s} {msg.splitlines()[0]}"
    if isinstance(ref, str):
        return [ref], f"{c.name:12s} {ref}"
    n, idx, t_ref, yref = ref
    problems, worst = [], 0.0
    for v, _, _ in c.taps:
        r = np.loadtxt(tmp / f"{c.name}.{v}.txt", ndmin=2)
        n_sci, r = int(r[0, 0]), r[1:]
        if n_sci != n:
            problems.append(f"{c.name}: Scilab stored {n_sci} samples of {v}, the "
                            f"page's run has {n}")
            continue
        if not (r.shape[0] == idx.size
                and np.allclose(r[:, 0], t_ref, rtol=0, atol=1e-8 * c.reference.t_end)):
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
    cases, results, wall, _ = scilab_runs
    problems = []
    for c in cases:
        if c.name in FAULTS or c.script:
            continue
        p, line = results[c.name]
        print(line)
        problems += p
    print(f"Scilab test: {len(cases)} models, {wall:.1f} s wall time; Scilab itself "
          f"{' + '.join(f'{t:.1f}' for t in SCILAB_TIME)} s (one process, and one more "
          f"after each crash or hang), the page's runs checked meanwhile")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("name", sorted(FAULTS))
def test_a_fault_fails_with_the_diagram_and_scilabs_message(scilab_runs, name):
    cases, results, wall, _ = scilab_runs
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


def test_a_subsystem_shown_alone_ships_as_a_model_that_runs():
    """The diagrams that show one subsystem on its own (free Inports: Scilab hangs
    simulating such a file, fault_hang) are each, block for block, a subsystem of
    their page's full model, and ship with their Inports as Constants holding the
    values the full model feeds them at t = 0; the rest unchanged."""
    def subsystems(desc):
        for sub in (desc.get("subsystems") or {}).values():
            yield sub
            yield from subsystems(sub)
    alone = [s for s in STORED if not _runnable(s)]
    assert len(alone) == 8
    for s in alone:
        inside = [sub for f in _models(s) for sub in subsystems(f.describe())]
        assert s.diagram.describe() in inside, s.name
        d, note = xcos.runnable(s.diagram, _models(s))
        assert "inputs are Constants" in note
        d.compile()                                  # runs on its own
        for b in s.diagram._blocks.values():
            held = d._blocks[b.name]
            assert held.type == ("Constant" if b.type == "Inport" else b.type)
            assert (held.at, held.flip) == (b.at, b.flip)
    s = next(s for s in STORED if s.name == "p6_27_2")      # P1 = P2 = 8 MPa at t = 0
    d, _ = xcos.runnable(s.diagram, _models(s))
    assert d._blocks["P1"].params["value"] == d._blocks["P2"].params["value"] == 8e6
    with pytest.raises(xcos.XcosError, match="Xcos would hang"):
        xcos.runnable(s.diagram, [])


def test_the_stored_runs_are_the_pages_and_a_changed_model_fails():
    """REFERENCE holds every shipped model's run; the check re-integrates stretches of
    it, so a model changed since (here 6.1's gain 0.1 % off) fails with the command."""
    store = np.load(REFERENCE)
    runs = _all_runs()
    assert {k.rsplit(".", 1)[0] for k in store.files} == set(runs)
    s = next(s for s in STORED if s.name == "p6_01")
    n, idx, X = _stored_run("p6_01", runs["p6_01"], store)
    assert n == 30000 and idx[-1] == n - 1 and X.shape == (3, idx.size)
    other = Diagram.from_description(s.diagram.describe())
    other._blocks["Gain"].params["gain"] *= 1.001
    with pytest.raises(AssertionError, match="does not reach the stored one.*--refresh"):
        _stored_run("p6_01", _Run(other, s.t_end, s.h), store)
    with pytest.raises(AssertionError, match="other states, initial values"):
        _stored_run("p6_01", _Run(s.diagram, s.t_end * 2, s.h), store)


def _xml(d, t_end=1.0, h=0.1) -> str:
    with zipfile.ZipFile(io.BytesIO(xcos.zcos_bytes(d, t_end, h))) as z:
        return z.read("content.xml").decode()


def _block(xml: str, label: str) -> tuple[str, list[str]]:
    """The opening tag of the block with identifier ``label`` and its ports' tags."""
    m = re.search(r'<BasicBlock id="([^"]+)"[^>]*value="' + re.escape(label) + '"[^>]*>',
                  xml)
    assert m, label
    ports = re.findall(r'<(?:ExplicitInputPort|ExplicitOutputPort)[^>]*parent="'
                       + re.escape(m.group(1)) + '".*?</\\w+Port>', xml)
    return m.group(0), ports


def test_a_flipped_block_is_mirrored_with_its_ports_on_the_other_sides():
    """flip=True in the book (a left-pointing triangle) is Xcos's mirror, not its flip
    (up-down): inputs on the right side, outputs on the left."""
    d = Diagram("flip")
    d.add("c", "Constant", value=1.0, at=(0, 0))
    d.add("g", "Gain", gain=2.0, at=(1, 0), flip=True)
    d.add("k", "Gain", gain=3.0, at=(2, 0))
    d.add("s", "Scope", at=(3, 0))
    d.connect("c", "g").connect("g", "k").connect("k", "s")
    xml = _xml(d)
    for name, mirrored in (("g", True), ("k", False)):
        tag, ports = _block(xml, name)
        assert ("mirror=true" in tag) == mirrored and "flip=true" not in tag
        w = float(re.search(r'width="([^"]+)"', xml[xml.index(tag):]).group(1))
        (inp,), (outp,) = ([p for p in ports if p.startswith("<ExplicitInputPort")],
                           [p for p in ports if p.startswith("<ExplicitOutputPort")])
        x_in = float(re.search(r'<mxGeometry as="geometry" x="([^"]+)"', inp).group(1))
        x_out = float(re.search(r'<mxGeometry as="geometry" x="([^"]+)"', outp).group(1))
        if mirrored:
            assert x_in >= w and x_out < 0          # in on the right, out on the left
            assert "align=right" in inp and "rotation=180" in inp
            assert "align=left" in outp and "rotation=180" in outp
        else:
            assert x_in < 0 and x_out >= w
            assert "align=left" in inp and "rotation=0" in inp


def test_links_blocks_and_superblock_ports_are_named_on_the_canvas():
    s = next(s for s in STORED if s.name == "p6_01")
    xml = _xml(s.diagram, s.t_end, s.h)
    for text in ("\u03b8\u0307", "E_lost", "E\u0307_lost", "\u03b8\u0308"):  # wires
        assert re.search(r'<ExplicitLink [^>]*value="' + text + '"', xml), text
    assert 'value="Integrator (IC = 20)"' in xml                   # name and IC
    assert 'value="Scope: theta, theta_dot, E_lost"' in xml       # plot window title
    assert ('<TextBlock' in xml and
            'plots, top to bottom: theta; theta_dot; E_lost against t (s)' in xml)
    s = next(s for s in STORED if s.name == "p6_27_1")
    xml = _xml(s.diagram, s.t_end, s.h)
    for label in ("Mechanics", "Flow rate", "Chamber 1"):
        assert f'value="{label}"' in xml
    for port in ("P\u2081", "P\u2082", "F_a", "x", "x\u0307"):    # Mechanics'
        assert re.search(r'<Explicit(Input|Output)Port[^>]*value="' + port + '"', xml), port


def test_every_to_workspace_variable_follows_one_rule():
    """Named after the wire's label in ASCII, else the signal's source (a
    subsystem's Outport inside it): the piston position of 6.27 is x, not Mechanics."""
    v = xcos.variable_name
    assert v(r"$\dot\theta$", "f") == "theta_dot"
    assert v(r"$\dot z_1$", "f") == "z1_dot"
    assert v(r"$\dot z_1 - \dot z_2$", "f") == "z1_dot_minus_z2_dot"
    assert v(r"$E_\mathrm{lost}$", "f") == "E_lost"
    assert v(r"$\theta_2/\theta_1$", "f") == "theta2_over_theta1"
    assert v(None, "Int_P1") == "Int_P1"
    names = {s.name: [t[0] for t in xcos.taps(_shipped(s), s.t_end, s.h)] for s in STORED}
    assert names["p6_01"] == ["theta", "theta_dot", "E_lost"]
    assert names["p6_22"] == ["z1_dot", "z1_minus_z2"]
    assert names["p6_27_1"] == ["x", "P1"]
    for name, vs in names.items():
        assert len(set(vs)) == len(vs), name
        for var in vs:
            assert re.fullmatch(r"[A-Za-z]\w{0,18}", var), (name, var)


def test_the_book_links_each_pages_models(tmp_path):
    """book/_ext/ch6_book.py writes the .zcos files and offers them below the Block
    diagram heading of each problem page, with how to run them and read the results."""
    import ch6_book

    files = ch6_book.xcos_files(ROOT / "book" / "problems",
                                {"p6_24_pneumatic_servo", "p6_22_locomotive_cars"})
    page = files["p6_24_pneumatic_servo"]
    assert [f.name for f in page] == ["p6_24_1", "p6_24_2", "p6_24_3"]
    assert [bool(f.note) for f in page] == [False, True, True]

    class App:
        ch6_xcos = {"p6_24_pneumatic_servo": page}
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
    assert 'href="../../_downloads/xcos/ch6_scopes.sce"' in out     # the scope labels
    assert '<code>exec("ch6_scopes.sce", -1)</code> once per Scilab session' in out
    for said in ("Tested with Scilab 6.1.1", "File › Open", 'xcos("p6_24_1.zcos")',
                 "▷ Start", "<code>.time</code>", "<code>.values</code>",
                 "MESA_GL_VERSION_OVERRIDE=3.0",
                 "<code>p6_24_2.zcos</code>, <code>p6_24_3.zcos</code> are subsystems "
                 "of <code>p6_24_1.zcos</code> shown on their own",
                 "the last one is at t_end − h"):
        assert said in out, said
    for f in page:                                   # its variables, its last sample
        for var in f.variables:
            assert f"<code>{var}</code>" in out
        assert f"= {f.t_end - f.h:.6g} s" in out
    six22 = ch6_book.xcos_paragraph(files["p6_22_locomotive_cars"], lambda n: n)
    assert "<code>z1_dot</code>, <code>z1_minus_z2</code>" in six22
    assert "subsystem" not in six22
    other = {"body": body, "pathto": ctx["pathto"]}
    ch6_book._link_xcos(App(), "book/problems/p6_01_disk_viscous_friction", "", other,
                        None)
    assert other["body"] == body

def _fake_app(tmp_path):
    class Builder:
        format = "html"

    class App:
        builder = Builder()
        srcdir = str(tmp_path / "src")
        outdir = str(tmp_path / "out")
    return App()


def test_the_book_exports_in_a_worker_and_collects_its_files_or_its_error(
        tmp_path, monkeypatch):
    """ch6_book starts the export at builder-inited in a forked process and collects
    it at the first page written (or at the end of the build): the files the worker
    made are written; an export error fails the build with the page's name; a worker
    that dies without a result fails it too."""
    import os

    import ch6_book
    from sphinx.errors import ExtensionError

    made = {"p6_99_x": [ch6_book.XcosFile("p6_99", "T", data=b"zcos bytes")]}
    monkeypatch.setattr(ch6_book, "xcos_files", lambda problems: (os.getpid(), made)[1])
    app = _fake_app(tmp_path)
    ch6_book._write_xcos(app)
    assert app.ch6_xcos == {} and app.ch6_xcos_job.proc.pid != os.getpid()
    ctx = {"body": "<p>no heading</p>", "pathto": lambda p, flag: p}
    ch6_book._link_xcos(app, "book/problems/p6_99_x", "", ctx, None)
    assert app.ch6_xcos == made and app.ch6_xcos_job is None
    out = tmp_path / "out" / ch6_book.XCOS_DIR
    assert (out / "p6_99.zcos").read_bytes() == b"zcos bytes"
    assert (out / "ch6_scopes.sce").is_file()
    ch6_book._collect_xcos_at_end(app, None)                  # once: nothing more to do

    def broken(problems):
        raise ExtensionError("ch6_book: p6_98_y: 'Mechanics' does not run on its own")
    monkeypatch.setattr(ch6_book, "xcos_files", broken)
    app = _fake_app(tmp_path)
    ch6_book._write_xcos(app)
    with pytest.raises(ExtensionError, match="p6_98_y: 'Mechanics' does not run"):
        ch6_book._collect_xcos_at_end(app, None)

    monkeypatch.setattr(ch6_book, "xcos_files", lambda problems: os._exit(3))
    app = _fake_app(tmp_path)
    ch6_book._write_xcos(app)
    with pytest.raises(ExtensionError, match="died without a result .exit code 3"):
        ch6_book._link_xcos(app, "book/problems/p6_99_x", "", ctx, None)


if __name__ == "__main__":
    if sys.argv[1:] != ["--refresh"]:
        sys.exit("usage: python tests/diagram/test_xcos.py --refresh  (rewrites "
                 f"{REFERENCE.relative_to(ROOT)}: the page's ODE4 runs, a few minutes)")
    refresh()


#: Run in the fixture's Scilab process, after the page's models (which never exec
#: ch6_scopes.sce) and before fault_hang; {dir} is the directory of its files.
_SCOPES = """d = "{dir}/";
r = [];
importXcosDiagram(d + "p6_01.zcos"); xcos_simulate(scs_m, 4); r = [r; labels("bare")];
exec(d + "ch6_scopes.sce", -1);
for m = ["p6_01", "p6_22", "p6_03", "p6_03"]
  importXcosDiagram(d + m + ".zcos"); xcos_simulate(scs_m, 4); r = [r; labels(m)];
end
mputl(r, d + "labels.txt");
"""


def _scopes_case(tmp: Path) -> Case:
    """The Scope-labels run (test_ch6_scopes_labels_every_scope_window_after_a_run),
    its files in tmp/scopes."""
    d = tmp / "scopes"
    d.mkdir()
    for s in STORED:
        if s.name in ("p6_01", "p6_22", "p6_03"):          # a few steps are enough
            (d / f"{s.name}.zcos").write_bytes(xcos.zcos_bytes(s.diagram, 20 * s.h, s.h))
    (d / xcos.SCOPES_SCRIPT_NAME).write_text(xcos.SCOPES_SCRIPT)
    return Case("scope_labels", b"", [], seconds=120.0, script=_SCOPES.replace("{dir}", str(d)))


def test_ch6_scopes_labels_every_scope_window_after_a_run(scilab_runs):
    """ch6_scopes.sce, exec'd once, labels the Scope windows after every xcos_simulate
    (what the GUI's Start calls, with graphics under xvfb): the time axis, each plot's
    signals and units, a legend with one entry per curve in the scope's colour order
    (CMSCOPE: 6.1, 6.22; CSCOPE of a Mux: 6.3, run twice). Without it the axes stay
    "t" and "y"."""
    cases, results, wall, tmp = scilab_runs
    problems, _ = results["scope_labels"]
    assert not problems, problems
    labels = tmp / "scopes" / "labels.txt"
    assert labels.exists(), "Scilab wrote no labels"
    got: dict[str, list] = {}
    for line in labels.read_text(encoding="utf-8").splitlines():
        tag, y0, *rest = line.split("~")
        got.setdefault(tag, []).append((float(y0), *rest))
    top_down = {tag: [r[1:] for r in sorted(rows)] for tag, rows in got.items()}
    assert top_down["bare"] == [("t", "y", "", "")] * 3
    assert top_down["p6_01"] == [("Time (s)", "θ", "θ", "1"),
                                 ("Time (s)", "θ̇ (1/s)", "θ̇", "3"),
                                 ("Time (s)", "E_lost (N·m)", "E_lost", "5")]
    v1, dz = xcos.canvas_text(r"$\dot z_1$"), xcos.canvas_text("$z_1 - z_2$")
    assert top_down["p6_22"] == [("Time (s)", f"{v1} (m/s)", v1, "1"),
                                 ("Time (s)", f"{dz} (m)", dz, "3")]
    assert top_down["p6_03"] == [("Time (s)", "x (m), v (m/s)", "x|v", "1 3")] * 2
