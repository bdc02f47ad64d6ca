"""Synchronized transitions: external events and what happens to them.

An event *occurrence* has a name, a time and a payload (field -> value).  A
transition ``on E(f1, f2)`` may fire at the instant of an occurrence of ``E``
if it is enabled with the payload's fields bound to its variables ``f1, f2``.
Each occurrence fires **at most one** transition (the conflict policy picks
among several candidates).

What happens to an occurrence that no enabled transition takes is the
runner's ``events`` mode:

- ``"drop"`` (default, the formal definition of synchronized nets): it lives
  for its instant.  If nothing takes it by the end of that instant
  (immediate firings at the same instant included), it is dropped and kept in
  ``Runner.dropped_events``; observers' ``on_drop`` is told.
- ``"latch"``: it is kept until a transition takes it, oldest first (the
  thesis's controller registers execution-end events this way).
"""

from __future__ import annotations

import collections
import heapq
import itertools
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from petrikit.errors import RunnerError

__all__ = ["Event", "EventMode", "EventQueue"]

EventMode = Literal["drop", "latch"]


@dataclass(frozen=True, slots=True)
class Event:
    name: str
    time: float
    payload: Mapping[str, Any] = field(default_factory=dict)
    seq: int = 0


class EventQueue:
    """Future occurrences (a heap by time, then arrival) and current ones."""

    def __init__(self, mode: EventMode = "drop") -> None:
        if mode not in ("drop", "latch"):
            raise RunnerError(f"events mode must be 'drop' or 'latch', got {mode!r}")
        self.mode: EventMode = mode
        self._future: list[tuple[float, int, Event]] = []
        # current occurrences by name, oldest first: the runner asks for the oldest of a
        # name at every step, and many latched occurrences must not make that a scan
        self._current: dict[str, collections.deque[Event]] = {}
        self._seq = itertools.count()

    def push(self, name: str, time: float, payload: Mapping[str, Any]) -> Event:
        if not isinstance(name, str) or not name:
            raise RunnerError(f"an event name must be non-empty text, got {name!r}")
        if isinstance(time, bool) or not isinstance(time, int | float) or not math.isfinite(time):
            raise RunnerError(f"event {name!r}: time must be a finite number, got {time!r}")
        event = Event(name, float(time), dict(payload), next(self._seq))
        heapq.heappush(self._future, (event.time, event.seq, event))
        return event

    def release(self, until: float) -> None:
        """Move occurrences due by ``until`` into the current set."""
        while self._future and self._future[0][0] <= until:
            event = heapq.heappop(self._future)[2]
            self._current.setdefault(event.name, collections.deque()).append(event)

    def current(self) -> Iterator[Event]:
        """The current occurrences in the order they arrived."""
        return iter(sorted((e for q in self._current.values() for e in q),
                           key=lambda e: e.seq))

    def oldest(self) -> dict[str, Event]:
        """The oldest current occurrence of each event name."""
        return {name: q[0] for name, q in self._current.items()}

    def oldest_of(self, name: str) -> Event:
        """The oldest current occurrence of ``name`` (KeyError when there is none)."""
        return self._current[name][0]

    def consume(self, event: Event) -> None:
        q = self._current[event.name]
        if q[0] is event:
            q.popleft()
        else:
            q.remove(event)
        if not q:
            del self._current[event.name]

    def end_instant(self) -> list[Event]:
        """Close the instant; return the occurrences dropped (drop mode only)."""
        if self.mode == "latch":
            return []
        dropped = list(self.current())
        self._current = {}
        return dropped

    def next_time(self) -> float | None:
        return self._future[0][0] if self._future else None

    @property
    def pending(self) -> tuple[Event, ...]:
        """Occurrences not yet taken: current (latched) ones, then future ones."""
        return (*self.current(), *(e for _, _, e in sorted(self._future)))
