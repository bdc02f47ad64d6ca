"""Building a task Petri net from symbol streams (thesis 4.6: Algorithms 4.1-4.3).

1. **Naive net** (4.1): a start place and a start transition; one branch per
   component, a place per symbol in temporal order; the first symbol of a
   component that starts later opens its branch with a *leading wait place*
   fed by the input transition of the place created last.
2. **Concurrency enforcement** (4.2): a wait place whose temporal successor
   is in its own branch gets a timed output transition (delay: the wait's
   duration).  Otherwise the place after it in its branch must wait for the
   place temporally before that one to start: an arc from that place's input
   transition puts a zero-valued token into the wait place, the wait place's
   output arc takes one more token, and the delay is the difference of the
   two start times.
3. **Folding** (4.3): immediately repeated sequences of places (longest
   first, per branch; places equal when component and primitive agree and
   goal and duration agree within a tolerance) are merged into the first
   instance; the transition that led into the next instance becomes the
   looping transition (annotation ``loop = "back"``) with a count place holding
   one token per repetition, the one that left the last instance the loop exit
   (``loop = "exit"``); a ``loop-value`` place keeps the head's token value
   for every pass.  Each fold is kept only if the folded net still starts the
   same symbols in the same order, each within what the fold moves it and
   :data:`FOLD_SLACK` (played with ideal executors); a loop whose passes
   synchronize differently with other branches stays unfolded.

The result is an ordinary :class:`~petrikit.core.petri.net.Net`: places
colored ``Dur`` (non-negative reals; a token's value is the duration of the
symbol its place stands for, zero-valued tokens act as plain tokens), count
places plain.  Output arcs carry the duration ratio as a multiplier
(``d * 0.5``), so the value of the start token, the *time seed*, scales the
whole reproduction.  A wait place's output transition is timed
(``after d * k``); every other ordinary place's output transition is
synchronized on the completion of its execution symbol (``on end_P3``).
Place kinds (``start``, ``ordinary``, ``auto`` for a leading wait place,
``count``) and symbols are kept as annotations.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from petrikit.core.petri.colors import Multiset, RealColors
from petrikit.core.petri.marking import Marking
from petrikit.core.petri.net import Net, NetBuilder
from petrikit.core.petri.runner import Firing, Runner
from petrikit.errors import PetriError, TPNError
from petrikit.symbols import WAIT, StreamBundle, Symbol, end_event

__all__ = ["FOLD_SECONDS", "FOLD_SLACK", "FoldingStopped", "TPNError", "TaskBuilder", "TaskPlace",
           "TaskTransition", "build_tpn", "construct", "end_event", "fold_time_limit"]

DUR = RealColors("Dur", 0.0, None)
MIN_DURATION = 1e-6


@dataclass
class TaskPlace:
    """A place of a :class:`TaskBuilder`: a symbol (``ordinary``), the start, or a loop's
    count; ``extra`` holds more annotations (a merge's support, a DMP)."""

    id: int
    kind: str                      # start | ordinary | count
    symbol: Symbol | None
    branch: str | None
    tokens: int = 0
    deleted: bool = False
    loop: int | None = None        # the loop (its head's id) whose body holds this place
    extra: dict[str, Any] = field(default_factory=dict)   # more annotations (merging)

    @property
    def is_wait(self) -> bool:
        return self.symbol is not None and self.symbol.is_wait

    @property
    def duration(self) -> float:
        return max(self.symbol.duration, MIN_DURATION) if self.symbol is not None else 1.0


@dataclass
class TaskTransition:
    """A transition of a :class:`TaskBuilder`: input places with the tokens it takes, output
    places (True: a zero-valued synchronization token), a delay or an end event."""

    id: int
    inputs: dict[int, int] = field(default_factory=dict)       # place -> tokens taken
    outputs: dict[int, bool] = field(default_factory=dict)     # place -> True: zero token
    delay: float | None = None     # seconds at seed 1 (timed), else synchronized
    loop: str | None = None
    priority: int = 0
    deleted: bool = False
    extra: dict[str, Any] = field(default_factory=dict)   # more annotations (merging)


class TaskBuilder:
    """A task net still being built: its places and transitions, which learning, merging
    and grafting edit before :meth:`to_net` makes the net (:func:`construct` makes one
    from symbol streams)."""

    def __init__(self) -> None:
        self.places: list[TaskPlace] = []
        self.transitions: list[TaskTransition] = []

    def place(self, kind: str, symbol: Symbol | None, branch: str | None,
              tokens: int = 0) -> TaskPlace:
        p = TaskPlace(len(self.places), kind, symbol, branch, tokens)
        self.places.append(p)
        return p

    def transition(self) -> TaskTransition:
        t = TaskTransition(len(self.transitions))
        self.transitions.append(t)
        return t

    def copy(self) -> TaskBuilder:
        """A copy a fold may change: places and transitions anew, symbols shared (they
        are immutable), annotations copied one level (their values are not changed)."""
        out = TaskBuilder()
        out.places = [dataclasses.replace(p, extra=dict(p.extra)) for p in self.places]
        out.transitions = [dataclasses.replace(t, inputs=dict(t.inputs),
                                               outputs=dict(t.outputs), extra=dict(t.extra))
                           for t in self.transitions]
        return out

    def live_places(self) -> list[TaskPlace]:
        """Symbol places (ordinary and auto) in temporal order."""
        return [p for p in self.places if not p.deleted and p.kind in ("ordinary", "auto")]

    def input_transition(self, p: TaskPlace) -> TaskTransition:
        for t in self.transitions:
            if not t.deleted and p.id in t.outputs and not t.outputs[p.id]:
                return t
        raise TPNError(f"place {p.id} has no input transition")  # pragma: no cover

    def output_transitions(self, p: TaskPlace) -> list[TaskTransition]:
        return [t for t in self.transitions if not t.deleted and p.id in t.inputs]

    def to_net(self, name: str = "task") -> Net:
        """The task Petri net: places P0, P1, ... in temporal order, the start place,
        the count places C<k>, transitions T0, T1, ... (the names the thesis uses)."""
        return _to_net(self, name)


def _naive(bundle: StreamBundle) -> TaskBuilder:
    """Algorithm 4.1."""
    b = TaskBuilder()
    start = b.place("start", None, None, tokens=1)
    t_start = b.transition()
    t_start.inputs[start.id] = 1
    last_place: dict[str, TaskPlace] = {}
    last_transition = t_start          # the input transition of the place created last
    for s in bundle:
        comp = s.component
        if comp in last_place:
            t = b.transition()
            t.inputs[last_place[comp].id] = 1
            p = b.place("ordinary", s, comp)
            t.outputs[p.id] = False
        elif not last_place:
            p = b.place("ordinary", s, comp)
            t = t_start
            t.outputs[p.id] = False
        else:
            # a new stream: a leading wait place from the transition that fed the last place
            spawner = b.places[-1]
            assert spawner.symbol is not None
            lead = Symbol(comp, WAIT, s.goal, spawner.symbol.start, s.start)
            w = b.place("auto", lead, comp)      # the thesis's auto-inserted place
            last_transition.outputs[w.id] = False
            t = b.transition()
            t.inputs[w.id] = 1
            p = b.place("ordinary", s, comp)
            t.outputs[p.id] = False
        last_place[comp] = p
        last_transition = t
    return b


def _enforce_concurrency(b: TaskBuilder) -> None:
    """Algorithm 4.2 (places in temporal order)."""
    places = b.live_places()
    for i, p in enumerate(places):
        if not p.is_wait:
            continue
        (out,) = b.output_transitions(p)
        assert p.symbol is not None
        if i + 1 < len(places) and places[i + 1].branch == p.branch:
            out.delay = p.symbol.duration
            continue
        n = next((k for k in range(i + 1, len(places)) if places[k].branch == p.branch), None)
        if n is None:  # pragma: no cover - streams end with a move, so a wait has a successor
            out.delay = p.symbol.duration
            continue
        before = places[n - 1]
        feeder = b.input_transition(before)
        if p.id not in feeder.outputs:       # (the same firing already marks the wait place)
            feeder.outputs[p.id] = True      # a zero-valued synchronization token
            out.inputs[p.id] = out.inputs.get(p.id, 1) + 1
        target, previous = places[n].symbol, before.symbol
        assert target is not None
        assert previous is not None
        out.delay = max(0.0, target.start - previous.start)


def _equal(a: TaskPlace, b: TaskPlace, tolerance: float) -> bool:
    sa, sb = a.symbol, b.symbol
    if sa is None or sb is None or a.kind != b.kind:
        return False
    if (sa.component, sa.primitive) != (sb.component, sb.primitive):
        return False
    if len(sa.goal) != len(sb.goal):
        return False
    if np.linalg.norm(np.subtract(sa.goal, sb.goal)) > tolerance:
        return False
    return abs(sa.duration - sb.duration) <= tolerance * max(1.0, sa.duration, sb.duration)


FOLD_SLACK = 0.005
"""How far (s) a fold may move a start.  Fitted durations of one repeated stroke differ
by fractions of a millisecond, and a loop of them is the same task; the keyboard arm's
two presses, whose waits differ by 30 to 110 ms, are not one loop of the same timing,
and stay unfolded."""

FOLD_SECONDS = 60.0
"""How long loop folding may take by default: each fold is checked by playing the net,
so a long demonstration with many components can make it slow.  When the time is up
the folds made so far are kept (the net is correct, only less compressed)."""

_fold_seconds: contextvars.ContextVar[float | None] = contextvars.ContextVar(
    "fold_seconds", default=FOLD_SECONDS)


@contextlib.contextmanager
def fold_time_limit(seconds: float | None) -> Iterator[None]:
    """Within this block, loop folding stops after ``seconds`` (None: never), for every
    way of learning (one demonstration, several, MIDI)."""
    token = _fold_seconds.set(seconds)
    try:
        yield
    finally:
        _fold_seconds.reset(token)


class FoldingStopped(UserWarning):
    """Loop folding ran out of its time: some repetitions stay unfolded."""


def _fold(b: TaskBuilder, tolerance: float, name: str) -> TaskBuilder:
    """Algorithm 4.3, repeated until no repetition is left (per branch, longest first;
    loops are not nested in loops).

    Every fold is checked: the folded net, played with zero-latency simulated
    executors, must start each component's symbols in the same order as the net
    before the fold, each as early as before up to the time the fold itself moves
    them (every pass now takes the first pass's durations and delays: the sum of
    their differences), and never by more than :data:`FOLD_SLACK`.  A fold that
    would change the behaviour (a loop whose passes synchronize differently with
    the other branches) is undone and skipped.
    """
    import time
    import warnings

    seconds = _fold_seconds.get()
    deadline = None if seconds is None else time.monotonic() + seconds
    reference = _behaviour(b.to_net(name))
    rejected: set[tuple[int, ...]] = set()
    folds = 0
    while True:
        found = _find_repetition(b, tolerance, rejected)
        if found is None:
            return b
        if deadline is not None and time.monotonic() > deadline:
            warnings.warn(FoldingStopped(
                f"loop folding stopped after {seconds:g} s with {folds} loop(s) folded; "
                "the net plays the demonstration as it is, but some repetitions stay "
                "unfolded (give more time with --fold-timeout)"), stacklevel=2)
            return b
        seq, count = found
        trial = b.copy()
        drift = _merge(trial, [[trial.places[p.id] for p in inst] for inst in seq], count)
        try:
            same = _same_behaviour(_behaviour(trial.to_net(name)), reference,
                                   min(drift, FOLD_SLACK))
        except PetriError:
            # the fold made a loop the runner cannot play (say, one that takes no time
            # and never ends): it changes the behaviour, so it is not taken
            same = False
        if same:
            b = trial
            folds += 1
        else:
            rejected.add((*tuple(p.id for p in seq[0]), len(seq)))


def execution_outputs(net: Net) -> dict[str, list[tuple[str, int, dict[str, Any]]]]:
    """Per transition, the move places it marks, as ``(place, index, annotations)``: a
    firing dispatches one execution symbol for each (wait places dispatch nothing)."""
    moves = {p.name for p in net.places if dict(p.annotations).get("kind") == "ordinary"
             and dict(p.annotations).get("primitive") != WAIT}
    out: dict[str, list[tuple[str, int, dict[str, Any]]]] = {}
    for a in net.arcs:
        if a.kind == "output" and a.place in moves:
            out.setdefault(a.transition, []).append(
                (a.place, net.place_index(a.place), dict(net.place(a.place).annotations)))
    return out


def symbol_duration(marking: Marking, index: int) -> float:
    """The duration a place's token commands: its largest value (zero-valued tokens are
    plain synchronization tokens)."""
    tokens = marking.colored[index]
    assert isinstance(tokens, Multiset)
    return float(max([v for v, _ in tokens.items() if v > 0] or [0.0]))


def _behaviour(net: Net) -> list[tuple[str, str, float]]:
    """What the net does with ideal executors, played on the runner itself: each move
    completes exactly its duration after it starts.  (component, primitive, start)."""
    from petrikit.plugins import resolve_policy

    runner = Runner(net, policy=resolve_policy("loop-first"), events="latch")
    events = set(runner.events)
    outputs = execution_outputs(net)
    started: list[tuple[str, str, float]] = []

    def dispatch(firing: Firing) -> None:
        for place, index, info in outputs.get(firing.transition, ()):
            started.append((str(info["component"]), str(info["primitive"]),
                            round(firing.time, 9)))
            if end_event(place) in events:   # a branch's last place has nothing to release
                runner.signal(end_event(place),
                              at=firing.time + symbol_duration(firing.marking, index))

    runner.observe(dispatch)
    runner.run(max_firings=10_000_000)
    return started


def _same_behaviour(a: list[tuple[str, str, float]], b: list[tuple[str, str, float]],
                    drift: float) -> bool:
    """Each component starts the same primitives in the same order, each within
    ``drift`` seconds of its time in the other."""
    def per_component(started: list[tuple[str, str, float]]
                      ) -> dict[str, list[tuple[str, float]]]:
        out: dict[str, list[tuple[str, float]]] = {}
        for component, primitive, at in started:
            out.setdefault(component, []).append((primitive, at))
        return out

    left, right = per_component(a), per_component(b)
    if left.keys() != right.keys():
        return False
    for component, starts in left.items():
        other = right[component]
        if len(starts) != len(other):
            return False
        for (p, t), (q, u) in zip(starts, other, strict=True):
            if p != q or abs(t - u) > drift + 1e-9:
                return False
    return True


def _find_repetition(b: TaskBuilder, tolerance: float, rejected: set[tuple[int, ...]]
                     ) -> tuple[list[list[TaskPlace]], int] | None:
    branches: dict[str | None, list[TaskPlace]] = {}
    for p in b.live_places():
        branches.setdefault(p.branch, []).append(p)
    for places in branches.values():
        n = len(places)
        for length in range(n // 2, 1, -1):
            for i in range(n - 2 * length + 1):
                inner = places[i].loop
                if inner is not None and places[i + length - 1].loop == inner:
                    # the first instance lies in one loop's body (bodies are contiguous):
                    # loops are not nested.  A nested loop's count is not restored on the
                    # next pass, so such folds almost always fail the behaviour check, and
                    # trying the O(n^2) of them, a simulation each, made learning cubic
                    continue
                k = i
                instances = [places[i:i + length]]
                while k + 2 * length <= n and all(
                        _equal(places[k + j], places[k + length + j], tolerance)
                        for j in range(length)):
                    instances.append(places[k + length:k + 2 * length])
                    k += length
                if len(instances) > 1 and ((*tuple(p.id for p in instances[0]), len(instances))) not in rejected:
                    return instances, len(instances) - 1
    return None


def _merge(b: TaskBuilder, instances: list[list[TaskPlace]], repetitions: int) -> float:
    """Fold the instances into the first, a loop of ``repetitions`` more passes; return
    how far that can move a start: the sum of the differences between the later passes'
    durations and delays and the first's, which the loop now takes for every pass."""
    first = instances[0]
    mapping: dict[int, int] = {}
    drift = 0.0
    for later in instances[1:]:
        for keep, gone in zip(first, later, strict=True):
            mapping[gone.id] = keep.id
            gone.deleted = True
            drift += abs(gone.duration - keep.duration)
    head, tail = first[0].id, first[-1].id
    for place in first:
        place.loop = head
    for place in b.places:         # an earlier loop whose head this fold merges away
        if place.kind == "loop-value" and place.extra["loop_head"] in mapping:
            place.extra["loop_head"] = mapping[place.extra["loop_head"]]
    # rewire every transition onto the surviving places
    for t in b.transitions:
        if t.deleted:
            continue
        t.inputs = {mapping.get(p, p): w for p, w in t.inputs.items()}
        outputs: dict[int, bool] = {}
        for p, zero in t.outputs.items():
            outputs[mapping.get(p, p)] = zero
        t.outputs = outputs
    # drop transitions that became equivalent to one that stays (same inputs, outputs)
    seen: dict[tuple[object, ...], TaskTransition] = {}
    for t in b.transitions:
        if t.deleted:
            continue
        key = (tuple(sorted(t.inputs.items())), tuple(sorted(t.outputs.items())))
        if key in seen:
            t.deleted = True
            drift += abs((t.delay or 0.0) - (seen[key].delay or 0.0))
        else:
            seen[key] = t
    # the transition from the tail back to the head loops; the other one from the tail exits
    loops = [t for t in b.transitions if not t.deleted and tail in t.inputs
             and head in t.outputs and not t.outputs[head]]
    for t in b.transitions:
        if not t.deleted and tail in t.inputs and t not in loops:
            t.loop = t.loop or "exit"
    for t in loops:
        count = b.place("count", None, None, tokens=repetitions)
        t.inputs[count.id] = 1
        t.loop = "back"
    # The head's token value (its duration times the time seed) is kept while the loop
    # runs, and every pass starts again from it.  Carried through the ratios of the
    # body's places, a pass came back to the head multiplied by their product, which
    # is 1 only up to rounding: each pass's durations then differed from the last's by a
    # rounding error, and the colored state space had no end.
    value = b.place("loop-value", None, None)
    value.extra["loop_head"] = head
    for t in b.transitions:
        if t.deleted:
            continue
        if t in loops:
            t.inputs[value.id] = 1
            t.outputs[value.id] = False
        elif head in t.outputs and not t.outputs[head]:        # entering the loop
            t.outputs[value.id] = False
        elif tail in t.inputs:                                 # leaving it
            t.inputs[value.id] = 1
    # Transitions of the first instance that differ from their later twins (they also
    # spawn a branch or feed another branch's wait place) must fire on the first pass
    # only: they get a one-token pass place and win by priority while it lasts.
    groups: dict[tuple[object, ...], list[TaskTransition]] = {}
    for t in b.transitions:
        if not t.deleted and t.loop is None:
            groups.setdefault(tuple(sorted(t.inputs.items())), []).append(t)
    for group in groups.values():
        if len(group) < 2:
            continue
        for rank, t in enumerate(sorted(group, key=lambda x: x.id)[:-1]):
            once = b.place("count", None, None, tokens=1)
            t.inputs[once.id] = 1
            t.priority = len(group) - rank
    return drift


def _ratio(num: float, den: float) -> str:
    return repr(round(num / den, 12))


def build_tpn(streams: dict[str, list[Symbol]] | StreamBundle, *, name: str = "task",
              tolerance: float = 0.05, fold: bool = True) -> Net:
    """The task Petri net of the streams (see the module docs).

    Raises
    ------
    TPNError
        When there is no symbol at all (nothing moved), or a stream starts or
        ends with a wait.
    """
    return construct(streams, tolerance=tolerance, fold=fold, name=name).to_net(name)


def construct(streams: dict[str, list[Symbol]] | StreamBundle, *, tolerance: float = 0.05,
              fold: bool = True, name: str = "task") -> TaskBuilder:
    """Algorithms 4.1-4.3 up to the net: what :func:`build_tpn` builds, still editable
    (merging grafts branches on it, learning adds DMPs); :meth:`TaskBuilder.to_net`
    makes the net."""
    bundle = streams if isinstance(streams, StreamBundle) else StreamBundle(streams)
    for comp, stream in bundle.streams.items():
        if stream and (stream[0].is_wait or stream[-1].is_wait):
            raise TPNError(f"the stream of {comp!r} must start and end with a move, not a wait")
    if len(bundle) == 0:
        raise TPNError("no component moved in the demonstration: there is no task to learn")
    b = _naive(bundle)
    _enforce_concurrency(b)
    if fold:
        b = _fold(b, tolerance, name)
    return b


def _to_net(b: TaskBuilder, name: str) -> Net:
    nb = NetBuilder(name)
    nb.colorset("Dur", DUR)
    names: dict[int, str] = {}
    k = 0
    for p in b.places:
        if p.deleted:
            continue
        if p.kind == "start":
            names[p.id] = "start"
            nb.place("start", color="Dur", tokens=[1.0], annotations={"kind": "start"})
            continue
        if p.kind == "count":
            names[p.id] = f"C{p.id}"
            nb.place(names[p.id], tokens=p.tokens, annotations={"kind": "count", **p.extra})
            continue
        if p.kind == "loop-value":
            names[p.id] = f"V{p.id}"
            nb.place(names[p.id], color="Dur", annotations={
                "kind": "loop-value", "loop": names[p.extra["loop_head"]]})
            continue
        assert p.symbol is not None
        names[p.id] = f"P{k}"
        k += 1
        s = p.symbol
        nb.place(names[p.id], color="Dur", annotations={
            "kind": p.kind, "component": s.component, "primitive": s.primitive,
            "goal": tuple(s.goal), "duration": s.duration, "start": s.start, "end": s.end,
            **p.extra})
    by_id = {p.id: p for p in b.places}
    j = 0
    for t in b.transitions:
        if t.deleted:
            continue
        tname = f"T{j}"
        j += 1
        main = [pid for pid in t.inputs if by_id[pid].kind in ("start", "ordinary", "auto")]
        if len(main) != 1:  # pragma: no cover - every transition leaves one symbol place
            raise TPNError(f"transition {tname} has {len(main)} symbol inputs")
        source = by_id[main[0]]
        options: dict[str, object] = {}
        if source.kind in ("ordinary", "auto") and source.is_wait:
            delay = t.delay if t.delay is not None else 0.0
            options["after"] = f"d * {_ratio(delay, source.duration)}"
        elif source.kind == "ordinary":
            options["on"] = end_event(names[source.id])
        annotations = ({"loop": t.loop} if t.loop else {}) | t.extra
        nb.transition(tname, annotations=annotations, priority=t.priority,
                      **options)  # type: ignore[arg-type]
        kept = [pid for pid in t.inputs if by_id[pid].kind == "loop-value"]
        for pid, taken in t.inputs.items():
            p = by_id[pid]
            if p.kind == "count":
                nb.arc(names[pid], tname, weight=taken)
            elif p.kind == "loop-value":
                nb.arc(names[pid], tname, inscription="h")
            elif taken == 1:
                nb.arc(names[pid], tname, inscription="d")
            else:  # the duration token and the zero-valued synchronization tokens
                nb.arc(names[pid], tname, inscription="d" + " ++ 0.0" * (taken - 1))
        for pid, zero in t.outputs.items():
            p = by_id[pid]
            if zero:
                nb.arc(tname, names[pid], inscription="0.0")
            elif kept and (pid in kept or pid == by_id[kept[0]].extra["loop_head"]):
                nb.arc(tname, names[pid], inscription="h")       # the loop's next pass
            elif p.kind == "loop-value":                        # entering the loop
                head = by_id[p.extra["loop_head"]]
                nb.arc(tname, names[pid],
                       inscription=f"d * {_ratio(head.duration, source.duration)}")
            else:
                nb.arc(tname, names[pid],
                       inscription=f"d * {_ratio(p.duration, source.duration)}")
    return nb.build()
