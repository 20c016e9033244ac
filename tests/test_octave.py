"""The MATLAB listings of the book, run in GNU Octave and compared with the pages' Python.

Every fenced ``matlab`` block of a problem page is shipped as an M-file of
``book/matlab`` (``ch6_book.matlab_listings`` names them; the build copies them into the
site and links them from the page). ``test_every_listing_is_its_file`` needs no Octave:
each page's block and its file must be the same text, and every file must be a page's
listing.

``test_every_listing_runs_in_octave`` runs every file in ONE Octave process (``pkg load
control``), each in its own function workspace, saves its numeric variables, and
compares them with the page's Python twin rebuilt from the page's stored parameters:
``ch6.lti.lsim`` with the hold stated, or the page's ODE4 run. Without ``octave`` or its
control package it skips and says so; in CI (``CI`` set) it fails.

What Octave cannot test, and how the test deals with it:

* **The hold.** Given no method, MATLAB's ``lsim`` chooses ZOH or FOH from the input's
  smoothness (MathWorks documents no more); Octave's (octave-control 3.4) always uses
  FOH and takes no method argument. So a listing that calls ``lsim`` without a method
  is compared with the page's FOH twin; where the page's own twin is ZOH (6.4) the test
  also runs ``lsim(c2d(sys, dt, 'zoh'), ...)`` on the listing's variables and compares
  that with the ZOH twin. MATLAB's automatic choice itself is tested nowhere.
* **Graphics.** ``plot``, ``figure``, ``grid``, ``xlabel`` and ``ylabel`` are stand-ins
  that check their arguments as the real ones would (x and y of each pair the same
  length, labels text) and draw nothing, so the test needs no display or gnuplot.
* **Simulink.** ``Prob6.m`` (6.7) calls ``sim('Prob6_6')``. Octave has no Simulink: the
  test gives it a stand-in ``sim`` that runs the model of the page (the Transfer Fcn
  k/(ms² + bs + k) driven by the Sine Wave U sin(w_in t), from rest) by ode4 at the
  caller's ``dt`` up to ``tstop`` and returns ``t``, ``x_in`` and ``x`` to the caller's
  workspace, as the model's To Workspace blocks do. What is tested is the M-file's
  loop, indexing and amplitude ratio, against the page's ODE4 sweep.
"""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.io import loadmat

import ch6_book                          # book/_ext, on sys.path by tests/conftest.py
from ch6 import ODE4
from ch6.blocks import saturation, sine_wave, step
from ch6.lti import lsim
from ch6_notebooks import PARAMETERS_KEY, load, output_metadata

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "book" / "problems"
LISTINGS = ch6_book.matlab_listings(PROBLEMS)

#: Largest difference allowed between Octave's and Python's values, relative to the
#: largest magnitude of the Python value, unless a comparison says otherwise.
DEFAULT_TOL = 1e-9
#: Seconds Octave may take for all listings before the test fails (it takes a few).
TIMEOUT = 300


# -- without Octave ------------------------------------------------------------------------
def test_every_listing_is_its_file():
    assert [name for _, _, name, _ in LISTINGS] == [
        "p6_04.m", "p6_05.m", "Prob6.m", "p6_09.m", "p6_17.m", "run_Prob22.m",
        "run_Prob23.m"]
    for stem, cell_id, name, code in LISTINGS:
        f = ROOT / ch6_book.MATLAB_SOURCES / name
        assert f.read_text(encoding="utf-8") == code, (
            f"{stem} (cell {cell_id}): the page's MATLAB listing and {f} differ")
    shipped = ch6_book.check_matlab_files(ROOT)
    assert sorted(n for _, n, _ in shipped) == sorted(p.name for p in (
        ROOT / ch6_book.MATLAB_SOURCES).glob("*.m"))
    assert set(CASES) == {name for _, _, name, _ in LISTINGS}


