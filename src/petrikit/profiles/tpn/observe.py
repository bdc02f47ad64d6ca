"""Goals that follow the world, and loops that end on an event (the thesis's future work:
"the movements are performed blindly").

With the engine's own means: a learned net that waits at its start for an observation
event with a payload, keeps the observed values as colored tokens, and makes the goals
of its moves expressions of them.

An observation rule reads ``EVENT(FIELD, ...): COMPONENT.DIM = EXPRESSION``, e.g.
``keyboard_offset(dx): arm.x = x + dx``: the ``x`` goal of every ``arm`` move is its
demonstrated value (named by the dimension, or ``goal``) plus the observed ``dx``.
:func:`observe` then

- puts, before the start transition, one transition per observed event, synchronized
  on it (``on keyboard_offset(dx)``), which keeps each field in a place of its own
  (``seen_keyboard_offset_dx``, color ``Seen``: any real);
- stores on each move place whose goal depends on an observation the goal as an
  expression, the demonstrated values filled in (``goal_expr = "(0.0709 + dx,
  8.1e-05)"``), and gives every transition that starts such a move a read arc on the
  places it needs (``seen_keyboard_offset_dx(dx)`` in and out), so that the firing
  binds ``dx``; the TPN controller evaluates the goal with that binding.

A branch choice ``BRANCH=EVENT`` (a branch of a merged net, by the name the merge
report gives it, e.g. ``arm:2.1``) takes that branch when ``EVENT`` has occurred
before the branch point, and the main path otherwise: the event (transition
``branch_choice_EVENT``) moves a token from ``armed_EVENT`` to ``chosen_EVENT``, which
the branch's first transition needs (and puts back) and which inhibits the main one.

A loop exit rule ``[COMPONENT=]EVENT`` makes the loops of a component (or all) repeat
until the event, instead of a fixed count: ``EVENT`` (transition ``loop_exit_EVENT``)
moves a token from ``armed_EVENT`` to ``stopped_EVENT``; the looping transition, which
no longer takes a count token, is inhibited by ``stopped_EVENT``, and the exit needs it
(and puts it back, for the other loops).  The pass under way is finished first: both stay
synchronized on the completion of the loop's last symbol.

>>> import numpy as np
>>> from petrikit.io.demo import Demonstration
>>> from petrikit.profiles.tpn.learn import learn
>>> t = np.linspace(0.0, 3.0, 301)
>>> x = np.interp(t, [0, 0.5, 1.0, 2.0, 2.5, 3.0], [0, 0, 1, 1, 0, 0])[:, None]
>>> demo = Demonstration(t, {"arm": x}, {"arm": ["x"]})
>>> net = observe(learn(demo), [parse_observation("shift(dx): arm.x = x + dx")],
...               dimensions=demo.dimensions)
>>> net.transition("observe_shift").trigger.event, net.place("P0").annotation("goal_expr")
('shift', '(1.0 + dx,)')
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

from petrikit.core.petri.colors import UNIT, ColorSet, RealColors
from petrikit.core.petri.expr import (
    Const,
    Name,
    Node,
    TupleExpr,
    compile_expression,
    parse_expression,
    substitute,
)
from petrikit.core.petri.net import Arc, Net, Place, Transition, Trigger
from petrikit.errors import ExpressionError, ObserveError

__all__ = ["BranchChoice", "LoopExit", "Observation", "ObserveError", "goal_evaluators",
           "observe", "parse_branch_choice", "parse_loop_exit", "parse_observation"]

SEEN = RealColors("Seen", None, None)
RESERVED = {"d", "goal"}
_RULE = re.compile(r"^\s*([A-Za-z_]\w*)\s*\(\s*([A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)*)\s*\)"
                   r"\s*:\s*([A-Za-z_]\w*)\.([A-Za-z_]\w*)\s*=\s*(.+?)\s*$")
_NAME = re.compile(r"^[A-Za-z_]\w*$")


@dataclass(frozen=True)
class Observation:
    """``EVENT(FIELDS): COMPONENT.DIM = EXPRESSION`` (see the module docs)."""

    event: str
    fields: tuple[str, ...]
    component: str
    dim: str
    expression: Node
    text: str


@dataclass(frozen=True)
class LoopExit:
    """Loops of ``component`` (``None``: every loop) end on ``event``."""

    event: str
    component: str | None = None


@dataclass(frozen=True)
class BranchChoice:
    """The branch named ``branch`` is taken when ``event`` has occurred."""

    branch: str
    event: str


def parse_branch_choice(text: str) -> BranchChoice:
    """Read ``BRANCH=EVENT``."""
    branch, eq, event = text.strip().rpartition("=")
    if not eq or not branch.strip() or not _NAME.match(event.strip()):
        raise ObserveError(f"{text!r}: write a branch choice as BRANCH=EVENT, e.g. "
                           "'arm:2.1=ornament' (branch names are in the merge report)")
    return BranchChoice(branch.strip(), event.strip())


def parse_observation(text: str) -> Observation:
    """Read ``EVENT(FIELD, ...): COMPONENT.DIM = EXPRESSION`` (a DSL expression)."""
    m = _RULE.match(text)
    if m is None:
        raise ObserveError(f"{text!r}: write an observation as EVENT(FIELD, ...): "
                           "COMPONENT.DIM = EXPRESSION, e.g. 'keyboard_offset(dx): arm.x = "
                           "x + dx'")
    event, fields_text, component, dim, expr_text = m.groups()
    fields = tuple(f.strip() for f in fields_text.split(","))
    if len(set(fields)) != len(fields):
        raise ObserveError(f"{text!r}: a field is named twice")
    bad = sorted(set(fields) & (RESERVED | {dim}))
    if bad:
        raise ObserveError(f"{text!r}: a field may not be called {bad[0]!r} (the name of "
                           "the duration, the demonstrated goal or the dimension)")
    try:
        expression = parse_expression(expr_text)
    except ExpressionError as err:
        raise ObserveError(f"{text!r}: {err}") from None
    unknown = sorted(expression.free_names() - set(fields) - {dim, "goal"})
    if unknown:
        raise ObserveError(f"{text!r}: {unknown[0]!r} is neither a field of {event} "
                           f"({', '.join(fields)}) nor the demonstrated {dim}")
    if not expression.free_names() & set(fields):
        raise ObserveError(f"{text!r}: the expression uses none of the fields of {event} "
                           f"({', '.join(fields)}), so the observation would change nothing")
    return Observation(event, fields, component, dim, expression, text.strip())


def parse_loop_exit(text: str) -> LoopExit:
    """Read ``EVENT`` or ``COMPONENT=EVENT``."""
    component, eq, event = text.strip().rpartition("=")
    for name in ([component] if eq else []) + [event]:
        if not _NAME.match(name.strip()):
            raise ObserveError(f"{text!r}: write a loop exit as EVENT or COMPONENT=EVENT")
    return LoopExit(event.strip(), component.strip() if eq else None)


@dataclass
class _Parts:
    """A net's objects, to edit before the net is made again with :class:`Net`: the one
    way from a net to a changed net, so that nothing a transition carries is lost."""

    places: list[Place]
    transitions: list[Transition]
    arcs: list[Arc]
    colorsets: dict[str, ColorSet]

    @classmethod
    def of(cls, net: Net) -> _Parts:
        return cls(list(net.places), list(net.transitions), list(net.arcs),
                   dict(net.colorsets))

    def build(self, net: Net) -> Net:
        return Net(net.name, tuple(self.places), tuple(self.transitions), tuple(self.arcs),
                   params=net.params, colorsets=self.colorsets, queries=net.queries)

    def place(self, name: str, color: ColorSet, tokens: int, **info: Any) -> None:
        self.places.append(Place(name, color, tokens, tuple(info.items())))

    def transition(self, name: str, trigger: Trigger, **info: Any) -> None:
        self.transitions.append(Transition(name, None, trigger, 0, tuple(info.items())))

    def arc(self, kind: Literal["input", "output", "inhibitor"], place: str, transition: str,
            inscription: Node | None = None) -> None:
        self.arcs.append(Arc(place, transition, kind, 1, inscription))

    def names(self) -> set[str]:
        return {p.name for p in self.places}


def _components(net: Net) -> list[str]:
    return list(dict.fromkeys(str(p.annotation("component")) for p in net.places
                              if p.annotation("kind") == "ordinary"))


def observe(net: Net, observations: Sequence[Observation] = (), *,
            dimensions: Mapping[str, Sequence[str]] | None = None,
            loop_exits: Sequence[LoopExit] = (),
            branch_events: Sequence[BranchChoice] = ()) -> Net:
    """``net`` with its goals following the observations and its loops ending on events
    (module docs).  ``dimensions`` names each component's goal dimensions (a
    demonstration's ``dimensions``); without it they are ``x0``, ``x1``, ...

    Raises
    ------
    ObserveError
        A rule names a component the net does not move, a dimension it does not have,
        an event the net already uses, or a loop exit for a component without a loop.
    """
    if "start" not in net.place_names:
        raise ObserveError(f"net {net.name!r} has no start place: not a task Petri net")
    components = _components(net)
    used_events = {str(t.trigger.event) for t in net.transitions if t.trigger.kind == "on"}
    parts = _Parts.of(net)
    if observations:
        _observe(net, parts, observations, components, dimensions or {}, used_events)
    for rule in loop_exits:
        _loop_exit(parts, rule, components, used_events)
    for choice in branch_events:
        _branch_event(parts, choice, used_events)
    return parts.build(net)


def _dims_of(net: Net, component: str, dimensions: Mapping[str, Sequence[str]]) -> list[str]:
    if component in dimensions:
        return list(dimensions[component])
    width = next(len(p.annotation("goal") or ()) for p in net.places
                 if p.annotation("component") == component)
    return [f"x{k}" for k in range(width)]


def _observe(net: Net, parts: _Parts,
             observations: Sequence[Observation], components: list[str],
             dimensions: Mapping[str, Sequence[str]], used_events: set[str]) -> None:
    events: dict[str, list[str]] = {}
    rules: dict[tuple[str, int], Observation] = {}
    for rule in observations:
        if rule.component not in components:
            raise ObserveError(f"{rule.text!r}: the net moves no component {rule.component!r} "
                               f"(it moves {', '.join(components)})")
        dims = _dims_of(net, rule.component, dimensions)
        if rule.dim not in dims:
            raise ObserveError(f"{rule.text!r}: component {rule.component!r} has dimensions "
                               f"{', '.join(dims)}, not {rule.dim!r}")
        if rule.event in used_events:
            raise ObserveError(f"{rule.text!r}: the net already uses the event {rule.event!r}")
        key = (rule.component, dims.index(rule.dim))
        if key in rules:
            raise ObserveError(f"{rule.text!r}: {rule.component}.{rule.dim} is already "
                               f"given by {rules[key].text!r}")
        rules[key] = rule
        for other, fs in events.items():
            clash = sorted(set(fs) & set(rule.fields)) if other != rule.event else []
            if clash:
                raise ObserveError(f"{rule.text!r}: the field {clash[0]!r} also comes from "
                                   f"{other}; a transition reading both would bind one "
                                   "variable twice, so name them apart")
        fields = events.setdefault(rule.event, [])
        fields += [f for f in rule.fields if f not in fields]
    parts.colorsets["Seen"] = SEEN
    seen = {(e, f): f"seen_{e}_{f}" for e, fs in events.items() for f in fs}
    for (e, f), place in seen.items():
        parts.place(place, SEEN, 0, kind="observation", event=e, field=f)
    # the chain of observations before the start transition
    start_outputs = {a.transition for a in parts.arcs if a.kind == "input"
                     and a.place == "start"}
    previous = "start"
    for e, fs in events.items():
        waiting = f"observed_{e}"
        parts.place(waiting, net.place("start").color, 0, kind="observed")
        name = f"observe_{e}"
        parts.transition(name, Trigger("on", event=e, fields=tuple(fs)), observe=e)
        parts.arc("input", previous, name, parse_expression("d"))
        parts.arc("output", waiting, name, parse_expression("d"))
        for f in fs:
            parts.arc("output", seen[(e, f)], name, Name(f))
        previous = waiting
    parts.arcs = [replace(a, place=previous) if a.kind == "input" and a.place == "start"
                  and a.transition in start_outputs else a for a in parts.arcs]
    # goals as expressions, and read arcs where a move starts
    starters: dict[str, list[str]] = {}
    for a in parts.arcs:
        if a.kind == "output":
            starters.setdefault(a.place, []).append(a.transition)
    reads: dict[str, set[tuple[str, str]]] = {}
    for i, place_obj in enumerate(parts.places):
        info = dict(place_obj.annotations)
        if info.get("kind") != "ordinary" or info.get("primitive") == "wait":
            continue
        component = str(info.get("component"))
        goal = tuple(float(g) for g in info.get("goal") or ())
        items: list[Node] = []
        needed: set[tuple[str, str]] = set()
        for k, value in enumerate(goal):
            given = rules.get((component, k))
            if given is None:
                items.append(Const(value))
                continue
            items.append(substitute(given.expression, {given.dim: value, "goal": value}))
            needed |= {(given.event, f) for f in given.expression.free_names()
                       if f in given.fields}
        if not needed:
            continue
        info["goal_expr"] = str(TupleExpr(tuple(items)))
        parts.places[i] = replace(place_obj, annotations=tuple(info.items()))
        for t in starters.get(place_obj.name, ()):
            reads.setdefault(t, set()).update(needed)
    for t, keys in reads.items():
        for event, field in sorted(keys):
            parts.arc("input", seen[(event, field)], t, Name(field))
            parts.arc("output", seen[(event, field)], t, Name(field))


def _loop_exit(parts: _Parts, rule: LoopExit, components: list[str],
               used_events: set[str]) -> None:
    if rule.component is not None and rule.component not in components:
        raise ObserveError(f"loop exit {rule.event!r}: the net moves no component "
                           f"{rule.component!r} (it moves {', '.join(components)})")
    if rule.event in used_events:
        raise ObserveError(f"loop exit {rule.event!r}: the net already uses that event")
    by_place = {p.name: dict(p.annotations) for p in parts.places}
    inputs: dict[str, list[tuple[str, int]]] = {}
    for k, a in enumerate(parts.arcs):
        if a.kind == "input":
            inputs.setdefault(a.transition, []).append((a.place, k))

    def source(t: str) -> str | None:
        main = [p for p, _ in inputs.get(t, ()) if by_place[p].get("kind") == "ordinary"]
        return main[0] if main else None

    roles = {t.name: t.annotation("loop") for t in parts.transitions}
    backs = [t for t, role in roles.items() if role == "back" and (
        rule.component is None
        or by_place.get(source(t) or "", {}).get("component") == rule.component)]
    if not backs:
        where = f"component {rule.component!r}" if rule.component else "the net"
        raise ObserveError(f"loop exit {rule.event!r}: {where} has no loop to end")
    if f"chosen_{rule.event}" in by_place:
        raise ObserveError(f"loop exit {rule.event!r}: the event already chooses a branch; "
                           "one occurrence cannot do both, use two events")
    armed, stopped = f"armed_{rule.event}", f"stopped_{rule.event}"
    _flag(parts, rule.event, armed, stopped, "loop-exit")
    drop: set[int] = set()
    for t in backs:
        tail = source(t)
        for place, k in inputs[t]:
            if by_place[place].get("kind") == "count":
                drop.add(k)
        parts.arc("inhibitor", stopped, t)
        for e in [x for x, role in roles.items() if role == "exit" and source(x) == tail]:
            parts.arc("input", stopped, e)
            parts.arc("output", stopped, e)
    parts.arcs = [a for k, a in enumerate(parts.arcs) if k not in drop]
    counts = {a.place for a in parts.arcs}
    parts.places = [p for p in parts.places
                    if p.annotation("kind") != "count" or p.name in counts]


def _flag(parts: _Parts, event: str, armed: str, flagged: str, kind: str) -> None:
    """``armed`` (one token) to ``flagged`` when ``event`` occurs (once)."""
    if armed in parts.names():
        return
    parts.place(armed, UNIT, 1, kind=kind, event=event)
    parts.place(flagged, UNIT, 0, kind=kind, event=event)
    key = kind.replace("-", "_")
    name = f"{key}_{event}"
    parts.transition(name, Trigger("on", event=event), **{key: event})
    parts.arc("input", armed, name)
    parts.arc("output", flagged, name)


def _branch_event(parts: _Parts, choice: BranchChoice, used_events: set[str]) -> None:
    firsts = [t.name for t in parts.transitions if t.annotation("branch") == choice.branch]
    if not firsts:
        known = sorted({str(t.annotation("branch")) for t in parts.transitions
                        if t.annotation("branch") is not None})
        raise ObserveError(f"branch choice {choice.branch!r}: the net has no such branch "
                           f"(its branches: {', '.join(known) or 'none'})")
    if choice.event in used_events:
        raise ObserveError(f"branch choice {choice.branch!r}: the net already uses the "
                           f"event {choice.event!r}")
    if f"stopped_{choice.event}" in parts.names():
        raise ObserveError(f"branch choice {choice.branch!r}: {choice.event!r} already ends "
                           "loops; one occurrence cannot do both, use two events")
    (first,) = firsts
    def origin(t: str) -> set[str]:
        return {a.place for a in parts.arcs if a.kind == "input" and a.transition == t}

    rivals = [t.name for t in parts.transitions
              if t.name != first and t.annotation("branch") is None
              and t.annotation("support") is not None and origin(t.name) == origin(first)]
    armed, chosen = f"armed_{choice.event}", f"chosen_{choice.event}"
    _flag(parts, choice.event, armed, chosen, "branch-choice")
    parts.arc("input", chosen, first)
    parts.arc("output", chosen, first)
    for t in rivals:
        parts.arc("inhibitor", chosen, t)


def goal_evaluators(net: Net) -> dict[str, Any]:
    """Per move place with a ``goal_expr``: a function from a firing's binding to the
    goal tuple (the TPN controller's).  A malformed expression is an ObserveError."""
    out: dict[str, Any] = {}
    for p in net.places:
        text = p.annotation("goal_expr")
        if text is None:
            continue
        try:
            evaluate = compile_expression(parse_expression(str(text)))
        except ExpressionError as err:
            raise ObserveError(f"place {p.name!r}: goal_expr {text!r}: {err}") from None
        out[p.name] = evaluate
    return out
