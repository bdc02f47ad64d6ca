"""The driver of a distributed exploration: levels, the termination count, budgets,
widening, witnesses.  It talks to the workers through a back end (in this process,
or Ray's actors) and never sees a state."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Protocol

from petrikit.analysis.budget import Budget
from petrikit.analysis.distributed import ClusterError, DistributedSpace
from petrikit.analysis.distributed.partition import (
    LOCAL_BITS,
    LOCAL_MASK,
    LevelReport,
    Limits,
    Partition,
)
from petrikit.core.petri.formula import Formula
from petrikit.core.petri.net import Net
from petrikit.errors import TokenOverflowError


class WorkerDied(Exception):
    """A worker of the back end is gone (its message names it)."""


class Backend(Protocol):
    engine: str
    n: int

    def start(self, net: Net, widths: list[int], goal: Formula | None, parents: bool,
              limits: Limits) -> tuple[int, bool]: ...
    def expand(self, level: int, timeout: float | None) -> list[LevelReport]: ...
    def end_level(self) -> list[dict[str, Any]]: ...
    def parent_of(self, part: int, local: int) -> tuple[int, int]: ...
    def summaries(self) -> list[dict[str, Any]]: ...
    def stop_workers(self) -> None: ...
    def close(self) -> None: ...


class InProcess:
    """Every partition in this process, expanded one after another: the protocol
    without the transport."""

    engine = "in-process partitions"

    def __init__(self, n: int) -> None:
        self.n = n
        self.parts: list[Partition] = []

    def start(self, net: Net, widths: list[int], goal: Formula | None, parents: bool,
              limits: Limits) -> tuple[int, bool]:
        self.parts = [Partition(i, self.n, net, widths, goal=goal, parents=parents,
                                limits=limits) for i in range(self.n)]
        owner = self.parts[0].owner_of_initial()
        return owner, self.parts[owner].seed()

    def expand(self, level: int, timeout: float | None) -> list[LevelReport]:
        reports = []
        for p in self.parts:
            report = LevelReport()
            for batches in p.expand(report):
                for o, batch in batches.items():
                    self.parts[o].receive(*batch)
                    report.sent[o] += 1
            reports.append(report)
        return reports

    def end_level(self) -> list[dict[str, Any]]:
        return [_ended(p) for p in self.parts]

    def parent_of(self, part: int, local: int) -> tuple[int, int]:
        return self.parts[part].parent_of(local)

    def summaries(self) -> list[dict[str, Any]]:
        return [p.summary() for p in self.parts]

    def stop_workers(self) -> None:
        self.parts = []

    def close(self) -> None:
        self.parts = []


def _ended(p: Partition) -> dict[str, Any]:
    """A partition's end of level (shared by the back ends)."""
    received = p.received
    new = p.end_level()
    return {"new": new, "received": received, "states": p.count, "goal_at": p.goal_at,
            "first_dead": p.first_dead, "peak_bytes": p.peak_bytes}


def backend_for(cluster: str, workers: int | None) -> Backend:
    from petrikit.analysis.portfolio import available_cores

    if cluster == "inprocess":
        return InProcess(workers or available_cores())
    if cluster == "ray" or cluster.startswith("ray://"):
        from petrikit.analysis.distributed.ray_cluster import RayBackend

        return RayBackend(None if cluster == "ray" else cluster, workers)
    raise ClusterError(f"unknown cluster {cluster!r}: give 'ray', 'ray://HOST:PORT' or "
                       "'inprocess'")


def run(net: Net, *, cluster: str, workers: int | None, goal: Formula | None,
        parents: bool, budget: Budget | None,
        progress: Callable[[int, int], object] | None = None) -> DistributedSpace:
    from petrikit.analysis.reachability import _pilot_widths, _statespace

    if _statespace is None or not hasattr(_statespace, "Expander"):
        raise ClusterError("the cluster needs petrikit's C kernel (built at install)")
    backend = backend_for(cluster, workers)
    try:
        widths = _pilot_widths(net, lambda states, edges: False)
        while True:
            limits = _limits(budget, backend)
            try:
                owner, in_m0 = backend.start(net, widths, goal, parents, limits)
            except WorkerDied as err:     # before the first level: nothing explored
                return _space(net, backend, "worker", 0, 0, 0, 0, [], [], None, goal, None,
                              None, [str(err)])
            try:
                return _levels(net, backend, goal, parents, budget,
                               (owner, 0) if in_m0 else None, progress)
            except _Overflow as over:
                backend.stop_workers()
                if widths[over.place] >= 63:
                    raise TokenOverflowError(
                        f"place {net.place_names[over.place]!r} would hold more than "
                        "2**63 - 1 tokens in a reachable marking") from None
                widths[over.place] = min(63, 2 * widths[over.place])
    finally:
        backend.close()


def _limits(budget: Budget | None, backend: Backend) -> Limits:
    if budget is None:
        return Limits()
    remaining = budget.remaining()
    share = float(getattr(backend, "memory_share", 1.0))
    return Limits(deadline=None if remaining is None else time.time() + remaining,
                  max_bytes=None if budget.max_memory is None else
                  int(int(budget.max_memory) * share / max(1, backend.n)))