def test_a_listing_that_differs_from_its_file_stops_the_build(tmp_path):
    for sub in ("book/problems", "book/matlab"):
        (tmp_path / sub).mkdir(parents=True)
    for stem, _, name, code in LISTINGS[:2]:
        shutil.copy(PROBLEMS / f"{stem}.ipynb", tmp_path / "book/problems")
        (tmp_path / "book/matlab" / name).write_text(code, encoding="utf-8")
    assert len(ch6_book.check_matlab_files(tmp_path)) == 2
    f = tmp_path / "book/matlab" / LISTINGS[1][2]
    f.write_text(LISTINGS[1][3].replace("0.6*ones", "0.7*ones"), encoding="utf-8")
    with pytest.raises(ch6_book.ExtensionError, match=r"p6_05_ssr_step_lsim \(cell "
                       r"cell-10\): the MATLAB listing differs from book/matlab/p6_05.m"):
        ch6_book.check_matlab_files(tmp_path)
    f.unlink()
    with pytest.raises(ch6_book.ExtensionError, match="with no file book/matlab/p6_05.m"):
        ch6_book.check_matlab_files(tmp_path)
    f.write_text(LISTINGS[1][3], encoding="utf-8")
    (tmp_path / "book/matlab/extra.m").write_text("x = 1;\n")
    with pytest.raises(ch6_book.ExtensionError, match="extra.m: no page shows"):
        ch6_book.check_matlab_files(tmp_path)


def test_the_build_ships_every_m_file(tmp_path):
    class Builder:
        format = "html"

    class App:
        srcdir, outdir, builder = str(ROOT), str(tmp_path), Builder()
    app = App()
    ch6_book._write_matlab(app)
    out = tmp_path / ch6_book.MATLAB_DIR
    assert sorted(p.name for p in out.iterdir()) == sorted(CASES)
    for name in CASES:
        assert (out / name).read_bytes() == (ROOT / ch6_book.MATLAB_SOURCES / name
                                             ).read_bytes()
    assert [n for n, _ in app.ch6_matlab["p6_23_quarter_car_bump"]] == ["run_Prob23.m"]
    Builder.format = "latex"                        # checked, not written
    ch6_book._write_matlab(App())


def test_the_book_links_each_pages_m_files():
    class App:
        ch6_matlab = {"p6_07_amplitude_ratio_sweep": [("Prob6.m", "sim('Prob6_6')\n")],
                      "p6_23_quarter_car_bump": [("run_Prob23.m", "% not sim('P')\n"
                                                                  "y = lsim(s, u, t);\n")]}
    path = lambda p, flag: "../../" + p                       # noqa: E731
    xcos = '<p class="ch6-xcos">Xcos model of this page: ...</p>'
    body = ('<section id="block-diagram">\n<h2>Block diagram<a class="headerlink" '
            f'href="#block-diagram">#</a></h2>{xcos}\n<p>The model.</p></section>')
    ctx = {"body": body, "pathto": path}
    ch6_book._link_matlab(App(), "book/problems/p6_23_quarter_car_bump", "", ctx, None)
    out = ctx["body"]
    assert out.count('class="ch6-matlab"') == 1
    assert out.index("ch6-xcos") < out.index("ch6-matlab") < out.index("The model.")
    assert 'href="../../_downloads/matlab/run_Prob23.m" download' in out
    assert "stand-in" not in out
    ctx = {"body": body.replace(xcos, ""), "pathto": path}
    ch6_book._link_matlab(App(), "book/problems/p6_07_amplitude_ratio_sweep", "", ctx,
                          None)
    assert "</h2><p class=\"ch6-matlab\">" in ctx["body"]
    assert "stand-in for <code>sim</code>" in ctx["body"]
    div = '<div class="ch6-xcos"><p>Xcos model ...</p><p>How to run it.</p></div>'
    ctx = {"body": body.replace(xcos, div), "pathto": path}
    ch6_book._link_matlab(App(), "book/problems/p6_23_quarter_car_bump", "", ctx, None)
    assert ctx["body"].index("</div>") < ctx["body"].index("ch6-matlab")
    other = {"body": body, "pathto": path}
    ch6_book._link_matlab(App(), "book/problems/p6_01_disk_viscous_friction", "", other,
                          None)
    assert other["body"] == body


# -- the pages' Python twins ---------------------------------------------------------------
def _parameters(stem: str) -> dict[str, Any]:
    """The stored parameters of a page (matrices and vectors as arrays)."""
    vals: dict[str, Any] = {}
    for _, meta in output_metadata(load(PROBLEMS / f"{stem}.ipynb"), PARAMETERS_KEY):
        for p in meta["parameters"]:
            v = p["value"]
            vals[p["name"]] = (np.array(ast.literal_eval(v), dtype=float)
                               if isinstance(v, str) and v.startswith("[") else v)
    return vals


