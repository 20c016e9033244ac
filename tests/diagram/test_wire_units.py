"""Units on the wires (ch6.diagram.units), the page's parameters in a diagram's
description and in its Xcos context, and two parameter studies run in Scilab (one process)."""

from __future__ import annotations

import functools
import os
import shutil
import signal
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ch6 import ODE4
from ch6.diagram import Diagram, DiagramError, xcos
from ch6.params import Parameters, Value


def _params() -> Parameters:
    P = Parameters("test")
    P.add("J", 2.0, "kg·m²", "assumed")
    P.add("omega0", 20.0, "rad/s", "assumed")
    P.add("b", 0.5, "N·m·s/rad", "assumed")
    P.add("m", 3.0, "kg", "assumed")
    P.add("k", 12.0, "N/m", "assumed")
    P.add("c", 1.5, "N·s/m", "assumed")
    P.add("x0", 0.1, "m", "assumed")
    P.add("F0", 2.0, "N", "assumed")
    return P


def disk(P: Parameters) -> Diagram:
    d = Diagram("disk")
    d.add("Gain", "Gain", gain=-P.b / P.J, at=(1, 1), flip=True)
    d.add("Integrator", "Integrator", initial_condition=P.omega0, state="omega",
          at=(1, 0))
    d.add("Math Function", "Math Function", function="square", at=(2, 2))
    d.add("Gain1", "Gain", gain=P.b, at=(3, 2))
    d.add("Integrator2", "Integrator", initial_condition=0.0, state="E_lost", at=(4, 2))
    d.add("Scope", "Scope", inputs=2, at=(5, 0.7))
    d.connect("Gain", "Integrator")
    d.connect("Integrator", "Gain")
    d.connect("Integrator", "Math Function")
    d.connect("Math Function", "Gain1")
    d.connect("Gain1", "Integrator2")
    d.connect("Integrator", "Scope:1", label="omega")
    d.connect("Integrator2", "Scope:2", label=r"$E_\mathrm{lost}$")  # E_lost in Scilab
    return d


def mass_spring(P: Parameters, c_gain=None) -> Diagram:
    """m x'' = F0 - c x' - k x, summed as forces."""
    d = Diagram("mbk")
    d.add("F", "Step", step_time=0.0, initial_value=0.0, final_value=P.F0)
    d.add("Sum", "Sum", signs="+--")
    d.add("inv_m", "Gain", gain=1 / P.m)
    d.add("v", "Integrator", initial_condition=0.0, state="v")
    d.add("x", "Integrator", initial_condition=P.x0, state="x")
    d.add("c", "Gain", gain=P.c if c_gain is None else c_gain, flip=True)
    d.add("k", "Gain", gain=P.k, flip=True)
    d.add("Scope", "Scope")
    d.connect("F", "Sum:1")
    d.connect("c", "Sum:2")
    d.connect("k", "Sum:3")
    d.connect("Sum", "inv_m")
    d.connect("inv_m", "v")
    d.connect("v", "x")
    d.connect("v", "c")
    d.connect("x", "k")
    d.connect("x", "Scope")
    return d


def test_units_propagate_through_gains_integrators_and_math():
    P = _params()
    wu = disk(P).check_units(P)
    assert str(wu) == "7 wires, 0 units declared: units consistent"
    assert wu.unit("Gain") == "1/s²"                 # -b/J times omega
    assert wu.unit("Integrator2") == "N·m"           # energy: b·omega² integrated
    assert wu.unit("Math Function") == "1/s²"


def test_a_sum_of_forces_is_consistent_and_its_units_are_named():
    P = _params()
    wu = mass_spring(P).check_units(P)
    assert wu.unit("Sum") == "N" and wu.unit("v") == "m/s" and wu.unit("x") == "m"


def test_a_sum_of_m_and_m_per_s_fails_naming_the_block_and_units():
    P = _params()
    d = Diagram("bad sum")
    d.add("x0", "Constant", value=P.x0)
    d.add("v", "Integrator", initial_condition=0.0, state="v")
    d.add("a", "Constant", value=P.F0 / P.m)
    d.add("Sum", "Sum", signs="++")
    d.add("Scope", "Scope")
    d.connect("a", "v")
    d.connect("x0", "Sum:1")
    d.connect("v", "Sum:2")
    d.connect("Sum", "Scope")
    with pytest.raises(DiagramError, match=r"Sum block 'Sum'.*unlike units \(1 m, 2 m/s\)"):
        d.check_units(P)


def test_a_wrong_gain_unit_breaks_the_force_sum():
    P = _params()
    with pytest.raises(DiagramError, match=r"Sum block 'Sum'.*1 N, 2 m/s², 3 N"):
        mass_spring(P, c_gain=P.c / P.m).check_units(P)      # c/m on a velocity: m/s²


