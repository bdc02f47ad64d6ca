"""Commands from a running net to an executor (what ``petrikit run --executor`` does).

A transition annotated ``command = "PRIMITIVE"`` sends an execution symbol to
the executor each time it fires: component from the ``component`` annotation
(default: the transition's name), goal from ``goal`` (a number or a tuple),
duration from ``duration`` (seconds, default 0).  When it is also annotated
``done = "EVENT"``, the executor's report is signalled to the runner as that
event, with the payload fields ``id`` and ``status``; transitions synchronized
on it may bind them (``on EVENT(id, status)``).

Completions reported while ``start`` runs are signalled at the instant of the
firing; completions from other threads are taken in at the next firing or
by :meth:`CommandBridge.drain`.  The task Petri net controller does the full
job (timeouts, failures, per-component accounting).
"""

from __future__ import annotations

import queue
from dataclasses import dataclass, field
from typing import Any

from petrikit.core.petri.runner import Firing, Runner
from petrikit.plugins.interfaces import ExecutorProtocol
from petrikit.symbols import Completion, ExecSymbol

__all__ = ["CommandBridge"]


@dataclass
class CommandBridge:
    runner: Runner
    executor: ExecutorProtocol
    sent: list[ExecSymbol] = field(default_factory=list)
    completions: list[Completion] = field(default_factory=list)
    _events: dict[int, str] = field(default_factory=dict)
    _inbox: queue.SimpleQueue[Completion] = field(default_factory=queue.SimpleQueue)

    def __post_init__(self) -> None:
        self.executor.bind(self._inbox.put)
        self.runner.observe(self._on_fire)

    def _on_fire(self, firing: Firing) -> None:
        t = self.runner.net.transition(firing.transition)
        command = t.annotation("command")
        if command is None:
            self.drain()
            return
        goal: Any = t.annotation("goal", ())
        symbol = ExecSymbol(id=len(self.sent) + 1, component=str(t.annotation("component",
                                                                             t.name)),
                            primitive=str(command), goal=goal,
                            duration=float(t.annotation("duration", 0.0)))
        done = t.annotation("done")
        if done is not None:
            self._events[symbol.id] = str(done)
        self.sent.append(symbol)
        try:
            self.executor.start(symbol)
        except Exception as err:  # noqa: BLE001 - the executor's fault fails its command
            self._inbox.put(Completion(symbol.id, "failed", self.runner.time,
                                       f"the executor raised {type(err).__name__}: {err}"))
        self.drain()

    def drain(self) -> int:
        """Take in reported completions; signal their events now.  Returns how many."""
        n = 0
        while True:
            try:
                c = self._inbox.get_nowait()
            except queue.Empty:
                return n
            n += 1
            self.completions.append(c)
            event = self._events.pop(c.id, None)
            if event is not None:
                self.runner.signal(event, id=c.id, status=c.status)
