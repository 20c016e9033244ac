"""Tests of ch6.analysis: signal measures and the event-driven switching reference."""

import math

import numpy as np
import pytest

from ch6.analysis import (Mode, count_reversals, settling_time, switched_reference,
                          window_amplitudes)

# ----------------------------------------------------------------------------- measures


def test_count_reversals_counts_sign_changes_and_ignores_the_dead_band():
    t = np.linspace(0, 3, 3001)
    v = np.sin(2 * np.pi * t)                 # zeros at 0.5, 1, ..., 2.5 (and 0, 3)
    assert count_reversals(v) == 5
    assert count_reversals(-v) == 5
    # a velocity that stops and chatters near zero: the chatter does not count
    chatter = np.concatenate([np.ones(5), 1e-6 * (-1.0) ** np.arange(100), -np.ones(5)])
    assert count_reversals(chatter) == 99
    assert count_reversals(chatter, threshold=1e-5) == 1
    # exact zeros between two signs: one reversal, not two
    assert count_reversals([1.0, 0.0, 0.0, -1.0]) == 1
    assert count_reversals([1.0, 0.0, 2.0]) == 0
    assert count_reversals(np.zeros(10)) == 0


def test_count_reversals_bad_input():
    with pytest.raises(ValueError, match="1-D"):
        count_reversals(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="threshold"):
        count_reversals([1.0, -1.0], threshold=-1)
    with pytest.raises(ValueError, match="finite"):
        count_reversals([1.0, np.nan])


def test_settling_time_of_a_first_order_step_is_grid_independent():
    tau = 0.5
    exact = -tau * math.log(0.02)             # 1 - exp(-t/tau) enters the 2 % band
    for n in (201, 2001, 20001):
        t = np.linspace(0, 10, n)
        y = 1 - np.exp(-t / tau)
        ts = settling_time(t, y, final=1.0)
        assert abs(ts - exact) < 0.2 * (t[1] - t[0]) ** 2 / tau + 1e-9
    # default final is the last sample, the band can be changed
    t = np.linspace(0, 10, 20001)
    y = 1 - np.exp(-t / tau)
    assert abs(settling_time(t, y, band=0.05) + tau * math.log(0.05)) < 1e-5
    # absolute band, needed for final = 0
    y0 = np.exp(-t / tau)
    assert abs(settling_time(t, y0, final=0.0, abs_band=0.02) - exact) < 1e-5


def test_settling_time_of_a_damped_oscillation_is_its_last_band_exit():
    t = np.linspace(0, 20, 200001)
    y = 1 - np.exp(-0.5 * t) * np.cos(5 * t)
    ts = settling_time(t, y, final=1.0)
    # at ts the deviation is on the band edge, and after it never leaves the band
    dev = np.abs(y - 1)
    assert abs(np.interp(ts, t, dev) - 0.02) < 1e-6
    assert np.all(dev[t > ts + 1e-4] <= 0.02)
    assert np.any(dev[(t > ts - 0.7) & (t < ts)] > 0.02)


def test_settling_time_bad_input():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="same length"):
        settling_time(t, t[:-1])
    with pytest.raises(ValueError, match="increasing"):
        settling_time(t[::-1], t)
    with pytest.raises(ValueError, match="abs_band"):
        settling_time(t, np.zeros(11), final=0.0)
    with pytest.raises(ValueError, match="still outside"):
        settling_time(t, t, final=5.0)
    with pytest.raises(ValueError, match="band"):
        settling_time(t, t, band=0)
    assert settling_time(t, np.ones(11)) == 0.0


def test_window_amplitudes_of_a_growing_and_a_shifted_sine():
    period = 0.5
    t = np.linspace(0, 5, 50001)
    w = window_amplitudes(t, 0.3 + 2 * np.sin(2 * np.pi * t / period), period)
    assert len(w) == 10
    assert np.allclose(w.start, period * np.arange(10)) and np.allclose(w.end, w.start + period)
    assert np.allclose(w.half_range, 2, atol=1e-6)
    assert np.allclose(w.center, 0.3, atol=1e-6)
    assert np.allclose(w.max_abs, 2.3, atol=1e-6)
    g = window_amplitudes(t, np.exp(0.2 * t) * np.sin(2 * np.pi * t / period), period)
    assert np.all(np.diff(g.half_range) > 0)
    # a trailing partial window is dropped; a window at the record end still counts
    assert len(window_amplitudes(t, t, 0.7)) == 7
    assert len(window_amplitudes(t, t, 2.5)) == 2


def test_window_amplitudes_bad_input():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="positive"):
        window_amplitudes(t, t, 0)
    with pytest.raises(ValueError, match="shorter than one window"):
        window_amplitudes(t, t, 2)
    with pytest.raises(ValueError, match="no sample"):
        window_amplitudes(np.array([0.0, 0.05, 1.0]), np.zeros(3), 0.1)
    with pytest.raises(ValueError, match="1-D"):
        window_amplitudes(t, np.zeros((2, 11)), 0.5)


# ----------------------------------------------------------------------------- switching

M, B, K = 1.0, 0.5, 20.0


