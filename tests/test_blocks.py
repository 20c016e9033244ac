"""Tests of ch6.blocks: values at and around edges, vectorisation, parameter errors."""

import math

import numpy as np
import pytest

from ch6 import LeftLimit
from ch6 import blocks as B


def test_step_is_right_continuous_and_left_limit_sees_before():
    assert B.step(0.999, 1.0, 0.0, 5.0) == 0.0
    assert B.step(1.0, 1.0, 0.0, 5.0) == 5.0
    assert B.step(LeftLimit(1.0), 1.0, 0.0, 5.0) == 0.0
    assert B.step(LeftLimit(1.001), 1.0, 0.0, 5.0) == 5.0
    np.testing.assert_array_equal(B.step(np.array([0.0, 1.0, 2.0]), 1.0, -1.0, 1.0),
                                  [-1.0, 1.0, 1.0])
    assert isinstance(B.step(0.5), float)


def test_step_edge_within_round_off():
    t = 3 * 0.1                         # 0.30000000000000004
    assert B.step(t, 0.3) == 1.0
    assert B.step(LeftLimit(t), 0.3) == 0.0


def test_pulse_two_steps():
    t = np.array([-0.01, 0.0, 0.019, 0.02, 0.03])
    np.testing.assert_array_equal(B.pulse(t, 5.0, 0.0, 0.02), [0, 5, 5, 0, 0])
    assert B.pulse(LeftLimit(0.02), 5.0, 0.0, 0.02) == 5.0
    assert B.pulse(LeftLimit(0.0), 5.0, 0.0, 0.02) == 0.0
    with pytest.raises(ValueError, match="width"):
        B.pulse(0.0, 1.0, 0.0, -0.1)


def test_pulse_generator_edges_and_periods():
    kw = dict(amplitude=2.0, period=0.0314, pulse_width=10.0)
    for n in range(0, 40, 7):
        up, down = n * 0.0314, n * 0.0314 + 0.00314
        assert B.pulse_generator(up, **kw) == 2.0
        assert B.pulse_generator(LeftLimit(up), **kw) == 0.0
        assert B.pulse_generator(down, **kw) == 0.0
        assert B.pulse_generator(LeftLimit(down), **kw) == 2.0
        assert B.pulse_generator(up + 0.001, **kw) == 2.0
        assert B.pulse_generator(up + 0.01, **kw) == 0.0
    t = np.arange(10000) * (10 * 0.0314 / 10000)   # ten whole periods
    y = B.pulse_generator(t, **kw)
    assert y.shape == t.shape
    # array and scalar forms agree
    np.testing.assert_array_equal(y, [B.pulse_generator(float(ti), **kw) for ti in t])
    # duty cycle 10 %
    assert abs(y.mean() / 2.0 - 0.1) < 0.01


def test_pulse_generator_phase_delay_and_limits():
    assert B.pulse_generator(0.5, period=1.0, pulse_width=50, phase_delay=1.0) == 0.0
    assert B.pulse_generator(1.2, period=1.0, pulse_width=50, phase_delay=1.0) == 1.0
    assert B.pulse_generator(0.3, period=1.0, pulse_width=0) == 0.0
    assert B.pulse_generator(0.99, period=1.0, pulse_width=100) == 1.0
    assert B.pulse_generator(LeftLimit(1.0), period=1.0, pulse_width=100) == 1.0


@pytest.mark.parametrize("kw,match", [
    (dict(period=0.0), "period"), (dict(period=-1.0), "period"), (dict(pulse_width=120), "0-100"),
    (dict(pulse_width=-5), "0-100"), (dict(period=float("nan")), "period")])
def test_pulse_generator_bad_parameters(kw, match):
    with pytest.raises(ValueError, match=match):
        B.pulse_generator(0.0, **kw)


def test_sine_wave_parameters():
    t = np.linspace(0, 1, 11)
    np.testing.assert_allclose(B.sine_wave(t, 0.05, 20.0, 0.3, 1.0),
                               0.05 * np.sin(20 * t + 0.3) + 1.0)
    assert B.sine_wave(0.0, 2.0, 1.0, np.pi / 2) == pytest.approx(2.0)


def test_ramp_and_clock():
    np.testing.assert_array_equal(B.ramp(np.array([0.0, 1.0, 3.0]), 2.0, 1.0, 5.0), [5.0, 5.0, 9.0])
    assert B.ramp(3.0, 2.0, 1.0, 5.0) == 9.0
    assert B.ramp(0.5, 2.0, 1.0, 5.0) == 5.0
    assert B.clock(0.25) == 0.25


def test_saturation():
    np.testing.assert_array_equal(B.saturation(np.array([-2.0, 0.1, 9.0]), 2.4, 0.0),
                                  [0.0, 0.1, 2.4])
    assert B.saturation(-1.0, np.inf, 0.0) == 0.0
    assert B.saturation(3.0, np.inf, 0.0) == 3.0
    assert B.saturation(0.5, 0.5, 0.5) == 0.5
    with pytest.raises(ValueError, match="above upper_limit"):
        B.saturation(0.0, upper_limit=-1.0, lower_limit=1.0)
    with pytest.raises(ValueError, match="NaN"):
        B.saturation(0.0, upper_limit=float("nan"))


