"""Several demonstrations of one task, one task Petri net (the thesis's future work: "no
PbD approach can be considered successful without generalizing upon demonstrations").

:func:`merge_streams` takes the symbol streams of N demonstrations (:func:`learn_many`
segments them first) and:

1. lines them up, component by component (:mod:`petrikit.profiles.tpn.align`: goals
   clustered within a tolerance, loops compressed, a star alignment);
2. keeps, between two symbols that every demonstration has, each distinct path as an
   alternative with its *support*, the fraction of demonstrations that took it; those
   under ``min_support`` are dropped and reported;
3. builds the *main* performance, the most supported path everywhere, each symbol with
   the mean goal and the mean start and end over the demonstrations that have it, and
   each loop with the mean number of passes (rounded half up); spreads go into the
   places' annotations (``duration_std``, ``duration_min``, ``duration_max``,
   ``goal_std``, ``support``, ``demonstrations``);
4. learns the task net of the main performance as one demonstration is learned
   (Algorithms 4.1-4.3), then grafts every other alternative as a branch: a transition
   in conflict with the main one, synchronized on the same completion, whose
   annotations are ``branch``, ``support`` and ``weight`` (the main transition gets
   ``support`` and ``weight`` too).  The ``first`` policy (and the TPN controller's
   default, ``loop-first``) takes the most supported; ``weighted`` draws by support.

Times.  A demonstration that took another path than the main one is later (or earlier)
from there on by the difference; before its times are averaged that difference is
taken out, so that the main performance keeps its own timing.  This treats an optional
part as time inserted into the whole performance, as an added ornament is.  Ties: the
centre of the alignment, and the main path between equally supported ones, go to the
earlier demonstration; apart from ties the result does not depend on the order of the
demonstrations.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from petrikit.core.petri.net import Net
from petrikit.io.demo import Demonstration
from petrikit.profiles.tpn.align import Aligned, Alternative, MergeError, Unit, align
from petrikit.profiles.tpn.construct import _Builder, _construct, _Place, _to_net
from petrikit.symbols import WAIT, Symbol

if TYPE_CHECKING:
    from petrikit.primitives import Shape

__all__ = [
    "DEFAULT_MIN_SUPPORT",
    "MIN_ALIGNED",
    "MergeError",
    "Merged",
    "learn_many",
    "merge_streams",
]

DEFAULT_MIN_SUPPORT = 0.25
"""Alternatives taken by fewer than a quarter of the demonstrations are dropped: with
four or more demonstrations, one odd demonstration does not make a branch."""

DEFAULT_GOAL_TOLERANCE = 0.1
"""Goals within a tenth of the component's range of goals are one symbol, unless the
user says otherwise: a robot's repeated moves to one place scatter by a few percent."""

MIN_ALIGNED = 0.5
"""At least half of a component's symbols must line up in every demonstration, or the
demonstrations are taken to show different tasks."""

EPS = 1e-9

ShapeOf = Callable[[int, Symbol], "Shape | None"]


@dataclass
class Merged:
    """The merged task net and what the merge found (``report``, JSON-ready)."""

    net: Net
    report: dict[str, Any]

    def lines(self) -> list[str]:
        """The report as text, for the command line."""
        r = self.report
        out = [f"{r['demonstrations']} demonstrations merged"
               + ("" if r["folded"] else " (loops not folded: a branch lies in one)")]
        for c, info in r["components"].items():
            out.append(f"  {c}: {info['symbols']} distinct symbols within goal tolerance "
                       f"{info['goal_tolerance']:.4g}; {info['aligned']} aligned in every "
                       f"demonstration (centre: {info['centre']})")
        for loop in r["loops"]:
            out.append(f"  loop of {loop['component']}: passes {loop['passes']} -> "
                       f"{loop['count']}")
        for b in r["branches"]:
            verdict = "kept" if b["kept"] else f"dropped ({b['reason']})"
            where = f"after {b['after']}" if b["after"] else "at the start"
            named = f" {b['branch']}" if b.get("branch") else ""
            out.append(f"  branch{named} of {b['component']} {where}: "
                       f"{b['path'] or 'skip'}, support {b['support']:.2f} "
                       f"({', '.join(b['sources'])}): {verdict}")
        return out


