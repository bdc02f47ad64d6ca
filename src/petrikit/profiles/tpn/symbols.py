"""Symbols (thesis 4.4): what a segmenter finds and what an executor is told to do.

A :class:`Symbol` is one primitive of one component in a demonstration: its
kind (``primitive``; the wait primitive is ``"wait"``), the goal state it
reaches, and when it starts and ends.  An :class:`ExecSymbol` is what the
controller sends to an executor: a unique id, the component, the primitive,
the goal and the duration to take.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["WAIT", "ExecSymbol", "Symbol"]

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
        if self.end < self.start:
            raise ValueError(f"symbol of {self.component!r} ends ({self.end}) before it starts "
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

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "component": self.component, "primitive": self.primitive,
                "goal": list(self.goal), "duration": self.duration}
