"""One worker's share of a distributed exploration: the states whose hash it owns.

A :class:`Partition` is plain Python over the C kernel's batch types (``Expander``,
``KeySet``); the cluster back end (``ray_cluster``) wraps one in each actor and moves
its batches.  Level by level, every partition expands the states it found in the
level before (its *frontier*), a chunk at a time, and hands each successor to the
partition that owns it; an owner stores the successors it has not seen, with the
parent's global id (``partition << 40 | local index``) and the transition, and takes
the bound statistics and the goal off them as packed numpy arrays.  No state is ever
a Python object.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.core.limits import resident_bytes
from petrikit.core.petri.formula import Formula, evaluate
from petrikit.core.petri.net import Net

LOCAL_BITS = 40                     # a global id: partition << 40 | local index
LOCAL_MASK = (1 << LOCAL_BITS) - 1
CHUNK = 1 << 16                     # frontier states expanded between two looks at the budget

Batch = tuple[npt.NDArray[np.uint64], npt.NDArray[np.int64], npt.NDArray[np.int32]]


@dataclass
class Limits:
    """What stops a partition within a level: a deadline (time.time(), shared by
    machines whose clocks agree to a second) and a ceiling on its resident memory."""

    deadline: float | None = None
    max_bytes: int | None = None


@dataclass
class LevelReport:
    """What a partition did in one level."""

    expanded: int = 0
    edges: int = 0
    dead: int = 0
    sent: list[int] = field(default_factory=list)     # batches, per partition
    stop: str | None = None                           # "timeout", "memory", "overflow"
    overflow_place: int = -1


class Partition:
    """The states of one partition, its frontier, parents and statistics."""

    def __init__(self, index: int, n_parts: int, net: Net, widths: list[int], *,
                 goal: Formula | None = None, parents: bool = True,
                 limits: Limits | None = None) -> None:
        from petrikit.analysis.reachability import _Layout, _statespace, _tables

        self.index, self.n_parts, self.net = index, n_parts, net
        self.layout = _Layout.pack(widths)
        tables = dict(_tables(net, self.layout))
        self.initial_key = self.layout.encode(net.initial_marking.counts.tolist())
        initial = self.initial_key.view(np.int64)
        self.expander = _statespace.Expander(
            n_words=self.layout.n_words, field_word=self.layout.word,
            field_shift=self.layout.shift, field_max=self.layout.maximum, initial=initial,
            **tables)
        self.seen = _statespace.KeySet(self.layout.n_words)
        self.words = self.layout.n_words
        self.goal, self.keep_parents = goal, parents
        self.limits = limits or Limits()
        self.frontier = np.zeros((0, self.words), dtype=np.uint64)
        self.frontier_base = 0            # local index of frontier[0]
        self.count = 0                    # states stored
        self._next: list[npt.NDArray[np.uint64]] = []
        # per batch of new states: its first local index, parents and transitions
        # (kept as they came: joining them at every level would copy them all again)
        self._starts: list[int] = []
        self._parent: list[npt.NDArray[np.int64]] = []
        self._via: list[npt.NDArray[np.int32]] = []
        n_p = len(net.places)
        self.place_max = np.zeros(n_p, dtype=np.int64)
        self.place_min = np.full(n_p, np.iinfo(np.int64).max, dtype=np.int64)
        self.max_total = 0
        self.edges = 0
        self.dead = 0
        self.first_dead: int | None = None      # a local index
        self.goal_at: int | None = None         # a local index
        self.received = 0                       # batches taken this level
        self.peak_bytes = 0
        self.cpu_started = time.process_time()

    # ------------------------------------------------------------------ storing

    def receive(self, keys: npt.NDArray[np.uint64], parents: npt.NDArray[np.int64],
                via: npt.NDArray[np.int32]) -> int:
        """Store the keys not seen before; returns how many were new."""
        self.received += 1
        if not len(keys):
            return 0
        fresh = np.frombuffer(self.seen.add(np.ascontiguousarray(keys)), dtype=bool)
        new = keys[fresh]
        if not len(new):
            return 0
        start = self.count
        self.count += len(new)
        self._next.append(new)
        if self.keep_parents:
            self._starts.append(start)
            self._parent.append(parents[fresh])
            self._via.append(via[fresh])
        self._note(new, start)
        return len(new)

    def _note(self, new: npt.NDArray[np.uint64], start: int) -> None:
        """Bound statistics and the goal, on a batch of new states."""
        counts = self.layout.columns(new)
        np.maximum(self.place_max, counts.max(axis=0), out=self.place_max)
        np.minimum(self.place_min, counts.min(axis=0), out=self.place_min)
        self.max_total = max(self.max_total, int(counts.sum(axis=1).max()))
        if self.goal is not None and self.goal_at is None:
            hold = evaluate(self.goal, self.net, lambda p: counts[:, p], len(new))
            where = np.flatnonzero(hold)
            if len(where):
                self.goal_at = start + int(where[0])

    def end_level(self) -> int:
        """The states stored in this level become the next frontier; returns how many."""
        self.frontier_base = self.count - sum(len(k) for k in self._next)
        self.frontier = np.concatenate(self._next) if self._next else \
            np.zeros((0, self.words), dtype=np.uint64)
        self._next = []
        self.received = 0
        self._peak()
        return len(self.frontier)

    def _peak(self) -> int:
        now = resident_bytes() or 0
        self.peak_bytes = max(self.peak_bytes, now)
        return now

    # ------------------------------------------------------------------ expanding

    def expand(self, report: LevelReport) -> Any:
        """The frontier's successors, a chunk at a time: yields, per chunk, a dict from
        partition to its batch.  Stops early (report.stop) at the deadline, past the
        memory ceiling, or when a count overflows its field."""
        report.sent = [0] * self.n_parts
        base = self.frontier_base
        for lo in range(0, len(self.frontier), CHUNK):
            why = self._spent()
            if why is not None:
                report.stop = why
                return
            keys = self.frontier[lo:lo + CHUNK]
            out = self.expander.expand(keys, self.n_parts)
            if out["overflow"] >= 0:
                report.stop, report.overflow_place = "overflow", int(out["overflow"])
                return
            degree = np.frombuffer(out["degree"], dtype=np.uint32)
            dead = np.flatnonzero(degree == 0)
            if len(dead) and self.first_dead is None:
                self.first_dead = base + lo + int(dead[0])
            report.dead += len(dead)
            report.edges += int(out["edges"])
            report.expanded += len(keys)
            succ = np.frombuffer(out["succ"], dtype=np.uint64).reshape(-1, self.words)
            ids = (np.frombuffer(out["src"], dtype=np.uint32).astype(np.int64) +
                   (base + lo)) | (self.index << LOCAL_BITS)
            via = np.frombuffer(out["via"], dtype=np.uint32).view(np.int32)
            cuts = np.frombuffer(out["cuts"], dtype=np.uint64).astype(np.int64).tolist()
            batches: dict[int, Batch] = {o: (succ[cuts[o]:cuts[o + 1]], ids[cuts[o]:cuts[o + 1]],
                                             via[cuts[o]:cuts[o + 1]])
                                         for o in range(self.n_parts) if cuts[o + 1] > cuts[o]}
            yield batches
        self.edges += report.edges
        self.dead += report.dead

    def owner_of_initial(self) -> int:
        """The partition that owns M0."""
        from petrikit.analysis.reachability import _statespace

        key = self.initial_key.reshape(1, -1)
        return int(np.frombuffer(_statespace.owners(key, self.n_parts), dtype=np.uint32)[0])

    def seed(self) -> bool:
        """Store M0 (in the partition that owns it) as local state 0, the first
        frontier; returns whether the goal holds in it."""
        key = self.initial_key.reshape(1, -1)
        self.receive(key, np.array([-1], dtype=np.int64), np.array([-1], dtype=np.int32))
        self.end_level()
        return self.goal_at is not None

    def _spent(self) -> str | None:
        lim = self.limits
        if lim.deadline is not None and time.time() >= lim.deadline:
            return "timeout"
        if lim.max_bytes is not None and self._peak() > lim.max_bytes:
            return "memory"
        return None

    def parent_of(self, local: int) -> tuple[int, int]:
        """A stored state's parent (a global id, -1 for M0) and transition."""
        import bisect

        if not 0 <= local < self.count or not self._starts:
            raise IndexError(f"partition {self.index} has no state {local}")
        i = bisect.bisect_right(self._starts, local) - 1
        at = local - self._starts[i]
        return int(self._parent[i][at]), int(self._via[i][at])

    def summary(self) -> dict[str, Any]:
        return {"index": self.index, "states": self.count, "edges": self.edges,
                "dead": self.dead, "first_dead": self.first_dead, "goal_at": self.goal_at,
                "place_max": self.place_max.tolist(), "place_min": self.place_min.tolist(),
                "max_total": self.max_total, "peak_bytes": max(self.peak_bytes, self._peak()),
                "table_bytes": self.seen.nbytes,
                "cpu_seconds": round(time.process_time() - self.cpu_started, 3)}