def _levels(net: Net, backend: Backend, goal: Formula | None, parents: bool,
            budget: Budget | None, goal_at: tuple[int, int] | None,
            progress: Callable[[int, int], object] | None = None) -> DistributedSpace:
    """The levels, until none brings a new state; ``goal_at`` is M0 where the goal
    holds there (then no level is explored)."""
    level, batches = 0, 0
    reason = "goal" if goal_at is not None else "complete"
    notes: list[str] = []
    dead_at: tuple[int, int] | None = None
    edges = dead = 0
    ended: list[dict[str, Any]] = []
    try:
        while goal_at is None:
            why = budget.exhausted() if budget is not None else None
            if why is not None:
                reason = "timeout" if why == "timeout" else \
                    "memory" if why == "memory" else "interrupted"
                break
            reports = backend.expand(level, budget.remaining() if budget else None)
            stops = [r.stop for r in reports if r.stop]
            if "overflow" in stops:
                raise _Overflow(next(r.overflow_place for r in reports
                                     if r.stop == "overflow"))
            ended = backend.end_level()
            sent = sum(sum(r.sent) for r in reports)
            taken = sum(e["received"] for e in ended)
            if sent != taken:      # pragma: no cover - the protocol's own check
                raise ClusterError(f"level {level}: {sent} batches sent but {taken} taken")
            batches += sent
            edges += sum(r.edges for r in reports)
            dead += sum(r.dead for r in reports)
            if dead_at is None:
                dead_at = next(((i, e["first_dead"]) for i, e in enumerate(ended)
                                if e["first_dead"] is not None), None)
            if goal is not None and goal_at is None:
                goal_at = next(((i, e["goal_at"]) for i, e in enumerate(ended)
                                if e["goal_at"] is not None), None)
            level += 1
            if progress is not None:
                progress(sum(e["states"] for e in ended), edges)
            if stops:
                reason = stops[0]
                break
            if goal_at is not None:
                reason = "goal"
                break
            if sum(e["new"] for e in ended) == 0:
                break
    except WorkerDied as err:
        reason = "worker"
        notes.append(str(err))
    except KeyboardInterrupt:
        reason = "interrupted"
    summaries: list[dict[str, Any]] = []
    deadlock_trace = goal_trace = None
    if reason != "worker":
        try:
            summaries = backend.summaries()
            if parents and dead_at is not None:
                deadlock_trace = _trace(net, backend, dead_at)
            if parents and goal_at is not None:
                goal_trace = _trace(net, backend, goal_at)
        except WorkerDied as err:
            reason = "worker"
            notes.append(str(err))
    return _space(net, backend, reason, level, edges, dead, batches, summaries, ended,
                  deadlock_trace, goal, goal_at, goal_trace, notes)


class _Overflow(Exception):
    """A count passed its place's field: run() doubles the field and starts again."""

    def __init__(self, place: int) -> None:
        self.place = place


def _trace(net: Net, backend: Backend, at: tuple[int, int]) -> list[str]:
    """The transitions from M0 to local state ``at[1]`` of partition ``at[0]``, by the
    parents, partition to partition."""
    names = [t.name for t in net.transitions]
    out: list[int] = []
    part, local = at
    while True:
        parent, via = backend.parent_of(part, local)
        if parent < 0:
            break
        out.append(via)
        part, local = parent >> LOCAL_BITS, parent & LOCAL_MASK
    return [names[t] for t in reversed(out)]


def _space(net: Net, backend: Backend, reason: str, level: int, edges: int, dead: int,
           batches: int, summaries: list[dict[str, Any]], ended: list[dict[str, Any]],
           deadlock_trace: list[str] | None, goal: Formula | None,
           goal_at: tuple[int, int] | None, goal_trace: list[str] | None,
           notes: list[str]) -> DistributedSpace:
    n_p = len(net.places)
    rows = summaries or [{"states": e["states"], "peak_bytes": e["peak_bytes"]} for e in ended]
    place_max = [max((s["place_max"][p] for s in summaries if s["states"]), default=0)
                 for p in range(n_p)]
    place_min = [min((s["place_min"][p] for s in summaries if s["states"]), default=0)
                 for p in range(n_p)]
    complete = reason == "complete"
    return DistributedSpace(
        complete=complete, reason=reason, states=sum(r["states"] for r in rows),
        edges=edges, levels=level, max_tokens_in_place=max(place_max, default=0),
        max_tokens_per_marking=max((s["max_total"] for s in summaries), default=0),
        place_max=place_max, place_min=place_min, dead=dead,
        deadlock_trace=deadlock_trace,
        goal_reached=None if goal is None else True if goal_at is not None else
        False if complete else None,
        goal_trace=goal_trace,
        workers=[{"states": r["states"], "peak_bytes": r.get("peak_bytes", 0),
                  "table_bytes": r.get("table_bytes", 0),
                  "cpu_seconds": r.get("cpu_seconds", 0.0)} for r in rows],
        seconds=0.0, batches=batches, engine=f"{backend.engine} ({backend.n} workers)",
        notes=notes)
