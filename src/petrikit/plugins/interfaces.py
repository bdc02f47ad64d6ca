"""The contracts plugin authors implement.

**Segmenter** — ``segment(times, samples, component) -> list[Symbol]``:
``times`` is a 1-D array of seconds (increasing), ``samples`` an array with
one row per time stamp and one column per dimension.  Return the symbols in
temporal order; raise :class:`~petrikit.errors.PluginError` (or ``ValueError``)
for input it cannot handle, with a message that names the problem.

**Executor** — receives execution symbols and reports how each ended:

- ``bind(report)`` is called once, before anything else, with the function
  the executor must call as ``report(Completion(...))`` for every symbol it
  was given, exactly once: ``"done"`` when it finished, ``"failed"`` (with a
  ``detail``) when it could not carry it out.  ``report`` is thread-safe and
  may be called from any thread, during or after ``start``.
- ``start(symbol)`` begins a symbol and returns at once (do the work in a
  thread, a timer, an event loop, or complete synchronously).  It must not
  wait for its own completion: :class:`Executor` holds its lock during
  ``_start``, and reporting from another thread needs that lock.
- ``cancel(symbol_id)`` asks it to stop a symbol; report it then (as
  ``"failed"``, detail ``"cancelled"``) unless it had already completed.
- ``close()`` releases ports, buses and threads; it is called once, last.
- ``capability(component, primitive)`` (optional) says the shortest duration, in
  seconds, in which the component can make a move of that primitive, or None when
  the executor does not know.  The controller's delay compensation never shortens a
  symbol below it, and reports symbols the net commands faster.  A value that is not
  a duration (negative, NaN, over an hour) or an exception is reported and ignored.

A symbol that never completes is the controller's business: it waits at most
a timeout derived from the symbol's duration, then counts the symbol as
``"timeout"``, cancels it, stops dispatching to that component, and reports
what was and was not executed.  A completion reported twice, or for an
unknown id, is ignored and recorded by the controller.

:class:`Executor` is a convenient base: it validates and serializes calls
(``start`` checks the symbol and holds a lock, subclasses override ``_start``)
and offers ``_done(symbol)`` / ``_failed(symbol, detail)``.

**ConflictPolicy** — see :class:`petrikit.core.petri.conflict.ConflictPolicy`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy.typing as npt

from petrikit.errors import PluginError
from petrikit.symbols import Completion, ExecSymbol, Status, Symbol

__all__ = ["Completion", "Executor", "ExecutorProtocol", "Report", "Segmenter"]

Report = Callable[[Completion], None]


@runtime_checkable
class Segmenter(Protocol):
    def segment(self, times: npt.ArrayLike, samples: npt.ArrayLike,
                component: str) -> Sequence[Symbol]:
        ...


@runtime_checkable
class ExecutorProtocol(Protocol):
    def bind(self, report: Report) -> None: ...

    def start(self, symbol: ExecSymbol) -> None: ...

    def cancel(self, symbol_id: int) -> None: ...

    def close(self) -> None: ...


class Executor:
    """Base class for executors (see the module docs for the contract).

    ``wall_clock`` says the executor's completions come from the world (a robot on a
    bus, a MIDI port): a controller must then run against the wall clock, and
    ``petrikit play`` does so by itself.
    """

    wall_clock: bool = False

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._report: Report | None = None
        self._active: dict[int, ExecSymbol] = {}
        self._closed = False

    def bind(self, report: Report) -> None:
        self._report = report

    def start(self, symbol: ExecSymbol) -> None:
        if not isinstance(symbol, ExecSymbol):
            raise PluginError(f"{type(self).__name__}.start needs an ExecSymbol, got "
                              f"{type(symbol).__name__}")
        with self._lock:
            if self._closed:
                raise PluginError(f"{type(self).__name__} is closed")
            if self._report is None:
                raise PluginError(f"{type(self).__name__}.start before bind()")
            if symbol.id in self._active:
                raise PluginError(f"symbol {symbol.id} was already started")
            self._active[symbol.id] = symbol
            self._start(symbol)

    def cancel(self, symbol_id: int) -> None:
        with self._lock:
            symbol = self._active.get(symbol_id)
            if symbol is not None:
                self._cancel(symbol)

    def close(self) -> None:
        with self._lock:
            if not self._closed:
                self._closed = True
                self._close()

    def capability(self, component: str, primitive: str) -> float | None:
        """The shortest duration (s) ``component`` can make a ``primitive`` in; None: the
        executor does not know (the controller then uses the fastest it has seen)."""
        return None

    # ---------------------------------------------------------- for subclasses

    def _start(self, symbol: ExecSymbol) -> None:
        raise NotImplementedError

    def _cancel(self, symbol: ExecSymbol) -> None:
        self._failed(symbol, "cancelled")

    def _close(self) -> None:
        return None

    def _done(self, symbol: ExecSymbol, at: float | None = None) -> None:
        self._finish(symbol, "done", "", at)

    def _failed(self, symbol: ExecSymbol, detail: str, at: float | None = None) -> None:
        self._finish(symbol, "failed", detail, at)

    def _finish(self, symbol: ExecSymbol, status: Status, detail: str,
                at: float | None) -> None:
        with self._lock:
            if self._active.pop(symbol.id, None) is None:
                return
            report = self._report
        assert report is not None
        report(Completion(symbol.id, status, at, detail))
