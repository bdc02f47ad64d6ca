"""T-timed transitions: enabling-memory clocks per binding element.

A timed transition ``after d`` fires once it has been *continuously* enabled
for ``d``.  The clock belongs to the binding element ``(transition, binding)``:
it starts when that binding becomes enabled, keeps running while it stays
enabled (other firings in between do not reset it), and is discarded the
moment it is disabled.  A firing disables the elements that are not enabled
in its intermediate marking (its inputs taken, its outputs not yet put): this
is the "newly enabled" rule of time Petri nets, under which the fired element
itself always restarts.  The delay is evaluated once, when the clock starts,
from the binding and the net parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from petrikit.errors import EvaluationError

__all__ = ["Clock", "ClockTable", "check_delay", "time_tolerance"]


def time_tolerance(t: float) -> float:
    """How close two instants must be to count as the same (relative 1e-9)."""
    return 1e-9 * max(1.0, abs(t))


def check_delay(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) \
            or value < 0:
        raise EvaluationError(f"{where}: a delay must be a finite number >= 0, got {value!r}")
    return float(value)


@dataclass(frozen=True, slots=True)
class Clock:
    since: float
    due: float


class ClockTable:
    """The running clocks, keyed by ``(transition index, binding)``."""

    __slots__ = ("_clocks",)

    def __init__(self) -> None:
        self._clocks: dict[tuple[int, Any], Clock] = {}

    def get(self, key: tuple[int, Any]) -> Clock | None:
        return self._clocks.get(key)

    def start(self, key: tuple[int, Any], now: float, delay: float) -> Clock:
        clock = Clock(now, now + delay)
        self._clocks[key] = clock
        return clock

    def keep_only(self, transition: int, alive: set[Any]) -> None:
        """Drop the clocks of ``transition`` whose binding is no longer enabled."""
        for key in [k for k in self._clocks if k[0] == transition and k[1] not in alive]:
            del self._clocks[key]

    def discard(self, key: tuple[int, Any]) -> None:
        self._clocks.pop(key, None)

    def next_due(self) -> float | None:
        return min((c.due for c in self._clocks.values()), default=None)

    def __len__(self) -> int:
        return len(self._clocks)
