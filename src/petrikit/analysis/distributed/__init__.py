"""Explicit exploration spread over processes or machines, on Ray.

``explore_distributed(net, cluster="ray")`` partitions the states by their hash: each
worker (a Ray actor) owns one partition in its own C hash table, expands the states it
owns breadth first, a level at a time, and sends every successor it does not own to
its owner as a packed numpy batch.  A worker's ``expand`` returns once every batch it
sent has been taken; the driver then ends the level on every worker and checks that
the batches sent and taken agree (the termination count), and stops when a level
brings no new state.  No state goes through the driver: it sees counts, and, for a
witness, the chain of parent ids that it follows from partition to partition.

What it answers: the state space's counts and bound statistics (the contest's
StateSpace), whether a deadlock is reachable, and whether a state formula is (EF φ),
each with a shortest firing sequence.  ``cluster="inprocess"`` runs the same protocol
with every partition in this process (no Ray): the reference the tests compare with.

Examples
--------
>>> from petrikit.dsl import load_net
>>> net = load_net("examples/kanban.pn", defines={"N": 2})
>>> space = explore_distributed(net, cluster="inprocess", workers=3)
>>> space.complete, space.states, space.edges
(True, 4600, 28120)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from petrikit.analysis.budget import Budget
from petrikit.core.petri.formula import Formula
from petrikit.core.petri.net import Net
from petrikit.errors import AnalysisError

__all__ = ["ClusterError", "DistributedSpace", "explore_distributed"]


class ClusterError(AnalysisError):
    """The cluster cannot be used: Ray is missing, an address does not answer, or the
    net is not one the workers explore."""


@dataclass
class DistributedSpace:
    """What a distributed exploration found.

    ``complete`` is False when it stopped early: ``reason`` is ``timeout``, ``memory``
    (a worker passed its share of the memory), ``interrupted``, ``goal`` (the formula
    holds in a reached marking: the answer is known), or ``worker`` (a worker died;
    ``notes`` says which).  Counts are then those of the levels finished.
    """

    complete: bool
    reason: str
    states: int
    edges: int
    levels: int
    max_tokens_in_place: int
    max_tokens_per_marking: int
    place_max: list[int]
    place_min: list[int]
    dead: int                             # dead states among the expanded ones
    deadlock_trace: list[str] | None      # a shortest sequence to a dead marking
    goal_reached: bool | None             # None: no goal was asked
    goal_trace: list[str] | None
    workers: list[dict[str, Any]]         # per worker: states, peak_bytes, table_bytes
    seconds: float
    batches: int                          # batches exchanged between workers
    engine: str
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self)


def explore_distributed(net: Net, *, cluster: str = "ray", workers: int | None = None,
                        goal: Formula | None = None, parents: bool = True,
                        budget: Budget | None = None,
                        progress: Callable[[int, int], object] | None = None
                        ) -> DistributedSpace:
    """Explore ``net`` breadth first on ``workers`` partitions of a cluster.

    Parameters
    ----------
    cluster:
        ``"ray"``: a Ray on this machine, started for the run (or the one this process
        already joined), one worker per core by default; ``"ray://HOST:PORT"``: a Ray
        cluster's client address (docs/cluster.md); ``"inprocess"``: every partition in
        this process, for tests and for reference.
    workers:
        Partitions, one actor each (default: the cluster's CPUs).
    goal:
        A state formula: the run stops at the first level that reaches a marking where
        it holds (``reason="goal"``) and gives a shortest trace to it.
    parents:
        Keep each state's parent (for the traces); without, 12 bytes a state less.
    budget:
        Its deadline and memory ceiling (shared out between the workers of a local Ray)
        stop the run; what the finished levels found is reported.
    progress:
        Called after each level as ``progress(states, edges)``.

    Raises
    ------
    ClusterError
        Without Ray (``pip install 'petrikit[cluster]'``), for an address that does not
        answer, or for a net with colors (unfold it first) or without the C kernel.
    """
    from petrikit.analysis.distributed.driver import run
    from petrikit.core.petri.formula import is_state

    if not isinstance(net, Net):
        raise ClusterError(f"explore_distributed needs a Net, got {type(net).__name__}")
    if not isinstance(cluster, str):
        raise ClusterError(f"cluster must be 'ray', 'ray://HOST:PORT' or 'inprocess', got "
                           f"{type(cluster).__name__}")
    if goal is not None and (not isinstance(goal, Formula) or not is_state(goal)):
        raise ClusterError(f"a goal is a state formula (petrikit.core.petri.formula), got "
                           f"{goal!r:.80}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or not 1 <= workers <= 4096):
        raise ClusterError(f"workers must be a whole number from 1 to 4096, got {workers!r}")
    if not net.is_plain:
        raise ClusterError("the cluster explores place/transition nets: unfold a colored "
                           "net first (petrikit.analysis.unfolding.unfold)")
    started = time.perf_counter()
    space = run(net, cluster=cluster, workers=workers, goal=goal, parents=parents,
                budget=budget, progress=progress)
    space.seconds = time.perf_counter() - started
    return space