# ---------------------------------------------------------------- averages
# exactly rounded sums (math.fsum): the same values in any order give the same mean, so
# the merged net does not depend on the order of the demonstrations


def _mean(values: Sequence[float]) -> float:
    return math.fsum(values) / len(values)


def _mean_goal(goals: Sequence[Sequence[float]]) -> tuple[float, ...]:
    return tuple(_mean([g[k] for g in goals]) for k in range(len(goals[0])))


def _std(values: Sequence[float]) -> float:
    m = _mean(values)
    return math.sqrt(math.fsum((v - m) ** 2 for v in values) / len(values))


# ---------------------------------------------------------------- checks


def _check_runs(runs: Sequence[Mapping[str, Sequence[Symbol]]], sources: Sequence[str]) -> None:
    if not runs:
        raise MergeError("no demonstrations to merge")
    for run, source in zip(runs[1:], sources[1:], strict=True):
        if set(run) != set(runs[0]):
            extra, missing = sorted(set(run) - set(runs[0])), sorted(set(runs[0]) - set(run))
            raise MergeError(f"{source} has other components than {sources[0]}"
                             + (f"; it adds {', '.join(extra)}" if extra else "")
                             + (f"; it lacks {', '.join(missing)}" if missing else ""))
    for run, source in zip(runs, sources, strict=True):
        if not any(run.values()):
            raise MergeError(f"{source} is empty: no component moves in it")
        for c, stream in run.items():
            for s in stream:
                if not all(math.isfinite(g) for g in s.goal):
                    raise MergeError(f"{source}: component {c!r} has a goal that is not a "
                                     f"number ({s.goal}) at t={s.start:g}")
    moving = [{c for c, s in run.items() if s} for run in runs]
    every = set.intersection(*moving)
    some = set.union(*moving)
    if some != every:
        c = min(some - every)
        has = [src for src, m in zip(sources, moving, strict=True) if c in m]
        lacks = [src for src, m in zip(sources, moving, strict=True) if c not in m]
        raise MergeError(f"component {c!r} moves in {', '.join(has)} but not in "
                         f"{', '.join(lacks)}: merged demonstrations must move the same "
                         "components (for MIDI, group the keys into components with the "
                         "midi-notes 'groups' option)")


def _goal_tolerances(runs: Sequence[Mapping[str, Sequence[Symbol]]],
                     given: float | Mapping[str, float] | None) -> dict[str, float]:
    """The user's, or DEFAULT_GOAL_TOLERANCE of the component's range of goals."""
    out: dict[str, float] = {}
    unknown = sorted(set(given) - set(runs[0]) - {"*"}) if isinstance(given, Mapping) else []
    if unknown:
        raise MergeError(f"a goal tolerance is given for {', '.join(unknown)}, which no "
                         f"demonstration moves (components: {', '.join(runs[0])})")
    for c in runs[0]:
        if isinstance(given, Mapping) and (c in given or "*" in given):
            out[c] = float(given[c] if c in given else given["*"])
        elif isinstance(given, int | float):
            out[c] = float(given)
        else:
            goals = [s.goal for run in runs for s in run[c] if not s.is_wait]
            widths = {len(g) for g in goals}
            spread = (float(np.ptp(np.asarray(goals, dtype=float), axis=0).max())
                      if goals and len(widths) == 1 else 0.0)
            out[c] = max(DEFAULT_GOAL_TOLERANCE * spread, EPS)
        if not (math.isfinite(out[c]) and out[c] > 0):
            raise MergeError(f"the goal tolerance of {c!r} must be a positive number, "
                             f"got {out[c]!r}")
    return out


