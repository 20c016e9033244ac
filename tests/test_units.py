"""ch6.units: the unit strings of the book parsed by sympy.physics.units; conversions;
parameter Values with expressions; the units check of a StateModel."""

from __future__ import annotations

import copy
import json
import pickle

import numpy as np
import pytest
import sympy as sp

from ch6.params import Parameters, Value, evaluate
from ch6.symbolic import StateModel, state_model
from ch6.units import UnitError, convert, convert_temperature, parse


@pytest.mark.parametrize("text, si", [
    ("N·s/m", "kg/s"), ("kg·m²", "kg·m²"), ("N·m·s/rad", "kg·m²/s"), ("–", "1"),
    ("1", "1"), ("A/(V·s)", "s²·A²/(kg·m²)"), ("1/s", "1/s"), ("°C·s/J", "s³·K/(kg·m²)"),
    ("J/(kg·K)", "m²/(s²·K)"), ("Ω", "Ω"), ("A/Wb³", "s⁶·A⁴/(kg³·m⁶)"), ("m^3", "m³"),
    ("kg·m⁻¹", "kg/m"), ("samples", "1"), ("%", "1"), ("mph", "m/s"),
])
def test_parse(text, si):
    assert str(parse(text)) == si


def test_scales():
    assert parse("N·s/m").scale == 1 and parse("rad/s").scale == 1
    assert float(parse("mph").scale) == pytest.approx(0.44704)
    assert float(parse("%").scale) == 0.01


@pytest.mark.parametrize("bad, msg", [
    ("", "empty unit: write '1'"), ("A, V", "several units"),
    ("furlong", "unknown unit 'furlong'"), ("N//m", "unexpected '/'"),
    ("2 m", "a number other than 1"), ("N·(m", "ends too early"), (3, "must be a string"),
])
def test_parse_errors(bad, msg):
    with pytest.raises(UnitError, match=msg):
        parse(bad)


def test_conversions_go_through_sympy():
    assert convert(60, "mph", "m/s") == pytest.approx(26.8224, abs=1e-12)
    assert convert(1, "rpm", "rad/s") == pytest.approx(2 * np.pi / 60)
    assert convert_temperature(27.99, "°C", "°F") == pytest.approx(82.382)
    assert convert_temperature(32, "°F", "°C") == pytest.approx(0.0, abs=1e-12)
    assert convert_temperature(0, "K", "°C") == pytest.approx(-273.15)
    with pytest.raises(UnitError, match="different dimensions"):
        convert(1, "m", "s")
    with pytest.raises(UnitError, match="temperature scale"):
        convert_temperature(1, "°X", "K")


def _P() -> Parameters:
    P = Parameters("t")
    P.add("J", 2.0, "kg·m²", "assumed")
    P.add("b", 0.5, "N·m·s/rad", "assumed")
    P.add("n", 3, "1", "assumed")
    P.add("k", 1e-3, "N/m", "assumed")
    return P


def test_value_is_the_float_with_an_expression():
    P = _P()
    assert isinstance(P.b, Value) and P.b.expr == "b"
    g = -P.b / P.J
    assert isinstance(g, Value) and g.expr == "-b/J" and g == -0.25
    assert repr(g) == "-0.25" and str(g) == "-0.25" and f"{g:.3f}" == "-0.250"
    assert json.dumps(g) == "-0.25"
    assert (P.b * P.J**2).expr == "b*J^2"
    assert (1 / (P.J + P.b)).expr == "1/(J + b)"
    assert (P.J - (P.b - P.k)).expr == "J - (b - k)"
    assert (-(P.J + P.b)).expr == "-(J + b)"
    assert (P.J * -P.b).expr == "J*(-b)"
    assert (2 * P.b).expr == "2*b" and (P.b ** -1).expr == "b^(-1)"
    assert (0.1 * P.J).expr == "0.1*J"
    assert type(P.n) is int                          # whole numbers stay ints
    assert type(np.sqrt(P.J)) is np.float64
    assert sp.sympify(P.b) == sp.Float(0.5) and sp.Symbol("x") * P.b == 0.5 * sp.Symbol("x")
    assert pickle.loads(pickle.dumps(g)).expr == "-b/J" and copy.deepcopy(g).expr == "-b/J"
    assert isinstance(P.b + np.array([1.0]), np.ndarray)
    for e in ("-b/J", "b*J^2", "1/(J + b)", "J*(-b)", "b^(-1)"):
        assert evaluate(e, P.context()) == pytest.approx(
            eval(e.replace("^", "**"), {}, P.context()))
    with pytest.raises(ValueError, match="no value for q"):
        evaluate("q*b", P.context())


