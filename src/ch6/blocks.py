"""Simulink source and nonlinear blocks as numpy-vectorised functions.

Every function is named after the Simulink block it mirrors and takes that block's
parameters under the same names (in snake case). The first argument is the block input:
the simulation time ``t`` for source blocks, the signal ``u`` for the others. It may be a
scalar (inside an ODE right-hand side) or an array (for a plot), so the same function
drives the simulation and draws its input. Scalars give floats back, arrays give arrays.

Source blocks are right-continuous, as in Simulink: at its step time a Step already has
its final value. When the solver asks for a value *at the end of a step* it passes the
time as a :class:`ch6.solvers.LeftLimit`, and at an edge that falls exactly there (to
within a few units of round-off) the block returns the value from before the edge. That
is how an edge on the step grid is integrated without error (see :mod:`ch6.solvers`).

Sources: :func:`step`, :func:`pulse`, :func:`pulse_generator`, :func:`sine_wave`,
:func:`ramp`, :func:`clock`. Nonlinear blocks: :func:`saturation`, :func:`dead_zone`,
:func:`sign`, :func:`abs_block`, :func:`coulomb_viscous_friction`, :func:`math_function`.
Grid check: :func:`check_on_grid`.

Invalid parameters (a lower limit above the upper one, a negative period, a pulse width
outside 0-100 %, a NaN) raise :class:`ValueError` saying what is wrong. So does a time
that is NaN (a source block has no value then); an infinite time is allowed where the
block has a limit there (Step, pulse, Ramp, Clock), and is an error for the periodic
blocks (Sine Wave, Pulse Generator).
"""

from __future__ import annotations

import math
from typing import Any, Iterable

import numpy as np

from .solvers import LeftLimit

__all__ = [
    "step",
    "pulse",
    "pulse_generator",
    "sine_wave",
    "ramp",
    "clock",
    "saturation",
    "dead_zone",
    "sign",
    "abs_block",
    "coulomb_viscous_friction",
    "math_function",
    "check_on_grid",
]

_EPS = float(np.finfo(float).eps)
#: An edge and a time closer than this many units of round-off are the same instant.
_EDGE_ULPS = 16.0
_TOL = _EDGE_ULPS * _EPS


def _out(value: np.ndarray, scalar: bool) -> Any:
    return float(value) if scalar else value


def _after(t: Any, edge: float) -> Any:
    """Whether ``t`` is at or after ``edge`` (right-continuous): a bool for a scalar,
    a bool array for an array. A :class:`LeftLimit` time at the edge counts as before it."""
    cls = t.__class__
    if cls is float or cls is LeftLimit or _is_scalar(t):   # the ODE hot path first
        # Written without builtins (max, abs): on a scalar, each call costs more than the
        # arithmetic, and a source block is called four times per RK4 step.
        tf = float(t)
        ef = float(edge)
        a = tf if tf >= 0.0 else -tf
        e = ef if ef >= 0.0 else -ef
        tol = _TOL * (e if e > a else a)           # NaN when t is NaN
        if not tol < 1e300:                        # t is NaN or infinite
            if tf != tf:
                _bad_time(t)
            return tf > 0.0                         # +inf is after any edge, -inf before
        return tf > ef + tol if cls is LeftLimit else tf >= ef - tol
    tt = np.asarray(t, dtype=float)
    if np.isnan(tt).any():
        _bad_time(tt)
    scale = np.minimum(np.maximum(np.abs(tt), abs(edge)), 1e300)  # +-inf: no tolerance
    return tt >= edge - _EDGE_ULPS * _EPS * scale