def _describe(aligned: Aligned, label: Hashable) -> str:
    if isinstance(label, tuple) and label and label[0] == "loop":
        return "(" + " ".join(_describe(aligned, x) for x in label[1]) + ")*"
    goal = aligned.clusters.get(label)
    shown = "" if goal is None else "@" + ",".join(f"{v:.3g}" for v in goal)
    return f"{label[0]}{shown}" if isinstance(label, tuple) else str(label)


def _check_aligned(aligned: Mapping[str, Aligned], sources: Sequence[str]) -> None:
    for c, a in aligned.items():
        longest = max(len(u) for u in a.units)
        if len(a.core[0]) < MIN_ALIGNED * longest:
            shown = "; ".join(f"{src}: " + " ".join(_describe(a, u.label) for u in us)
                              for src, us in zip(sources, a.units, strict=True))
            raise MergeError(
                f"the demonstrations do not show the same task: of the up to {longest} "
                f"symbols of component {c!r}, {len(a.core[0])} line up in all of them (at "
                f"least half must). Its symbols: {shown}. A larger goal tolerance merges "
                "goals that are close")


# ---------------------------------------------------------------- times


def _shifts(aligned: Mapping[str, Aligned], count: int, origins: Sequence[float]
            ) -> list[list[tuple[float, float]]]:
    """Per demonstration, ``(at, amount)``: from ``at`` on it is ``amount`` seconds later
    than the main performance would be (every path off the main one counts, kept or
    dropped)."""
    shifts: list[list[tuple[float, float]]] = [[] for _ in range(count)]
    for a in aligned.values():
        n = len(a.core[0])
        for r, alternatives in enumerate(a.regions):
            if r == n:            # after the last common symbol: nothing of it follows
                continue
            main = alternatives[0]
            begin = [a.core[d][r - 1].end if r > 0 else origins[d] for d in range(count)]
            end = [a.core[d][r].start for d in range(count)]
            typical = _mean([end[d] - begin[d] for d in main.demos])
            for alt in alternatives[1:]:
                for d in alt.demos:
                    shifts[d].append((end[d], (end[d] - begin[d]) - typical))
        for k in range(n):          # loops with different numbers of passes
            units = [a.core[d][k] for d in range(count)]
            if len({u.passes for u in units}) > 1:
                profile = _loop_profile(list(enumerate(units)))
                for d, u in enumerate(units):
                    shifts[d].append((u.end, (u.end - u.start) - profile.span))
    return shifts


def _tau(shifts: list[tuple[float, float]], t: float) -> float:
    return t - sum(amount for at, amount in shifts if at <= t + EPS)


@dataclass
class _LoopProfile:
    """A loop whose numbers of passes differ, as the mean number of passes (rounded
    half up).  Pass ``k`` is timed by the demonstrations that made a pass ``k``: its
    start after the loop's, and each move's start and end after the pass's."""

    passes: int
    moves: list[tuple[float, float, tuple[float, ...], str, list[tuple[int, Symbol]]]]

    @property
    def span(self) -> float:
        return self.moves[-1][1]


def _loop_profile(group: Sequence[tuple[int, Unit]]) -> _LoopProfile:
    units = [u for _, u in group]
    length = len(units[0].moves) // units[0].passes
    passes = math.floor(_mean([u.passes for u in units]) + 0.5)
    moves = []
    for k in range(passes):
        having = [(d, u) for d, u in group if u.passes > k]
        begin = _mean([u.moves[k * length].start - u.start for _, u in having])
        for j in range(length):
            sources = [(d, u.moves[k * length + j]) for d, u in having]
            firsts = [u.moves[k * length].start for _, u in having]
            lo = begin + _mean([s.start - f for (_, s), f in
                                        zip(sources, firsts, strict=True)])
            hi = begin + _mean([s.end - f for (_, s), f in
                                        zip(sources, firsts, strict=True)])
            goal = _mean_goal([s.goal for _, s in sources])
            moves.append((lo, max(lo, hi), goal, sources[0][1].primitive, sources))
    return _LoopProfile(passes, moves)


