"""Step studies: how a fixed-step solver's error shrinks as the step is refined.

Every notebook checks ODE4 against an independent reference. At the production step the
error is often round-off, so the notebooks also run a few coarse steps, where truncation
dominates, and show that halving the step divides the error by about ``2**order``.
:func:`step_study` runs that and returns a :class:`StepStudy`, which prints as a
fixed-format table (what nbval compares) and asserts the ratios with :meth:`StepStudy.check`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from ._text import text_table

__all__ = ["StepStudy", "step_study"]


@dataclass(frozen=True)
class StepStudy:
    """Errors of one quantity for a sequence of steps (largest first).

    Attributes
    ----------
    steps, errors : ndarray
        The steps and the error measured at each.
    quantity, unit : str
        What the error is of (for the table header), and its unit.
    extra : dict
        Further columns, ``{header: values}``.
    """

    steps: np.ndarray
    errors: np.ndarray
    quantity: str
    unit: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def ratios(self) -> np.ndarray:
        """Error ratios of consecutive steps, ``errors[i] / errors[i+1]``."""
        return self.errors[:-1] / self.errors[1:]

    @property
    def orders(self) -> np.ndarray:
        """Observed orders of consecutive steps, ``log(error ratio) / log(step ratio)``."""
        return np.log(self.ratios) / np.log(self.steps[:-1] / self.steps[1:])

    def __str__(self) -> str:
        head = ["h (s)", *self.extra, f"{self.quantity}" + (f" ({self.unit})" if self.unit else ""),
                "ratio", "order"]
        rows = []
        for i, (h, e) in enumerate(zip(self.steps, self.errors)):
            ratio = f"{self.ratios[i - 1]:.2f}" if i else ""
            order = f"{self.orders[i - 1]:.2f}" if i else ""
            cols = [f"{v[i]:.4g}" for v in self.extra.values()]
            rows.append([f"{h:.6g}", *cols, f"{e:.3e}", ratio, order])
        return text_table(head, rows)

    def __repr__(self) -> str:
        return str(self)

    def check(self, ratio_between: tuple[float, float]) -> None:
        """Raise :class:`AssertionError` unless every error ratio lies in the band.

        For halved steps a method of order ``p`` gives ratios near ``2**p`` (16 for ODE4).
        """
        lo, hi = ratio_between
        bad = [(float(h), float(r)) for h, r in zip(self.steps[1:], self.ratios) if not lo < r < hi]
        if bad:
            raise AssertionError(f"step study of {self.quantity}: error ratios outside "
                                 f"({lo}, {hi}) at "
                                 + ", ".join(f"h = {h:g} (ratio {r:.3g})" for h, r in bad))


def step_study(error: Callable[[float], float], steps: Sequence[float], *, quantity: str,
               unit: str = "", extra: Mapping[str, Callable[[float], float]] | None = None
               ) -> StepStudy:
    """Measure ``error(h)`` for each step ``h`` (give them largest first, usually halving).

    Parameters
    ----------
    error : callable
        Runs the simulation with step ``h`` and returns its error against the reference
        (for example the largest absolute difference from the closed form).
    steps : sequence of float
        The steps, largest first.
    quantity, unit : str
        Names the error in the table, e.g. ``"max |x error|"`` and ``"m"``.
    extra : mapping, optional
        Further columns computed from ``h``, e.g. ``{"ωn·h": lambda h: wn * h}``.

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.integrate import solve_ivp
    >>> from ch6 import ODE4
    >>> def err(h):
    ...     s = solve_ivp(lambda t, y: -y, (0, 2), [1.0], method=ODE4, dt=h)
    ...     return np.max(np.abs(s.y[0] - np.exp(-s.t)))
    >>> study = step_study(err, [0.2, 0.1, 0.05], quantity="max |y error|")
    >>> study.check(ratio_between=(14, 19))
    >>> print(study)
    h (s)  max |y error|  ratio  order
    -----  -------------  -----  -----
    0.2    5.797e-06
    0.1    3.332e-07      17.40  4.12
    0.05   1.998e-08      16.68  4.06
    """
    hs = np.asarray(list(steps), dtype=float)
    if hs.size < 2 or np.any(np.diff(hs) >= 0) or np.any(hs <= 0):
        raise ValueError("steps must be at least two positive steps, largest first")
    errs = np.array([float(error(h)) for h in hs])
    if not np.all(np.isfinite(errs)) or np.any(errs <= 0):
        raise ValueError(f"the errors must be finite and positive, got {errs}; at round-off level "
                         f"(or exactly 0) the study says nothing: use coarser steps")
    cols = {name: np.array([f(h) for h in hs]) for name, f in (extra or {}).items()}
    return StepStudy(hs, errs, quantity, unit, cols)
