"""The main performance of several aligned demonstrations: each symbol the mean of
the demonstrations' symbols behind it, on one timeline (:mod:`petrikit.profiles.tpn.merge`).

A demonstration that took another path than the main one is later (or earlier) from
there on by the difference; :func:`time_shifts` finds those differences and
:func:`tau` takes them out of a demonstration's times before they are averaged.  Means
are exactly rounded sums (``math.fsum``): the same values in any order give the same
mean, so the result does not depend on the order of the demonstrations.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from petrikit.profiles.tpn.align import Aligned, Alternative, Unit
from petrikit.symbols import WAIT, Symbol

__all__ = ["EPS", "Item", "LoopProfile", "group_moves", "loop_profile", "main_path", "mean",
           "mean_goal", "std", "tau", "time_shifts", "with_waits"]

EPS = 1e-9


def mean(values: Sequence[float]) -> float:
    return math.fsum(values) / len(values)


def mean_goal(goals: Sequence[Sequence[float]]) -> tuple[float, ...]:
    return tuple(mean([g[k] for g in goals]) for k in range(len(goals[0])))


def std(values: Sequence[float]) -> float:
    m = mean(values)
    return math.sqrt(math.fsum((v - m) ** 2 for v in values) / len(values))


Shift = tuple[float, float, frozenset[str]]
"""``(at, amount, components)``: from ``at`` on, a demonstration is ``amount`` seconds
later than the main performance would be, in those components."""


def time_shifts(aligned: Mapping[str, Aligned], count: int, origins: Sequence[float]
                ) -> list[list[Shift]]:
    """Per demonstration, where it took longer than the main performance (every path off
    the main one counts, kept or dropped, and every loop with more passes) and in which
    components that time shows.

    An ornament of one component delays that component's later symbols.  Whether it
    delays the others too depends on the performer: one hand whose fingers are the
    components waits for the ornament; an arm and a gripper that move on their own do
    not.  So each shift reaches another component when that component's later common
    symbols in this demonstration are late, against the other demonstrations', by at
    least half the shift."""
    raw: list[list[tuple[float, float, str]]] = [[] for _ in range(count)]
    for c, a in aligned.items():
        n = len(a.core[0])
        for r, alternatives in enumerate(a.regions):
            if r == n:            # after the last common symbol: nothing of it follows
                continue
            main = alternatives[0]
            begin = [a.core[d][r - 1].end if r > 0 else origins[d] for d in range(count)]
            end = [a.core[d][r].start for d in range(count)]
            typical = mean([end[d] - begin[d] for d in main.demos])
            for alt in alternatives[1:]:
                for d in alt.demos:
                    raw[d].append((end[d], (end[d] - begin[d]) - typical, c))
        for k in range(n):          # loops with different numbers of passes
            units = [a.core[d][k] for d in range(count)]
            if len({u.passes for u in units}) > 1:
                profile = loop_profile(list(enumerate(units)))
                for d, u in enumerate(units):
                    raw[d].append((u.end, (u.end - u.start) - profile.span, c))
    return [[(at, amount, _reach(aligned, origins, d, at, amount, c))
             for at, amount, c in shifts] for d, shifts in enumerate(raw)]


def _reach(aligned: Mapping[str, Aligned], origins: Sequence[float], d: int, at: float,
           amount: float, origin: str) -> frozenset[str]:
    """The components a shift of demonstration ``d`` shows in (see :func:`time_shifts`)."""
    reached = {origin}
    others = [e for e in range(len(origins)) if e != d]
    if not others or abs(amount) <= EPS:
        return frozenset(reached)
    for c, a in aligned.items():
        if c == origin:
            continue
        late = [(a.core[d][k].start - origins[d])
                - mean([a.core[e][k].start - origins[e] for e in others])
                for k in range(len(a.core[0])) if a.core[d][k].start >= at - EPS]
        if late and sorted(late)[len(late) // 2] / amount >= 0.5:
            reached.add(c)
    return frozenset(reached)


def tau(shifts: list[Shift], t: float, component: str) -> float:
    """Time ``t`` of ``component`` in a demonstration, on the main performance's clock."""
    return t - sum(amount for at, amount, reach in shifts
                   if at <= t + EPS and component in reach)


@dataclass
class LoopProfile:
    """A loop whose numbers of passes differ, as the mean number of passes (rounded
    half up).  Pass ``k`` is timed by the demonstrations that made a pass ``k``: its
    start after the loop's, and each move's start and end after the pass's."""

    passes: int
    moves: list[tuple[float, float, tuple[float, ...], str, list[tuple[int, Symbol]]]]

    @property
    def span(self) -> float:
        return self.moves[-1][1]