def test_an_integrator_whose_input_is_not_its_state_over_time_fails():
    P = _params()
    d = Diagram("wrong integrator")
    d.add("a", "Constant", value=P.F0)                 # a force into a position
    d.add("x", "Integrator", initial_condition=P.x0, state="x")
    d.add("Scope", "Scope")
    d.connect("a", "x")
    d.connect("x", "Scope")
    with pytest.raises(DiagramError, match=r"Integrator block 'x'.*input is in N.*"
                                           r"must be m/s"):
        d.check_units(P)


def _feedback_loop(title, name, block_type, x0=0.0, **params):
    """x' = f(x): Integrator "x" fed by block ``name`` of its own output, and a Scope."""
    d = Diagram(title)
    d.add("x", "Integrator", initial_condition=x0, state="x")
    d.add(name, block_type, **params)
    d.add("Scope", "Scope")
    d.connect(name, "x").connect("x", name).connect("x", "Scope")
    return d


def test_plain_numbers_need_declarations_and_declarations_are_checked():
    P = _params()
    d = _feedback_loop("fcn", "f", "Fcn", expression="-3*u")
    with pytest.raises(DiagramError, match="no unit reaches"):
        d.check_units(P)
    with pytest.raises(DiagramError, match="Integrator block 'x'"):
        d.check_units(P, units={"x": "m"})            # the Fcn gives m, not m/s
    assert d.check_units(P, units={"x": "m", "f": "m/s"}).unit("f") == "m/s"
    with pytest.raises(DiagramError, match="neither a block nor a state"):
        d.check_units(P, units={"y": "m"})
    with pytest.raises(DiagramError, match="unknown unit 'furlong'"):
        d.check_units(P, units={"x": "furlong"})


def test_exp_of_a_dimensional_signal_fails():
    P = _params()
    d = Diagram("exp")
    d.add("x", "Constant", value=P.x0)
    d.add("e", "Math Function", function="exp")
    d.add("Scope", "Scope")
    d.connect("x", "e")
    d.connect("e", "Scope")
    with pytest.raises(DiagramError, match="exp of a signal in m"):
        d.check_units(P)


def test_description_keeps_expressions_and_context():
    P = _params()
    d = disk(P)
    d.check_units(P)
    desc = d.describe()
    gain = desc["blocks"][0]
    assert gain["params"]["gain"] == -0.25 and gain["exprs"] == {"gain": "-b/J"}
    assert desc["context"]["b"] == 0.5 and desc["context"]["J"] == 2.0
    assert {w["unit"] for w in desc["wire_units"]} >= {"1/s", "N·m"}
    back = Diagram.from_description(desc)
    g = back._blocks["Gain"].params["gain"]
    assert isinstance(g, Value) and g.expr == "-b/J" and g == -0.25
    assert back.context == desc["context"]
    changed = back.with_context({"b": 1.0})
    assert changed._blocks["Gain"].params["gain"] == -0.5
    assert changed._blocks["Gain1"].params["gain"] == 1.0
    with pytest.raises(DiagramError, match="not in the diagram's context"):
        back.with_context({"q": 1.0})


def test_xcos_writes_the_context_and_the_dialog_expressions():
    P = _params()
    d = disk(P)
    d.check_units(P)
    xml = xcos.content_xml(d, 2.0, 0.01)
    assert '<add value="J = 2"/>' in xml and '<add value="b = 0.5"/>' in xml
    assert 'value="-b/J"' in xml and 'value="omega0"' in xml
    assert 'value="-0.25"' not in xml


def _scilab():
    if shutil.which("scilab") and shutil.which("xvfb-run"):
        return ["xvfb-run", "-a", "scilab", "-nw", "-nb", "-quit", "-f"]
    msg = "Scilab is not installed: the Xcos parameter studies were not run"
    if os.environ.get("CI"):
        pytest.fail("FAILED in CI: " + msg)
    pytest.skip(msg)


#: Java's fast JIT tier only and one GC thread, as in test_xcos.py (Java does the file
#: import only, never the numbers).
SCILAB_ENV = {"_JAVA_OPTIONS": "-XX:TieredStopAtLevel=1 -XX:+UseSerialGC"}
#: Seconds the Scilab process running both parameter studies may take.
STUDY_SECONDS = 150