@dataclass
class Expect:
    """One Octave variable and the Python value it must equal."""

    value: Any
    what: str                      # the Python twin it comes from
    tol: float = DEFAULT_TOL


@dataclass
class Case:
    """One listing: the Octave commands run after it, and what its variables must be."""

    page: str
    expect: Callable[[dict], dict[str, Expect]]   # page parameters -> variable -> Expect
    after: str = ""                                # Octave, in the listing's workspace
    plots: int = 1                                 # plot calls the listing makes
    note: str = ""


def _grid(t_end: float, dt: float) -> np.ndarray:
    return np.linspace(0.0, t_end, round(t_end / dt) + 1)


def _p6_04(P):
    t = _grid(P["t_end"], P["dt_s"])
    Fa = np.zeros_like(t)
    Fa[:int(P["n_on"])] = P["F0"]
    tf = ([1.0], [P["m"], P["b"], P["k"]])
    return {"t": Expect(t, "t = 0:0.001:5"), "Fa": Expect(Fa, "Fa(1:51) = 8"),
            "z": Expect(lsim(tf, Fa, t, hold="foh")[0], "ch6.lti.lsim, hold='foh'"),
            "z_zoh": Expect(lsim(tf, Fa, t, hold="zoh")[0], "ch6.lti.lsim, hold='zoh' "
                            "(the page's twin)")}


def _p6_05(P):
    t = _grid(P["t_end"], P["dt_s"])
    u = P["u0"] * np.ones_like(t)
    sys = (P["A"], P["B"], P["C"], np.array([[P["D"]]]))
    return {"A": Expect(P["A"], "A"), "B": Expect(P["B"], "B"), "C": Expect(P["C"], "C"),
            "D": Expect(P["D"], "D"), "x0": Expect(P["x0"], "x0"), "u": Expect(u, "u"),
            "y": Expect(lsim(sys, u, t, P["x0"], hold=P["hold"])[0],
                        f"ch6.lti.lsim, hold={P['hold']!r} (the page's twin; Octave's "
                        "FOH is the same for this constant input)")}


def _p6_09(P):
    t = _grid(P["t_end"], P["T"])
    u = sine_wave(t, amplitude=P["amp"], frequency=P["omega"])
    sys = (P["A"], P["B"].reshape(-1, 1), P["C_out"].reshape(1, -1), np.array([[P["D"]]]))
    return {"A": Expect(P["A"], "A"), "B": Expect(P["B"], "B"),
            "C": Expect(P["C_out"], "C"), "x0": Expect(P["x0"], "x0"),
            "u": Expect(u, "u = 0.5 sin 10t"),
            "y": Expect(lsim(sys, u, t, P["x0"], hold=P["hold"])[0],
                        f"ch6.lti.lsim, hold={P['hold']!r} (the page's twin)")}


def _p6_17(P):
    t = _grid(P["t_end"], P["T"])
    u = saturation(P["k"] * t**2, P["E_max"], P["E_min"])
    tf = ([P["RC"], 0.0], [P["RC"], 1.0])
    return {"t": Expect(t, "t = 0:1e-4:0.2"), "u": Expect(u, "the input blocks of 6.16"),
            "y": Expect(lsim(tf, u, t, hold=P["hold"])[0],
                        f"ch6.lti.lsim, hold={P['hold']!r} (the page's twin)")}


def _matrices_6_22(P):
    m1, m2, m3, k, b, br = (P[n] for n in ("m1", "m2", "m3", "k", "b", "b_r"))
    A = np.array([[0, 1, 0, 0, 0, 0],
                  [-k / m1, -(b + br) / m1, k / m1, b / m1, 0, 0],
                  [0, 0, 0, 1, 0, 0],
                  [k / m2, b / m2, -2 * k / m2, -(2 * b + br) / m2, k / m2, b / m2],
                  [0, 0, 0, 0, 0, 1],
                  [0, 0, k / m3, b / m3, -k / m3, -(b + br) / m3]])
    B = np.array([0, 1 / m1, 0, 0, 0, 0])
    C = np.array([[0, 1, 0, 0, 0, 0], [1, 0, -1, 0, 0, 0]], dtype=float)
    return A, B, C


