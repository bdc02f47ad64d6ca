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

The steps live in :mod:`~petrikit.profiles.tpn.align` (1), :mod:`~petrikit.profiles.
tpn.consensus` (3) and :mod:`~petrikit.profiles.tpn.graft` (4); this module checks the
input and puts them together.

Times.  A demonstration that took another path than the main one is later (or earlier)
from there on by the difference; before its times are averaged that difference is
taken out, so that the main performance keeps its own timing.  That time counts for
the component that took the other path, and for another component where its later
symbols in that demonstration show it (:func:`~petrikit.profiles.tpn.consensus.
time_shifts`): one hand waits for a finger's ornament, a gripper need not wait for
an arm's.  Ties: the
centre of the alignment, and the main path between equally supported ones, go to the
earlier demonstration; apart from ties the result does not depend on the order of the
demonstrations.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from petrikit.core.petri.net import Net
from petrikit.io.demo import Demonstration
from petrikit.profiles.tpn.align import (
    MIN_ALIGNED,
    Aligned,
    Alternative,
    MergeError,
    align,
    lined_up,
)
from petrikit.profiles.tpn.consensus import (
    EPS,
    Item,
    in_order,
    main_path,
    mean,
    time_shifts,
    with_waits,
)
from petrikit.profiles.tpn.construct import TaskBuilder, TaskPlace, construct
from petrikit.profiles.tpn.graft import (
    Grafter,
    NeedsUnfolded,
    annotate,
    annotate_counts,
    between,
    branch_chain,
)
from petrikit.symbols import Symbol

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
"""The default tolerance where the goals show no clear gap between their scatter and
the distances between distinct goals: a tenth of the component's range of goals (at
least twice the scatter; :func:`_read_tolerance`)."""


ShapeOf = Callable[[int, Symbol], "Shape | None"]


@dataclass
class Merged:
    """The merged task net and what the merge found (``report``, JSON-ready)."""

    net: Net
    report: dict[str, Any]

    def _repr_html_(self) -> str:
        """The merge report, in a notebook."""
        import html

        return "<pre>" + html.escape("\n".join(self.lines())) + "</pre>"

    def lines(self) -> list[str]:
        """The report as text, for the command line."""
        r = self.report
        out = [f"{r['demonstrations']} demonstrations merged"
               + ("" if r["folded"] else " (loops not folded: a branch lies in one)")]
        for c, info in r["components"].items():
            out.append(f"  {c}: {info['symbols']} distinct symbols within goal tolerance "
                       f"{info['goal_tolerance']:.4g}; {info['aligned']} aligned in every "
                       f"demonstration (centre: {info['centre']})")
            out.append(f"    the tolerance: {info['goal_tolerance_reason']}")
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
                         "MIDI reader's 'groups' option)")


def _goal_tolerances(runs: Sequence[Mapping[str, Sequence[Symbol]]],
                     given: float | Mapping[str, float] | None
                     ) -> dict[str, tuple[float, str]]:
    """Per component, the goal tolerance and why: the user's, or one read off the goals
    themselves (:func:`_read_tolerance`)."""
    out: dict[str, tuple[float, str]] = {}
    unknown = sorted(set(given) - set(runs[0]) - {"*"}) if isinstance(given, Mapping) else []
    if unknown:
        raise MergeError(f"a goal tolerance is given for {', '.join(unknown)}, which no "
                         f"demonstration moves (components: {', '.join(runs[0])})")
    for c in runs[0]:
        if isinstance(given, Mapping) and (c in given or "*" in given):
            out[c] = (float(given[c] if c in given else given["*"]), "given")
        elif isinstance(given, int | float):
            out[c] = (float(given), "given")
        else:
            by_demo = [[s.goal for s in run[c] if not s.is_wait] for run in runs]
            widths = {len(g) for goals in by_demo for g in goals}
            out[c] = (_read_tolerance([np.asarray(g, dtype=float).reshape(len(g), -1)
                                       for g in by_demo]) if len(widths) == 1
                      else (EPS, "goals of different sizes"))
        value = out[c][0]
        if not (math.isfinite(value) and value > 0):
            raise MergeError(f"the goal tolerance of {c!r} must be a positive number, "
                             f"got {value!r}")
    return out


CLEAR_GAP = 4.0
"""How many times the nearest distinct goals must lie farther apart than the scatter,
for the gap between them to set the tolerance."""


