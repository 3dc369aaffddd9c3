"""The time loop of a stage: advance a model to its end time through the stop times of its diagnostics
samples and checkpoints, with the callbacks a stage hangs on them (DESIGN.md: the time loop lives in one
place; stages only read → run → write).

The model needs ``time`` (read and write), ``stable_dt()`` and ``step(dt)``. Between stops it takes its
own stable steps; the last step before a stop is shortened to land on it exactly.
"""

from __future__ import annotations

import math
import time as wallclock
from dataclasses import dataclass
from typing import Callable, Protocol

from tqdm import tqdm

from .config import US

#: A step that reaches a stop to within this relative distance lands on it (round-off of the summed steps).
LANDING_SLACK = 1e-12


class SteppedModel(Protocol):
    time: float

    def stable_dt(self) -> float: ...

    def step(self, dt: float) -> None: ...


def stop_times(t_end: float, every: float) -> list[float]:
    """every, 2·every, …, t_end (the last one cut to t_end) [s]."""
    n = math.ceil(t_end / every - 1e-9)
    return [min(i * every, t_end) for i in range(1, n + 1)]


@dataclass
class Callbacks:
    """What a stage does at the stops: ``sample`` at the diagnostics times, ``checkpoint(final)`` at the
    checkpoint times (final = the end time), after the sample of the same time; ``restart`` between them,
    after a step, when ``restart_every_s`` of wall time has passed since the last checkpoint or restart."""

    sample: Callable[[], None]
    checkpoint: Callable[[bool], None]
    restart: Callable[[], None] | None = None
    restart_every_s: float | None = None


def run(model: SteppedModel, t_end: float, sample_every: float, checkpoint_every: float, callbacks: Callbacks, *,
        label: str = "", show: bool = False, halt_after: int | None = None) -> None:
    """Advance `model` from model.time to t_end [s] (see the module docstring); a progress bar in µs when
    `show`. halt_after: raise KeyboardInterrupt (as if interrupted) after this many checkpoints before the
    end in this call: the test hook of a run killed midway."""
    ck = stop_times(t_end, checkpoint_every)
    dg = set(stop_times(t_end, sample_every))
    ck_set = set(ck)
    bar = tqdm(total=round(t_end / US, 3), initial=round(model.time / US, 3), unit="µs", disable=not show, desc=label,
               bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} µs [{elapsed}<{remaining}]")
    written = 0
    every = callbacks.restart_every_s if callbacks.restart is not None else None
    last = wallclock.monotonic()
    try:
        for stop in sorted(ck_set | dg):
            if stop <= model.time * (1 + LANDING_SLACK):
                continue
            while model.time < stop:
                dt = model.stable_dt()
                if model.time + dt >= stop * (1 - LANDING_SLACK):
                    model.step(stop - model.time)
                    model.time = stop
                else:
                    model.step(dt)
                    if every is not None and wallclock.monotonic() - last >= every:
                        callbacks.restart()
                        last = wallclock.monotonic()
            bar.update(round(model.time / US, 3) - bar.n)
            if stop in dg:
                callbacks.sample()
            if stop in ck_set:
                callbacks.checkpoint(stop >= t_end)
                last = wallclock.monotonic()
                written += stop < t_end
                if halt_after is not None and written >= halt_after and stop < t_end:
                    raise KeyboardInterrupt(f"halted after {written} restart points (test hook)")
    finally:
        bar.close()