# ---------------------------------------------------------------- the main performance


@dataclass
class _Item:
    """One symbol of the main performance and the demonstrations' symbols behind it."""

    symbol: Symbol
    sources: list[tuple[int, Symbol]] = field(default_factory=list)


def _mean_move(component: str, sources: list[tuple[int, Symbol]],
               shifts: list[list[tuple[float, float]]]) -> _Item:
    first = sources[0][1]
    goal = _mean_goal([s.goal for _, s in sources])
    start = _mean([_tau(shifts[d], s.start) for d, s in sources])
    end = _mean([_tau(shifts[d], s.end) for d, s in sources])
    return _Item(Symbol(component, first.primitive, goal, start, max(end, start)), sources)


def _group_moves(component: str, group: list[tuple[int, Unit]],
                 shifts: list[list[tuple[float, float]]]) -> list[_Item]:
    units = [u for _, u in group]
    if len({u.passes for u in units}) == 1:     # pass by pass (exactly one demonstration's)
        return [_mean_move(component, [(d, u.moves[k]) for d, u in group], shifts)
                for k in range(len(units[0].moves))]
    profile = _loop_profile(group)
    begin = _mean([_tau(shifts[d], u.start) for d, u in group])
    return [_Item(Symbol(component, primitive, goal, begin + lo, begin + hi), list(sources))
            for lo, hi, goal, primitive, sources in profile.moves]


def _with_waits(component: str, items: list[_Item],
                waits: Mapping[tuple[int, str, float], Symbol],
                following: Mapping[tuple[int, str, float], Symbol]) -> list[_Item]:
    """Waits between moves: a wait goes between two moves of the main performance when
    at least as many of the demonstrations that made those two moves one after the
    other waited between them as did not (with no such demonstration: when there is
    time between them).  Its spread is that of those waits."""
    out: list[_Item] = []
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
        goal = (_mean_goal([w.goal for _, w in after])
                if after else a.symbol.goal)
        out.append(_Item(Symbol(component, WAIT, goal, a.symbol.end, b.symbol.start), after))
    return out


def _main(aligned: Aligned, kept: list[list[Alternative]],
          shifts: list[list[tuple[float, float]]], count: int
          ) -> tuple[list[list[_Item]], list[list[_Item]]]:
    """The main performance of one component, as its items per region and per core unit."""
    n = len(aligned.core[0])
    regions: list[list[_Item]] = []
    cores: list[list[_Item]] = []
    for r in range(n + 1):
        main = kept[r][0]
        items: list[_Item] = []
        for j in range(len(main.labels)):
            items += _group_moves(aligned.component, [(d, p[j]) for d, p in
                                                      zip(main.demos, main.paths, strict=True)],
                                  shifts)
        regions.append(items)
        if r < n:
            cores.append(_group_moves(aligned.component,
                                      [(d, aligned.core[d][r]) for d in range(count)], shifts))
    return regions, cores


# ---------------------------------------------------------------- grafting branches


class _NeedsUnfolded(Exception):
    """A branch touches a folded loop: build again without folding."""


def _spread(values: Sequence[float]) -> dict[str, float]:
    return {"duration_std": _std(values), "duration_min": min(values),
            "duration_max": max(values)}


def _annotate(place: _Place, item: _Item, count: int) -> None:
    durations = [s.duration for _, s in item.sources]
    place.extra.update(_spread(durations))
    goals = [s.goal for _, s in item.sources]
    place.extra["goal_std"] = tuple(_std([g[k] for g in goals]) for k in range(len(goals[0])))
    demos = len({d for d, _ in item.sources})
    place.extra["demonstrations"] = demos
    place.extra["support"] = round(demos / count, 6)


