"""Conflict policies: which of the transitions ready at one instant fires first.

At any instant the runner collects every *candidate* (a transition with a
binding that may fire now) and asks the policy for one; it fires it and asks
again, so the policy resolves effective conflicts (two candidates that need
the same tokens) and also orders independent firings.

Two policies live in the core; the plugins layer adds more by name.

- :class:`PriorityPolicy` (the default): the highest ``priority``, then
  definition order (then binding order).  Fully deterministic.
- :class:`RandomPolicy`: uniform among the candidates of the highest
  priority, from a seeded splitmix64 stream, so a seed gives one run.

Examples
--------
>>> policy = RandomPolicy(seed=7)
>>> [policy.below(10) for _ in range(5)]
[3, 0, 9, 5, 4]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    from petrikit.core.petri.marking import Marking
    from petrikit.core.petri.net import Net
    from petrikit.core.petri.semantics import Binding

__all__ = ["Candidate", "ConflictPolicy", "PriorityPolicy", "RandomPolicy"]

_MASK = (1 << 64) - 1


@dataclass(frozen=True, slots=True)
class Candidate:
    """A transition that may fire now, with the binding it would fire with."""

    transition: int          # index in net.transitions
    name: str
    binding: Binding
    priority: int
    enabled_since: float     # when this binding became enabled (for "longest waiting" rules)
    event: str | None = None  # the event occurrence it would consume, if synchronized


@runtime_checkable
class ConflictPolicy(Protocol):
    """Chooses one candidate; candidates come in definition order (transition, binding)."""

    def choose(self, net: Net, marking: Marking, candidates: Sequence[Candidate],
               time: float) -> int:
        """Return the index (into ``candidates``) of the one to fire."""
        ...


def _top(candidates: Sequence[Candidate]) -> list[int]:
    best = max(c.priority for c in candidates)
    return [i for i, c in enumerate(candidates) if c.priority == best]


class PriorityPolicy:
    """Highest priority first, then definition order: the deterministic default."""

    name = "priority"

    def choose(self, net: Net, marking: Marking, candidates: Sequence[Candidate],
               time: float) -> int:
        return _top(candidates)[0]

    def __repr__(self) -> str:
        return "PriorityPolicy()"


class RandomPolicy:
    """Uniform among the highest-priority candidates, reproducible from ``seed``.

    The stream is splitmix64; a draw below ``n`` is Lemire's multiply-shift
    ``(x * n) >> 64``.  No draw is made when only one candidate is left, so
    the C token-game kernel and this class consume the stream identically.
    """

    name = "random"

    def __init__(self, seed: int = 0) -> None:
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise TypeError(f"seed must be an integer, got {seed!r}")
        self.seed = seed
        self.state = seed & _MASK

    def next_u64(self) -> int:
        self.state = (self.state + 0x9E3779B97F4A7C15) & _MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
        return z ^ (z >> 31)

    def below(self, n: int) -> int:
        """A uniform integer in ``range(n)``."""
        return (self.next_u64() * n) >> 64

    def choose(self, net: Net, marking: Marking, candidates: Sequence[Candidate],
               time: float) -> int:
        top = _top(candidates)
        if len(top) == 1:
            return top[0]
        return top[self.below(len(top))]

    def __repr__(self) -> str:
        return f"RandomPolicy(seed={self.seed})"