def loop_profile(group: Sequence[tuple[int, Unit]]) -> LoopProfile:
    units = [u for _, u in group]
    length = len(units[0].moves) // units[0].passes
    passes = math.floor(mean([u.passes for u in units]) + 0.5)
    moves = []
    for k in range(passes):
        having = [(d, u) for d, u in group if u.passes > k]
        begin = mean([u.moves[k * length].start - u.start for _, u in having])
        for j in range(length):
            sources = [(d, u.moves[k * length + j]) for d, u in having]
            firsts = [u.moves[k * length].start for _, u in having]
            lo = begin + mean([s.start - f for (_, s), f in
                                        zip(sources, firsts, strict=True)])
            hi = begin + mean([s.end - f for (_, s), f in
                                        zip(sources, firsts, strict=True)])
            goal = mean_goal([s.goal for _, s in sources])
            moves.append((lo, max(lo, hi), goal, sources[0][1].primitive, sources))
    return LoopProfile(passes, moves)


@dataclass
class Item:
    """One symbol of the main performance and the demonstrations' symbols behind it."""

    symbol: Symbol
    sources: list[tuple[int, Symbol]] = field(default_factory=list)


def mean_move(component: str, sources: list[tuple[int, Symbol]],
               shifts: list[list[Shift]]) -> Item:
    first = sources[0][1]
    goal = mean_goal([s.goal for _, s in sources])
    start = mean([tau(shifts[d], s.start, component) for d, s in sources])
    end = mean([tau(shifts[d], s.end, component) for d, s in sources])
    return Item(Symbol(component, first.primitive, goal, start, max(end, start)), sources)


def group_moves(component: str, group: list[tuple[int, Unit]],
                 shifts: list[list[Shift]]) -> list[Item]:
    units = [u for _, u in group]
    if len({u.passes for u in units}) == 1:     # pass by pass (exactly one demonstration's)
        return [mean_move(component, [(d, u.moves[k]) for d, u in group], shifts)
                for k in range(len(units[0].moves))]
    profile = loop_profile(group)
    begin = mean([tau(shifts[d], u.start, component) for d, u in group])
    return [Item(Symbol(component, primitive, goal, begin + lo, begin + hi), list(sources))
            for lo, hi, goal, primitive, sources in profile.moves]


def in_order(items: list[Item]) -> list[Item]:
    """The items in the order the alignment gives, each starting no earlier than the one
    before it.  A mean start can come before the previous symbol's: the two means are
    taken over different demonstrations when only some have one of them (an ornament),
    and with noisy timing they cross.  Such a start moves to the previous one's (the
    item itself is updated: the plan refers to it)."""
    for before, item in itertools.pairwise(items):
        s = item.symbol
        if s.start < before.symbol.start:
            start = before.symbol.start
            item.symbol = Symbol(s.component, s.primitive, s.goal, start, max(s.end, start))
    return items


def with_waits(component: str, items: list[Item],
                waits: Mapping[tuple[int, str, float], Symbol],
                following: Mapping[tuple[int, str, float], Symbol]) -> list[Item]:
    """Waits between moves: a wait goes between two moves of the main performance when
    at least as many of the demonstrations that made those two moves one after the
    other waited between them as did not (with no such demonstration: when there is
    time between them).  Its spread is that of those waits."""
    out: list[Item] = []
    for a, b in zip(items, [*items[1:], None], strict=True):
        out.append(a)
        if b is None or b.symbol.start <= a.symbol.end + EPS:
            continue
        later = dict(b.sources)
        after, direct = [], 0
        for d, s in a.sources:
            nxt = following.get((d, component, s.start))
            if nxt is None or d not in later or nxt is not later[d]:
                continue
            w = waits.get((d, component, s.end))
            if w is None:
                direct += 1
            else:
                after.append((d, w))
        if direct > len(after):
            continue
        goal = (mean_goal([w.goal for _, w in after])
                if after else a.symbol.goal)
        out.append(Item(Symbol(component, WAIT, goal, a.symbol.end, b.symbol.start), after))
    return out


def main_path(aligned: Aligned, kept: list[list[Alternative]],
          shifts: list[list[Shift]], count: int
          ) -> tuple[list[list[Item]], list[list[Item]]]:
    """The main performance of one component, as its items per region and per core unit."""
    n = len(aligned.core[0])
    regions: list[list[Item]] = []
    cores: list[list[Item]] = []
    for r in range(n + 1):
        main = kept[r][0]
        items: list[Item] = []
        for j in range(len(main.labels)):
            items += group_moves(aligned.component, [(d, p[j]) for d, p in
                                                      zip(main.demos, main.paths, strict=True)],
                                  shifts)
        regions.append(items)
        if r < n:
            cores.append(group_moves(aligned.component,
                                      [(d, aligned.core[d][r]) for d in range(count)], shifts))
    return regions, cores