@dataclass
class Study:
    """A parameter study for Scilab: ``diagram`` run for ``t_end`` at ``h`` as exported,
    then with the context changed by ``change``, by ``scicos_simulate(scs_m, list(),
    struct(...), "nw")`` or (``as_struct=False``) by lines added to the diagram's
    context, as Simulation > Set Context does; the last sample of the To Workspace
    ``variables`` of each run is compared."""

    name: str
    diagram: Diagram
    t_end: float
    h: float
    change: dict
    variables: list
    as_struct: bool = True

    def lines(self, tmp: Path) -> str:
        last = ", ".join(f"{v}.values($)" for v in self.variables)
        if self.as_struct:
            struct = ", ".join(f'"{k}", {v!r}' for k, v in self.change.items())
            rerun = f'Info = scicos_simulate(scs_m, list(), struct({struct}), "nw");\n'
        else:
            rerun = "".join(f'scs_m.props.context($+1) = "{k} = {v!r}";\n'
                            for k, v in self.change.items())
            rerun += 'Info = scicos_simulate(scs_m, list(), "nw");\n'
        return (f'importXcosDiagram("{tmp / (self.name + ".zcos")}");\n'
                'Info = scicos_simulate(scs_m, list(), "nw");\n'
                f"base = [{last}];\n" + rerun +
                f'fprintfMat("{tmp / (self.name + ".txt")}", [base, {last}, '
                f'{self.variables[0]}.time($)], "%.17g");\n')


def _disk_study() -> Study:
    P = _params()
    d = disk(P)
    d.check_units(P)
    return Study("disk", d, 2.0, 0.01, {"b": 1.0}, ["E_lost"])


@functools.cache
def _p6_22() -> Any:
    import ch6_stored as stored                        # book/_ext, on sys.path
    root = Path(__file__).resolve().parents[2]
    nb = root / "book" / "problems" / "p6_22_locomotive_cars.ipynb"
    return next(s for s in stored.read_notebook(nb) if s.name == "p6_22")


def _cars_study() -> Study:
    s = _p6_22()
    d = s.diagram                                      # the first surge oscillations
    return Study("cars", d, 20.0, s.h, {"k": 2 * d.context["k"]},
                 ["z1_dot", "z1_minus_z2"], as_struct=False)


@pytest.fixture(scope="module")
def studies(tmp_path_factory) -> dict:
    """Both parameter studies, run one after the other in one Scilab process:
    {name: (before, after, time of the last sample)}, or {name: why there is none}."""
    cmd = _scilab()
    tmp = tmp_path_factory.mktemp("study")
    runs = [_disk_study(), _cars_study()]
    lines = ["loadXcosLibs(); loadScicos();"]
    for st in runs:
        (tmp / f"{st.name}.zcos").write_bytes(xcos.zcos_bytes(st.diagram, st.t_end, st.h))
        # each in a try: a Scilab error in one leaves the other to run, and says why
        lines.append(f"try\n{st.lines(tmp)}catch\n  mputl(strcat(lasterror(), ' '), "
                     f'"{tmp / (st.name + ".err")}");\nend')
    # Scilab 6.1.1 may corrupt its heap re-simulating a State-Space diagram
    # ("corrupted size vs. prev_size") and then hang on exit: end it at once
    lines.append('unix("kill -9 " + string(getpid()));')
    (tmp / "run.sce").write_text("\n".join(lines) + "\n")
    proc = subprocess.Popen(cmd + [str(tmp / "run.sce")], cwd=tmp,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True, env=dict(os.environ, **SCILAB_ENV))
    try:
        proc.wait(timeout=STUDY_SECONDS)
        ended = "Scilab ended without writing it"
    except subprocess.TimeoutExpired:   # the studies without a result fail below
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        ended = f"no answer from Scilab in {STUDY_SECONDS} s (both studies)"
    out: dict[str, Any] = {}
    for st in runs:
        f, err = tmp / f"{st.name}.txt", tmp / f"{st.name}.err"
        row = np.loadtxt(f) if f.exists() else None
        n = len(st.variables)
        out[st.name] = (row[:n], row[n:2 * n], float(row[-1])) if row is not None else (
            "Scilab: " + err.read_text().strip() if err.exists()
            else ended)
    return out


def _result(studies: dict, name: str) -> tuple[np.ndarray, np.ndarray, float]:
    got = studies[name]
    assert not isinstance(got, str), f"the {name} study wrote no result: {got}"
    return got


def _last_state(diagram: Diagram, t_end: float, h: float, t_last: float) -> np.ndarray:
    cd = diagram.compile()
    sol = solve_ivp(cd.rhs, (0.0, t_end), cd.x0, method=ODE4, dt=h)
    return sol.y[:, int(np.argmin(abs(sol.t - t_last)))]


