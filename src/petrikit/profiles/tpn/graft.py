"""Grafting the alternatives of a merge onto the main performance's task net: each a
branch in conflict with the main path, back into it (:mod:`petrikit.profiles.tpn.merge`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from petrikit.profiles.tpn.align import Aligned, Alternative
from petrikit.profiles.tpn.consensus import EPS, Item, mean, mean_goal, std
from petrikit.profiles.tpn.construct import TaskBuilder, TaskPlace
from petrikit.symbols import WAIT, Symbol

__all__ = ["Grafter", "NeedsUnfolded", "annotate", "annotate_counts", "between",
           "branch_chain"]


class NeedsUnfolded(Exception):
    """A branch touches a folded loop: build again without folding."""


def spread(values: Sequence[float]) -> dict[str, float]:
    return {"duration_std": std(values), "duration_min": min(values),
            "duration_max": max(values)}


def annotate(place: TaskPlace, item: Item, count: int) -> None:
    durations = [s.duration for _, s in item.sources]
    place.extra.update(spread(durations))
    goals = [s.goal for _, s in item.sources]
    place.extra["goal_std"] = tuple(std([g[k] for g in goals]) for k in range(len(goals[0])))
    demos = len({d for d, _ in item.sources})
    place.extra["demonstrations"] = demos
    place.extra["support"] = round(demos / count, 6)


class Grafter:
    def __init__(self, b: TaskBuilder, shaped: Callable[[TaskPlace, Item], None]) -> None:
        self.b = b
        self.shaped = shaped
        self.at = {(p.symbol.component, round(p.symbol.start, 9)): p for p in b.places
                   if not p.deleted and p.symbol is not None and p.kind != "auto"}

    def find(self, item: Item) -> TaskPlace | None:
        """The place built for a symbol of the main performance (by component and start:
        within a component no two symbols start together), if it was not folded away."""
        return self.at.get((item.symbol.component, round(item.symbol.start, 9)))

    def place_of(self, item: Item) -> TaskPlace:
        """As :meth:`find`, for a branch to attach to: not inside a folded loop."""
        p = self.find(item)
        if p is None or p.loop is not None:
            raise NeedsUnfolded
        return p

    def name_of(self, item: Item) -> str:
        """The place's name in the built net (the order :meth:`TaskBuilder.to_net` names them)."""
        target = self.find(item)
        k = 0
        for p in self.b.places:
            if p.deleted or p.kind in ("start", "count", "loop-value"):
                continue
            if p is target:
                return f"P{k}"
            k += 1
        return "a folded loop"

    def main_outputs(self, p: TaskPlace) -> list[Any]:
        outs = [t for t in self.b.output_transitions(p) if "branch" not in t.extra]
        if len(outs) > 1:
            raise NeedsUnfolded
        return outs

    def main_output(self, p: TaskPlace) -> Any:
        """The transition leaving ``p`` on the main path; the end of a stream gets one
        that ends it, so that going on in a branch is a choice, not a certainty."""
        outs = self.main_outputs(p)
        if outs:
            return outs[0]
        t = self.b.transition()
        t.inputs[p.id] = 1
        return t

    def graft(self, chain: list[Item], before: Item, after: list[Item],
              rejoin: Item | None, alt: Alternative, name: str, support: float) -> None:
        """``chain`` (the alternative's symbols) from ``before``'s place, instead of
        ``after`` (the main symbols it replaces), into ``rejoin``'s place."""
        b = self.b
        origin = self.place_of(before)
        bypassed = [self.main_output(origin)]
        for item in after:
            bypassed += self.main_outputs(self.place_of(item))
        successors = {self.place_of(i).id for i in after}
        target = self.place_of(rejoin) if rejoin is not None else None
        if target is not None:
            successors.add(target.id)
        places = []
        for item in chain:
            p = b.place("ordinary", item.symbol, item.symbol.component)
            p.extra.update({"branch": name, "support": support,
                            "demonstrations": len(alt.demos)})
            self.shaped(p, item)
            places.append(p)
        first = b.transition()
        first.inputs[origin.id] = 1
        first.extra.update({"branch": name, "support": support, "weight": support})
        first.outputs.update({p: z for p, z in bypassed[0].outputs.items()
                              if p not in successors})
        last = first
        for p in places:
            last.outputs[p.id] = False
            t = b.transition()
            t.inputs[p.id] = 1
            if p.is_wait:
                assert p.symbol is not None
                t.delay = p.symbol.duration
            last = t
        if target is not None:
            last.outputs[target.id] = False
        for t in bypassed[1:]:
            last.outputs.update({p: z for p, z in t.outputs.items() if p not in successors})


