"""Built-in conflict policies, registered through the same hook as any plugin.

========== ================================================================
priority   highest priority, then definition order (the default)
loop-first the thesis's rule: a looping transition (annotation
           ``loop = "back"``) wins over a loop exit (``loop = "exit"``);
           then priority, then definition order
random     uniform among the highest-priority candidates; ``seed``
fifo       the candidate enabled longest (``enabled_since``), then priority,
           then definition order
weighted   random, proportional to each transition's ``weight`` annotation
           (default 1) among the highest-priority candidates; ``seed``
first      the most supported branch (``support`` annotation, which a net
           merged from several demonstrations carries), then as loop-first
========== ================================================================
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any, ClassVar

from pydantic import Field

from petrikit.core.petri.conflict import Candidate, PriorityPolicy, RandomPolicy
from petrikit.core.petri.marking import Marking
from petrikit.core.petri.net import Net
from petrikit.plugins.hookspecs import hookimpl
from petrikit.plugins.specs import ConflictPolicySpec, NoOptions, PluginOptions

__all__ = ["FifoPolicy", "LoopFirstPolicy", "MostSupportedPolicy", "SeedOptions",
           "WeightedPolicy"]


class SeedOptions(PluginOptions):
    seed: int = Field(0, description="seed of the random stream")


def _top(candidates: Sequence[Candidate]) -> list[int]:
    best = max(c.priority for c in candidates)
    return [i for i, c in enumerate(candidates) if c.priority == best]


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
                raise ValueError(f"transition {candidates[i].name!r}: weight annotation must "
                                 f"be a number >= 0, got {w!r}")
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


def _seeded(cls: Any) -> Any:
    def factory(options: SeedOptions) -> Any:
        return cls(options.seed)

    return factory


@hookimpl
def petrikit_conflict_policies() -> Iterable[ConflictPolicySpec]:
    return [
        ConflictPolicySpec("priority", lambda options: PriorityPolicy(), NoOptions,
                           "highest priority, then definition order (the default)"),
        ConflictPolicySpec("loop-first", lambda options: LoopFirstPolicy(), NoOptions,
                           "looping transitions win over loop exits (the thesis's rule)"),
        ConflictPolicySpec("random", _seeded(RandomPolicy), SeedOptions,
                           "uniform among the highest-priority candidates, seeded"),
        ConflictPolicySpec("fifo", lambda options: FifoPolicy(), NoOptions,
                           "the candidate enabled longest first"),
        ConflictPolicySpec("weighted", _seeded(WeightedPolicy), SeedOptions,
                           "random in proportion to 'weight' annotations, seeded"),
        ConflictPolicySpec("first", lambda options: MostSupportedPolicy(), NoOptions,
                           "the most supported branch ('support' annotations), then "
                           "loop-first"),
    ]
