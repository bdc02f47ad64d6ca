"""Conflict policies: which of the transitions ready at one instant fires first.

*Conflict* has one meaning in petrikit, the Petri-net one: two transitions compete for
the same tokens, so firing one may disable the other.  :attr:`Net.conflict
<petrikit.core.petri.net.Net.conflict>` is the structural relation (two transitions
share an input place); a merged task net's branches are in structural conflict by
construction; and at run time, two *candidates* that need the same tokens are in
effective conflict, which a conflict policy resolves.

At any instant the runner collects every candidate (a transition with a binding that
may fire now) and asks the policy for one; it fires it and asks again, so the policy
resolves effective conflicts and also orders independent firings.

Every built-in policy lives here; :mod:`petrikit.plugins.conflict` registers them by
name, as a third-party package registers its own.

========== ================================================================
priority   :class:`PriorityPolicy` (the default): the highest ``priority``,
           then definition order (then binding order); deterministic
loop-first :class:`LoopFirstPolicy`, the thesis's rule: a looping transition
           (annotation ``loop = "back"``) wins over a loop exit
           (``loop = "exit"``); then priority, then definition order
random     :class:`RandomPolicy`: uniform among the candidates of the highest
           priority, from a seeded splitmix64 stream, so a seed gives one run
fifo       :class:`FifoPolicy`: the candidate enabled longest
           (``enabled_since``), then priority, then definition order
weighted   :class:`WeightedPolicy`: random, proportional to each transition's
           ``weight`` annotation (default 1) among the highest-priority
           candidates; seeded
first      :class:`MostSupportedPolicy`: the most supported branch (the
           ``support`` annotation a net merged from several demonstrations
           carries), then as loop-first
========== ================================================================

Examples
--------
>>> policy = RandomPolicy(seed=7)
>>> [policy.below(10) for _ in range(5)]
[3, 0, 9, 5, 4]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Protocol, runtime_checkable

from petrikit.errors import RunnerError

if TYPE_CHECKING:
    from petrikit.core.petri.marking import Marking
    from petrikit.core.petri.net import Net
    from petrikit.core.petri.semantics import Binding

__all__ = ["Candidate", "ConflictPolicy", "FifoPolicy", "LoopFirstPolicy", "MostSupportedPolicy",
           "PriorityPolicy", "RandomPolicy", "WeightedPolicy"]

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


class LoopFirstPolicy:
    """Looping transitions before loop exits (thesis 4.7), then priority, then order."""

    name = "loop-first"
    RANK: ClassVar[dict[str, int]] = {"back": 0, "exit": 2}

    def choose(self, net: Net, marking: Marking, candidates: Sequence[Candidate],
               time: float) -> int:
        def rank(i: int) -> tuple[int, int, int]:
            c = candidates[i]
            role = net.transitions[c.transition].annotation("loop")
            return (self.RANK.get(role, 1), -c.priority, i)

        return min(range(len(candidates)), key=rank)


class MostSupportedPolicy(LoopFirstPolicy):
    """The candidate with the largest ``support`` annotation (a branch of a merged task
    net: the fraction of demonstrations that took it); without one, as loop-first."""

    name = "first"

    def choose(self, net: Net, marking: Marking, candidates: Sequence[Candidate],
               time: float) -> int:
        def support(i: int) -> float:
            value = net.transitions[candidates[i].transition].annotation("support", None)
            return float(value) if isinstance(value, int | float) else -1.0

        best = max(support(i) for i in range(len(candidates)))
        if best < 0:
            return super().choose(net, marking, candidates, time)
        return next(i for i in range(len(candidates)) if support(i) == best)


class FifoPolicy:
    """The candidate that has waited longest, then priority, then definition order."""

    name = "fifo"

    def choose(self, net: Net, marking: Marking, candidates: Sequence[Candidate],
               time: float) -> int:
        return min(range(len(candidates)),
                   key=lambda i: (candidates[i].enabled_since, -candidates[i].priority, i))


class WeightedPolicy(RandomPolicy):
    """Random among the highest-priority candidates, in proportion to their weights."""

    name = "weighted"

    def choose(self, net: Net, marking: Marking, candidates: Sequence[Candidate],
               time: float) -> int:
        top = _top(candidates)
        weights = []
        for i in top:
            w = net.transitions[candidates[i].transition].annotation("weight", 1)
            if isinstance(w, bool) or not isinstance(w, int | float) or w < 0:
                raise RunnerError(f"transition {candidates[i].name!r}: its weight annotation "
                                  f"must be a number >= 0, got {w!r}")
            weights.append(float(w))
        total = sum(weights)
        if total <= 0:
            return top[0]
        # a 53-bit uniform draw from the same splitmix64 stream
        u = (self.next_u64() >> 11) * (1.0 / (1 << 53)) * total
        for i, w in zip(top, weights, strict=True):
            if u < w:
                return i
            u -= w
        return top[-1]

    def __repr__(self) -> str:
        return f"WeightedPolicy(seed={self.seed})"
