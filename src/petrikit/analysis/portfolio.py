"""The portfolio: sound techniques side by side on every core, the first proof wins.

One question (a query, an examination, a property of ``check``) is a set of *keys*
to decide.  Each :class:`Technique` tries to decide some of them and reports every
answer it proves through ``emit(key, answer)`` as soon as it has it.  :func:`race`
runs the techniques in worker processes (forked: the net is shared, not copied),
takes the first answer for each key, and stops every worker once all keys are
decided or the budget is spent.  Every technique is sound on its own, so which one
wins changes how fast an answer comes, never what it is.

``jobs`` is how many workers run at once (``Budget.jobs``, ``--jobs``; default all
the cores this process may use).  With one job the techniques run one after the
other in this process, each with what is left of the budget, and only for the keys
still open: the sequential behaviour of earlier versions.

A worker that crashes, is killed (say by the kernel for memory) or raises is
reported in :attr:`Race.notes`; the others go on, and the keys it did not decide
stay open for them.  Each worker's memory ceiling is the budget's divided among the
workers running at once.

Examples
--------
>>> from petrikit.analysis.budget import Budget
>>> def slow(budget, emit):
...     while not budget.exhausted():
...         pass
>>> def quick(budget, emit):
...     emit("answer", 42)
>>> result = race([Technique("slow", slow), Technique("quick", quick)], ["answer"],
...               Budget(timeout=30, jobs=2))
>>> result.answers["answer"], result.by["answer"]
(42, 'quick')
"""

from __future__ import annotations

import multiprocessing
import os
import time
import traceback
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any, Self

from petrikit.analysis.budget import Budget

__all__ = ["Background", "Race", "Technique", "available_cores", "jobs_of", "race"]

Emit = Callable[[Hashable, Any], None]


@dataclass(frozen=True)
class Technique:
    """A named way to decide keys: ``run(budget, emit)`` calls ``emit(key, answer)``
    for each answer it proves, and returns when it has nothing more to try."""

    name: str
    run: Callable[[Budget, Emit], None]