def _bad_time(t: Any, block: str = "") -> None:
    """Raise the error for a time that is NaN (or, for periodic blocks, infinite)."""
    who = f"{block}: " if block else ""
    tt = np.asarray(t, dtype=float)
    nan = bool(np.isnan(tt).any())
    hint = ("a source block has no value at a NaN time (it usually comes from a state "
            "that blew up)" if nan else "this periodic block has no value at an infinite time")
    if _is_scalar(t):
        raise ValueError(f"{who}the time t is {float(t)!r}: {hint}; give a finite time")
    bad = np.flatnonzero(np.isnan(tt) if nan else ~np.isfinite(tt))
    raise ValueError(f"{who}the time array holds {bad.size} {'NaN' if nan else 'infinite'} "
                     f"value(s), the first at index {bad[0]} ({float(tt.flat[bad[0]])!r}): "
                     f"{hint}; give finite times")


def _is_scalar(t: Any) -> bool:
    return isinstance(t, (float, int)) or (np.ndim(t) == 0 and not isinstance(t, np.ndarray))


def _check_finite(name: str, value: float) -> None:
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")


def step(t: Any, step_time: float = 1.0, initial_value: float = 0.0,
         final_value: float = 1.0) -> Any:
    """Simulink **Step** block.

    Parameters
    ----------
    t : float or array_like
        Time, s.
    step_time : float
        "Step time": the instant the output changes, s.
    initial_value, final_value : float
        "Initial value" before ``step_time`` and "Final value" from ``step_time`` on.

    Returns
    -------
    float or ndarray
        ``initial_value`` for ``t < step_time``, ``final_value`` for ``t >= step_time``.

    Examples
    --------
    >>> step([0.0, 0.5, 1.0, 1.5], step_time=1.0, final_value=5.0)
    array([0., 0., 5., 5.])
    """
    st = float(step_time)
    if not st - st == 0.0:                     # NaN or infinite (cheaper than a call)
        _check_finite("step_time", step_time)
    on = _after(t, st)
    if on.__class__ is bool:
        return float(final_value if on else initial_value)
    return np.where(on, float(final_value), float(initial_value))


def pulse(t: Any, amplitude: float = 1.0, start_time: float = 0.0, width: float = 1.0) -> Any:
    """A single rectangular pulse built as in the solutions: a Step of ``+amplitude`` at
    ``start_time`` plus a Step of ``-amplitude`` delayed by ``width``.

    Parameters
    ----------
    t : float or array_like
        Time, s.
    amplitude : float
        Height of the pulse.
    start_time : float
        Time of the rising edge, s.
    width : float
        Duration, s (>= 0). The output is ``amplitude`` on ``[start_time, start_time + width)``.

    Examples
    --------
    >>> pulse([0.0, 0.01, 0.02, 0.03], amplitude=5.0, width=0.02)
    array([5., 5., 0., 0.])
    """
    if not width >= 0:
        raise ValueError(f"pulse width must be >= 0 s, got width={width!r}")
    t0, a = float(start_time), float(amplitude)
    t1 = t0 + float(width)
    if not (t0 - t0 == 0.0 and t1 - t1 == 0.0):
        _check_finite("start_time", t0)
        _check_finite("start_time + width", t1)
    on, off = _after(t, t0), _after(t, t1)
    if on.__class__ is bool:                   # a scalar time: the ODE hot path
        return (a if on else 0.0) - (a if off else 0.0)
    return np.where(on, a, 0.0) - np.where(off, a, 0.0)