def _read_tolerance(by_demo: Sequence[np.ndarray]) -> tuple[float, str]:
    """A goal tolerance from the goals of each demonstration, with the reason.

    Every recording scatters: one demonstration's goal is another's plus noise, and a
    segmenter that stops a slowing move early cuts it short by a varying amount.  The
    scatter is read from the demonstrations against each other: for every goal, the
    distance to the nearest goal of any other demonstration (so that demonstrations of
    another task, or an ornament only some make, still find their like), of which the
    upper quartile; twice that is the floor.  (Where that is no smaller than a move
    goes, the demonstrations disagree rather than scatter, and a tenth of the range
    is taken.)  The goals' single-linkage merge heights,
    sorted, then rise from the scatter to the distances between distinct goals: the
    tolerance is the geometric mean of the two heights around the largest jump (at least
    :data:`CLEAR_GAP` fold) whose upper height is above the floor, so a jump within
    the noise never sets it.  Without such a jump, a tenth of the goals' range
    (:data:`DEFAULT_GOAL_TOLERANCE`), at least the floor.  Goals repeated exactly (no
    scatter): half the smallest distance between distinct goals."""
    from scipy.cluster.hierarchy import linkage

    present = [g for g in by_demo if len(g)]
    points = np.concatenate(present) if present else np.zeros((0, 1))
    spread = float(np.ptp(points, axis=0).max()) if len(points) else 0.0
    fallback = max(DEFAULT_GOAL_TOLERANCE * spread, EPS)
    if len(points) < 2:
        return fallback, "a tenth of the goals' range (too few goals to read a scatter)"
    near: list[float] = []
    for d, goals in enumerate(by_demo):
        others = [g for e, g in enumerate(by_demo) if e != d and len(g)]
        if len(goals) and others:
            rest = np.concatenate(others)
            near += np.min(np.linalg.norm(goals[:, None, :] - rest[None, :, :], axis=2),
                           axis=1).tolist()
    scatter = float(np.quantile(near, 0.75)) if near else 0.0
    steps = [float(np.linalg.norm(b - a)) for goals in present
             for a, b in itertools.pairwise(goals)]
    stride = float(np.median(steps)) if steps else spread
    if scatter * CLEAR_GAP > stride:
        # the demonstrations disagree by as much as a move goes: that is no scatter
        return fallback, (f"a tenth of the goals' range: the demonstrations' goals lie "
                          f"{scatter:.3g} from each other's, as far as a move goes "
                          f"({stride:.3g}), so no scatter can be read")
    heights = np.sort(linkage(points, method="single")[:, 2])
    if scatter <= EPS:
        distinct = heights[heights > EPS]
        if len(distinct):
            return (float(distinct[0]) / 2,
                    (f"half the smallest distance between distinct goals ({distinct[0]:.3g}); "
                    "the demonstrations repeat their goals exactly"))
        return fallback, "a tenth of the goals' range (one goal only)"
    floor = 2.0 * scatter
    low, high = np.maximum(heights[:-1], EPS), heights[1:]
    ratios = np.where(high > floor, high / low, 0.0)
    if len(ratios) and ratios.max() >= CLEAR_GAP:
        k = int(np.argmax(ratios))
        return (max(float(np.sqrt(low[k] * high[k])), floor),
                (f"between the goals' scatter across demonstrations (three in four within "
                f"{scatter:.3g} of another demonstration's) and the distances between "
                f"distinct goals (from {high[k]:.3g})"))
    return (max(fallback, floor),
            (f"a tenth of the goals' range, at least twice their scatter ({scatter:.3g}): no "
            "clear gap between the scatter and the distances between distinct goals"))


def _describe(aligned: Aligned, label: Hashable) -> str:
    if isinstance(label, tuple) and label and label[0] == "loop":
        return "(" + " ".join(_describe(aligned, x) for x in label[1]) + ")*"
    goal = aligned.clusters.get(label)
    shown = "" if goal is None else "@" + ",".join(f"{v:.3g}" for v in goal)
    return f"{label[0]}{shown}" if isinstance(label, tuple) else str(label)


def _check_aligned(aligned: Mapping[str, Aligned], sources: Sequence[str],
                   chosen: Mapping[str, tuple[float, str]]) -> None:
    for c, a in aligned.items():
        longest = max(len(u) for u in a.units)
        if lined_up(a) < MIN_ALIGNED:
            shown = "; ".join(f"{src}: " + " ".join(_describe(a, u.label) for u in us)
                              for src, us in zip(sources, a.units, strict=True))
            value, why = chosen[c]
            raise MergeError(
                f"the demonstrations do not show the same task: of the up to {longest} "
                f"symbols of component {c!r}, {len(a.core[0])} line up in all of them (at "
                f"least half must). Its symbols: {shown}. The goal tolerance was "
                f"{value:.3g} ({why}){_suggestion(c, a, value)}")