class _Grafter:
    def __init__(self, b: _Builder, shaped: Callable[[_Place, _Item], None]) -> None:
        self.b = b
        self.shaped = shaped
        self.at = {(p.symbol.component, round(p.symbol.start, 9)): p for p in b.places
                   if not p.deleted and p.symbol is not None and p.kind != "auto"}

    def place_of(self, item: _Item) -> _Place:
        p = self.at.get((item.symbol.component, round(item.symbol.start, 9)))
        if p is None or p.loop is not None:
            raise _NeedsUnfolded
        return p

    def main_outputs(self, p: _Place) -> list[Any]:
        outs = [t for t in self.b.output_transitions(p) if "branch" not in t.extra]
        if len(outs) > 1:
            raise _NeedsUnfolded
        return outs

    def main_output(self, p: _Place) -> Any:
        """The transition leaving ``p`` on the main path; the end of a stream gets one
        that ends it, so that going on in a branch is a choice, not a certainty."""
        outs = self.main_outputs(p)
        if outs:
            return outs[0]
        t = self.b.transition()
        t.inputs[p.id] = 1
        return t

    def graft(self, chain: list[_Item], before: _Item, after: list[_Item],
              rejoin: _Item | None, alt: Alternative, name: str, support: float) -> None:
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


def _branch_chain(aligned: Aligned, r: int, alt: Alternative, before: _Item,
                  wait_at_end: bool) -> list[_Item]:
    """The alternative's moves and waits, timed from the end of ``before`` by the mean
    offsets of the demonstrations that took it."""
    c = aligned.component
    moves_of = [[s for u in path for s in u.moves] for path in alt.paths]
    origin = [aligned.core[d][r - 1].end for d in alt.demos]
    width = len(moves_of[0])
    items: list[_Item] = []
    for j in range(width):
        sources = [(d, moves[j]) for d, moves in zip(alt.demos, moves_of, strict=True)
                   if j < len(moves)]
        begins = [s.start - origin[alt.demos.index(d)] for d, s in sources]
        ends = [s.end - origin[alt.demos.index(d)] for d, s in sources]
        goal = _mean_goal([s.goal for _, s in sources])
        start = before.symbol.end + _mean(begins)
        end = before.symbol.end + _mean(ends)
        items.append(_Item(Symbol(c, sources[0][1].primitive, goal, start, max(start, end)),
                           sources))
    out: list[_Item] = []
    previous = before
    for item in items:
        if item.symbol.start > previous.symbol.end + EPS:
            out.append(_Item(Symbol(c, WAIT, previous.symbol.goal, previous.symbol.end,
                                    item.symbol.start)))
        out.append(item)
        previous = item
    if wait_at_end and r < len(aligned.core[0]):
        rest = _mean([aligned.core[d][r].start - o
                              for d, o in zip(alt.demos, origin, strict=True)])
        end = before.symbol.end + rest
        if end > previous.symbol.end + EPS:
            out.append(_Item(Symbol(c, WAIT, previous.symbol.goal, previous.symbol.end, end)))
    return out


# ---------------------------------------------------------------- the whole