def pulse_generator(t: Any, amplitude: float = 1.0, period: float = 1.0, pulse_width: float = 50.0,
                    phase_delay: float = 0.0) -> Any:
    """Simulink **Pulse Generator** block (time based).

    Parameters
    ----------
    t : float or array_like
        Time, s.
    amplitude : float
        "Amplitude" of the pulses.
    period : float
        "Period", s (> 0).
    pulse_width : float
        "Pulse Width", in % of the period (0 to 100).
    phase_delay : float
        "Phase delay", s: the first pulse starts here; the output is 0 before it.

    Returns
    -------
    float or ndarray
        ``amplitude`` on ``[phase_delay + n*period, phase_delay + (n + pulse_width/100)*period)``
        for ``n = 0, 1, ...``, else 0.

    Examples
    --------
    >>> t = [0.0, 0.001, 0.002, 0.02]
    >>> pulse_generator(t, amplitude=5500, period=0.02, pulse_width=10)
    array([5500., 5500.,    0., 5500.])
    """
    if not (math.isfinite(period) and period > 0):
        raise ValueError(f"Pulse Generator period must be a finite positive number of "
                         f"seconds, got {period!r}")
    if not 0.0 <= pulse_width <= 100.0:
        raise ValueError(f"Pulse Generator pulse_width is a percentage of the period and "
                         f"must lie in 0-100, got {pulse_width!r}")
    _check_finite("phase_delay", phase_delay)
    # plain floats: a parameter may be a ch6.params.Value (slower arithmetic)
    period, phase_delay = float(period), float(phase_delay)
    w = float(pulse_width) / 100.0
    if _is_scalar(t):
        phase = (float(t) - phase_delay) / period          # in cycles
        if not phase - phase == 0.0:                       # NaN or infinite
            _bad_time(t, "pulse_generator")
        ap = phase if phase >= 0.0 else -phase
        tol = _TOL * (ap if ap > 1.0 else 1.0)
        n = round(phase)
        if abs(phase - n) <= tol:                          # at a rising edge
            if isinstance(t, LeftLimit):                   # end of the previous cycle
                high = n - 1 >= 0 and w >= 1.0
            else:
                high = n >= 0 and w > 0.0
        else:
            n = math.floor(phase)
            r = phase - n
            if isinstance(t, LeftLimit) and abs(r - w) <= tol:  # just before a falling edge
                high = n >= 0
            else:
                high = n >= 0 and r < w - tol
        return float(amplitude) if high else 0.0
    phase = (np.asarray(t, dtype=float) - phase_delay) / period
    if not np.isfinite(phase).all():
        _bad_time(t, "pulse_generator")
    tol = _EDGE_ULPS * _EPS * np.maximum(np.abs(phase), 1.0)
    nearest = np.round(phase)
    at_edge = np.abs(phase - nearest) <= tol
    n = np.where(at_edge, nearest, np.floor(phase))
    r = np.where(at_edge, 0.0, phase - n)
    high = (n >= 0) & np.where(at_edge, w > 0.0, r < w - tol)
    return np.where(high, float(amplitude), 0.0)


def sine_wave(t: Any, amplitude: float = 1.0, frequency: float = 1.0, phase: float = 0.0,
              bias: float = 0.0) -> Any:
    """Simulink **Sine Wave** block (time based): ``amplitude*sin(frequency*t + phase) + bias``.

    Parameters
    ----------
    t : float or array_like
        Time, s.
    amplitude : float
        "Amplitude".
    frequency : float
        "Frequency", rad/s (not Hz, as in Simulink).
    phase : float
        "Phase", rad.
    bias : float
        "Bias", added to the sine.

    Raises
    ------
    ValueError
        If a parameter or the time is NaN or infinite (the sine of an infinite time has
        no value), naming which.
    """
    if _is_scalar(t):
        try:   # plain floats: a parameter may be a ch6.params.Value (slower arithmetic)
            v = (float(amplitude) * math.sin(float(frequency) * float(t) + float(phase))
                 + float(bias))
        except ValueError:                                 # math.sin(inf)
            v = math.nan
        if v - v == 0.0:                                   # finite (cheap test)
            return v
        _sine_wave_error(t, amplitude, frequency, phase, bias)
    tt = np.asarray(t, dtype=float)
    with np.errstate(invalid="ignore", over="ignore"):
        v = amplitude * np.sin(frequency * tt + phase) + bias
    if np.isfinite(v).all():
        return v
    _sine_wave_error(tt, amplitude, frequency, phase, bias)


def _sine_wave_error(t: Any, amplitude, frequency, phase, bias) -> None:
    for name, value in (("amplitude", amplitude), ("frequency", frequency),
                        ("phase", phase), ("bias", bias)):
        if not np.all(np.isfinite(value)):
            raise ValueError(f"sine_wave: {name} must be finite, got {value!r}")
    if not np.all(np.isfinite(t)):
        _bad_time(t, "sine_wave")
    raise ValueError(f"sine_wave: the output overflowed (amplitude={amplitude!r}, "
                     f"bias={bias!r}); use finite parameters of a sensible size")


