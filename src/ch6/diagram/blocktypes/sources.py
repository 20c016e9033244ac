"""Sources: Constant, Clock, Step, Pulse Generator, Sine Wave, Ramp."""

from __future__ import annotations

import numpy as np

from ... import blocks as B
from ..glyphs import num
from ._spec import REQUIRED, SOURCE, BlockType, by_function


def _constant_glyph(p: dict) -> tuple[str, str]:
    v = p["value"]
    if np.ndim(v) == 0:
        return f"${num(v)}$", ""
    return "$[" + ",\\ ".join(num(x) for x in np.ravel(v)) + "]$", ""


def _step_glyph(p: dict) -> tuple[str, str]:
    return "Step", (f"${num(p['initial_value'])} \\to {num(p['final_value'])}$ at "
                    f"${num(p['step_time'])}$ s")


def _pulse_glyph(p: dict) -> tuple[str, str]:
    return "Pulse", (f"${num(p['amplitude'])}$, $T = {num(p['period'])}$ s, "
                     f"${num(p['pulse_width'])}\\%$")


def _sine_glyph(p: dict) -> tuple[str, str]:
    bias = float(p["bias"])
    extra = f" {'-' if bias < 0 else '+'} {num(abs(bias))}" if bias else ""
    ph = f" + {num(p['phase'])}" if p["phase"] else ""
    wave = f"{num(p['amplitude'])}\\,\\sin({num(p['frequency'])}t{ph}){extra}"
    return "Sine", f"${wave}$"


def _pulse(b, t, u) -> list:
    p = b.params
    return [B.pulse_generator(t, p["amplitude"], p["period"], p["pulse_width"],
                              p["phase_delay"])]


def _sine(b, t, u) -> list:
    p = b.params
    return [B.sine_wave(t, p["amplitude"], p["frequency"], p["phase"], p["bias"])]


def _zero(p, t, d_in, n) -> float:
    return 0.0


TYPES = [
    BlockType(
        "Constant", "sources", {"value": REQUIRED}, "a constant", "a number", **SOURCE,
        output=lambda b, t, u: [b.params["value"]], derivative=_zero,
        glyph=_constant_glyph),
    BlockType(
        "Clock", "sources", {}, "ch6.blocks.clock",
        "{py:func}`ch6.blocks.clock` (the time `t`)", **SOURCE,
        output=lambda b, t, u: [B.clock(t)], derivative=lambda p, t, d_in, n: 1.0,
        glyph=lambda p: ("Clock", "")),
    BlockType(
        "Step", "sources", {"step_time": 1.0, "initial_value": 0.0, "final_value": 1.0},
        "ch6.blocks.step", "{py:func}`ch6.blocks.step`", **SOURCE,
        check=by_function(lambda p: B.step(0.0, p["step_time"], p["initial_value"],
                                           p["final_value"])),
        output=lambda b, t, u: [B.step(t, b.params["step_time"],
                                       b.params["initial_value"],
                                       b.params["final_value"])],
        derivative=_zero, glyph=_step_glyph),
    BlockType(
        "Pulse Generator", "sources",
        {"amplitude": 1.0, "period": 1.0, "pulse_width": 50.0, "phase_delay": 0.0},
        "ch6.blocks.pulse_generator",
        "{py:func}`ch6.blocks.pulse_generator` (one pulse: {py:func}`ch6.blocks.pulse`)",
        **SOURCE,
        check=by_function(lambda p: B.pulse_generator(0.0, p["amplitude"], p["period"],
                                                      p["pulse_width"],
                                                      p["phase_delay"])),
        output=_pulse, derivative=_zero, glyph=_pulse_glyph),
    BlockType(
        "Sine Wave", "sources",
        {"amplitude": 1.0, "frequency": 1.0, "phase": 0.0, "bias": 0.0},
        "ch6.blocks.sine_wave", "{py:func}`ch6.blocks.sine_wave`", **SOURCE,
        output=_sine,
        derivative=lambda p, t, d_in, n: (p["amplitude"] * p["frequency"]
                                          * np.cos(p["frequency"] * t + p["phase"])),
        glyph=_sine_glyph),
    BlockType(
        "Ramp", "sources", {"slope": 1.0, "start_time": 0.0, "initial_output": 0.0},
        "ch6.blocks.ramp", "{py:func}`ch6.blocks.ramp`", **SOURCE,
        output=lambda b, t, u: [B.ramp(t, b.params["slope"], b.params["start_time"],
                                       b.params["initial_output"])],
        derivative=lambda p, t, d_in, n: (p["slope"]
                                          * float(B.step(t, p["start_time"], 0.0, 1.0))),
        glyph=lambda p: ("Ramp", f"slope ${num(p['slope'])}$")),
]
