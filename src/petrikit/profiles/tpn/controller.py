"""The TPN controller (thesis 4.7): runs a task Petri net against executors.

It holds a :class:`~petrikit.core.petri.runner.Runner` on the task net (the
``loop-first`` policy and latched events by default) started with the *time
seed* as the value of the start token (1: demonstration speed, 0.5: twice as
fast).  Whenever a token reaches the place of a move symbol it makes an
execution symbol (the duration is the token's value) and starts it on the
component's executor; when the executor reports it done, the controller
signals ``end_<place>`` so the synchronized transition can fire.

With ``compensate=True`` the controller measures how late each symbol of a
component completed and shortens (or lengthens) that component's next
symbols by the accumulated delay, by at most half of each: the thesis's
future-work "information propagation", reported beside the plain TPN by
the keyboard demo.  It never shortens a symbol below what its component can do
(:meth:`TPNController.capability`: what its executor declares through an optional
``capability(component, primitive)`` method, else the shortest duration the component
has been seen to achieve for that primitive); a delay it cannot make up is carried on.
Symbols the net itself commands faster than that are listed in the report
(``below_capability``), compensated or not.

A move place that stores a learned shape (``dmp_weights``, :mod:`petrikit.primitives`)
hands it to the executor in the symbol's ``extra["shape"]``; executors that know DMPs
(``sim``, ``keyboard-physics``) run the move as that shape, the others ignore it.

Faults: a failed symbol, or one not reported within
``duration * timeout_factor + timeout_margin`` seconds, stops that
component: nothing more is dispatched to it, and the run ends when nothing
else can happen, with :class:`ExecutionReport` saying what was and was not
executed.  A completion for an unknown id, or a second one for the same id,
is ignored and listed (``ignored``).  Completions may arrive from any thread.

``run()`` is event-driven by default (exact); ``mode="tick", tick=1/300``
advances at a fixed rate like the thesis's controller.  ``realtime=True``
follows the wall clock (executors get it as their clock) and records, for
every execution symbol, how late it was dispatched (:meth:`jitter_stats`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import queue
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from petrikit.core.petri.colors import Multiset
from petrikit.core.petri.net import Net
from petrikit.core.petri.runner import Firing, Runner
from petrikit.errors import PetriError, PluginError, RunnerError
from petrikit.plugins.interfaces import ExecutorProtocol
from petrikit.profiles.tpn.construct import execution_outputs, symbol_duration
from petrikit.symbols import Completion, ExecSymbol, end_event

__all__ = ["Dispatch", "ExecutionReport", "TPNController"]


@dataclass
class Dispatch:
    symbol: ExecSymbol
    place: str
    start: float
    deadline: float
    status: Literal["running", "done", "failed", "timeout"] = "running"
    end: float | None = None
    detail: str = ""

    def to_dict(self) -> dict[str, Any]:
        d = self.symbol.to_dict()
        d.update(place=self.place, start=self.start, end=self.end, status=self.status)
        if self.detail:
            d["detail"] = self.detail
        return d


@dataclass
class ExecutionReport:
    dispatched: list[Dispatch]
    skipped: list[str]                      # places reached on a stopped component
    failed_components: list[str]
    ignored: list[Completion]
    time: float
    finished: bool                          # every branch ran to its end
    # symbols commanded faster than their component has been seen to move (or than
    # its executor declares it can): place, component, primitive, commanded, capability
    below_capability: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    notes: list[str] = dataclasses.field(default_factory=list)   # e.g. a bad capability

    def _repr_svg_(self) -> str:
        """The run as a timeline in a notebook: a row per component, a bar per symbol
        (petrikit.view.svg)."""
        from petrikit.view.svg import run_svg

        return run_svg(self)

    @property
    def ok(self) -> bool:
        return self.finished and not self.failed_components

    def summary(self) -> str:
        done = sum(d.status == "done" for d in self.dispatched)
        text = f"{done} of {len(self.dispatched)} execution symbols completed by t={self.time:g}s"
        if self.failed_components:
            bad = [d for d in self.dispatched if d.status in ("failed", "timeout")]
            text += (f"; stopped components: {', '.join(self.failed_components)} ("
                     + ", ".join(f"symbol {d.symbol.id} {d.status} at {d.place}" for d in bad)
                     + ")")
        if self.skipped:
            text += f"; not executed: {', '.join(self.skipped)}"
        if self.below_capability:
            worst = min(self.below_capability, key=lambda b: b["commanded"] / b["capability"])
            text += (f"; {len(self.below_capability)} commanded faster than their component "
                     f"can move (e.g. {worst['component']} {worst['primitive']} at "
                     f"{worst['place']}: {worst['commanded']:.3g} s, it takes "
                     f"{worst['capability']:.3g} s)")
        return text


MAX_CAPABILITY = 3600.0
"""The longest capability (shortest duration of a move) an executor may declare, s."""

OBSERVED_SCATTER = 0.02
"""A command this much (as a fraction) shorter than a floor only seen in the run is not
reported as below it (:meth:`TPNController._margin`)."""


class TPNController:
    """Execute a task net; ``executors`` is one executor or one per component."""

    def __init__(self, net: Net, executors: ExecutorProtocol | Mapping[str, ExecutorProtocol], *,
                 seed: float = 1.0, mode: Literal["exact", "tick"] = "exact",
                 tick: float | None = None, policy: Any = "loop-first",
                 timeout_factor: float = 3.0, timeout_margin: float = 1.0,
                 grace: float = 0.2, compensate: bool = False, realtime: bool = False) -> None:
        if not (isinstance(seed, int | float) and math.isfinite(seed) and seed > 0):
            raise RunnerError(f"the time seed must be a positive number, got {seed!r}")
        if "start" not in net.place_names:
            raise RunnerError(f"net {net.name!r} has no start place: not a task Petri net")
        from petrikit.plugins import resolve_policy

        marking = net.marking({**_initial(net), "start": [float(seed)]})
        self.net = net
        self.seed = float(seed)
        self.runner: Runner = Runner(net, policy=resolve_policy(policy), marking=marking, mode=mode,
                                          tick=tick, events="latch")
        self.runner.observe(self._on_fire)
        self._events = set(self.runner.events)
        self.realtime = realtime
        self._t0 = time.perf_counter()
        # (intended, actual) dispatch times, in seconds since the start (real time only)
        self.jitter: list[tuple[float, float]] = []
        self._executors = executors
        self._inbox: queue.SimpleQueue[Completion] = queue.SimpleQueue()
        self._peeked: list[Completion] = []     # taken off the queue while waiting
        bound: set[int] = set()
        for ex in self._all_executors():
            if id(ex) in bound:
                continue
            bound.add(id(ex))
            ex.bind(self._receive)
            set_clock = getattr(ex, "set_clock", None)
            if callable(set_clock):
                set_clock(self.clock)
        self._by_id: dict[int, Dispatch] = {}
        self._new: list[ExecSymbol] = []
        self.dispatched: list[Dispatch] = []
        self.skipped: list[str] = []
        self.failed: list[str] = []
        self.ignored: list[Completion] = []
        self._next_id = 1
        self.timeout_factor = timeout_factor
        self.timeout_margin = timeout_margin
        self.grace = grace
        self.compensate = compensate
        self._lag: dict[str, float] = {}     # per component: measured delay not yet made up
        # per (component, primitive): the shortest duration seen achieved, and what the
        # executor declares (None: nothing, or nothing usable)
        self._shortest: dict[tuple[str, str], float] = {}
        self._declared: dict[tuple[str, str], float | None] = {}
        self.below_capability: list[dict[str, Any]] = []
        self.notes: list[str] = []
        # per transition: the move places it marks (so a firing is handled in O(outputs))
        self._outputs_of = execution_outputs(net)
        # the learned shapes (DMPs) of move places, handed to executors with each symbol
        self._shapes: dict[str, Any] = {}
        from petrikit.errors import PrimitiveError
        from petrikit.primitives import Shape
        from petrikit.profiles.tpn.observe import ObserveError, goal_evaluators

        try:
            # goals that are expressions of observed values (profiles.tpn.observe)
            self._goal_of = goal_evaluators(net)
        except ObserveError as err:
            raise RunnerError(str(err)) from None
        for outputs in self._outputs_of.values():
            for place, _, info in outputs:
                try:
                    shape = Shape.from_annotations(info)
                except PrimitiveError as err:
                    raise RunnerError(f"place {place!r}: {err}") from None
                if shape is not None:
                    self._shapes[place] = shape

    def _receive(self, completion: Completion) -> None:
        """What executors call: a completion without a time is stamped with the
        controller's clock (simulated or wall) as it arrives."""
        if completion.time is None:
            completion = dataclasses.replace(completion, time=self.clock())
        self._inbox.put(completion)

    def clock(self) -> float:
        """Controller time: the runner's (simulated) or the wall clock since the start."""
        if self.realtime:
            return time.perf_counter() - self._t0
        return self.runner.time

    def _sleep_until(self, target: float) -> bool:
        """Wait for the wall clock (blocking on the completions queue most of the way,
        spinning the last stretch).  True when a completion came in first."""
        while True:
            left = target - self.clock()
            if left <= 0:
                return False
            if self._peeked or not self._inbox.empty():
                return True
            if left > 0.002:
                try:
                    self._peeked.append(self._inbox.get(timeout=left - 0.0015))
                except queue.Empty:
                    continue
                return True

    def jitter_stats(self) -> dict[str, float] | None:
        """Mean, p99 and max of actual minus intended dispatch time (ms), real time only."""
        if not self.jitter:
            return None
        late = np.array([a - i for i, a in self.jitter]) * 1000.0
        return {"mean_ms": float(late.mean()), "p99_ms": float(np.percentile(late, 99)),
                "max_ms": float(late.max()), "count": float(len(late))}

    # ---------------------------------------------------------- executors

    def _all_executors(self) -> list[ExecutorProtocol]:
        if isinstance(self._executors, Mapping):
            return list(self._executors.values())
        return [self._executors]

    def _executor_for(self, component: str) -> ExecutorProtocol:
        if isinstance(self._executors, Mapping):
            ex = self._executors.get(component) or self._executors.get("*")
            if ex is None:
                raise PluginError(f"no executor for component {component!r} (have: "
                                  f"{', '.join(self._executors)})")
            return ex
        return self._executors

    # ---------------------------------------------------------- the thesis's interface

    def exec_symbols(self) -> list[ExecSymbol]:
        """The execution symbols made since the last call (``getExecSymbols``)."""
        out, self._new = self._new, []
        return out

    def signal(self, event: str, *, at: float | None = None, **payload: Any) -> None:
        """An external event for the net, e.g. an observation (``keyboard_offset``
        with ``dx=0.03``) or the event that ends a loop; see ``Runner.signal``."""
        self.runner.signal(event, at=at, **payload)

    def signal_exec_end(self, ids: list[int] | int, *, at: float | None = None) -> None:
        """Tell the net that these execution symbols have completed (``SignalExecEnd``)."""
        for i in [ids] if isinstance(ids, int) else ids:
            self._inbox.put(Completion(i, "done", self.runner.time if at is None else at))

    # ---------------------------------------------------------- running

    def _on_fire(self, firing: Firing) -> None:
        stamp = self.clock() if self.realtime else 0.0     # before any work of ours
        for place, index, info in self._outputs_of.get(firing.transition, ()):
            duration = symbol_duration(firing.marking, index)
            component = str(info["component"])
            primitive = str(info["primitive"])
            floor = self.capability(component, primitive)
            if floor is not None and duration < floor - self._margin(component, primitive,
                                                                     floor):
                self.below_capability.append({"place": place, "component": component,
                                              "primitive": primitive, "commanded": duration,
                                              "capability": floor})
            if self.compensate:
                # the thesis's "information propagation": make up the measured delay of
                # earlier symbols of this component, by at most half of this one, and
                # never by commanding it faster than it can move: what cannot be made
                # up now is carried on to the next symbols
                lag = self._lag.get(component, 0.0)
                adjust = max(-0.5 * duration, min(0.5 * duration, lag))
                target = duration - adjust
                if floor is not None:
                    # no faster than the component can move (commanded faster, a finger
                    # overshoots and settles late), nor slower than the net says: a
                    # floor read off this run is only the fastest seen so far
                    target = max(target, min(duration, floor))
                self._lag[component] = lag - (duration - target)
                duration = target
            shape = self._shapes.get(place)
            goal = info.get("goal", ())
            if place in self._goal_of:
                try:
                    goal = self._goal_of[place](dict(firing.binding))
                except PetriError as err:
                    raise RunnerError(f"place {place!r}: its goal {info['goal_expr']} "
                                      f"cannot be computed: {err}") from None
                goal = _finite_goal(goal, place, info["goal_expr"], firing.binding)
            symbol = ExecSymbol(self._next_id, component, str(info["primitive"]),
                                goal, duration,
                                extra={"shape": shape} if shape is not None else {})
            self._next_id += 1
            if symbol.component in self.failed:
                self.skipped.append(place)
                continue
            now = self.runner.time
            if self.realtime:
                self.jitter.append((now, stamp))
            d = Dispatch(symbol, place, now, now + symbol.duration * self.timeout_factor
                         + self.timeout_margin)
            self._by_id[symbol.id] = d
            self.dispatched.append(d)
            self._new.append(symbol)
            try:
                self._executor_for(symbol.component).start(symbol)
            except Exception as err:  # noqa: BLE001 - fails its symbol, not the run
                d.status = "failed"
                d.end = now
                d.detail = f"the executor raised {type(err).__name__}: {err}"
                self._stop(symbol.component)

    def _drain(self) -> None:
        while True:
            if self._peeked:
                c = self._peeked.pop(0)
            else:
                try:
                    c = self._inbox.get_nowait()
                except queue.Empty:
                    return
            d = self._by_id.get(c.id)
            if d is None or d.status != "running":
                self.ignored.append(c)
                continue
            assert c.time is not None     # stamped by _receive
            d.end = max(c.time, d.start)
            if c.status == "done" and d.end > d.deadline + 1e-9:
                # as the wall clock would have it: past the deadline is a timeout
                d.status = "timeout"
                d.detail = (f"completed at t={d.end:g}s, after its deadline "
                            f"t={d.deadline:g}s")
                self._stop(d.symbol.component)
            elif c.status == "done":
                d.status = "done"
                key = (d.symbol.component, d.symbol.primitive)
                took = d.end - d.start
                if took > 0:
                    self._shortest[key] = min(self._shortest.get(key, math.inf), took)
                late = took - d.symbol.duration
                self._lag[d.symbol.component] = self._lag.get(d.symbol.component, 0.0) + late
                event = end_event(d.place)
                if event in self._events:   # a branch's last place has nothing to release
                    self.runner.signal(event, at=max(d.end, self.runner.time))
            else:
                d.status = "failed" if c.status == "failed" else "timeout"
                d.detail = c.detail
                self._stop(d.symbol.component)

    def _await_completion(self) -> bool:
        """Before a deadline passes, give executors on other threads a moment (wall time)."""
        if self._peeked:
            return True
        try:
            self._peeked.append(self._inbox.get(timeout=self.grace))
        except queue.Empty:
            return False
        return True

    def _stop(self, component: str) -> None:
        if component not in self.failed:
            self.failed.append(component)

    def _expire(self) -> None:
        now = self.runner.time
        for d in self.dispatched:
            if d.status == "running" and d.deadline <= now + 1e-12:
                d.status = "timeout"
                d.detail = f"no completion within {d.deadline - d.start:g}s"
                self._stop(d.symbol.component)
                with contextlib.suppress(PluginError):   # cancel is best effort
                    self._executor_for(d.symbol.component).cancel(d.symbol.id)
        self._drain()

    def advance(self, dt: float | None = None) -> list[ExecSymbol]:
        """One step of an external loop (the thesis calls ``advance()`` at 300 Hz): take
        in completions, move ``dt`` seconds on (default: one tick), expire overdue
        symbols; returns the execution symbols dispatched meanwhile."""
        self._drain()
        if dt is None and self.runner.mode != "tick":
            raise RunnerError("advance() needs dt in exact mode")
        self.runner.advance(dt)
        self._drain()
        self._expire()
        return self.exec_symbols()

    def report(self) -> ExecutionReport:
        last = max([self.runner.time, *(d.end for d in self.dispatched if d.end is not None)])
        return ExecutionReport(list(self.dispatched), list(self.skipped), list(self.failed),
                               list(self.ignored), last, self._finished(),
                               list(self.below_capability), list(self.notes))

    def capability(self, component: str, primitive: str) -> float | None:
        """The shortest duration ``component`` can make a ``primitive`` in: what its
        executor declares (``capability(component, primitive)``, when it has that
        method and answers), else the shortest it has been seen to achieve in this run
        (which counts its settling too, so it errs long); None when neither is known.
        Compensation never shortens a symbol below it."""
        key = (component, primitive)
        if key not in self._declared:
            self._declared[key] = self._declare(component, primitive)
        declared = self._declared[key]
        return declared if declared is not None else self._shortest.get(key)

    def _margin(self, component: str, primitive: str, floor: float) -> float:
        """How much shorter than the floor a command must be to count as below it.  A
        declared floor is exact.  A floor seen in this run is one measured duration, and
        the moves of one primitive in a learned net scatter around it (four strokes of
        0.3 s, their starts and ends fitted to the samples, differ by 0.1 ms): a command
        within 2 % of it is within that scatter, not a stroke too fast to make."""
        if self._declared.get((component, primitive)) is not None:
            return 1e-9
        return OBSERVED_SCATTER * floor

    def _declare(self, component: str, primitive: str) -> float | None:
        """What the executor says; nonsense (negative, not a number, over an hour, an
        error) is noted in the report and ignored, never a crash."""
        try:
            ask = getattr(self._executor_for(component), "capability", None)
        except PluginError:
            return None
        if not callable(ask):
            return None
        try:
            value = ask(component, primitive)
        except Exception as err:  # noqa: BLE001 - a plugin's fault, reported
            self.notes.append(f"the executor of {component!r} failed to say its capability "
                              f"for {primitive!r} ({type(err).__name__}: {err}); ignored")
            return None
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int | float) or \
                not math.isfinite(value) or not 0 <= value <= MAX_CAPABILITY:
            self.notes.append(f"the executor of {component!r} declared a capability of "
                              f"{value!r} s for {primitive!r}, which is not a duration "
                              f"between 0 and {MAX_CAPABILITY:g} s; ignored")
            return None
        return float(value)

    def run(self, *, until: float | None = None, max_steps: int = 10_000_000) -> ExecutionReport:
        """Run until the task is over (or ``until``); executors are closed by the caller."""
        r = self.runner
        if self.realtime:   # the wall clock starts with the run, at the runner's time
            self._t0 = time.perf_counter() - r.time
        for _ in range(max_steps):
            self._drain()
            if not self.realtime:
                # settle this instant first: what fires now may dispatch symbols whose
                # completions come before the next due time (an event far ahead, say)
                r.advance_to(r.time)
                self._drain()
            running = [d.deadline for d in self.dispatched if d.status == "running"]
            nxt = r.next_due()
            deadline = min(running) if running else None
            times = [x for x in (nxt, deadline) if x is not None]
            if not times:
                r.advance_to(r.time)
                self._drain()
                if r.next_due() is None and not any(d.status == "running"
                                                    for d in self.dispatched):
                    break
                continue
            target = min(times)
            if (not self.realtime and deadline is not None and target == deadline
                    and self._await_completion()):
                continue   # a completion came in from another thread: take it first
            if until is not None and target > until:
                r.advance_to(until)
                self._drain()
                break
            if self.realtime and self._sleep_until(target):
                continue            # a completion came in while waiting: it may come first
            if r.mode == "tick" and self.realtime:
                r.advance()             # paced by the wall clock, one tick at a time
            else:
                if r.mode == "tick":
                    # a deadline between ticks is seen at the tick after it (advance_to
                    # rounds down: to a time before the next tick it would not move)
                    target = r.at_tick(target)
                r.advance_to(max(target, r.time))   # idle ticks are skipped, not stepped
            if deadline is not None and r.time + 1e-12 >= deadline:
                self._expire()
        self._drain()
        return self.report()

    def _finished(self) -> bool:
        if self.failed or any(d.status != "done" for d in self.dispatched):
            return False
        # every branch's last place holds its token: nothing is left to fire
        return self.runner.next_due() is None


def _initial(net: Net) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for p in net.places:
        value = net.initial_marking[p.name]
        out[p.name] = value if not isinstance(value, Multiset) else value.as_dict()
    return out


def _finite_goal(goal: Any, place: str, expr: Any, binding: Any) -> tuple[float, ...]:
    """A computed goal as finite floats: a robot is never sent to infinity or NaN."""
    values = goal if isinstance(goal, tuple) else (goal,)
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError, OverflowError):
        raise RunnerError(f"place {place!r}: its goal {expr} gave {goal!r} for "
                          f"{dict(binding)}, not numbers") from None
    if not all(math.isfinite(v) for v in out):
        raise RunnerError(f"place {place!r}: its goal {expr} gave {out} for "
                          f"{dict(binding)}: a goal must be finite")
    return out