def ramp(t: Any, slope: float = 1.0, start_time: float = 0.0, initial_output: float = 0.0) -> Any:
    """Simulink **Ramp** block: ``initial_output`` until ``start_time``, then rising with ``slope``.

    Parameters
    ----------
    t : float or array_like
        Time, s.
    slope : float
        "Slope", output units per second.
    start_time : float
        "Start time", s.
    initial_output : float
        "Initial output".
    """
    if _is_scalar(t):
        tf, t0 = float(t), float(start_time)
        if tf > t0:
            return float(initial_output) + float(slope) * (tf - t0)
        return float(initial_output)
    tt = np.asarray(t, dtype=float)
    return initial_output + slope * np.maximum(tt - start_time, 0.0)


def clock(t: Any) -> Any:
    """Simulink **Clock** block: the simulation time itself (feed it into an expression).

    >>> saturation(1500 * clock(np.array([0.02, 0.05])) ** 2, upper_limit=2.4)
    array([0.6, 2.4])
    """
    return float(t) if _is_scalar(t) else np.asarray(t, dtype=float)


def saturation(u: Any, upper_limit: float = 0.5, lower_limit: float = -0.5) -> Any:
    """Simulink **Saturation** block: ``u`` clipped to ``[lower_limit, upper_limit]``.

    Either limit may be infinite (``np.inf``), as in the solutions' one-sided spring
    (``lower_limit=0``, ``upper_limit=inf``).

    Raises
    ------
    ValueError
        If ``lower_limit > upper_limit`` or a limit is NaN.

    Examples
    --------
    >>> saturation(np.array([-1.0, 0.2, 3.0]), upper_limit=2.4, lower_limit=0.0)
    array([0. , 0.2, 2.4])
    """
    if upper_limit != upper_limit or lower_limit != lower_limit:   # NaN
        raise ValueError("Saturation limits must not be NaN")
    if lower_limit > upper_limit:
        raise ValueError(f"Saturation lower_limit ({lower_limit!r}) is above upper_limit "
                         f"({upper_limit!r}); swap them")
    if _is_scalar(u):
        x = float(u)             # comparisons, not min/max: NaN passes through, as np.clip
        if x < lower_limit:
            return float(lower_limit)
        if x > upper_limit:
            return float(upper_limit)
        return x
    return np.clip(np.asarray(u, dtype=float), lower_limit, upper_limit)


def dead_zone(u: Any, start: float = -0.5, end: float = 0.5) -> Any:
    """Simulink **Dead Zone** block.

    Zero for ``start <= u <= end``; ``u - end`` above it and ``u - start`` below it.

    Parameters
    ----------
    u : float or array_like
        Input signal.
    start, end : float
        "Start of dead zone" and "End of dead zone" (``start <= end``).
    """
    if start > end:
        raise ValueError(f"Dead Zone start ({start!r}) is above end ({end!r}); swap them")
    if u.__class__ is float:                     # the ODE hot path
        return u - float(end) if u > end else (u - float(start) if u < start else 0.0)
    uu = np.asarray(u, dtype=float)
    y = np.where(uu > end, uu - end, np.where(uu < start, uu - start, 0.0))
    return _out(y, _is_scalar(u))


def sign(u: Any) -> Any:
    """Simulink **Sign** block: +1, -1, or 0 for ``u == 0`` (Simulink's sgn(0) = 0)."""
    if _is_scalar(u):
        uf = float(u)
        return 1.0 if uf > 0 else (-1.0 if uf < 0 else 0.0)
    return np.sign(np.asarray(u, dtype=float))


def abs_block(u: Any) -> Any:
    """Simulink **Abs** block: ``|u|``."""
    return abs(float(u)) if _is_scalar(u) else np.abs(np.asarray(u, dtype=float))


