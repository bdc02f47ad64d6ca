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
from typing import Any

from petrikit.analysis.budget import Budget

__all__ = ["Race", "Technique", "available_cores", "race"]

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
        for tech in todo:
            if wanted <= out.answers.keys() or budget.exhausted():
                break
            def heard(key: Hashable, answer: Any, name: str = tech.name) -> None:
                take(name, key, answer)

            try:
                tech.run(budget, heard)
            except MemoryError:
                out.notes.append(f"{tech.name}: ran out of memory")
        return out
    _run_parallel(todo, wanted, budget, jobs, take, out)
    return out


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
    ctx = multiprocessing.get_context("fork")
    share = None if budget.max_memory is None else max(1 << 26, int(budget.max_memory) // jobs)
    running: list[_Worker] = []
    queue = list(todo)
    try:
        while True:
            while queue and len(running) < jobs and not budget.exhausted():
                tech = queue.pop(0)
                theirs, ours = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_work, args=(tech, budget, share, ours),
                                   name=f"petrikit-{tech.name}", daemon=True)
                proc.start()
                ours.close()
                running.append(_Worker(tech, proc, theirs))
            if not running or wanted <= out.answers.keys():
                return
            left = budget.remaining()
            ready = wait([w.conn for w in running], timeout=0.05 if left is None
                         else min(0.05, left))
            for w in running:
                if w.conn in ready:
                    _drain(w, take, out)
            for w in list(running):
                if w.finished or not w.process.is_alive():
                    _drain(w, take, out)
                    w.process.join(timeout=1.0)
                    code = w.process.exitcode
                    if not w.finished and code not in (0, None):
                        out.notes.append(f"{w.technique.name}: worker stopped with "
                                         f"{_how(code)}; the others went on")
                    w.conn.close()
                    running.remove(w)
            if budget.exhausted():
                return
    finally:
        for w in running:
            if w.process.is_alive():
                w.process.kill()
            w.process.join(timeout=1.0)
            w.conn.close()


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