def _suggestion(component: str, aligned: Aligned, value: float) -> str:
    """The next tolerance up: one that joins the two nearest goals now apart."""
    goals = np.asarray([g for g in aligned.clusters.values() if g is not None], dtype=float)
    if len(goals) < 2:
        return ""
    gaps = np.linalg.norm(goals[:, None, :] - goals[None, :, :], axis=2)
    nearest = float(np.min(gaps[np.triu_indices(len(goals), k=1)]))
    if not nearest > value:
        return ""
    return (f". If they are one task recorded with more noise, a larger tolerance joins "
            f"close goals: --goal-tolerance {component}={float(f'{1.2 * nearest:.2g}'):g}")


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
    one per component (``"*"``: the others) (default: read off the goals' own scatter,
    :func:`_read_tolerance`); ``tolerance`` is :func:`~petrikit.profiles.tpn.construct.build_tpn`'s, for folding loops;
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
    chosen = _goal_tolerances(runs, goal_tolerance)
    tolerances = {c: value for c, (value, _) in chosen.items()}
    aligned = align(runs, tolerances)
    _check_aligned(aligned, sources, chosen)
    report: dict[str, Any] = {"demonstrations": count, "sources": sources,
                              "min_support": min_support, "components": {}, "branches": [],
                              "loops": [], "folded": fold}
    kept: dict[str, list[list[Alternative]]] = {}
    for c, a in aligned.items():
        report["components"][c] = {"goal_tolerance": tolerances[c],
                                   "goal_tolerance_reason": chosen[c][1],
                                   "symbols": len(a.clusters), "aligned": len(a.core[0]),
                                   "centre": sources[a.centre]}
        kept[c] = [[alt for k, alt in enumerate(region)
                    if k == 0 or len(alt.demos) / count >= min_support - EPS]
                   for region in a.regions]
    starts = origins or [min(s.start for st in run.values() for s in st) for run in runs]
    shifts = time_shifts(aligned, count, starts)
    waits = {(d, c, s.start): s for d, run in enumerate(runs) for c, st in run.items()
             for s in st if s.is_wait}
    following: dict[tuple[int, str, float], Symbol] = {}
    for d, run in enumerate(runs):
        for c, st in run.items():
            moves = [s for s in st if not s.is_wait]
            following.update({(d, c, x.start): y for x, y in itertools.pairwise(moves)})
    plan = {c: main_path(a, kept[c], shifts, count) for c, a in aligned.items()}
    streams: dict[str, list[Symbol]] = {}
    flat: dict[str, list[Item]] = {}
    for c, (regions, cores) in plan.items():
        items = in_order([x for r, region in enumerate(regions)
                          for x in region + (cores[r] if r < len(cores) else [])])
        flat[c] = with_waits(c, items, waits, following)
        streams[c] = [x.symbol for x in flat[c]]
    for c, a in aligned.items():
        for k in range(len(a.core[0])):
            units_k = [a.core[d][k] for d in range(count)]
            if units_k[0].passes > 1:
                passes = [u.passes for u in units_k]
                report["loops"].append({"component": c, "passes": passes,
                                        "count": math.floor(mean(passes) + 0.5)})
    try:
        b = _assemble(streams, flat, plan, aligned, kept, tolerance, fold, name, count,
                      report, shape_of)
    except NeedsUnfolded:
        report["folded"] = False
        report["branches"] = []
        try:
            b = _assemble(streams, flat, plan, aligned, kept, tolerance, False, name, count,
                          report, shape_of)
        except NeedsUnfolded:     # pragma: no cover - every symbol has its own place
            raise MergeError("a branch could not be attached to the main path (two "
                             "symbols of one component start at the same time); a "
                             "larger --min-support drops it") from None
    return Merged(b.to_net(name), report)


def _assemble(streams: dict[str, list[Symbol]], flat: dict[str, list[Item]],
              plan: Mapping[str, tuple[list[list[Item]], list[list[Item]]]],
              aligned: Mapping[str, Aligned], kept: Mapping[str, list[list[Alternative]]],
              tolerance: float, fold: bool, name: str, count: int,
              report: dict[str, Any], shape_of: ShapeOf | None) -> TaskBuilder:
    b = construct(streams, tolerance=tolerance, fold=fold, name=name)

    def shaped(place: TaskPlace, item: Item) -> None:
        """The mean DMP of the demonstrated segments behind a move."""
        if shape_of is None or item.symbol.is_wait:
            return
        from petrikit.primitives import average

        shapes = [x for x in (shape_of(d, s) for d, s in item.sources) if x is not None]
        if shapes and len({x.dims for x in shapes}) == 1:
            place.extra.update(average(shapes).annotations())

    grafter = Grafter(b, shaped)
    for items in flat.values():
        for item in items:
            p = grafter.find(item)
            if p is not None and item.sources:
                annotate(p, item, count)
                shaped(p, item)
    annotate_counts(b, aligned, plan)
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
                entry["after"] = grafter.name_of(before)
                if alt not in kept[c][r]:
                    entry.update(kept=False, reason=f"support under {report['min_support']}")
                    continue
                after_items = between(flat[c], before, cores[r][0] if r < n else None)
                rejoin = None
                if r < n:
                    rejoin = cores[r][0]
                    if after_items and after_items[-1].symbol.is_wait:
                        rejoin = after_items.pop()
                name_b = f"{c}:{r}.{k}"
                chain = branch_chain(a, r, alt, before,
                                      wait_at_end=rejoin is not None and
                                      not rejoin.symbol.is_wait)
                origin_out = grafter.main_output(grafter.place_of(before))
                origin_out.extra.update(support=round(main_support, 6),
                                        weight=round(main_support, 6))
                grafter.graft(chain, before, after_items, rejoin, alt, name_b, support)
                entry.update(kept=True, reason=None, branch=name_b)
    return b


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
    sampled = all(d.clock == "sampled" for d in demos)     # a performance has no rate
    for rate, source in zip(rates[1:], names[1:], strict=True):
        if sampled and abs(rate - rates[0]) > 0.01 * rates[0]:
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
