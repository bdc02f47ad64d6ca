"""The Ray back end: one actor per partition, batches sent actor to actor.

Each actor is a threaded actor wrapping a :class:`Partition`.  Its ``expand`` sends
every batch for another partition straight to that partition's actor
(``peer.receive.remote(keys, parents, via)``: numpy arrays, which Ray moves through
its shared-memory object store), keeps at most ``WINDOW`` of them unanswered (so a
fast sender cannot fill the store), and returns once all are answered.  Meanwhile
the actor's other threads take the batches its peers send it, one at a time (a
lock), beside its own expansion: the C calls of both release the GIL.  The driver only starts
levels, ends them, and reads counts.
"""

from __future__ import annotations

import contextlib
import socket
import threading
import uuid
from typing import Any

from petrikit.analysis.distributed import ClusterError
from petrikit.analysis.distributed.partition import LevelReport, Limits, Partition
from petrikit.core.petri.formula import Formula
from petrikit.core.petri.net import Net

WINDOW = 8                  # batches a worker may have in flight, to all its peers
CONNECT_SECONDS = 10.0      # to reach a cluster's address before giving up


def _ray() -> Any:
    from petrikit.extras import require

    return require("ray", extra="cluster", purpose="exploring on a cluster (--cluster ray)")


class _Worker:
    """The actor's body (made a Ray actor class by RayBackend, once Ray is imported)."""

    def __init__(self, index: int, n: int, net: Net, widths: list[int],
                 goal: Formula | None, parents: bool, limits: Limits) -> None:
        self.part = Partition(index, n, net, widths, goal=goal, parents=parents,
                              limits=limits)
        self.peers: list[Any] = []
        self.lock = threading.Lock()

    def set_peers(self, peers: list[Any]) -> int:
        self.peers = peers
        return self.part.owner_of_initial()

    def seed(self) -> bool:
        return self.part.seed()

    def expand(self, level: int) -> LevelReport:
        del level
        ray = _ray()
        report = LevelReport()
        pending: list[Any] = []
        me = self.part.index
        for batches in self.part.expand(report):
            for o, batch in batches.items():
                report.sent[o] += 1
                if o == me:
                    self.receive(*batch)
                else:
                    pending.append(self.peers[o].receive.remote(*batch))
            if len(pending) > WINDOW:
                ray.get(pending[:-WINDOW])
                pending = pending[-WINDOW:]
        ray.get(pending)
        return report

    def receive(self, keys: Any, parents: Any, via: Any) -> int:
        with self.lock:     # (one batch at a time; expand runs beside it)
            return self.part.receive(keys, parents, via)

    def end_level(self) -> dict[str, Any]:
        from petrikit.analysis.distributed.driver import _ended

        return _ended(self.part)

    def parent_of(self, local: int) -> tuple[int, int]:
        return self.part.parent_of(local)

    def summary(self) -> dict[str, Any]:
        return self.part.summary()


class RayBackend:
    """Partitions on Ray actors: a local Ray started for the run (and stopped after
    it), the Ray this process already joined, or a cluster's client address."""

    engine = "Ray actors"

    def __init__(self, address: str | None, workers: int | None) -> None:
        ray = _ray()
        self.ray = ray
        self.started_here = False
        self.memory_share = 1.0
        if address is not None:
            _reachable(address)
            try:
                ray.init(address=address, logging_level="ERROR", log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as err:  # a refused handshake
                raise ClusterError(f"cannot join the Ray cluster at {address}: {err}") \
                    from None
            self.started_here = True          # (this client's connection, not the cluster)
            self.memory_share = 0.0           # machines of their own: no shared ceiling
        elif not ray.is_initialized():
            from petrikit.analysis.portfolio import available_cores

            ray.init(num_cpus=max(workers or 0, available_cores()), include_dashboard=False,
                     logging_level="ERROR", log_to_driver=False,
                     object_store_memory=_store_bytes())
            self.started_here = True
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.n = workers or max(1, cpus)
        self.actors: list[Any] = []
        # threaded: a peer's batches are taken on other threads while expand runs (the
        # C kernel's calls release the GIL, so both use a core)
        self._class = ray.remote(num_cpus=0, max_restarts=0, max_concurrency=4)(_Worker)

    def start(self, net: Net, widths: list[int], goal: Formula | None, parents: bool,
              limits: Limits) -> tuple[int, bool]:
        if self.memory_share == 0.0:
            limits = Limits(deadline=limits.deadline)
        # named, so that an operator (or a test) can find a run's workers
        run = uuid.uuid4().hex[:12]
        self.actors = [self._class.options(name=f"petrikit-partition-{run}-{i}",
                                           namespace="petrikit")
                       .remote(i, self.n, net, widths, goal, parents, limits)
                       for i in range(self.n)]
        owner = self._get([a.set_peers.remote(self.actors) for a in self.actors])[0]
        return owner, bool(self._get(self.actors[owner].seed.remote()))

    def _get(self, refs: Any, timeout: float | None = None) -> Any:
        from petrikit.analysis.distributed.driver import WorkerDied

        errors = self.ray.exceptions
        try:
            return self.ray.get(refs, timeout=timeout)
        except errors.GetTimeoutError:
            raise WorkerDied("a worker did not answer within the budget") from None
        except errors.RayError as err:
            # a dead actor, or a live one whose batch to a dead one failed
            text = str(err)
            dead = [i for i, a in enumerate(self.actors) if a._actor_id.hex() in text]
            who = f"worker {dead[0]}" if dead else "a worker"
            raise WorkerDied(f"{who} died ({type(err).__name__}); the run ends with "
                             "the levels finished before") from None

    def expand(self, level: int, timeout: float | None) -> list[LevelReport]:
        grace = None if timeout is None else timeout + 30.0
        return list(self._get([a.expand.remote(level) for a in self.actors], grace))

    def end_level(self) -> list[dict[str, Any]]:
        return list(self._get([a.end_level.remote() for a in self.actors]))

    def parent_of(self, part: int, local: int) -> tuple[int, int]:
        parent, via = self._get(self.actors[part].parent_of.remote(local))
        return int(parent), int(via)

    def summaries(self) -> list[dict[str, Any]]:
        return list(self._get([a.summary.remote() for a in self.actors]))

    def stop_workers(self) -> None:
        if not self.ray.is_initialized():       # (shut down under us)
            self.actors = []
            return
        for actor in self.actors:
            with contextlib.suppress(ValueError, self.ray.exceptions.RayError):
                self.ray.kill(actor)         # (one already gone)
        self.actors = []

    def close(self) -> None:
        self.stop_workers()
        if self.started_here:
            self.ray.shutdown()


def _store_bytes() -> int:
    """Ray's shared-memory store for a local run: a tenth of the memory (at least
    256 MB, at most 4 GB); the batches in flight are few (WINDOW a worker)."""
    from petrikit.core.limits import machine_bytes

    total = machine_bytes() or (8 << 30)
    return int(min(4 << 30, max(256 << 20, total // 10)))


def _reachable(address: str) -> None:
    """Fail fast (CONNECT_SECONDS) on an address that does not answer: Ray's own
    client retries for minutes."""
    rest = address.removeprefix("ray://")
    host, _, port = rest.rpartition(":")
    if not host or not port.isdigit():
        raise ClusterError(f"a Ray address is ray://HOST:PORT, got {address!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=CONNECT_SECONDS):
            pass
    except OSError as err:
        raise ClusterError(f"the Ray cluster at {address} does not answer: "
                           f"{err.strerror or err}") from None