def test_a_parameter_study_in_scilab_matches_the_python_run(studies):
    """scicos_simulate(scs_m, list(), struct("b", 1), "nw") against the page's
    diagram with b = 1: its expressions evaluated again, recompiled, run by ODE4."""
    st = _disk_study()
    d, t_end, h = st.diagram, st.t_end, st.h
    (base,), (lost,), t_last = _result(studies, "disk")
    ref0 = _last_state(d, t_end, h, t_last)
    ref1 = _last_state(d.with_context({"b": 1.0}), t_end, h, t_last)
    assert abs(t_last - (t_end - h)) < 1e-9
    assert abs(base - ref0[1]) < 1e-6 * abs(ref0[1])
    assert abs(lost - ref1[1]) < 1e-6 * abs(ref1[1])
    assert abs(lost - base) > 1.0                    # the study changed the run


def test_a_state_space_dialog_is_a_matrix_of_the_context():
    st = _cars_study()
    xml = xcos.content_xml(st.diagram, st.t_end, st.h)
    assert "-k/m1" in xml and "1/m1" in xml            # the dialog of A, of B


def test_a_matrix_parameter_study_in_scilab_matches_the_python_run(studies):
    """6.22's State-Space A and B are written as matrices of the context
    (``[0, 1, ...; -k/m1, ...]``): doubling the coupler stiffness k in Scilab's
    context changes A, and the run matches the page's diagram with k doubled. The
    change goes into the context's lines: Scilab 6.1.1's ``scicos_simulate`` with a
    ``struct`` corrupts its heap on this diagram (also with A as bare numbers) and
    never exits."""
    st = _cars_study()
    d, t_end, h = st.diagram, st.t_end, st.h
    before, after, t_last = _result(studies, "cars")
    ref0 = _last_state(d, t_end, h, t_last)
    ref1 = _last_state(d.with_context(st.change), t_end, h, t_last)
    y0 = np.array([ref0[1], ref0[0] - ref0[2]])        # C picks v1 and z1 - z2
    y1 = np.array([ref1[1], ref1[0] - ref1[2]])
    assert np.allclose(before, y0, rtol=1e-6, atol=0)
    assert np.allclose(after, y1, rtol=1e-6, atol=0)
    assert abs(after[1] - before[1]) > 0.2 * abs(before[1])   # the stretch changed


def test_without_a_context_the_dialogs_keep_their_numbers():
    """A diagram whose units were never checked (a subsystem exported on its own) has
    no context: an expression would name undefined variables, so numbers stay."""
    P = _params()
    xml = xcos.content_xml(disk(P), 2.0, 0.01)
    assert 'value="-0.25"' in xml and 'value="-b/J"' not in xml


def test_a_dimensionless_system_has_a_dimensionless_time():
    P = Parameters("nd")
    P.add("a", 2.0, "1", "assumed")
    P.add("x0", 1.0, "1", "assumed")
    d = _feedback_loop("x' = -a x", "g", "Gain", x0=P.x0, gain=-P.a)
    with pytest.raises(DiagramError, match="must be 1/s"):
        d.check_units(P)
    assert str(d.check_units(P, time="1")).startswith("3 wires")
    # the Scope windows' time axis (ch6_scopes.sce reads it from the context), kept
    # through the description
    for diagram in (d, Diagram.from_description(d.describe())):
        xml = xcos.content_xml(diagram, 1.0, 0.1)
        assert '<add value="// ch6_xlabel: Time"/>' in xml
        assert 'value="x"' in xml                   # the scope's input: no unit shown
    assert "ch6_xlabel" not in xcos.content_xml(disk(_params()), 1.0, 0.1)


def test_a_scope_input_port_is_labelled_with_its_signals_and_units():
    """What ch6_scopes.sce turns into a plot's y label and legend: one "name (unit)"
    per signal, through a Mux."""
    P = _params()
    d = Diagram("mux")
    d.add("F", "Constant", value=P.F0)
    d.add("v", "Integrator", initial_condition=0.0, state="v")
    d.add("g", "Gain", gain=1 / P.m)
    d.add("mux", "Mux", inputs=2)
    d.add("Scope", "Scope")
    d.connect("F", "g", label="$F$").connect("g", "v", label=r"$\dot v$")
    d.connect("F", "mux:1").connect("v", "mux:2", label="$v$")
    d.connect("mux", "Scope")
    d.check_units(P)
    xml = xcos.content_xml(d, 1.0, 0.1)
    first = next(w.src for w in d._wires if (w.dst, w.dst_port) == ("mux", 1))
    want = {"F": "F (N); v (m/s)", "v": "v (m/s); F (N)"}[first]   # as laid out
    assert f'value="{want}"' in xml