def test_parameter_units():
    P = _P()
    assert str(P.unit_of(-P.b / P.J)) == "1/s" and str(P.unit_of(P.k * P.J)) == "kg²·m²/s²"
    assert str(P.unit_of(2.0)) == "1"
    P.add("w", [1.0, 2.0], ["A", "V"], "assumed")
    assert P["w"].unit == "A, V" and [str(u) for u in P["w"].units] == ["A", "V"]
    with pytest.raises(UnitError, match="parameter 'w' has one unit per element"):
        P.unit_of("w")
    with pytest.raises(UnitError, match="parameter 'x' of problem t: empty unit"):
        P.add("x", 1.0, "", "assumed")
    with pytest.raises(UnitError, match="2 units for a value of 3 elements"):
        P.add("y", [1.0, 2.0, 3.0], ["A", "V"], "assumed")


def _disk():
    t = sp.Symbol("t", nonnegative=True)
    J, b = sp.symbols("J b", positive=True)
    th = sp.Function("theta")(t)
    return state_model([sp.Eq(J * th.diff(t, 2), -b * th.diff(t))], [th], t,
                       names=["theta", "omega"])


def test_state_model_units_consistent():
    m = _disk()
    chk = m.check_units({"theta": "rad", "omega": "rad/s"}, _P())
    assert str(chk) == "2 equations, 2 terms: consistent"
    data, meta = chk._repr_mimebundle_()
    assert meta["ch6.units"]["equations"] == 2
    assert meta["ch6.units"]["symbols"]["b"] == "N·m·s/rad"
    # units remembered by with_units, kept through subs
    m2 = m.with_units({"theta": "rad", "omega": "rad/s"}, _P())
    assert str(m2.check_units()) == "2 equations, 2 terms: consistent"


def test_state_model_units_mismatch_names_equation_term_and_units():
    m = _disk()
    P = Parameters("t")
    P.add("J", 2.0, "kg·m²", "assumed")
    P.add("b", 0.5, "N·s/m", "assumed")               # a linear damper's unit: wrong
    with pytest.raises(UnitError, match=r"equation domega/dt = -b\*omega/J: the term "
                                        r"-b\*omega/J has unit 1/\(m²·s²\), but its "
                                        r"state over time has unit 1/s²"):
        m.check_units({"theta": "rad", "omega": "rad/s"}, P)
    with pytest.raises(UnitError, match="symbol [bJ] has no unit"):
        m.check_units({"theta": "rad", "omega": "rad/s"})
    with pytest.raises(UnitError, match="no symbol named 'q'"):
        m.check_units({"q": "rad"})


def test_outputs_and_functions():
    t, x, u = sp.symbols("t x u")
    k, c, x0 = sp.symbols("k c x0")
    m = StateModel(t, [x], [u], sp.Matrix([-k * x + c * sp.sign(u) * sp.exp(-x / x0)]))
    units = {"x": "m", "u": "N", "k": "1/s", "c": "m/s", "x0": "m"}
    assert str(m.check_units(units)) == "1 equation, 2 terms: consistent"
    with pytest.raises(UnitError, match=r"exp\(-x/x0\).*must be dimensionless"):
        m.check_units({**units, "x0": "s"})
    mo = m.with_outputs([k * x * u])
    with pytest.raises(UnitError, match="the output y1 has no unit"):
        mo.check_units(units)
    assert str(mo.check_units(units, outputs=["N·m/s"])) == "2 equations, 3 terms: consistent"
    with pytest.raises(UnitError, match="output 1 = .*has unit"):
        mo.check_units(units, outputs=["N"])
