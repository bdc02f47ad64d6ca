"""The ``sim`` executor: simulated components, completions on the controller's clock.

Each symbol completes after its duration plus a latency drawn per component
from a normal distribution (``latency`` maps a component name, or ``"*"``
for all, to ``{"mean": s, "std": s}``; zero by default), reproducibly from
``seed``.  ``fail`` and ``hang`` name symbol ids that fail or never complete,
to rehearse faults.  With ``realtime`` each completion is reported when it
happens on the wall clock (under a controller run with ``realtime=True``).
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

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
