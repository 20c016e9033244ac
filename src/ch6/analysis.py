"""Signal measures and an event-driven reference for switching models.

The solutions text describes responses in words: "fewer oscillations", "quicker
response", "the amplitude grows", "stays bounded", "symmetric about zero". The notebooks
turn each into a number with the measures here, computed on a simulated record
``(t, y)`` (1-D arrays, ``t`` increasing):

* :func:`count_reversals`: how many times a velocity changes sign (oscillations);
* :func:`settling_time`: when a response enters its 2 % band for good;
* :func:`window_amplitudes`: half peak-to-peak, largest magnitude and centre of ``y``
  in successive windows of equal length (growth, boundedness, offset).

Switching models (a one-sided spring, stick/slip friction) are not smooth, so a
fixed-step solver loses accuracy at every switch. :func:`switched_reference` is the
independent reference for them: it integrates one smooth mode at a time with scipy's
DOP853 at tight tolerance, stops where a guard function crosses zero (an event, located
to round-off), lets a user function pick the next mode from the state, and restarts.
It returns a :class:`SwitchedSolution` with the joined record and every switch (time,
guard, modes, state), so a notebook can print and assert contact and release times.

Example: a mass that slides into a one-sided spring at x = 0.5 m and leaves it again::

    free = Mode(lambda t, x: [x[1], -b / m * x[1]],
                guards={"contact": (lambda t, x: x[0] - 0.5, +1)})
    contact = Mode(lambda t, x: [x[1], (-b * x[1] - k * (x[0] - 0.5)) / m],
                   guards={"release": (lambda t, x: x[0] - 0.5, -1)})

    def select(t, x, mode, guard):      # mode, guard are None at the start
        return "contact" if x[0] > 0.5 else "free"

    ref = switched_reference({"free": free, "contact": contact}, (0, 20), [0, 0.4],
                             select=select)
    ref.switch_times("contact"), ref.switch_times("release"), ref.sol(t_grid)

A stuck mode (stick/slip friction, velocity held at zero) returns a state reset from
``select``: ``return "stick", [x[0], 0.0]``.

Bad input (arrays of different lengths, a decreasing ``t``, a non-positive window, a
guard without a direction, an unknown mode name) raises :class:`ValueError` saying what
is wrong and what to do.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from scipy.integrate import solve_ivp

__all__ = [
    "count_reversals",
    "settling_time",
    "window_amplitudes",
    "WindowAmplitudes",
    "Mode",
    "Switch",
    "SwitchedSolution",
    "switched_reference",
]


# --------------------------------------------------------------------------- helpers

def _record(t: Any, y: Any, *, need_increasing: bool = True) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.ndim != 1:
        raise ValueError(f"t and y must be 1-D arrays (one signal); got shapes {t.shape} "
                         f"and {y.shape}. "
                         "Pass one row of a solution, e.g. sol.y[0]")
    if t.size != y.size:
        raise ValueError(f"t and y must have the same length; got {t.size} and {y.size}")
    if t.size < 2:
        raise ValueError(f"need at least 2 samples, got {t.size}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and y must be finite (no nan or inf); did the simulation blow up?")
    if need_increasing and np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing (a fixed-step grid or a solver's output); "
                         "a record with repeated switch times: drop the duplicates first")
    return t, y


# --------------------------------------------------------------------------- measures

def count_reversals(v: Any, *, threshold: float = 0.0) -> int:
    """Number of sign changes of a velocity record ``v``.

    Samples with ``abs(v) <= threshold`` are ignored, so a velocity that rests at zero
    (or chatters within ``threshold`` of it, as a fixed-step solver's does while stuck)
    does not count, and one that passes through zero counts once however many samples
    sit near zero. Reversals are counted from one sample outside the band to the next.

    Parameters
    ----------
    v : array_like, 1-D
        The velocity samples (any order of magnitude; only signs matter).
    threshold : float, keyword-only
        Non-negative dead band around zero, in the units of ``v``.

    Returns
    -------
    int
        The number of reversals (0 for a record of one sign).
    """
    v = np.asarray(v, dtype=float)
    if v.ndim != 1:
        raise ValueError(f"v must be a 1-D array (one velocity signal); got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("v must be finite (no nan or inf)")
    if not (np.isfinite(threshold) and threshold >= 0):
        raise ValueError(f"threshold must be a finite number >= 0, got {threshold!r}")
    s = np.sign(v[np.abs(v) > threshold])
    return int(np.count_nonzero(s[1:] != s[:-1]))


def settling_time(t: Any, y: Any, final: float | None = None, band: float = 0.02, *,
                  abs_band: float | None = None) -> float:
    """Time after which ``y`` stays within ``band * abs(final)`` of ``final``.

    It is the last time ``abs(y - final) > band * abs(final)`` (the 2 % criterion by
    default), found by linear interpolation between the last sample outside the band and
    the next one, so it does not jump by a whole step when the step changes. A record
    that never leaves the band settles at ``t[0]``.

    Parameters
    ----------
    t, y : array_like, 1-D
        The record; ``t`` strictly increasing.
    final : float, optional
        The final value; by default ``y[-1]`` (the record must then be long enough to
        have settled).
    band : float
        Relative half-width of the band (0.02 for 2 %).
    abs_band : float, keyword-only, optional
        Absolute half-width instead of ``band * abs(final)``; needed when ``final`` is 0.

    Raises
    ------
    ValueError
        On bad input, a zero band, or a record that is still outside the band at its end.
    """
    t, y = _record(t, y)
    final = float(y[-1]) if final is None else float(final)
    if not np.isfinite(final):
        raise ValueError(f"final must be finite, got {final!r}")
    if abs_band is None:
        if not (np.isfinite(band) and band > 0):
            raise ValueError(f"band must be a positive fraction (0.02 for 2 %), got {band!r}")
        width = band * abs(final)
        if width == 0:
            raise ValueError("final is 0, so a relative band is empty; pass abs_band= (the band "
                             "half-width in the units of y)")
    else:
        if not (np.isfinite(abs_band) and abs_band > 0):
            raise ValueError(f"abs_band must be a finite positive width, got {abs_band!r}")
        width = float(abs_band)
    dev = np.abs(y - final) - width          # > 0 outside the band
    outside = np.flatnonzero(dev > 0)
    if outside.size == 0:
        return float(t[0])
    i = int(outside[-1])
    if i == t.size - 1:
        raise ValueError(f"y is still outside the band (final {final:.6g} +/- {width:.3g}) at the "
                         f"end of the record, t = {t[-1]:.6g}; simulate longer or check final")
    # dev[i] > 0 >= dev[i+1]: interpolate the crossing
    frac = dev[i] / (dev[i] - dev[i + 1])
    return float(t[i] + frac * (t[i + 1] - t[i]))


@dataclass(frozen=True)
class WindowAmplitudes:
    """Measures of ``y`` in successive windows ``[start[j], end[j])`` of equal length.

    Attributes
    ----------
    start, end : ndarray
        Window start and end times.
    half_range : ndarray
        Half peak-to-peak, ``(max - min) / 2``: the amplitude of an oscillation.
    max_abs : ndarray
        Largest magnitude ``max(abs(y))``.
    center : ndarray
        ``(max + min) / 2``: the offset of an oscillation (0 when symmetric about zero).
    """

    start: np.ndarray
    end: np.ndarray
    half_range: np.ndarray
    max_abs: np.ndarray
    center: np.ndarray

    def __len__(self) -> int:
        return int(self.start.size)


def window_amplitudes(t: Any, y: Any, window: float) -> WindowAmplitudes:
    """Half peak-to-peak, largest magnitude and centre of ``y`` in successive windows.

    The windows start at ``t[0]`` and have length ``window``; a sample at a window
    boundary belongs to the window it starts. Only complete windows are returned (a
    trailing part shorter than ``window`` is dropped). Vectorised: one pass of
    :func:`numpy.maximum.reduceat` and :func:`numpy.minimum.reduceat`.

    Use a window of one period (or a whole number of periods) of the oscillation: the
    ``half_range`` sequence then grows for an unstable response and stays level for a
    bounded one.

    Raises
    ------
    ValueError
        On bad input, a non-positive window, or a record shorter than one window.
    """
    t, y = _record(t, y)
    window = float(window)
    if not (np.isfinite(window) and window > 0):
        raise ValueError(f"window must be a finite positive length of time, got {window!r}")
    span = t[-1] - t[0]
    tol = 1e-9 * max(1.0, abs(span) / window)
    n = int(np.floor(span / window + tol))
    if n < 1:
        raise ValueError(f"the record ({span:.6g} s) is shorter than one window ({window:.6g} s); "
                         "use a shorter window or a longer record")
    t0 = t[0]
    idx = np.floor((t - t0) / window + tol).astype(int)
    # samples at the very end (t = t0 + n*window) belong to the dropped window n
    keep = idx < n
    idx, yk = idx[keep], y[keep]
    starts = np.searchsorted(idx, np.arange(n))
    counts = np.diff(np.append(starts, idx.size))
    if np.any(counts == 0):
        j = int(np.flatnonzero(counts == 0)[0])
        raise ValueError(f"window {j} (from t = {t0 + j * window:.6g} s) holds no sample; "
                         "use a window longer than the sampling interval")
    hi = np.maximum.reduceat(yk, starts)
    lo = np.minimum.reduceat(yk, starts)
    absmax = np.maximum.reduceat(np.abs(yk), starts)
    start = t0 + window * np.arange(n)
    return WindowAmplitudes(start=start, end=start + window, half_range=(hi - lo) / 2,
                            max_abs=absmax, center=(hi + lo) / 2)


# --------------------------------------------------------------------------- switching

Guard = tuple[Callable[[float, np.ndarray], float], int]


@dataclass(frozen=True)
class Mode:
    """One smooth mode of a switching model.

    Attributes
    ----------
    rhs : callable
        ``rhs(t, x) -> dx/dt``, smooth while the model stays in this mode.
    guards : mapping
        ``{name: (g, direction)}``: the mode ends where ``g(t, x)`` crosses zero in the
        given direction (+1 upward, -1 downward). The direction is required: a new mode
        usually starts on its guard (``g = 0``) and must move away from it without
        firing.
    """

    rhs: Callable[[float, np.ndarray], Any]
    guards: Mapping[str, Guard] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not callable(self.rhs):
            raise ValueError(f"Mode.rhs must be a function rhs(t, x), got {self.rhs!r}")
        for name, spec in self.guards.items():
            if not (isinstance(spec, tuple) and len(spec) == 2 and callable(spec[0])):
                raise ValueError(f"guard {name!r} must be a pair (g, direction) with g(t, x) a "
                                 f"function, got {spec!r}")
            if spec[1] not in (1, -1):
                raise ValueError(f"guard {name!r}: direction must be +1 (g crosses zero upward) "
                                 f"or -1 (downward), got {spec[1]!r}")


@dataclass(frozen=True)
class Switch:
    """One switch: at time ``t`` guard ``guard`` of ``from_mode`` fired (``None`` for the
    start) and ``to_mode`` began from state ``x`` (after any reset)."""

    t: float
    guard: str | None
    from_mode: str | None
    to_mode: str
    x: np.ndarray


@dataclass
class SwitchedSolution:
    """The result of :func:`switched_reference`.

    Attributes
    ----------
    t, y : ndarray
        The joined record of all segments, shape ``(N,)`` and ``(n_states, N)``; a switch
        time appears twice (end of one segment, start of the next).
    switches : list of Switch
        The initial mode choice, then every switch in time order.
    segments : list of (mode, t_start, t_end)
        One entry per smooth segment.
    nfev : int
        Right-hand side evaluations.
    """

    t: np.ndarray
    y: np.ndarray
    switches: list[Switch]
    segments: list[tuple[str, float, float]]
    nfev: int
    _dense: list[Any] = field(repr=False, default_factory=list)

    @property
    def t_switch(self) -> np.ndarray:
        """Times of the switches (the initial choice excluded)."""
        return np.array([s.t for s in self.switches[1:]], dtype=float)

    @property
    def modes(self) -> list[str]:
        """The mode of each segment, in order."""
        return [m for m, _, _ in self.segments]

    def switch_times(self, guard: str | None = None, *, to: str | None = None) -> np.ndarray:
        """Times at which guard ``guard`` fired and/or mode ``to`` began."""
        return np.array([s.t for s in self.switches[1:]
                         if (guard is None or s.guard == guard)
                         and (to is None or s.to_mode == to)],
                        dtype=float)

    def mode_at(self, t: float) -> str:
        """The mode in force at time ``t`` (the later one at a switch)."""
        return self.segments[self._segment(np.asarray([t], dtype=float))[0]][0]

    def _segment(self, t: np.ndarray) -> np.ndarray:
        t0 = self.segments[0][1]
        t1 = self.segments[-1][2]
        lo, hi = min(t0, t1), max(t0, t1)
        if np.any((t < lo - 1e-12 * max(1.0, abs(hi))) | (t > hi + 1e-12 * max(1.0, abs(hi)))):
            raise ValueError(f"times outside the solved span [{lo:.6g}, {hi:.6g}]")
        starts = np.array([s for _, s, _ in self.segments])
        return np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)

    def sol(self, t: Any) -> np.ndarray:
        """Dense output: the state at times ``t`` (scalar or 1-D), shape ``(n_states, ...)``,
        each time evaluated in its own segment's interpolant (DOP853's 7th-order one)."""
        tt = np.asarray(t, dtype=float)
        flat = np.atleast_1d(tt).ravel()
        seg = self._segment(flat)
        out = np.empty((self.y.shape[0], flat.size))
        for j in np.unique(seg):
            sel = seg == j
            out[:, sel] = self._dense[j](flat[sel])
        return out[:, 0] if tt.ndim == 0 else out.reshape((self.y.shape[0],) + tt.shape)


def switched_reference(modes: Mapping[str, Mode], t_span: Sequence[float], x0: Any, *,
                       select: Callable[..., Any], rtol: float = 1e-12, atol: float = 1e-12,
                       max_switches: int = 10_000, **options: Any) -> SwitchedSolution:
    """Event-driven reference solution of a switching model.

    Integrates the mode chosen by ``select`` with :func:`scipy.integrate.solve_ivp`
    (DOP853, ``rtol``, ``atol``) until one of that mode's guards crosses zero in its
    direction (a terminal event, located to round-off), asks ``select`` for the next
    mode, and restarts from the event state; until ``t_span[1]``.

    Parameters
    ----------
    modes : mapping of str to Mode
        The smooth modes, by name.
    t_span : (t0, t1)
        The time span, ``t1 > t0``.
    x0 : array_like
        The initial state.
    select : callable, keyword-only
        ``select(t, x, mode, guard)`` returns the name of the mode to run next, or a pair
        ``(name, x_new)`` to also reset the state (e.g. hold a stuck velocity at exactly
        zero). It is called with ``mode = guard = None`` at ``t0``, then after each event
        with the mode that ended and the name of the guard that fired.
    rtol, atol : float
        DOP853 tolerances (defaults 1e-12).
    max_switches : int
        Limit on the number of switches; more raise :class:`RuntimeError` (a Zeno
        sequence or chatter between modes means the model or ``select`` is wrong).
    **options
        Passed on to ``solve_ivp`` (e.g. ``max_step``); not ``method``, ``events`` or
        ``dense_output``.

    Returns
    -------
    SwitchedSolution
    """
    t0, t1, x = _check_switched(modes, t_span, x0, select, options)
    choose = _chooser(modes, select)
    name, x = choose(t0, x, None, None)
    switches = [Switch(t0, None, None, name, x.copy())]
    segments: list[tuple[str, float, float]] = []
    ts, ys, dense = [], [], []
    nfev = 0
    t = t0
    zero_runs = 0
    while True:
        mode = modes[name]
        gnames, events = _events(mode)
        s = solve_ivp(mode.rhs, (t, t1), x, method="DOP853", rtol=rtol, atol=atol,
                      events=events or None, dense_output=True, **options)
        if s.status == -1:
            raise RuntimeError(f"DOP853 failed in mode {name!r} from t = {t:.6g}: {s.message}")
        nfev += s.nfev
        ts.append(s.t)
        ys.append(s.y)
        dense.append(s.sol)
        t_end = float(s.t[-1])
        segments.append((name, t, t_end))
        if s.status == 0:                    # reached t1
            break
        fired = [i for i, te in enumerate(s.t_events) if te.size]
        i = min(fired, key=lambda k: s.t_events[k][0])
        x_event = s.y_events[i][0].copy()
        zero_runs = zero_runs + 1 if t_end - t <= 1e-14 * max(1.0, abs(t_end)) else 0
        if zero_runs >= 3:
            raise RuntimeError(f"guard {gnames[i]!r} of mode {name!r} fires at once at "
                               f"t = {t_end:.6g} "
                               "(zero-length segments): check the guard directions and that select "
                               "picks a mode that moves away from its guards")
        if len(switches) > max_switches:
            raise RuntimeError(f"more than {max_switches} switches by t = {t_end:.6g}: a "
                               "Zeno sequence "
                               "or chatter between modes; check the model and select")
        new, x = choose(t_end, x_event, name, gnames[i])
        switches.append(Switch(t_end, gnames[i], name, new, x.copy()))
        name, t = new, t_end
    return SwitchedSolution(t=np.concatenate(ts), y=np.concatenate(ys, axis=1), switches=switches,
                            segments=segments, nfev=nfev, _dense=dense)


def _check_switched(modes: Mapping[str, Mode], t_span: Sequence[float], x0: Any,
                    select: Callable[..., Any],
                    options: dict) -> tuple[float, float, np.ndarray]:
    """The arguments of :func:`switched_reference` checked: (t0, t1, a copy of x0)."""
    if not isinstance(modes, Mapping) or not modes:
        raise ValueError("modes must be a non-empty mapping {name: Mode(...)}")
    for name, mode in modes.items():
        if not isinstance(mode, Mode):
            raise ValueError(f"modes[{name!r}] must be a ch6.analysis.Mode, got "
                             f"{type(mode).__name__}")
    if not callable(select):
        raise ValueError("select must be a function select(t, x, mode, guard) -> name or (name, x)")
    try:
        t0, t1 = (float(v) for v in t_span)
    except (TypeError, ValueError):
        raise ValueError(f"t_span must be a pair (t0, t1) of numbers, got {t_span!r}") from None
    if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
        raise ValueError(f"t_span must be finite with t1 > t0, got {t_span!r}")
    x = np.asarray(x0, dtype=float).ravel().copy()
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be a non-empty finite state vector, got {x0!r}")
    for bad in ("method", "events", "dense_output"):
        if bad in options:
            raise ValueError(f"switched_reference sets {bad!r} itself; do not pass it")
    return t0, t1, x


def _chooser(modes: Mapping[str, Mode], select: Callable[..., Any]) -> Callable:
    """``select`` wrapped: its answer checked, (mode name, a copy of the state)."""
    def choose(t: float, x: np.ndarray, mode: str | None,
               guard: str | None) -> tuple[str, np.ndarray]:
        out = select(t, x.copy(), mode, guard)
        if isinstance(out, tuple):
            if len(out) != 2:
                raise ValueError(f"select must return a mode name or (name, x_new), got {out!r}")
            name, xn = out
            xn = np.asarray(xn, dtype=float).ravel()
            if xn.shape != x.shape or not np.all(np.isfinite(xn)):
                raise ValueError(f"select returned a state of shape {xn.shape} (or not finite); "
                                 f"the state has shape {x.shape}")
        else:
            name, xn = out, x
        if name not in modes:
            where = "at the start" if mode is None else f"after guard {guard!r} of mode {mode!r}"
            raise ValueError(f"select returned {name!r} {where} (t = {t:.6g}); known modes: "
                             f"{sorted(modes)}")
        return name, xn.copy()
    return choose


def _events(mode: Mode) -> tuple[list[str], list]:
    """A mode's guard names and its guards as terminal ``solve_ivp`` events."""
    gnames = list(mode.guards)
    events = []
    for g in gnames:
        fn, direction = mode.guards[g]
        ev = (lambda f: (lambda tt, xx: float(f(tt, xx))))(fn)
        ev.terminal = True
        ev.direction = direction
        events.append(ev)
    return gnames, events