#: Every this many ODE4 steps of 6.22 (h = 0.01 s) is a sample of run_Prob22.m (0.1 s).
STRIDE_6_22 = 10


def _p6_22(P):
    A, B, C = _matrices_6_22(P)
    F_a = P["F_a"]
    n = round(P["t_end"] / P["h"])
    # The page's ODE4 run (the State-Space block driven by the Step block, from rest),
    # without 60000 solver calls: for a linear model with a constant input one ODE4 step
    # is an affine map x -> Phi x + g. ODE4 itself gives Phi and g, from one step of the
    # unit states and of the rest state (7 columns of one run), and the map is applied n
    # times: the same arithmetic as the run, in another order (it agreed with the
    # solve_ivp run to 5e-11 of the largest value when this was written).
    BF = (B * F_a)[:, None]
    one = solve_ivp(lambda t, X: (A @ X.reshape(6, 7) + BF).ravel(), (0.0, P["h"]),
                    np.hstack([np.eye(6), np.zeros((6, 1))]).ravel(), method=ODE4,
                    dt=P["h"])
    step_map = one.y[:, -1].reshape(6, 7)
    g = step_map[:, 6]
    Phi = step_map[:, :6] - g[:, None]
    x = np.zeros((n + 1, 6))
    for j in range(n):
        x[j + 1] = Phi @ x[j] + g
    y_ode4 = (x[::STRIDE_6_22] @ C.T)
    t = np.linspace(0.0, P["t_end"], n + 1)[::STRIDE_6_22]
    y_lsim = lsim((A, B.reshape(-1, 1), C, np.zeros((2, 1))), np.full(t.size, F_a), t,
                  np.zeros(6), hold="zoh")[0]
    return {**{n: Expect(P[p], p) for n, p in (("m1", "m1"), ("m2", "m2"), ("m3", "m3"),
                                               ("k", "k"), ("b", "b"), ("br", "b_r"),
                                               ("Fa", "F_a"))},
            "A": Expect(A, "A of the page"), "t": Expect(t, "every 10th ODE4 step"),
            "y": Expect(y_lsim, "ch6.lti.lsim, hold='zoh'"),
            "y_vs_ode4": Expect(y_ode4, "the page's ODE4 run, h = 0.01 s", 1e-8)}


def _p6_23(P):
    t = _grid(P["t_end"], P["h"])
    m1, m2, k1, b, k2 = (P[n] for n in ("m1", "m2", "k1", "b", "k2"))
    A = np.array([[0, 1, 0, 0], [-k1 / m1, -b / m1, k1 / m1, b / m1], [0, 0, 0, 1],
                  [k1 / m2, b / m2, -(k1 + k2) / m2, -b / m2]])
    B = np.array([[0], [0], [0], [k2 / m2]])
    C = np.array([[1, 0, -1, 0], [0, 1, 0, -1]], dtype=float)
    zin = step(t, 0.0, 0.0, P["H"]) + step(t, P["T_b"], 0.0, -P["H"])  # the Step blocks
    return {**{n: Expect(P[n], n) for n in ("m1", "m2", "k1", "b", "k2")},
            "zin": Expect(zin, "the two Step blocks and the Sum, sampled"),
            "y": Expect(lsim((A, B, C, np.zeros((2, 1))), zin, t, hold="zoh")[0],
                        "ch6.lti.lsim, hold='zoh' (the page's twin)")}


