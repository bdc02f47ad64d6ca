"""Symbols (thesis 4.4): what a segmenter finds, what an executor is told to do, and how
it reports back.  Segmenters, executors and the TPN profile all speak this vocabulary,
so it lives below the plugins and the profiles both.

A :class:`Symbol` is one primitive of one component in a demonstration: its
kind (``primitive``; the wait primitive is ``"wait"``), the goal state it
reaches, and when it starts and ends.  An :class:`ExecSymbol` is what the
controller sends to an executor: a unique id, the component, the primitive,
the goal and the duration to take.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Literal

from petrikit.errors import SymbolError

__all__ = ["WAIT", "Completion", "ExecSymbol", "Status", "StreamBundle", "Symbol", "end_event"]

WAIT = "wait"


def _goal(value: Any) -> tuple[float, ...]:
    if isinstance(value, int | float):
        return (float(value),)
    return tuple(float(v) for v in value)


@dataclass(frozen=True, slots=True)
class Symbol:
    """One segment of one component's stream.  ``goal`` is a tuple of floats."""

    component: str
    primitive: str
    goal: tuple[float, ...]
    start: float
    end: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "goal", _goal(self.goal))
        object.__setattr__(self, "start", float(self.start))
        object.__setattr__(self, "end", float(self.end))
        if self.end < self.start:
            raise SymbolError(f"symbol of {self.component!r} ends ({self.end}) before it starts "
                             f"({self.start})")

    @property
    def duration(self) -> float:
        return self.end - self.start

    @property
    def is_wait(self) -> bool:
        return self.primitive == WAIT


@dataclass(frozen=True, slots=True)
class ExecSymbol:
    """A command for an executor: do ``primitive`` towards ``goal`` in ``duration`` s."""

    id: int
    component: str
    primitive: str
    goal: tuple[float, ...] = ()
    duration: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "goal", _goal(self.goal))
        object.__setattr__(self, "duration", float(self.duration))

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "component": self.component, "primitive": self.primitive,
                "goal": list(self.goal), "duration": self.duration}


class StreamBundle:
    """The symbol streams of all components, read in temporal order (``getNextSymbol``).

    Symbols are ordered by start time; a tie is broken by the order of the
    components as given (the order of the demonstration's columns), so the
    order is deterministic.
    """

    def __init__(self, streams: dict[str, list[Symbol]]) -> None:
        self.streams = {c: list(s) for c, s in streams.items()}
        self.components = list(self.streams)
        for c, stream in self.streams.items():
            for a, b in itertools.pairwise(stream):
                if b.start < a.start:
                    raise SymbolError(f"the symbols of {c!r} are not in temporal order "
                                     f"({a.start} then {b.start})")
            for s in stream:
                if s.component != c:
                    raise SymbolError(f"a symbol of {s.component!r} is in the stream of {c!r}")

    def __iter__(self) -> Iterator[Symbol]:
        order = {c: i for i, c in enumerate(self.components)}
        items = [(s.start, order[c], k, s) for c, stream in self.streams.items()
                 for k, s in enumerate(stream)]
        for *_, s in sorted(items, key=lambda x: x[:3]):
            yield s

    def __len__(self) -> int:
        return sum(len(s) for s in self.streams.values())


Status = Literal["done", "failed", "timeout"]


@dataclass(frozen=True)
class Completion:
    """How a symbol ended.  ``time`` is when, on the controller's clock (simulated or
    wall); leave it ``None`` and the controller stamps the moment it is told."""

    id: int
    status: Status = "done"
    time: float | None = None
    detail: str = ""


def end_event(place: str) -> str:
    """The event that tells the net the execution symbol of ``place`` has completed."""
    return f"end_{place}"
