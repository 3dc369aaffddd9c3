"""The one driver loop of the verification cases: march from t = 0 to t_end with the case's own step rule.

Each case gives ``next_dt(t)`` (its stable step, landing on t_end its own way: see :func:`land_even`) and
``advance(t, dt)``; :func:`march` runs them and calls ``observe(t)`` after each step.
"""

from __future__ import annotations

import math
from typing import Callable

#: A time within this relative distance of t_end counts as t_end (round-off of the summed steps).
END_SLACK = 1e-12


def land_even(t: float, t_end: float, dt: float) -> float:
    """The step that splits what is left of [t, t_end] into equal steps no longer than dt."""
    return (t_end - t) / math.ceil((t_end - t) / dt - 1e-9)


def march(t_end: float, next_dt: Callable[[float], float], advance: Callable[[float, float], None],
          observe: Callable[[float], None] | None = None) -> tuple[float, int]:
    """Advance from 0 to t_end; returns (the time reached, the number of steps)."""
    t, n = 0.0, 0
    while t < t_end * (1 - END_SLACK):
        dt = next_dt(t)
        advance(t, dt)
        t += dt
        n += 1
        if observe is not None:
            observe(t)
    return t, n