def _p6_07(P):
    """The page's sweep: every run in the input phase tau = w t, one ODE4 solve."""
    num, den = [P["k"] / P["m"]], [1.0, P["b"] / P["m"], P["k"] / P["m"]]
    A = np.array([[0.0, 1.0], [-den[2], -den[1]]])
    Bv = np.array([[0.0], [1.0]])
    omegas = P["dw"] * np.arange(1, int(P["n_w"]) + 1)
    inv_w = 1.0 / omegas
    span, n = 2 * np.pi * P["n_cycles"], int(P["n_steps"])

    def rhs(tau, y):
        Z = y.reshape(2, -1)
        return ((A @ Z + Bv * sine_wave(tau, P["U"], 1.0)) * inv_w).ravel()

    sol = solve_ivp(rhs, (0.0, span), np.zeros(2 * omegas.size), method=ODE4,
                    dt=span / n)
    x = num[0] * sol.y.reshape(2, omegas.size, -1)[0]
    window = slice(int(P["i_first"]) - 1, n + 1)
    AR = np.max(x[:, window], axis=1) / np.max(sine_wave(sol.t, P["U"], 1.0))
    return {"w": Expect(omegas, "w = 1:1:100"),
            "AR": Expect(AR, "the page's ODE4 sweep (in tau = w t)")}


CASES: dict[str, Case] = {
    "p6_04.m": Case("p6_04_mbk_pulse_lsim", _p6_04,
                    after="z_zoh = lsim(c2d(sysG, 0.001, 'zoh'), Fa, t);",
                    note="lsim without a method: Octave's FOH; ZOH by c2d"),
    "p6_05.m": Case("p6_05_ssr_step_lsim", _p6_05),
    "Prob6.m": Case("p6_07_amplitude_ratio_sweep", _p6_07,
                    note="Simulink's sim stood in by ode4 of the page's model"),
    "p6_09.m": Case("p6_09_rlc_lsim", _p6_09),
    "p6_17.m": Case("p6_17_washout_filter_lsim", _p6_17),
    "run_Prob22.m": Case("p6_22_locomotive_cars", _p6_22, after="y_vs_ode4 = y;"),
    "run_Prob23.m": Case("p6_23_quarter_car_bump", _p6_23, plots=0),
}


# -- in Octave -----------------------------------------------------------------------------
_STUBS = {
    "plot.m": """function varargout = plot(varargin)
  % stand-in for plot: checks the x-y pairs as plot would, draws nothing
  global ch6_plots
  a = varargin; k = 1;
  while k <= numel(a)
    if ischar(a{k}), error('plot: a line style without data'); end
    if k == numel(a) || ischar(a{k+1})
      y = a{k}; x = 1:size(y(:,:), 1); k = k + 1;
    else
      x = a{k}; y = a{k+1}; k = k + 2;
    end
    if k <= numel(a) && ischar(a{k}), k = k + 1; end
    if ~isnumeric(x) || ~isnumeric(y) || isempty(y)
      error('plot: x and y must be numeric and not empty');
    end
    if isvector(y), ny = numel(y); else, ny = size(y, 1); end
    if numel(x) ~= ny
      error('plot: x has %d points and y %d', numel(x), ny);
    end
  end
  ch6_plots = ch6_plots + 1;
  varargout = cell(1, nargout);
end
""",
    "figure.m": """function varargout = figure(varargin)
  % stand-in for figure: draws nothing
  varargout = cell(1, nargout);
end
""",
    "grid.m": """function grid(varargin)
  % stand-in for grid
  if ~all(cellfun(@ischar, varargin)), error('grid: arguments must be text'); end
end
""",
}
for _label in ("xlabel", "ylabel"):
    _STUBS[f"{_label}.m"] = f"""function varargout = {_label}(s, varargin)
  % stand-in for {_label}: the label must be text
  if ~ischar(s), error('{_label}: the label must be text'); end
  varargout = cell(1, nargout);
end
"""


