"""Non-autonomous execution: a net against a clock and external events.

A :class:`Runner` holds the marking, the clocks of timed transitions and the
pending events, and moves through time on request:

- ``advance_to(t)`` fires everything that is due up to ``t``, in time order;
- ``advance(dt)`` is ``advance_to(time + dt)``; in tick mode ``advance()``
  moves one tick;
- ``signal(event, **payload)`` registers an external event (now, or ``at=``);
- ``step()`` fires one transition at the current instant;
- ``run(max_firings=..., until=...)`` runs until a budget, a time, or until
  nothing can happen any more.

**What fires at an instant.**  Every *candidate* competes: an enabled
immediate transition, a timed binding element whose clock is due, and a
synchronized transition enabled with the payload of a current occurrence of
its event.  The conflict policy picks one; it fires; the candidates are
recomputed; and so on until there are none.  Then time moves on.  Candidates
are listed in definition order (transition, then binding), so the default
:class:`PriorityPolicy` fires the highest priority, then the first defined.
More than ``max_instant_firings`` firings at one instant raise
:class:`~petrikit.errors.ZenoError`.

**Two ways to move time.**  ``mode="exact"`` (default) jumps straight to the
next instant at which something can happen (the earliest clock or event), with
no quantization.  ``mode="tick"`` with ``tick=1/300`` behaves like the
thesis's fixed-rate controller: things happen only at multiples of the tick,
a timed transition fires at the first tick at or after its due time, an event
is seen at the first tick at or after it arrives.  When every delay and event
time is a multiple of the tick, both modes fire the same transitions in the
same order at the same times.

Events are described in :mod:`petrikit.core.petri.sync`, clocks in
:mod:`petrikit.core.petri.timed`.

Examples
--------
>>> from petrikit import NetBuilder, Runner
>>> b = NetBuilder("blink")
>>> b.place("off", tokens=1); b.place("on")
>>> b.transition("switch_on", on="press"); b.transition("switch_off", after=0.5)
>>> b.arc("off", "switch_on"); b.arc("switch_on", "on")
>>> b.arc("on", "switch_off"); b.arc("switch_off", "off")
>>> r = Runner(b.build())
>>> _ = r.signal("press", at=1.0)
>>> [(f.time, f.transition) for f in r.advance_to(2.0)]
[(1.0, 'switch_on'), (1.5, 'switch_off')]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from petrikit.core.petri import tokengame
from petrikit.core.petri._compiled import CompiledTransition, tables
from petrikit.core.petri.conflict import Candidate, ConflictPolicy, PriorityPolicy, RandomPolicy
from petrikit.core.petri.marking import Marking
from petrikit.core.petri.net import Net
from petrikit.core.petri.semantics import (
    EMPTY_BINDING,
    Binding,
    _as_marking,
    _consume,
    _iter_bindings,
    _produce,
    bindings,
    fire,
)
from petrikit.core.petri.sync import Event, EventMode, EventQueue
from petrikit.core.petri.timed import ClockTable, check_delay, time_tolerance
from petrikit.core.petri.unfolded_game import UnfoldedGame, unfolded_game
from petrikit.errors import (
    EvaluationError,
    PetriError,
    RunnerError,
    TokenOverflowError,
    ZenoError,
)

__all__ = [
    "Candidate",
    "ConflictPolicy",
    "Firing",
    "PriorityPolicy",
    "RandomPolicy",
    "RunResult",
    "Runner",
]

MIN_TICK = 1e-6
"""The finest fixed-rate step, a microsecond: a thousand times finer than a 1 kHz loop."""

_TRACE_CHUNK = 1 << 16
"""Firings the batched path records per kernel call (then hands them on, or keeps them)."""

StopReason = Literal["dead", "until", "max_firings"]


@dataclass(frozen=True, slots=True)
class Firing:
    """One firing: when, what, with which binding, the marking after it."""

    time: float
    transition: str
    binding: Binding
    marking: Marking
    event: Event | None = None


@dataclass(frozen=True, slots=True)
class RunResult:
    """What :meth:`Runner.run` did.

    ``reason`` is ``"dead"`` when nothing can happen any more (no candidate,
    no running clock, no future event), ``"until"`` when the time limit was
    reached, ``"max_firings"`` when the firing budget was used up.  ``trace``
    holds the fired transition indices when asked for.
    """

    fired: int
    time: float
    reason: StopReason
    trace: npt.NDArray[np.int64] | None = None


Observer = Callable[[Firing], object]
DropObserver = Callable[[Event], object]


class Runner:
    """Execute a net against time and external events (see the module docs).

    Parameters
    ----------
    net:
        The net to run.
    policy:
        Chooses among candidates at one instant; default :class:`PriorityPolicy`.
    marking:
        Start marking; default ``net.initial_marking``.
    start:
        Start time in seconds.
    mode, tick:
        ``"exact"`` (event-driven) or ``"tick"`` (fixed rate, ``tick`` seconds).
    events:
        ``"drop"`` or ``"latch"``: what happens to an event nothing takes.
    max_instant_firings:
        Firings allowed at one instant before :class:`ZenoError`.
    """

    def __init__(self, net: Net, *, policy: ConflictPolicy | None = None,
                 marking: Marking | None = None, start: float = 0.0,
                 mode: Literal["exact", "tick"] = "exact", tick: float | None = None,
                 events: EventMode = "drop", max_instant_firings: int = 100_000) -> None:
        if not isinstance(net, Net):
            raise RunnerError(f"Runner needs a Net, got {type(net).__name__}")
        self._net = net
        self._policy: ConflictPolicy = policy if policy is not None else PriorityPolicy()
        if isinstance(policy, str):
            raise RunnerError(f"policy={policy!r}: give a policy object; for one by name, "
                              f"policy=petrikit.plugins.resolve_policy({policy!r})")
        if not callable(getattr(self._policy, "choose", None)):
            raise RunnerError(f"policy {self._policy!r} has no choose() method")
        self._marking = _as_marking(net, marking) if marking is not None else net.initial_marking
        if mode not in ("exact", "tick"):
            raise RunnerError(f"mode must be 'exact' or 'tick', got {mode!r}")
        if mode == "tick":
            if tick is None or isinstance(tick, bool) or not isinstance(tick, int | float) \
                    or not math.isfinite(tick) or tick <= 0:
                raise RunnerError(f"tick mode needs tick= a positive number of seconds, "
                                  f"got {tick!r}")
            if tick < MIN_TICK:
                raise RunnerError(f"tick={tick!r} is below {MIN_TICK:g} s, the finest step "
                                  "the runner takes (instants closer than 1e-9 relative are "
                                  "one instant)")
        elif tick is not None:
            raise RunnerError("tick= is only used with mode='tick'")
        if not isinstance(start, int | float) or not math.isfinite(start):
            raise RunnerError(f"start must be a finite time, got {start!r}")
        if max_instant_firings < 1:
            raise RunnerError("max_instant_firings must be >= 1")
        self._mode = mode
        self._tick = float(tick) if tick is not None else 0.0
        self._time = float(start)
        if mode == "tick":
            self._time = self._to_tick(self._time, up=True)
        self._events = EventQueue(events)
        self._limit = max_instant_firings
        self._observers: list[Observer] = []
        self._drop_observers: list[DropObserver] = []
        self.dropped_events: list[Event] = []
        self._clocks = ClockTable()
        self._since: dict[tuple[int, Binding], float] = {}
        self._enabled: dict[int, list[Binding]] = {}
        self._synced: dict[str, list[int]] = {}
        for ct in net._compiled:
            trig = net.transitions[ct.index].trigger
            if trig.kind == "on":
                assert trig.event is not None
                self._synced.setdefault(trig.event, []).append(ct.index)
        self._affected = net.derived(tables).affected
        self._refresh(range(len(net.transitions)))

    # ------------------------------------------------------------ state

    @property
    def net(self) -> Net:
        return self._net

    @property
    def marking(self) -> Marking:
        return self._marking

    @property
    def time(self) -> float:
        return self._time

    @property
    def policy(self) -> ConflictPolicy:
        return self._policy

    @property
    def events(self) -> tuple[str, ...]:
        """The events some transition is synchronized on."""
        return tuple(self._synced)

    @property
    def mode(self) -> Literal["exact", "tick"]:
        return self._mode

    @property
    def tick(self) -> float | None:
        return self._tick if self._mode == "tick" else None

    @property
    def pending_events(self) -> tuple[Event, ...]:
        return self._events.pending

    def observe(self, on_fire: Observer, *, on_drop: DropObserver | None = None) -> None:
        """Call ``on_fire(firing)`` after every firing (and ``on_drop(event)`` for drops).

        Observers are called as soon as the marking has changed; they may read the
        runner and signal events, but must not advance or step it.
        """
        self._observers.append(on_fire)
        if on_drop is not None:
            self._drop_observers.append(on_drop)

    def unobserve(self, on_fire: Observer) -> None:
        """Stop calling ``on_fire`` (and the drop observer registered with it)."""
        for i, known in enumerate(self._observers):
            if known is on_fire:
                del self._observers[i]
                return
        raise RunnerError(f"{on_fire!r} is not observing this runner")

    def next_due(self) -> float | None:
        """The next time something is scheduled (a clock or a future event), or None."""
        return self._next_time()

    # ------------------------------------------------------------ events

    def signal(self, event: str, *, at: float | None = None, **payload: Any) -> Event:
        """Register an occurrence of ``event`` now (or at time ``at``).

        It is acted on by the next ``advance``/``advance_to``/``run``/``step``.

        Raises
        ------
        RunnerError
            No transition is synchronized on ``event``, the payload lacks a
            field a transition on it needs, or ``at`` is in the past.
        """
        if event not in self._synced:
            known = ", ".join(sorted(self._synced)) or "none"
            raise RunnerError(f"no transition of {self._net.name!r} is synchronized on event "
                              f"{event!r} (events: {known})")
        for t in self._synced[event]:
            fields = self._net._compiled[t].fields
            missing = [f for f in fields if f not in payload]
            if missing:
                raise RunnerError(f"event {event!r}: transition "
                                  f"{self._net.transitions[t].name!r} needs payload field(s) "
                                  f"{', '.join(missing)}")
        for name, value in payload.items():
            problem = _payload_problem(value)
            if problem:
                raise RunnerError(f"event {event!r}: field {name!r} {problem}; a field is a "
                                  "number, a text, a boolean or a tuple of them")
        when = self._time if at is None else at
        if isinstance(when, bool) or not isinstance(when, int | float) \
                or not math.isfinite(when):
            raise RunnerError(f"event {event!r}: at= must be a finite time, got {when!r}")
        if when < self._time - time_tolerance(self._time):
            raise RunnerError(f"event {event!r} at t={when} is in the past "
                              f"(the runner is at t={self._time})")
        return self._events.push(event, max(float(when), self._time), payload)

    # ------------------------------------------------------------ moving time

    def advance_to(self, t: float) -> list[Firing]:
        """Fire everything due up to time ``t`` (inclusive); return the firings in order."""
        collected: list[Firing] = []
        self._run(until=t, max_firings=None, collect=collected)
        return collected

    def advance(self, dt: float | None = None) -> list[Firing]:
        """Move ``dt`` seconds on (in tick mode, by default one tick)."""
        if dt is None:
            if self._mode != "tick":
                raise RunnerError("advance() needs dt in exact mode")
            dt = self._tick
        if isinstance(dt, bool) or not isinstance(dt, int | float) or not dt >= 0:
            raise RunnerError(f"dt must be a number >= 0, got {dt!r}")
        return self.advance_to(self._time + dt)

    def step(self) -> Firing | None:
        """Fire one candidate at the current instant, if there is one."""
        self._events.release(self._time + time_tolerance(self._time))
        candidates = self._candidates()
        if not candidates:
            return None
        collected: list[Firing] = []
        self._fire(self._pick(candidates), collected)
        return collected[0]

    def run(self, *, until: float | None = None, max_firings: int | None = None,
            trace: bool = False) -> RunResult:
        """Run until ``until`` (default: for ever), ``max_firings``, or until nothing can happen.

        A plain net whose transitions are all immediate, run with the built-in
        priority or random policy, takes a batched path (a C kernel where it
        was built) that fires millions of transitions per second with exactly
        the same choices as the general path.
        """
        if max_firings is not None and (isinstance(max_firings, bool)
                                        or not isinstance(max_firings, int) or max_firings < 0):
            raise RunnerError(f"max_firings must be a whole number >= 0, got {max_firings!r}")
        if tokengame.supports(self._net, self._policy):
            return self._run_batched(until, max_firings, trace)
        if tokengame.supports(self._net, self._policy, colored=True):
            # a finite colored net: the same game on its unfolding, same choices
            game = unfolded_game(self._net, max_firings)
            counts = game.counts(self._marking) if game is not None else None
            if game is not None and counts is not None:
                return self._run_batched(until, max_firings, trace, game, counts)
        record: list[int] | None = [] if trace else None
        fired, reason = self._run(until=until, max_firings=max_firings, collect=None,
                                  record=record)
        arr = np.array(record, dtype=np.int64) if record is not None else None
        return RunResult(fired, self._time, reason, arr)

    # ------------------------------------------------------------ internals

    def at_tick(self, t: float) -> float:
        """The first tick at or after ``t`` (``t`` itself in exact mode)."""
        return self._to_tick(t, up=True) if self._mode == "tick" else t

    def _to_tick(self, t: float, *, up: bool) -> float:
        k = t / self._tick
        # the firing rule's tolerance, in ticks: a time within it of a tick is that tick
        # (in ticks alone, a tick of 1e12 s would take 0.5 s for tick 0 and never move)
        tol = time_tolerance(t) / self._tick
        n = math.ceil(k - tol) if up else math.floor(k + tol)
        return n * self._tick

    def _next_time(self) -> float | None:
        times = [x for x in (self._clocks.next_due(), self._events.next_time()) if x is not None]
        if not times:
            return None
        nxt = max(min(times), self._time)
        return self._to_tick(nxt, up=True) if self._mode == "tick" else nxt

    def _run(self, *, until: float | None, max_firings: int | None,
             collect: list[Firing] | None,
             record: list[int] | None = None) -> tuple[int, StopReason]:
        if until is not None:
            if isinstance(until, bool) or not isinstance(until, int | float) \
                    or math.isnan(until):
                raise RunnerError(f"until must be a time, got {until!r}")
            if until < self._time - time_tolerance(self._time):
                raise RunnerError(f"cannot go back in time: the runner is at t={self._time}, "
                                  f"asked for t={until}")
        horizon = math.inf if until is None else float(until)
        fired = 0
        while True:
            budget = None if max_firings is None else max_firings - fired
            n, exhausted = self._settle(budget, collect, record)
            fired += n
            if exhausted:
                return fired, "max_firings"
            nxt = self._next_time()
            if nxt is None:
                if math.isfinite(horizon):
                    self._move_to(horizon)
                    return fired, "until"
                return fired, "dead"
            if nxt > horizon + time_tolerance(horizon):
                self._move_to(horizon)
                return fired, "until"
            self._time = nxt

    def _move_to(self, t: float) -> None:
        if self._mode == "tick":
            t = self._to_tick(t, up=False)
        self._time = max(t, self._time)

    def _settle(self, budget: int | None, collect: list[Firing] | None,
                record: list[int] | None) -> tuple[int, bool]:
        """Fire at the current instant until no candidate is left (or the budget)."""
        self._events.release(self._time + time_tolerance(self._time))
        fired = 0
        while True:
            if budget is not None and fired >= budget:
                return fired, True
            # events signalled during this instant (say, by an observer) count at once
            self._events.release(self._time + time_tolerance(self._time))
            candidates = self._candidates()
            if not candidates:
                break
            if fired >= self._limit:
                names = sorted({c.name for c in candidates})
                raise ZenoError(f"more than {self._limit} firings at t={self._time} and still "
                                f"going: {', '.join(names[:8])} keep firing without time "
                                "passing (a loop of immediate transitions?)")
            chosen = self._pick(candidates)
            if record is not None:
                record.append(chosen.transition)
            self._fire(chosen, collect)
            fired += 1
        for event in self._events.end_instant():
            self.dropped_events.append(event)
            for observer in self._drop_observers:
                observer(event)
        return fired, False

    def _pick(self, candidates: Sequence[Candidate]) -> Candidate:
        try:
            index = self._policy.choose(self._net, self._marking, candidates, self._time)
        except PetriError:
            raise
        except Exception as err:  # noqa: BLE001 - a plugin's fault: name it, end the run
            names = ", ".join(c.name for c in candidates[:5])
            raise RunnerError(f"conflict policy {type(self._policy).__name__} failed at "
                              f"t={self._time:g} choosing among {names}: "
                              f"{type(err).__name__}: {err}") from None
        if isinstance(index, bool) or not isinstance(index, int | np.integer) \
                or not 0 <= index < len(candidates):
            raise RunnerError(f"conflict policy {type(self._policy).__name__} returned "
                              f"{index!r}; it must return an index in 0..{len(candidates) - 1}")
        return candidates[int(index)]

    def _candidates(self) -> list[Candidate]:
        net = self._net
        now = self._time
        tol = time_tolerance(now)
        out: list[Candidate] = []
        oldest = self._events.oldest()
        for t in sorted(self._enabled):
            tr = net.transitions[t]
            kind = tr.trigger.kind
            if kind == "immediate":
                for b in self._enabled[t]:
                    out.append(Candidate(t, tr.name, b, tr.priority, self._since[(t, b)]))
            elif kind == "after":
                for b in self._enabled[t]:
                    clock = self._clocks.get((t, b))
                    if clock is not None and clock.due <= now + tol:
                        out.append(Candidate(t, tr.name, b, tr.priority, clock.since))
            else:
                assert tr.trigger.event is not None
                occurrence = oldest.get(tr.trigger.event)
                if occurrence is None:
                    continue
                ct = net._compiled[t]
                if ct.fields:
                    found = list(_iter_bindings(net, self._marking, ct, occurrence.payload))
                else:
                    found = self._enabled[t]
                for b in found:
                    since = self._since.get((t, b), now)
                    out.append(Candidate(t, tr.name, b, tr.priority, since, occurrence.name))
        return out

    def _fire(self, cand: Candidate, collect: list[Firing] | None) -> None:
        net = self._net
        ct = net._compiled[cand.transition]
        affected = self._affected[cand.transition]
        # Clocks follow the intermediate-marking rule of time Petri nets: an element
        # not enabled once the inputs are taken (before the outputs are put) is
        # disabled by this firing, and restarts its clock if enabled again after it.
        intermediate = _consume(net, self._marking, ct, cand.binding)
        self._forget_disabled(affected, intermediate)
        self._marking = _produce(net, intermediate, ct, cand.binding)
        event = None
        if cand.event is not None:
            event = self._events.oldest_of(cand.event)
            self._events.consume(event)
        key = (cand.transition, _strip_fields(ct.fields, cand.binding))
        self._clocks.discard(key)
        self._since.pop(key, None)
        self._enabled.pop(cand.transition, None)
        # Observers hear of the firing as soon as the marking has changed, before the
        # enabled sets are recomputed, so that a controller dispatches with the least delay.
        try:
            if collect is not None or self._observers:
                firing = Firing(self._time, cand.name, cand.binding, self._marking, event)
                if collect is not None:
                    collect.append(firing)
                for observer in self._observers:
                    observer(firing)
        finally:
            self._refresh(self._affected[cand.transition])

    def _forget_disabled(self, transitions: Sequence[int], marking: Marking) -> None:
        """Drop the clocks of timed elements that are not enabled in ``marking``."""
        net = self._net
        for t in transitions:
            old = self._enabled.get(t)
            ct = net._compiled[t]
            if not old or ct.delay is None:   # only clocks follow the intermediate rule
                continue
            alive = set(_enabling_bindings(net, marking, ct))
            for b in old:
                if b not in alive:
                    self._since.pop((t, b), None)
                    self._clocks.discard((t, b))

    def _refresh(self, transitions: Any) -> None:
        """Recompute the enabled bindings (and clocks) of ``transitions``."""
        net = self._net
        now = self._time
        for t in transitions:
            ct = net._compiled[t]
            found = _enabling_bindings(net, self._marking, ct)
            alive = set(found)
            old = self._enabled.get(t, [])
            for b in old:
                if b not in alive:
                    self._since.pop((t, b), None)
            if found:
                self._enabled[t] = found
                for b in found:
                    self._since.setdefault((t, b), now)
            else:
                self._enabled.pop(t, None)
            if ct.delay is not None:
                self._clocks.keep_only(t, alive)
                for b in found:
                    if self._clocks.get((t, b)) is None:
                        where = f"transition {ct.name!r} delay"
                        try:
                            value = ct.delay(dict(b))
                        except EvaluationError as err:
                            raise EvaluationError(f"{where}: {err}; binding {b!r}") from None
                        self._clocks.start((t, b), now, check_delay(value, f"{where} ({b!r})"))

    def _run_batched(self, until: float | None, max_firings: int | None, trace: bool,
                     game: UnfoldedGame | None = None,
                     start: npt.NDArray[np.int64] | None = None) -> RunResult:
        if until is not None and until < self._time - time_tolerance(self._time):
            raise RunnerError(f"cannot go back in time: the runner is at t={self._time}, "
                              f"asked for t={until}")
        policy = self._policy
        assert isinstance(policy, PriorityPolicy | RandomPolicy)
        steps = self._limit if max_firings is None else max_firings
        watched = bool(self._observers)
        # fired transitions come back in chunks, so that memory follows what fired (and,
        # with only observers watching, one chunk), never what max_firings allowed
        chunk = min(steps, _TRACE_CHUNK) if trace or watched else 0
        buffer = np.empty(chunk, dtype=np.int64) if chunk else None
        kept: list[npt.NDArray[np.int64]] = []
        counts = np.array(self._marking.counts if start is None else start, dtype=np.int64)
        played = self._net if game is None else game.net
        m = self._marking
        fired = 0
        while True:
            outcome = tokengame.play(played, counts, policy,
                                     min(steps - fired, chunk) if chunk else steps, buffer)
            if buffer is not None:
                done = buffer[:outcome.fired]
                if game is not None:            # the colored transitions, for the caller
                    done = np.array(game.colored, dtype=np.int64)[done]
                if trace:
                    kept.append(done.copy())
                for k, t in enumerate(done.tolist() if watched else ()):
                    binding = EMPTY_BINDING if game is None else \
                        game.binding[int(buffer[k])]
                    m = fire(self._net, m, t, binding or None)
                    firing = Firing(self._time, self._net.transitions[t].name, binding, m)
                    for observer in self._observers:
                        observer(firing)
            fired += outcome.fired
            if not chunk or outcome.status != tokengame.BUDGET or fired >= steps:
                break
        counts.flags.writeable = False
        # (a plain game leaves colored places alone: only colored arcs reach them)
        self._marking = Marking._trusted(self._marking.places, counts, self._marking._colored) \
            if game is None else game.marking(counts)
        self._enabled.clear()
        self._since.clear()
        self._refresh(range(len(self._net.transitions)))
        recorded = (np.concatenate(kept) if kept else np.empty(0, dtype=np.int64)) \
            if trace else None
        if outcome.status == tokengame.OVERFLOW:
            raise TokenOverflowError("a token count would pass 2**63 - 1; the run stopped after "
                                     f"{fired} firings")
        if outcome.status == tokengame.BUDGET and max_firings is None:
            raise ZenoError(f"more than {self._limit} firings at t={self._time} and still "
                            "going: the net is live and untimed, so give run() max_firings=")
        if outcome.status == tokengame.DEAD:
            if until is not None and math.isfinite(until):
                self._move_to(float(until))
                return RunResult(fired, self._time, "until", recorded)
            return RunResult(fired, self._time, "dead", recorded)
        return RunResult(fired, self._time, "max_firings", recorded)


def _enabling_bindings(net: Net, marking: Marking, ct: CompiledTransition) -> list[Binding]:
    """The bindings that enable ``ct`` before any event: event fields left out."""
    found = bindings(net, marking, ct.index) if ct.plain else \
        list(_iter_bindings(net, marking, ct, None))
    if ct.fields:
        found = [_strip_fields(ct.fields, b) for b in found]
    return found


def _strip_fields(fields: tuple[str, ...], binding: Binding) -> Binding:
    if not fields:
        return binding
    return Binding((k, v) for k, v in binding.items() if k not in fields)



def _payload_problem(value: Any, depth: int = 0) -> str | None:
    """What makes ``value`` unfit to be a token (None when it is fit)."""
    from petrikit.core.petri.expr import MAX_INT_BITS, MAX_TEXT

    if isinstance(value, bool) or value is None:
        return None
    if isinstance(value, int):
        return None if value.bit_length() <= MAX_INT_BITS else \
            f"is an integer of more than {MAX_INT_BITS} bits"
    if isinstance(value, float):
        return None if math.isfinite(value) else f"is {value!r}"
    if isinstance(value, str):
        return None if len(value) <= MAX_TEXT else f"is a text of more than {MAX_TEXT:,} " \
            "characters"
    if isinstance(value, tuple) and depth < 8:
        for item in value:
            problem = _payload_problem(item, depth + 1)
            if problem:
                return problem
        return None
    return f"is a {type(value).__name__}"