def merge_streams(runs: Sequence[Mapping[str, Sequence[Symbol]]], *, name: str = "task",
                  tolerance: float = 0.05,
                  goal_tolerance: float | Mapping[str, float] | None = None,
                  min_support: float = DEFAULT_MIN_SUPPORT, fold: bool = True,
                  sources: Sequence[str] | None = None,
                  origins: Sequence[float] | None = None,
                  shape_of: ShapeOf | None = None) -> Merged:
    """One task net from the symbol streams of several demonstrations (module docs).

    ``goal_tolerance``: how close two goals must be to be the same symbol, one number or
    one per component (``"*"``: the others) (default: :data:`DEFAULT_GOAL_TOLERANCE` of the component's range of goals); ``tolerance``
    is :func:`~petrikit.profiles.tpn.construct.build_tpn`'s, for folding loops;
    ``sources`` names the demonstrations in messages and the report; ``shape_of(d,
    symbol)``, when given, is the DMP of demonstration ``d``'s segment of a move, and
    each move place stores the mean of its segments' (:func:`learn_many` with ``dmp``).

    Raises
    ------
    MergeError
        No demonstrations, an empty one, a goal that is not a number, components that
        move in some demonstrations only, or demonstrations that do not line up (see
        :data:`MIN_ALIGNED`).
    """
    count = len(runs)
    sources = list(sources or [f"demonstration {i + 1}" for i in range(count)])
    if len(sources) != count:
        raise MergeError(f"{len(sources)} names for {count} demonstrations")
    if not (isinstance(min_support, int | float) and 0 <= min_support <= 1):
        raise MergeError(f"min_support must lie between 0 and 1, got {min_support!r}")
    _check_runs(runs, sources)
    moving = [c for c in runs[0] if runs[0][c]]
    runs = [{c: list(run[c]) for c in moving} for run in runs]
    tolerances = _goal_tolerances(runs, goal_tolerance)
    aligned = align(runs, tolerances)
    _check_aligned(aligned, sources)
    report: dict[str, Any] = {"demonstrations": count, "sources": sources,
                              "min_support": min_support, "components": {}, "branches": [],
                              "loops": [], "folded": fold}
    kept: dict[str, list[list[Alternative]]] = {}
    for c, a in aligned.items():
        report["components"][c] = {"goal_tolerance": tolerances[c],
                                   "symbols": len(a.clusters), "aligned": len(a.core[0]),
                                   "centre": sources[a.centre]}
        kept[c] = [[alt for k, alt in enumerate(region)
                    if k == 0 or len(alt.demos) / count >= min_support - EPS]
                   for region in a.regions]
    starts = origins or [min(s.start for st in run.values() for s in st) for run in runs]
    shifts = _shifts(aligned, count, starts)
    waits = {(d, c, s.start): s for d, run in enumerate(runs) for c, st in run.items()
             for s in st if s.is_wait}
    following: dict[tuple[int, str, float], Symbol] = {}
    for d, run in enumerate(runs):
        for c, st in run.items():
            moves = [s for s in st if not s.is_wait]
            following.update({(d, c, x.start): y for x, y in itertools.pairwise(moves)})
    plan = {c: _main(a, kept[c], shifts, count) for c, a in aligned.items()}
    streams: dict[str, list[Symbol]] = {}
    flat: dict[str, list[_Item]] = {}
    for c, (regions, cores) in plan.items():
        items = [x for r, region in enumerate(regions)
                 for x in region + (cores[r] if r < len(cores) else [])]
        flat[c] = _with_waits(c, items, waits, following)
        streams[c] = [x.symbol for x in flat[c]]
    for c, a in aligned.items():
        for k in range(len(a.core[0])):
            units_k = [a.core[d][k] for d in range(count)]
            if units_k[0].passes > 1:
                passes = [u.passes for u in units_k]
                report["loops"].append({"component": c, "passes": passes,
                                        "count": math.floor(_mean(passes) + 0.5)})
    try:
        b = _assemble(streams, flat, plan, aligned, kept, tolerance, fold, name, count,
                      report, shape_of)
    except _NeedsUnfolded:
        report["folded"] = False
        report["branches"] = []
        try:
            b = _assemble(streams, flat, plan, aligned, kept, tolerance, False, name, count,
                          report, shape_of)
        except _NeedsUnfolded:     # pragma: no cover - every symbol has its own place
            raise MergeError("a branch could not be attached to the main path (two "
                             "symbols of one component start at the same time); a "
                             "larger --min-support drops it") from None
    return Merged(_to_net(b, name), report)