def _sim_stub(P: dict) -> str:
    """Octave's stand-in for Simulink's sim('Prob6_6'), with the page's parameters."""
    a1, a0, g, U = P["b"] / P["m"], P["k"] / P["m"], P["k"] / P["m"], P["U"]
    return f"""function sim(model)
  % stand-in for Simulink's sim: the page's Prob6_6.mdl, the Transfer Fcn
  % k/(m s^2 + b s + k) driven by the Sine Wave U sin(w_in t), by ode4 (RK4) at the
  % caller's dt up to tstop, from rest; t, x_in and x go to the caller's workspace
  if ~strcmp(model, 'Prob6_6'), error('sim: no stand-in for the model %s', model); end
  w_in = evalin('caller', 'w_in'); tstop = evalin('caller', 'tstop');
  dt = evalin('caller', 'dt');
  A = [0 1; -{a0!r} -{a1!r}]; B = [0; 1]; C = [{g!r} 0]; U = {U!r};
  n = round(tstop/dt);
  t = (0:n)'*dt;
  % one RK4 step is affine: z+ = Phi*z + G0*u(t) + Gh*u(t + dt/2) + G1*u(t + dt)
  Phi = rk4(A, B, dt, eye(2), 0, 0, 0);
  G0 = rk4(A, B, dt, [0; 0], 1, 0, 0); Gh = rk4(A, B, dt, [0; 0], 0, 1, 0);
  G1 = rk4(A, B, dt, [0; 0], 0, 0, 1);
  u = @(tt) U*sin(w_in*tt);
  w = G0*u(t(1:n)') + Gh*u(t(1:n)' + dt/2) + G1*u(t(2:n+1)');
  [V, L] = eig(Phi);                 % z(j+1) = Phi*z(j) + w(j), one mode at a time
  q = V \\ w;
  zq = zeros(2, n + 1);
  for i = 1:2
    zq(i, 2:end) = filter(1, [1 -L(i, i)], q(i, :));
  end
  assignin('caller', 't', t);
  assignin('caller', 'x_in', u(t));
  assignin('caller', 'x', real(C*V*zq)');
end

function zn = rk4(A, B, h, z, u0, uh, u1)
  k1 = A*z + B*u0; k2 = A*(z + h/2*k1) + B*uh;
  k3 = A*(z + h/2*k2) + B*uh; k4 = A*(z + h*k3) + B*u1;
  zn = z + h/6*(k1 + 2*k2 + 2*k3 + k4);
end
"""


_HARNESS = r"""1;
function ch6_status(out, msg)
  fid = fopen([out '.status'], 'w'); fprintf(fid, '%s', msg); fclose(fid);
end

function ch6_run(ch6_file, ch6_out, ch6_after)
  % the listing in this function's own workspace, then its numeric variables saved
  global ch6_plots
  ch6_plots = 0;
  ch6_status(ch6_out, 'started');
  ch6_t0 = tic();
  try
    source(ch6_file);
    eval(ch6_after);
  catch ch6_err
    ch6_status(ch6_out, ['error: ' ch6_err.message]);
    return;
  end
  ch6_s = struct('ch6_plots', ch6_plots);
  ch6_names = who();
  for ch6_i = 1:numel(ch6_names)
    ch6_n = ch6_names{ch6_i};
    if ~strncmp(ch6_n, 'ch6_', 4) && isnumeric(eval(ch6_n))
      ch6_s.(ch6_n) = double(eval(ch6_n));
    end
  end
  save('-v7', [ch6_out '.mat'], '-struct', 'ch6_s');
  ch6_status(ch6_out, 'ok');
  printf('--- %s %.2f s\n', ch6_file, toc(ch6_t0));
end

fid = fopen('versions.txt', 'w');
fprintf(fid, 'octave %s\n', OCTAVE_VERSION);
try
  pkg load control
  v = ver('control');
  fprintf(fid, 'control %s\n', v.Version);
  fclose(fid);
catch err
  fprintf(fid, 'control missing: %s\n', err.message);
  fclose(fid);
  exit(3);
end
warning('off', 'Octave:shadowed-function');
addpath(fullfile(pwd, 'stubs'));
"""

#: Deliberate faults: each must fail with the file's name and Octave's message.
FAULTS = {
    "fault_error.m": ("y = lsim(ss(-1, 1, 1, 0), ones(1, 3), 0:2);\nerror('a fault');\n",
                      "error: a fault"),
    # MATLAB's lsim(sys, u, t, x0, method): octave-control 3.4 takes no method; this is
    # why run_Prob23.m states its hold with c2d
    "fault_method.m": ("y = lsim(ss(-1, 1, 1, 0), ones(1, 3), 0:2, 0, 'zoh');\n",
                       "error: Invalid call to lsim"),
}


def _octave() -> str | None:
    return shutil.which("octave")


def _skip_or_fail(msg: str):
    if os.environ.get("CI"):
        pytest.fail("FAILED in CI: " + msg)
    print("\n" + "!" * 88 + "\n" + msg + "\n" + "!" * 88)
    pytest.skip(msg)


