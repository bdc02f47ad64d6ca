"""The ``replay`` executor: the thesis's baseline controller, a first-order lag.

A component follows each commanded move (a ramp from where it is to the goal
over the symbol's duration) through a first-order lag of time constant
``tau``, which stands for the controller's stiffness: high stiffness (small
``tau``) follows closely, low stiffness lags.  The symbol completes when the
component is within ``tolerance`` (a fraction of the move) of the goal.  For
a ramp of length ``D`` the lag trails by ``tau (1 - exp(-D/tau))`` times the
ramp's slope at its end, and then closes the gap exponentially, so the
completion comes ``tau * ln(gap / (tolerance * move))`` after the ramp ends
(or with it, if the gap is already small enough).

:func:`petrikit.demos.keyboard.replay` replays a whole recorded trajectory
the same way, for the keyboard experiment's baseline.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from pydantic import Field

from petrikit.plugins.interfaces import Executor
from petrikit.plugins.specs import PluginOptions
from petrikit.symbols import ExecSymbol

__all__ = ["ReplayExecutor", "ReplayOptions", "settling_time"]


class ReplayOptions(PluginOptions):
    tau: float = Field(0.05, gt=0, description="time constant of the lag (s): 1 / stiffness")
    tolerance: float = Field(0.02, gt=0, lt=1, description="done within this fraction of the "
                             "move from the goal")


def settling_time(duration: float, tau: float, tolerance: float) -> float:
    """Seconds from the start of a ramp of ``duration`` until the lag is within tolerance."""
    if duration <= 0:
        return tau * math.log(1.0 / tolerance)
    gap = (tau / duration) * (1.0 - math.exp(-duration / tau))   # as a fraction of the move
    extra = tau * math.log(gap / tolerance) if gap > tolerance else 0.0
    return duration + extra


class ReplayExecutor(Executor):
    def __init__(self, options: ReplayOptions | None = None) -> None:
        super().__init__()
        self.options = options or ReplayOptions.model_validate({})
        self.clock: Callable[[], float] = lambda: 0.0
        self.position: dict[str, tuple[float, ...]] = {}
        self.log: list[tuple[ExecSymbol, float, float]] = []

    def set_clock(self, clock: Callable[[], float]) -> None:
        self.clock = clock

    def _start(self, symbol: ExecSymbol) -> None:
        now = self.clock()
        before = self.position.get(symbol.component, symbol.goal)
        move = float(np.linalg.norm(np.subtract(symbol.goal, before))) if len(before) == len(
            symbol.goal) else 0.0
        took = settling_time(symbol.duration, self.options.tau, self.options.tolerance) \
            if move > 0 else symbol.duration
        self.position[symbol.component] = symbol.goal
        self.log.append((symbol, now, now + took))
        self._done(symbol, at=now + took)