def _assemble(streams: dict[str, list[Symbol]], flat: dict[str, list[_Item]],
              plan: Mapping[str, tuple[list[list[_Item]], list[list[_Item]]]],
              aligned: Mapping[str, Aligned], kept: Mapping[str, list[list[Alternative]]],
              tolerance: float, fold: bool, name: str, count: int,
              report: dict[str, Any], shape_of: ShapeOf | None) -> _Builder:
    b = _construct(streams, tolerance, fold, name)

    def shaped(place: _Place, item: _Item) -> None:
        """The mean DMP of the demonstrated segments behind a move."""
        if shape_of is None or item.symbol.is_wait:
            return
        from petrikit.primitives import average

        shapes = [x for x in (shape_of(d, s) for d, s in item.sources) if x is not None]
        if shapes and len({x.dims for x in shapes}) == 1:
            place.extra.update(average(shapes).annotations())

    grafter = _Grafter(b, shaped)
    for c, items in flat.items():
        for item in items:
            p = grafter.at.get((c, round(item.symbol.start, 9)))
            if p is not None and item.sources:
                _annotate(p, item, count)
                shaped(p, item)
    _annotate_counts(b, grafter, aligned, plan)
    for c, a in aligned.items():
        cores = plan[c][1]
        n = len(a.core[0])
        for r, region in enumerate(a.regions):
            main_support = len(region[0].demos) / count
            for k, alt in enumerate(region[1:], start=1):
                support = len(alt.demos) / count
                entry: dict[str, Any] = {
                    "component": c, "region": r, "support": round(support, 6),
                    "path": " ".join(_describe(a, lab) for lab in alt.labels),
                    "main": " ".join(_describe(a, lab) for lab in region[0].labels),
                    "sources": [report["sources"][d] for d in alt.demos]}
                report["branches"].append(entry)
                if r == 0:
                    entry.update(kept=False, after=None,
                                 reason="an alternative start of a stream is not supported")
                    continue
                before = cores[r - 1][-1]
                entry["after"] = _place_name(b, grafter, before)
                if alt not in kept[c][r]:
                    entry.update(kept=False, reason=f"support under {report['min_support']}")
                    continue
                after_items = _between(flat[c], before, cores[r][0] if r < n else None)
                rejoin = None
                if r < n:
                    rejoin = cores[r][0]
                    if after_items and after_items[-1].symbol.is_wait:
                        rejoin = after_items.pop()
                name_b = f"{c}:{r}.{k}"
                chain = _branch_chain(a, r, alt, before,
                                      wait_at_end=rejoin is not None and
                                      not rejoin.symbol.is_wait)
                origin_out = grafter.main_output(grafter.place_of(before))
                origin_out.extra.update(support=round(main_support, 6),
                                        weight=round(main_support, 6))
                grafter.graft(chain, before, after_items, rejoin, alt, name_b, support)
                entry.update(kept=True, reason=None, branch=name_b)
    return b


def _annotate_counts(b: _Builder, grafter: _Grafter, aligned: Mapping[str, Aligned],
                     plan: Mapping[str, tuple[list[list[_Item]], list[list[_Item]]]]) -> None:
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
                by_id[q].extra.update(passes_mean=_mean(found[0]), passes_min=min(found[0]),
                                      passes_max=max(found[0]))


def _between(items: list[_Item], before: _Item, stop: _Item | None) -> list[_Item]:
    i = items.index(before)
    j = items.index(stop) if stop is not None else len(items)
    return items[i + 1:j]


def _place_name(b: _Builder, grafter: _Grafter, item: _Item) -> str:
    """The place's name in the built net (the order :func:`_to_net` names them)."""
    target = grafter.at.get((item.symbol.component, round(item.symbol.start, 9)))
    k = 0
    for p in b.places:
        if p.deleted or p.kind in ("start", "count"):
            continue
        if p is target:
            return f"P{k}"
        k += 1
    return "a folded loop"