@dataclass
class Runs:
    versions: dict[str, str]
    status: dict[str, str]
    values: dict[str, dict]
    expected: dict[str, dict[str, Expect]]
    log: str
    wall: float
    octave: float
    refs: float = 0.0
    lines: list[str] = field(default_factory=list)


@pytest.fixture(scope="module")
def octave_runs(tmp_path_factory) -> Runs:
    octave = _octave()
    if octave is None:
        _skip_or_fail("GNU Octave is not installed (apt-get install octave "
                      "octave-control): the MATLAB listings were not run in Octave")
    tmp = tmp_path_factory.mktemp("octave")
    (tmp / "stubs").mkdir()
    for name, text in _STUBS.items():
        (tmp / "stubs" / name).write_text(text)
    (tmp / "stubs" / "sim.m").write_text(_sim_stub(_parameters(CASES["Prob6.m"].page)))
    lines = [_HARNESS]
    files = {name: ROOT / ch6_book.MATLAB_SOURCES / name for name in CASES}
    for name, (text, _) in FAULTS.items():
        files[name] = tmp / name
        files[name].write_text(text)
    for name, f in files.items():
        after = CASES[name].after if name in CASES else ""
        lines.append(f"ch6_run('{f}', '{tmp / name}', '{after.replace(chr(39), 2 * chr(39))}');")
    script = tmp / "run_all.m"
    script.write_text("\n".join(lines) + "\n")
    env = {**os.environ, "LC_ALL": "C"}
    env.pop("DISPLAY", None)
    t0 = time.perf_counter()
    times = {}
    with open(tmp / "octave.log", "w") as fh:
        proc = subprocess.Popen([octave, "--no-gui", "--no-window-system", "--norc",
                                 "--quiet", str(script)], stdout=fh,
                                stderr=subprocess.STDOUT, cwd=tmp, env=env)
        waiter = threading.Thread(target=lambda: (proc.wait(), times.setdefault(
            "octave", time.perf_counter() - t0)))
        waiter.start()
        t1 = time.perf_counter()       # the Python twins, while Octave runs
        expected = {name: c.expect(_parameters(c.page)) for name, c in CASES.items()}
        refs = time.perf_counter() - t1
        waiter.join(timeout=TIMEOUT)
        if waiter.is_alive():
            proc.kill()
            waiter.join()
            started = [n for n in files if (tmp / f"{n}.status").exists()
                       and (tmp / f"{n}.status").read_text() == "started"]
            pytest.fail(f"Octave did not finish in {TIMEOUT} s (running "
                        f"{', '.join(started) or 'its start-up'}); its log: "
                        f"{tmp / 'octave.log'}")
    log = (tmp / "octave.log").read_text(errors="replace")
    versions = dict(line.split(" ", 1) for line in
                    (tmp / "versions.txt").read_text().splitlines()
                    if " " in line) if (tmp / "versions.txt").exists() else {}
    if versions.get("control", "").startswith("missing") or proc.returncode == 3:
        _skip_or_fail("octave-control is not installed (apt-get install octave-control): "
                      "the MATLAB listings were not run in Octave "
                      f"({versions.get('control', 'no version file')})")
    status, values = {}, {}
    for name in files:
        st = tmp / f"{name}.status"
        status[name] = st.read_text().strip() if st.exists() else "not run"
        if status[name] == "ok":
            values[name] = {k: v for k, v in loadmat(tmp / f"{name}.mat").items()
                            if not k.startswith("__")}
    return Runs(versions, status, values, expected, log, time.perf_counter() - t0,
                times.get("octave", float("nan")), refs)


def _difference(got: np.ndarray, want: Any) -> tuple[float | None, str]:
    """(largest difference relative to the largest |want|, or None, and why not)."""
    want = np.atleast_1d(np.asarray(want, dtype=float))
    got = np.atleast_1d(np.asarray(got, dtype=float))
    if got.size != want.size:
        return None, f"Octave has {got.shape}, Python {want.shape}"
    if want.ndim == 2 and got.shape != want.shape:
        got = got.reshape(want.shape[::-1]).T if got.shape == want.shape[::-1] else got
    if got.shape != want.shape:
        got = got.reshape(want.shape)
    scale = max(float(np.max(np.abs(want))), 1e-300)
    return float(np.max(np.abs(got - want))) / scale, ""