def branch_chain(aligned: Aligned, r: int, alt: Alternative, before: Item,
                  wait_at_end: bool) -> list[Item]:
    """The alternative's moves and waits, timed from the end of ``before`` by the mean
    offsets of the demonstrations that took it."""
    c = aligned.component
    moves_of = [[s for u in path for s in u.moves] for path in alt.paths]
    origin = [aligned.core[d][r - 1].end for d in alt.demos]
    width = len(moves_of[0])
    items: list[Item] = []
    for j in range(width):
        sources = [(d, moves[j]) for d, moves in zip(alt.demos, moves_of, strict=True)
                   if j < len(moves)]
        begins = [s.start - origin[alt.demos.index(d)] for d, s in sources]
        ends = [s.end - origin[alt.demos.index(d)] for d, s in sources]
        goal = mean_goal([s.goal for _, s in sources])
        start = before.symbol.end + mean(begins)
        end = before.symbol.end + mean(ends)
        items.append(Item(Symbol(c, sources[0][1].primitive, goal, start, max(start, end)),
                           sources))
    out: list[Item] = []
    previous = before
    for item in items:
        if item.symbol.start > previous.symbol.end + EPS:
            out.append(Item(Symbol(c, WAIT, previous.symbol.goal, previous.symbol.end,
                                    item.symbol.start)))
        out.append(item)
        previous = item
    if wait_at_end and r < len(aligned.core[0]):
        rest = mean([aligned.core[d][r].start - o
                              for d, o in zip(alt.demos, origin, strict=True)])
        end = before.symbol.end + rest
        if end > previous.symbol.end + EPS:
            out.append(Item(Symbol(c, WAIT, previous.symbol.goal, previous.symbol.end, end)))
    return out


def annotate_counts(b: TaskBuilder, aligned: Mapping[str, Aligned],
                     plan: Mapping[str, tuple[list[list[Item]], list[list[Item]]]]) -> None:
    """A folded loop's count place gets the spread of the demonstrations' passes
    (``passes_mean``, ``passes_min``, ``passes_max``)."""
    spans: list[tuple[str, float, float, list[int]]] = []
    for c, a in aligned.items():
        for k, items in enumerate(plan[c][1]):
            passes = [a.core[d][k].passes for d in range(len(a.core))]
            if max(passes) > 1:
                spans.append((c, items[0].symbol.start, items[-1].symbol.end, passes))
    by_id = {p.id: p for p in b.places}
    for t in b.transitions:
        if t.deleted or t.loop != "back":
            continue
        heads = [by_id[q].symbol for q in t.outputs if by_id[q].symbol is not None]
        found = [passes for c, lo, hi, passes in spans for h in heads
                 if h is not None and h.component == c and lo - EPS <= h.start <= hi + EPS]
        if not found:
            continue
        for q in t.inputs:
            if by_id[q].kind == "count":
                by_id[q].extra.update(passes_mean=mean(found[0]), passes_min=min(found[0]),
                                      passes_max=max(found[0]))


def between(items: list[Item], before: Item, stop: Item | None) -> list[Item]:
    i = items.index(before)
    j = items.index(stop) if stop is not None else len(items)
    return items[i + 1:j]