def learn_many(demos: Sequence[Demonstration], *, segmenter: str = "velocity",
               options: Mapping[str, Any] | None = None, name: str = "task",
               tolerance: float = 0.05,
               goal_tolerance: float | Mapping[str, float] | None = None,
               min_support: float = DEFAULT_MIN_SUPPORT,
               sources: Sequence[str] | None = None, dmp: bool = False,
               observe: Sequence[Any] = (), loop_exits: Sequence[Any] = (),
               branch_events: Sequence[Any] = ()) -> Merged:
    """Segment each demonstration, then :func:`merge_streams`.  The demonstrations must
    record the same components with the same dimensions on the same clock (sample rates
    within 1 %).  With ``dmp`` each move place stores the mean DMP of the demonstrated
    segments aligned into it; ``observe`` and ``loop_exits`` are :func:`~petrikit.
    profiles.tpn.learn.learn`'s; ``branch_events`` (``"arm:2.1=ornament"``) takes a
    branch when an event has occurred (:mod:`petrikit.profiles.tpn.observe`).

    >>> import numpy as np
    >>> from petrikit.io.demo import Demonstration
    >>> t = np.linspace(0.0, 3.0, 301)
    >>> def demo(up):
    ...     x = np.interp(t, [0, 0.5, 0.5 + up, 2.0, 2.0 + up, 3.0], [0, 0, 1, 1, 0, 0])
    ...     return Demonstration(t, {"arm": x[:, None]}, {"arm": ["x"]})
    >>> merged = learn_many([demo(0.4), demo(0.6)])
    >>> first = dict(merged.net.place("P0").annotations)
    >>> round(first["duration"], 2), round(first["duration_std"], 2)
    (0.5, 0.1)
    """
    from petrikit.errors import PluginError
    from petrikit.profiles.tpn.learn import segment

    count = len(demos)
    names = list(sources or [f"demonstration {i + 1}" for i in range(count)])
    if count == 0:
        raise MergeError("no demonstrations to merge")
    if len(names) != count:
        raise MergeError(f"{len(names)} names for {count} demonstrations")
    rates = []
    for demo, source in zip(demos, names, strict=True):
        if len(demo.times) < 2:
            raise MergeError(f"{source} is empty: it has {len(demo.times)} samples")
        if demo.dimensions != demos[0].dimensions and set(demo.components) == set(
                demos[0].components):
            c = next(c for c in demo.dimensions
                     if demo.dimensions[c] != demos[0].dimensions.get(c))
            raise MergeError(f"component {c!r} has dimensions {demo.dimensions[c]} in "
                             f"{source} but {demos[0].dimensions[c]} in {names[0]}")
        rates.append(1.0 / float(np.median(np.diff(demo.times))))
    for rate, source in zip(rates[1:], names[1:], strict=True):
        if abs(rate - rates[0]) > 0.01 * rates[0]:
            raise MergeError(f"{source} is sampled at {rate:.4g} Hz, {names[0]} at "
                             f"{rates[0]:.4g} Hz: put the demonstrations on one clock "
                             "(resample them) before merging")
    runs = []
    for demo, source in zip(demos, names, strict=True):
        try:
            runs.append(segment(demo, segmenter=segmenter, options=options))
        except PluginError as err:
            raise MergeError(f"{source}: {err}") from None
    from petrikit.profiles.tpn.learn import segment_shape

    def shape_of(d: int, symbol: Symbol) -> Shape | None:
        return segment_shape(demos[d], symbol)

    merged = merge_streams(runs, name=name, tolerance=tolerance,
                           goal_tolerance=goal_tolerance, min_support=min_support,
                           sources=names, origins=[float(d.times[0]) for d in demos],
                           shape_of=shape_of if dmp else None)
    from petrikit.profiles.tpn.learn import with_observations

    merged.net = with_observations(merged.net, observe, loop_exits, demos[0].dimensions,
                                   branch_events)
    return merged