@dataclass
class Race:
    """What a race decided: ``answers[key]``, which technique gave it (``by``), and
    notes on workers that failed."""

    answers: dict[Hashable, Any] = field(default_factory=dict)
    by: dict[Hashable, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity, else the machine's)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):       # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def jobs_of(budget: Budget) -> int:
    """How many workers a budget allows: its ``jobs``, else every core."""
    return max(1, budget.jobs if budget.jobs is not None else available_cores())


def race(techniques: Iterable[Technique], keys: Iterable[Hashable], budget: Budget, *,
         on_answer: Emit | None = None) -> Race:
    """Decide ``keys`` with ``techniques`` (in priority order), within ``budget``."""
    todo = list(techniques)
    wanted = set(keys)
    out = Race()

    def take(technique: str, key: Hashable, answer: Any) -> None:
        if key in wanted and key not in out.answers:
            out.answers[key] = answer
            out.by[key] = technique
            if on_answer is not None:
                on_answer(key, answer)

    jobs = jobs_of(budget)
    if jobs == 1 or len(todo) == 1 or not _can_fork():
        _in_turn(todo, wanted, budget, take, out)
        return out
    _run_parallel(todo, wanted, budget, jobs, take, out)
    return out


def _in_turn(todo: list[Technique], wanted: set[Hashable], budget: Budget,
             take: Callable[[str, Hashable, Any], None], out: Race) -> None:
    """The techniques one after another in this process, while keys are open."""
    for tech in todo:
        if wanted <= out.answers.keys() or budget.exhausted():
            break

        def heard(key: Hashable, answer: Any, name: str = tech.name) -> None:
            take(name, key, answer)

        try:
            tech.run(budget, heard)
        except MemoryError:
            out.notes.append(f"{tech.name}: ran out of memory")


def _can_fork() -> bool:
    return "fork" in multiprocessing.get_all_start_methods()


@dataclass
class _Worker:
    technique: Technique
    process: Any
    conn: Connection
    finished: bool = False


def _run_parallel(todo: list[Technique], wanted: set[Hashable], budget: Budget, jobs: int,
                  take: Callable[[str, Hashable, Any], None], out: Race) -> None:
    pool = _Pool(todo, wanted, budget, jobs, take, out)
    try:
        while pool.poll(0.05):
            pass
    finally:
        pool.stop()


class _Pool:
    """Worker processes for a queue of techniques, at most ``jobs`` at a time."""

    def __init__(self, todo: list[Technique], wanted: set[Hashable], budget: Budget,
                 jobs: int, take: Callable[[str, Hashable, Any], None], out: Race,
                 parts: int | None = None) -> None:
        self.ctx = multiprocessing.get_context("fork")
        # each worker's memory ceiling: the budget's, shared by all that run at once
        self.share = None if budget.max_memory is None else \
            max(1 << 26, int(budget.max_memory) // (parts or jobs))
        self.queue, self.wanted, self.budget, self.jobs = list(todo), wanted, budget, jobs
        self.take, self.out = take, out
        self.running: list[_Worker] = []
        self._fill()

    def _fill(self) -> None:
        while self.queue and len(self.running) < self.jobs and not self.budget.exhausted():
            tech = self.queue.pop(0)
            theirs, ours = self.ctx.Pipe(duplex=False)
            proc = self.ctx.Process(target=_work, args=(tech, self.budget, self.share, ours),
                                    name=f"petrikit-{tech.name}", daemon=True)
            proc.start()
            ours.close()
            self.running.append(_Worker(tech, proc, theirs))

    def poll(self, timeout: float) -> bool:
        """Take what the workers sent within ``timeout`` seconds; False once there is
        nothing more to wait for (all decided, all finished, or the budget spent)."""
        self._fill()
        if not self.running or self.wanted <= self.out.answers.keys():
            return False
        left = self.budget.remaining()
        ready = wait([w.conn for w in self.running],
                     timeout=timeout if left is None else min(timeout, left))
        for w in self.running:
            if w.conn in ready:
                _drain(w, self.take, self.out)
        for w in list(self.running):
            if w.finished or not w.process.is_alive():
                _drain(w, self.take, self.out)
                w.process.join(timeout=1.0)
                code = w.process.exitcode
                if not w.finished and code not in (0, None):
                    self.out.notes.append(f"{w.technique.name}: worker stopped with "
                                          f"{_how(code)}; the others went on")
                w.conn.close()
                self.running.remove(w)
        self._fill()
        return bool(self.running) and not self.budget.exhausted() and \
            not self.wanted <= self.out.answers.keys()

    def stop(self) -> None:
        for w in self.running:
            if w.process.is_alive():
                w.process.kill()
            w.process.join(timeout=1.0)
            w.conn.close()
        self.running = []
        self.queue = []


class Background:
    """Techniques started in worker processes while this process goes on with work of
    its own (``check`` explores the state space meanwhile); :meth:`collect` waits for
    their answers when they are needed, :meth:`stop` ends them.  With one job nothing
    runs in the background: :meth:`collect` runs the techniques here, in turn.

    >>> def slow_square(budget, emit):
    ...     emit("square", 7 * 7)
    >>> with Background([Technique("square", slow_square)], ["square"],
    ...                 Budget(timeout=30, jobs=2)) as side:
    ...     mine = sum(range(10))                  # this process's own work
    ...     side.collect().answers["square"], mine
    (49, 45)
    """

    def __init__(self, techniques: Iterable[Technique], keys: Iterable[Hashable],
                 budget: Budget) -> None:
        self.todo = list(techniques)
        self.wanted = set(keys)
        self.budget = budget
        self.out = Race()
        workers = jobs_of(budget) - 1            # this process keeps a core for itself
        self.pool = _Pool(self.todo, self.wanted, budget, workers, self._take, self.out,
                          parts=workers + 1) \
            if workers >= 1 and self.todo and _can_fork() else None

    def _take(self, technique: str, key: Hashable, answer: Any) -> None:
        if key in self.wanted and key not in self.out.answers:
            self.out.answers[key] = answer
            self.out.by[key] = technique

    def collect(self) -> Race:
        """Every answer the techniques give within the budget (waiting for them)."""
        if self.pool is None:
            rest, self.todo = self.todo, []
            _in_turn(rest, self.wanted, self.budget, self._take, self.out)
            return self.out
        while self.pool.poll(0.05):
            pass
        self.pool.stop()
        return self.out

    def drop(self, technique: str) -> None:
        """The key named like ``technique`` is no longer wanted: the technique, which
        only served it, is stopped (or never started)."""
        self.wanted.discard(technique)
        self.todo = [t for t in self.todo if t.name != technique]
        if self.pool is not None:
            self.pool.queue = [t for t in self.pool.queue if t.name != technique]
            for w in list(self.pool.running):
                if w.technique.name == technique:
                    w.process.kill()
                    w.process.join(timeout=1.0)
                    w.conn.close()
                    self.pool.running.remove(w)

    def stop(self) -> None:
        if self.pool is not None:
            self.pool.stop()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *_: object) -> None:
        self.stop()


def _drain(w: _Worker, take: Callable[[str, Hashable, Any], None], out: Race) -> None:
    try:
        while not w.finished and w.conn.poll():
            message = w.conn.recv()
            if message[0] == "answer":
                take(w.technique.name, message[1], message[2])
            elif message[0] == "failed":
                out.notes.append(f"{w.technique.name}: {message[1]}; the others went on")
                w.finished = True
            else:
                w.finished = True
    except (EOFError, OSError):
        pass                         # the worker died mid-message: reported by its exit code


def _how(code: int) -> str:
    if code < 0:
        import signal

        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = str(-code)
        extra = " (killed: out of memory?)" if -code == signal.SIGKILL else ""
        return f"signal {name}{extra}"
    return f"exit code {code}"


def _work(tech: Technique, budget: Budget, memory: int | None, conn: Connection) -> None:
    """A worker process: run one technique, sending each answer as it comes."""
    import signal

    limited: Any = budget
    while memory is not None and limited is not None:   # this process's copy of the chain
        if limited.max_memory is not None:
            limited.max_memory = memory
        limited = getattr(limited, "parent", None)

    # Ctrl-C reaches the whole process group; the coordinator decides what stops
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    started = time.monotonic()
    # stop a little before the coordinator does, so that what was found is sent in time
    budget = budget.slice(0.95) if budget.deadline is not None else budget
    try:
        tech.run(budget, lambda key, answer: conn.send(("answer", key, answer)))
        conn.send(("done", time.monotonic() - started))
    except MemoryError:
        conn.send(("failed", "ran out of memory"))
    except BaseException as err:    # noqa: BLE001 - a worker's failure is reported, not lost
        last = traceback.extract_tb(err.__traceback__)[-1:]
        where = f" at {last[0].filename.rsplit('/', 1)[-1]}:{last[0].lineno}" if last else ""
        conn.send(("failed", f"{type(err).__name__}: {err}{where}"))
    finally:
        conn.close()
        os._exit(0)                  # no atexit handlers, no flushing the parent's buffers