def _check(name: str, runs: Runs) -> tuple[list[str], str]:
    """(problems, report line) of one listing."""
    st = runs.status[name]
    if st != "ok":
        return [f"{name}: Octave stopped: {st}"], f"{name:13s} {st}"
    vals, case = runs.values[name], CASES[name]
    problems, parts = [], []
    if int(vals["ch6_plots"].item()) != case.plots:
        problems.append(f"{name}: {int(vals['ch6_plots'].item())} plot calls, expected "
                        f"{case.plots}")
    for var, e in runs.expected[name].items():
        if var not in vals:
            problems.append(f"{name}: Octave has no numeric variable {var}")
            continue
        d, why = _difference(vals[var], e.value)
        if d is None:
            problems.append(f"{name}: {var}: {why}")
        elif not d <= e.tol:
            problems.append(f"{name}: {var} differs from {e.what} by {d:.3g} (relative to "
                            f"its largest value); tolerance {e.tol:g}")
        if d is not None and np.size(e.value) > 1:
            parts.append(f"{var} {d:.1e}")
    secs = re.search(rf"^--- \S*/{re.escape(name)} ([\d.]+) s$", runs.log, re.M)
    line = (f"{name:13s} ok in {float(secs[1]) if secs else float('nan'):.2f} s; largest "
            f"relative differences: {', '.join(parts)}")
    return problems, line + (f" ({case.note})" if case.note else "")


def test_every_listing_runs_in_octave(octave_runs):
    runs = octave_runs
    print(f"\nGNU Octave {runs.versions.get('octave')}, octave-control "
          f"{runs.versions.get('control')}")
    problems = []
    for name in CASES:
        p, line = _check(name, runs)
        print(line)
        problems += p
    printed = [ln for ln in runs.log.splitlines() if ln and not ln.startswith("---")]
    print("Octave printed:" + "".join(f"\n  {ln}" for ln in printed))
    print(f"Octave test: {len(CASES)} listings and {len(FAULTS)} faults in one Octave "
          f"process, {runs.octave:.1f} s; the Python twins {runs.refs:.1f} s meanwhile; "
          f"{runs.wall:.1f} s in all")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("name", sorted(FAULTS))
def test_a_fault_fails_with_its_file_and_octaves_message(octave_runs, name):
    if name == "fault_method.m" and not octave_runs.versions.get("control", "").startswith(
            "3.4"):
        pytest.skip("this fault is of octave-control 3.4's lsim, which takes no method; "
                    f"found {octave_runs.versions.get('control')}")
    assert octave_runs.status[name].startswith(FAULTS[name][1]), octave_runs.status[name]
    problems, line = _check(name, octave_runs) if name in CASES else (
        [f"{name}: Octave stopped: {octave_runs.status[name]}"], "")
    assert problems and name in problems[0] and FAULTS[name][1] in problems[0]


def test_the_hold_matters_where_the_page_says_so(octave_runs):
    """6.4's Octave run (no method: FOH) is not the page's ZOH twin: the comparison can
    fail, by about the 1 % the page prints."""
    runs = octave_runs
    z = runs.values["p6_04.m"]["z"]
    d, _ = _difference(z, runs.expected["p6_04.m"]["z_zoh"].value)
    assert 5e-3 < d < 2e-2
    d, _ = _difference(runs.values["p6_04.m"]["z_zoh"], runs.expected["p6_04.m"]["z"].value)
    assert 5e-3 < d < 2e-2


def test_a_changed_parameter_is_caught(octave_runs):
    """The comparison sees a page parameter the M-file does not share."""
    P = _parameters(CASES["run_Prob23.m"].page)
    P["k2"] *= 1.001
    want = _p6_23(P)
    d, _ = _difference(octave_runs.values["run_Prob23.m"]["y"], want["y"].value)
    assert d > 1e-4
    d, _ = _difference(octave_runs.values["run_Prob23.m"]["k2"], want["k2"].value)
    assert d > DEFAULT_TOL


def test_octave_is_not_silently_missing_in_ci(monkeypatch):
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="FAILED in CI: no octave"):
        _skip_or_fail("no octave")