def coulomb_viscous_friction(u: Any, offset: float = 1.0, gain: float = 1.0) -> Any:
    """Simulink **Coulomb & Viscous Friction** block: ``sign(u)*(gain*|u| + offset)``.

    The output at ``u == 0`` is 0, as Simulink's ``sgn(0)`` is 0.

    Parameters
    ----------
    u : float or array_like
        Velocity.
    offset : float
        "Coulomb friction value (Offset)" (>= 0): the force at any non-zero velocity.
    gain : float
        "Coefficient of viscous friction (Gain)" (>= 0).
    """
    if offset < 0 or gain < 0:
        raise ValueError(f"Coulomb & Viscous Friction needs offset >= 0 and gain >= 0, "
                         f"got offset={offset!r}, gain={gain!r}")
    if _is_scalar(u):
        uf = float(u)
        return float(gain) * uf + float(offset) * (1.0 if uf > 0 else (-1.0 if uf < 0 else 0.0))
    uu = np.asarray(u, dtype=float)
    return gain * uu + offset * np.sign(uu)


_MATH_FUNCTIONS = {
    "exp": np.exp,
    "log": np.log,
    "log10": np.log10,
    "square": np.square,
    "sqrt": np.sqrt,
    "reciprocal": np.reciprocal,
}


def math_function(u: Any, function: str = "square", exponent: float | None = None) -> Any:
    """Simulink **Math Function** block.

    Parameters
    ----------
    u : float or array_like
        Input signal.
    function : str
        One of ``"exp"``, ``"log"``, ``"log10"``, ``"square"``, ``"sqrt"``,
        ``"reciprocal"`` or ``"pow"`` (then ``exponent`` is required).
    exponent : float, optional
        The power for ``"pow"``: ``u**exponent`` (as the solutions' ``x1**(1/4)``).

    Raises
    ------
    ValueError
        For an unknown function name, a missing exponent, or (for a fractional power) a
        negative input, whose real power does not exist; the message says where.
    """
    if u.__class__ is float:   # the ODE hot path: the exactly rounded ones without numpy
        if function == "square":
            return u * u
        if function == "sqrt" and u >= 0.0:
            return math.sqrt(u)
    uu = np.asarray(u, dtype=float)
    if function == "pow":
        if exponent is None:
            raise ValueError('math_function(..., "pow") needs exponent=, e.g. exponent=0.25')
        if exponent != round(exponent) and np.any(uu < 0):
            raise ValueError(f"math_function pow with the fractional exponent {exponent!r} got "
                             f"a negative input (min {uu.min():.6g}); its real power does not "
                             f"exist. Check the model's operating range or the step size")
        y = np.power(uu, exponent)
    elif function in _MATH_FUNCTIONS:
        y = _MATH_FUNCTIONS[function](uu)
    else:
        raise ValueError(f"unknown Math Function {function!r}; choose one of "
                         f"{sorted([*_MATH_FUNCTIONS, 'pow'])}")
    return _out(y, _is_scalar(u))


def check_on_grid(times: Iterable[float], dt: float, t0: float = 0.0) -> np.ndarray:
    """Check that switching times lie on the fixed-step grid ``t0 + k*dt``.

    An input edge on the grid is integrated exactly by the fixed-step solvers; one
    between grid points costs an error of order ``dt``. Returns the grid indices ``k``.

    Raises
    ------
    ValueError
        Naming the first time that is not on the grid and the nearest grid times.
    """
    ts = np.atleast_1d(np.asarray(list(times), dtype=float))
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite positive step, got {dt!r}")
    k = np.round((ts - t0) / dt)
    off = np.abs((ts - t0) / dt - k) > 1e-9 * np.maximum(1.0, np.abs(k))
    if off.any():
        bad = float(ts[off][0])
        lo = t0 + math.floor((bad - t0) / dt) * dt
        raise ValueError(f"switching time {bad!r} s is not on the grid t0 + k*dt (dt={dt!r}); "
                         f"the nearest grid times are {lo:.10g} and {lo + dt:.10g}. Choose dt "
                         f"so that it divides the switching times")
    return k.astype(int)
