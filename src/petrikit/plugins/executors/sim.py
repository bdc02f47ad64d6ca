"""The ``sim`` executor: simulated components, completions on the controller's clock.

Each symbol completes after its duration plus a latency drawn per component
from a normal distribution (``latency`` maps a component name, or ``"*"``
for all, to ``{"mean": s, "std": s}``; zero by default), reproducibly from
``seed``.  ``fail`` and ``hang`` name symbol ids that fail or never complete,
to rehearse faults.  With ``realtime`` each completion is reported when it
happens on the wall clock (under a controller run with ``realtime=True``).

:meth:`SimExecutor.path` is the trajectory a component followed: each symbol a move
from where the component was to the symbol's goal over the time it took, as its learned
DMP when the symbol carries one (``extra["shape"]``, see :mod:`petrikit.primitives`)
and ``primitives`` is ``"dmp"``, as a straight move otherwise.  A component starts at
``start`` (per component), else at its first DMP's demonstrated start, else at its first
goal.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field

from petrikit.errors import PluginError
from petrikit.plugins.interfaces import Executor
from petrikit.plugins.specs import PluginOptions
from petrikit.symbols import ExecSymbol

__all__ = ["Latency", "SimExecutor", "SimOptions"]


class Latency(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    mean: float = 0.0
    std: float = Field(0.0, ge=0)


class SimOptions(PluginOptions):
    latency: dict[str, Latency] = Field(default_factory=dict,
                                        description="per component (or '*'): mean, std (s)")
    seed: int = 0
    fail: list[int] = Field(default_factory=list, description="symbol ids that fail")
    hang: list[int] = Field(default_factory=list, description="symbol ids that never complete")
    realtime: bool = Field(False, description="report each completion when it happens (wall "
                           "clock, from a timer thread) instead of at once")
    primitives: Literal["dmp", "straight"] = Field(
        "dmp", description="run moves as their learned DMP where a symbol has one, or "
        "always as straight moves")
    start: dict[str, list[float]] = Field(default_factory=dict,
                                          description="per component: where it starts")


class SimExecutor(Executor):
    """Completes each symbol at ``start + duration + latency`` on the controller's clock."""

    def __init__(self, options: SimOptions | None = None) -> None:
        super().__init__()
        self.options = options or SimOptions.model_validate({})
        self._rng = np.random.default_rng(self.options.seed)
        self.clock: Callable[[], float] = lambda: 0.0
        self.log: list[tuple[ExecSymbol, float, float]] = []    # symbol, start, end

    def set_clock(self, clock: Callable[[], float]) -> None:
        self.clock = clock

    def latency(self, component: str) -> float:
        spec = self.options.latency.get(component) or self.options.latency.get("*")
        if spec is None:
            return 0.0
        return float(spec.mean + (self._rng.normal(0.0, spec.std) if spec.std else 0.0))

    def _start(self, symbol: ExecSymbol) -> None:
        now = self.clock()
        if symbol.id in self.options.hang:
            return
        if symbol.id in self.options.fail:
            self._failed(symbol, "simulated failure", at=now)
            return
        end = now + max(0.0, symbol.duration + self.latency(symbol.component))
        self.log.append((symbol, now, end))
        if self.options.realtime:
            timer = threading.Timer(max(0.0, end - self.clock()), self._done, args=(symbol,),
                                    kwargs={"at": end})
            timer.daemon = True
            timer.start()
        else:
            self._done(symbol, at=end)

    def path(self, component: str, *, rate: float = 1000.0
             ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Times and positions (one row per time) of ``component`` over its symbols."""
        from petrikit.primitives import rollout

        mine = sorted((e for e in self.log if e[0].component == component),
                      key=lambda e: e[1])
        if not mine:
            raise PluginError(f"the sim executor ran nothing for {component!r}")
        first = mine[0][0]
        shape = first.extra.get("shape")
        here = np.asarray(self.options.start.get(component)
                          or (shape.start if shape is not None else first.goal), dtype=float)
        times: list[npt.NDArray[np.float64]] = []
        rows: list[npt.NDArray[np.float64]] = []
        for symbol, begin, end in mine:
            goal = np.asarray(symbol.goal, dtype=float)
            shape = symbol.extra.get("shape") if self.options.primitives == "dmp" else None
            if shape is not None and end > begin and shape.dims == len(goal):
                t, y = rollout(shape, start=here, goal=goal, duration=end - begin,
                               dt=1.0 / rate)
                t = begin + t
            else:
                steps = max(2, round((end - begin) * rate) + 1)
                t = np.linspace(begin, end, steps)
                y = here + np.linspace(0.0, 1.0, steps)[:, None] * (goal - here)
            times.append(t)
            rows.append(y)
            here = goal
        return np.concatenate(times), np.concatenate(rows)
