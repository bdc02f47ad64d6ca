"""Which colors can ever reach each place: a fixed point over the colored net.

Start from the initial marking's colors; a transition's binding is *possible* when
each of its input tokens has a possible color (multiplicities, inhibitor arcs and
priorities ignored, which only adds bindings) and its guard holds; its outputs'
colors are then possible too.  Repeat until nothing new appears.

Every binding that fires in a reachable marking is possible (by induction on the
firing sequence), so an unfolding that lists only possible bindings has the same
reachable markings and the same firings as the whole one: it is exact, not an
approximation, and often far smaller.  The search for a transition's bindings is
the colored engine's own (:class:`petrikit.core.petri.semantics._BindingSearch`),
run on a marking where every possible color is present in abundance; a transition
is looked at again only when one of its input places gains a color.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from typing import Any, Protocol

import numpy as np

from petrikit.core.petri.colors import Multiset
from petrikit.core.petri.net import Net
from petrikit.errors import EvaluationError

__all__ = ["Flow", "possible_colors"]

_PLENTY = 1 << 62            # tokens of each possible color, more than any arc asks


class Budget(Protocol):
    """What the fixed point and the unfolding ask of a budget (``petrikit.analysis.Budget``
    is one)."""

    def exhausted(self) -> str | None: ...


class Flow:
    """Per place, the possible colors (``()`` stands for a plain place's token)."""

    def __init__(self, colors: list[set[Any]], steps: int) -> None:
        self.colors = colors
        self.steps = steps                    # bindings tried


class _Saturated:
    """What the binding search reads of a marking: every possible color, plenty of it."""

    def __init__(self, n: int, colored: list[bool]) -> None:
        self.pools: list[dict[Any, int]] = [{} for _ in range(n)]
        self.colored = [_Items(self.pools[p]) if colored[p] else None for p in range(n)]
        self.counts = np.zeros(n, dtype=np.int64)


class _Items:
    def __init__(self, pool: dict[Any, int]) -> None:
        self.pool = pool

    def items(self) -> Iterable[tuple[Any, int]]:
        return self.pool.items()


def possible_colors(net: Net, budget: Budget | None = None,
                    max_steps: int = 500_000) -> Flow | None:
    """The possible colors of each place of ``net`` (module docs), or None when the
    budget or ``max_steps`` bindings run out first (then every color is possible, as
    far as anyone may assume)."""
    from petrikit.core.petri.semantics import _BindingSearch

    n = len(net.places)
    colored = [not p.is_plain for p in net.places]
    sat = _Saturated(n, colored)
    colors: list[set[Any]] = [set() for _ in range(n)]
    m0 = net.initial_marking
    for p in range(n):
        if colored[p]:
            ms = m0.colored[p]
            for value, k in (ms.items() if ms is not None else ()):
                if k > 0:
                    colors[p].add(value)
                    sat.pools[p][value] = _PLENTY
        elif m0.counts[p] > 0:
            colors[p].add(())
            sat.counts[p] = _PLENTY
    members = [p.color for p in net.places]
    compiled = net.compiled
    readers: list[list[int]] = [[] for _ in range(n)]
    for ct in compiled:
        for p, _w in ct.inputs_plain:
            readers[p].append(ct.index)
        for p, *_rest in ct.inputs_colored:
            readers[p].append(ct.index)
    todo = deque(range(len(compiled)))
    queued = [True] * len(compiled)
    last: list[dict[int, int] | None] = [None] * len(compiled)
    found: list[list[Any]] = [list(c) for c in colors]      # each place's, in order found
    steps = 0
    while todo:
        t = todo.popleft()
        queued[t] = False
        ct = compiled[t]
        if ct.guard_constant is False or ct.fields:
            continue
        if any(sat.counts[p] == 0 for p, _w in ct.inputs_plain):
            continue
        grown: set[int] = set()
        check_guard = ct.guard is not None and ct.guard_constant is None
        try:
            for view in _views(ct, found, sat, last, t):
                search = _BindingSearch(net, view, ct, check_guard)
                for binding in search.search(0, {}):
                    steps += 1
                    if not steps & 1023 and (steps > max_steps or (
                            budget is not None and budget.exhausted())):
                        return None
                    _produce(ct, dict(binding), colors, found, sat, colored, grown, members)
        except EvaluationError:
            return None                 # the engine will say what is wrong, and where
        for p in grown:
            for u in readers[p]:
                if not queued[u]:
                    queued[u] = True
                    todo.append(u)
    return Flow(colors, steps)


class _View:
    """A saturated marking whose colored places offer the given colors only."""

    def __init__(self, sat: _Saturated, offered: dict[int, Iterable[Any]]) -> None:
        self.counts = sat.counts
        self.colored = list(sat.colored)
        for p, values in offered.items():
            self.colored[p] = _Items(dict.fromkeys(values, _PLENTY))


def _views(ct: Any, found: list[list[Any]], sat: _Saturated,
           last: list[dict[int, int] | None], t: int) -> list[Any]:
    """The markings to search for transition t's new bindings (semi-naive): the first
    time, every possible color; after that, for each input place in turn, only its
    colors new since t was last searched, with the places before it at their old
    colors and those after it at all of theirs, so that no binding is found twice.
    A place read by more than one term is searched whole (a binding may mix old
    and new colors there)."""
    places = [p for p, *_rest in ct.inputs_colored]
    terms = sum(len(entry[2]) for entry in ct.inputs_colored)
    now = {p: len(found[p]) for p in places}
    before = last[t]
    last[t] = now
    if before is None or terms != len(set(places)):
        return [sat]
    views = []
    ordered = list(dict.fromkeys(places))
    for i, p in enumerate(ordered):
        if now[p] == before[p]:
            continue
        offered: dict[int, Iterable[Any]] = {q: found[q][:before[q]] for q in ordered[:i]}
        offered[p] = found[p][before[p]:now[p]]
        views.append(_View(sat, offered))
    return views


def _produce(ct: Any, env: dict[str, Any], colors: list[set[Any]], found: list[list[Any]],
             sat: _Saturated, colored: list[bool], grown: set[int], members: list[Any]
             ) -> None:
    for p, _w in ct.outputs_plain:
        if () not in colors[p]:
            colors[p].add(())
            found[p].append(())
            sat.counts[p] = _PLENTY
            grown.add(p)
    for p, _w, evaluator, _arc in ct.outputs_colored:
        value = evaluator(env)
        produced = value.items() if isinstance(value, Multiset) else ((value, 1),)
        for v, k in produced:
            # a value outside the place's color set is an error when it fires, not a
            # color (the unfolding and the engine say so)
            if k > 0 and v not in colors[p] and members[p].contains(v):
                colors[p].add(v)
                found[p].append(v)
                if colored[p]:
                    sat.pools[p][v] = _PLENTY
                else:
                    sat.counts[p] = _PLENTY
                grown.add(p)