def _one_sided_spring():
    free = Mode(lambda t, x: [x[1], -B / M * x[1]],
                guards={"contact": (lambda t, x: x[0] - 0.5, +1)})
    contact = Mode(lambda t, x: [x[1], (-B * x[1] - K * (x[0] - 0.5)) / M],
                   guards={"release": (lambda t, x: x[0] - 0.5, -1)})

    def select(t, x, mode, guard):
        return "contact" if x[0] > 0.5 or (x[0] == 0.5 and x[1] > 0) else "free"

    return {"free": free, "contact": contact}, select


def test_one_sided_spring_contact_time_matches_the_closed_form():
    modes, select = _one_sided_spring()
    ref = switched_reference(modes, (0, 20), [0.0, 0.4], select=select)
    # free coasting x = (m v0 / b)(1 - exp(-b t / m)) reaches 0.5 at:
    t_contact = -(M / B) * math.log(1 - 0.5 * B / (M * 0.4))
    assert ref.modes == ["free", "contact", "free"]
    assert abs(ref.switch_times("contact")[0] - t_contact) < 1e-10
    assert ref.switch_times(to="free").size == 1
    t_rel = ref.switch_times("release")[0]
    assert np.allclose(ref.t_switch, [ref.switch_times("contact")[0], t_rel])
    assert abs(ref.sol(t_rel)[0] - 0.5) < 1e-12
    # after release it coasts: x_final = x(t_rel) + m v(t_rel) / b, exactly
    v_rel = ref.sol(t_rel)[1]
    assert v_rel < 0
    assert abs(ref.y[0, -1] - (0.5 + M * v_rel / B * (1 - math.exp(-B * (20 - t_rel) / M)))) < 1e-10
    assert ref.mode_at(t_rel + 1) == "free" and ref.mode_at(t_rel - 0.1) == "contact"
    # dense output agrees with the stored steps, and keeps the shape of t
    assert np.allclose(ref.sol(ref.t[:50]), ref.y[:, :50], rtol=0, atol=1e-13)
    assert ref.sol(np.zeros((2, 3))).shape == (2, 2, 3)
    assert ref.nfev > 0
    with pytest.raises(ValueError, match="outside the solved span"):
        ref.sol(25.0)


def test_stick_slip_reference_sticks_with_velocity_held_at_zero():
    # Coulomb friction F_c = 1 N, breakaway F_st = 1.2 N, a 5 N step on m = 1, k = 100
    fa, k, fc, fst = 5.0, 100.0, 1.0, 1.2

    def slip(sgn):
        return Mode(lambda t, x: [x[1], fa - k * x[0] - sgn * fc],
                    guards={"v=0": (lambda t, x: x[1], -sgn)})

    stick = Mode(lambda t, x: [0.0, 0.0])

    def select(t, x, mode, guard):
        net = fa - k * x[0]
        if mode == "stick" or abs(net) <= fst:
            return ("stick", [x[0], 0.0]) if abs(net) <= fst else ("slip+" if net > 0 else "slip-")
        return "slip+" if net > 0 else "slip-"

    ref = switched_reference({"slip+": slip(+1), "slip-": slip(-1), "stick": stick},
                             (0, 2), [0.0, 0.0], select=select)
    # half periods of omega = 10 rad/s: peak 0.08 m at pi/10, back to 0.04 m at pi/5, stuck
    assert ref.modes == ["slip+", "slip-", "stick"]
    assert np.allclose(ref.t_switch, [math.pi / 10, math.pi / 5], rtol=0, atol=1e-10)
    assert abs(ref.switches[1].x[0] - 0.08) < 1e-10
    assert ref.switches[2].to_mode == "stick" and ref.switches[2].x[1] == 0.0
    stuck = ref.t > ref.t_switch[-1]
    assert np.all(ref.y[1, stuck] == 0.0) and np.allclose(ref.y[0, stuck], 0.04, atol=1e-10)


def test_switched_reference_bad_input():
    modes, select = _one_sided_spring()
    with pytest.raises(ValueError, match="direction"):
        Mode(lambda t, x: x, guards={"g": (lambda t, x: x[0], 0)})
    with pytest.raises(ValueError, match="pair"):
        Mode(lambda t, x: x, guards={"g": lambda t, x: x[0]})
    with pytest.raises(ValueError, match="known modes"):
        switched_reference(modes, (0, 1), [0, 0.4], select=lambda t, x, m, g: "flying")
    with pytest.raises(ValueError, match="t1 > t0"):
        switched_reference(modes, (1, 0), [0, 0.4], select=select)
    with pytest.raises(ValueError, match="Mode"):
        switched_reference({"a": object()}, (0, 1), [0], select=select)
    with pytest.raises(ValueError, match="sets 'method'"):
        switched_reference(modes, (0, 1), [0, 0.4], select=select, method="RK45")
    with pytest.raises(ValueError, match="shape"):
        switched_reference(modes, (0, 1), [0, 0.4], select=lambda t, x, m, g: ("free", [0.0]))


def test_switched_reference_refuses_a_mode_that_fires_at_once():
    # a guard that is met at the start and whose select keeps re-entering the mode
    sticky = Mode(lambda t, x: [-1.0], guards={"low": (lambda t, x: x[0], -1)})
    with pytest.raises(RuntimeError, match="zero-length|switches"):
        switched_reference({"a": sticky}, (0, 1), [0.0], select=lambda t, x, m, g: "a",
                           max_switches=50)
