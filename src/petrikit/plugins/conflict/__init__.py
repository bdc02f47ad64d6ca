"""The built-in conflict policies, registered by name through the same hook as any
plugin.  The policies themselves, and what each does, are in
:mod:`petrikit.core.petri.conflict`: the runner needs its default without plugins, and
one home keeps the six together."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from pydantic import Field

from petrikit.core.petri.conflict import (
    FifoPolicy,
    LoopFirstPolicy,
    MostSupportedPolicy,
    PriorityPolicy,
    RandomPolicy,
    WeightedPolicy,
)
from petrikit.plugins.hookspecs import hookimpl
from petrikit.plugins.specs import ConflictPolicySpec, NoOptions, PluginOptions

__all__ = ["FifoPolicy", "LoopFirstPolicy", "MostSupportedPolicy", "SeedOptions",
           "WeightedPolicy"]


class SeedOptions(PluginOptions):
    seed: int = Field(0, description="seed of the random stream")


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