def test_dead_zone():
    np.testing.assert_array_equal(B.dead_zone(np.array([-2.0, -0.5, 0.0, 0.5, 2.0]), -0.5, 0.5),
                                  [-1.5, 0.0, 0.0, 0.0, 1.5])
    with pytest.raises(ValueError, match="swap"):
        B.dead_zone(0.0, 1.0, -1.0)


def test_sign_of_zero_is_zero():
    assert B.sign(0.0) == 0.0 and B.sign(-3.0) == -1.0 and B.sign(2) == 1.0
    np.testing.assert_array_equal(B.sign(np.array([-1e-300, 0.0, 1e-300])), [-1.0, 0.0, 1.0])
    assert B.abs_block(-2.5) == 2.5


def test_coulomb_viscous_friction():
    np.testing.assert_allclose(
        B.coulomb_viscous_friction(np.array([-2.0, 0.0, 3.0]), offset=1.5, gain=0.5),
        [-2.5, 0.0, 3.0])
    with pytest.raises(ValueError, match="offset"):
        B.coulomb_viscous_friction(1.0, offset=-1.0)


def test_math_function():
    assert B.math_function(0.0625, "pow", 0.25) == pytest.approx(0.5)
    assert B.math_function(3.0, "square") == 9.0
    np.testing.assert_allclose(B.math_function(np.array([1.0, 4.0]), "sqrt"), [1.0, 2.0])
    with pytest.raises(ValueError, match="negative input"):
        B.math_function(-0.01, "pow", 0.25)
    with pytest.raises(ValueError, match="exponent"):
        B.math_function(1.0, "pow")
    with pytest.raises(ValueError, match="unknown Math Function"):
        B.math_function(1.0, "cube")


def test_check_on_grid():
    np.testing.assert_array_equal(B.check_on_grid([0.0, 0.02, 0.05], 1e-4), [0, 200, 500])
    np.testing.assert_array_equal(B.check_on_grid([0.0314 * 3, 0.0314 * 3 + 0.00314], 1e-5),
                                  [9420, 9734])
    with pytest.raises(ValueError, match=r"switching time 0\.01495 s is not on the grid"):
        B.check_on_grid([0.01495], 1e-4)


# --- bad input (issue 6, item 6) -------------------------------------------------------------

NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize("param", ["amplitude", "frequency", "phase", "bias"])
@pytest.mark.parametrize("bad", [NAN, INF])
@pytest.mark.parametrize("t", [0.5, np.array([0.0, 0.5])], ids=["scalar", "array"])
def test_sine_wave_rejects_a_non_finite_parameter(param, bad, t):
    with pytest.raises(ValueError, match=f"sine_wave: {param} must be finite"):
        B.sine_wave(t, **{param: bad})


@pytest.mark.parametrize("t", [NAN, INF, -INF, np.array([0.0, NAN]), np.array([INF, 1.0])])
def test_sine_wave_rejects_a_non_finite_time(t):
    with pytest.raises(ValueError, match="sine_wave: the time"):
        B.sine_wave(t)


def test_sine_wave_at_an_infinite_time_says_why_not_math_domain_error():
    with pytest.raises(ValueError, match="no value at an infinite time"):
        B.sine_wave(INF, amplitude=2.0, frequency=3.0)


def test_sine_wave_still_fast_path_values():
    assert B.sine_wave(0.5, 2.0, 3.0, 0.1, 1.0) == 2.0 * math.sin(1.6) + 1.0
    np.testing.assert_array_equal(B.sine_wave(np.array([0.0, 0.5]), 2.0, 3.0),
                                  2.0 * np.sin(np.array([0.0, 1.5])))


@pytest.mark.parametrize("block", [B.step, B.pulse, B.pulse_generator])
def test_source_blocks_reject_a_nan_time(block):
    with pytest.raises(ValueError, match="NaN time"):
        block(NAN)
    with pytest.raises(ValueError, match="1 NaN value.s., the first at index 1"):
        block(np.array([0.0, NAN, 1.0]))


def test_pulse_generator_rejects_an_infinite_time():
    with pytest.raises(ValueError, match="pulse_generator: .* infinite time"):
        B.pulse_generator(INF)
    with pytest.raises(ValueError, match="pulse_generator: .*1 infinite value"):
        B.pulse_generator(np.array([0.0, -INF]))


def test_step_and_pulse_have_limits_at_infinite_times():
    # documented: +inf is after every edge, -inf before (no tolerance at infinity)
    assert B.step(INF, 1.0, 2.0, 5.0) == 5.0 and B.step(-INF, 1.0, 2.0, 5.0) == 2.0
    assert B.pulse(INF, 3.0, 0.0, 1.0) == 0.0 and B.pulse(-INF, 3.0, 0.0, 1.0) == 0.0
    np.testing.assert_array_equal(B.step(np.array([-INF, 0.0, 1.0, INF]), 1.0),
                                  [0.0, 0.0, 1.0, 1.0])
