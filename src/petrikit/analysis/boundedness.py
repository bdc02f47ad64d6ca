"""Boundedness with evidence: per-place bounds, the method that proved each, witnesses.

:func:`boundedness` tries the cheap sound checks first and explores only when
it must:

1. *structural* (LP): ``y >= 1`` with ``y^T W <= 0`` proves every place
   bounded, for any initial marking;
2. *state equation* (LP): a finite maximum of ``M(p)`` over ``M = M0 + W x``
   proves ``p`` bounded by it;
3. *pumping sequence*: before any coverability construction, a depth-first
   search for a firing sequence ``prefix`` from M0 to some M, and a sequence
   ``pump`` from M to M' >= M with M'(p) > M(p); firing ``prefix`` then
   ``pump`` as often as you like makes ``p`` grow without end.  Witnesses are
   replayed with :func:`fire` before they are reported
   (:mod:`petrikit.analysis.pumping`);
4. *coverability*: for the places still open, the minimal coverability set:
   an ``OMEGA`` proves a place unbounded, a finite maximum is its exact bound.

Bounds from LP are upper bounds (``exact=False``) unless a reachable marking
attains them or a complete state space is given.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> net = parse_net("place p = 1\\nplace q\\ntransition t : p -> p + q")
>>> report = boundedness(net)
>>> report.bounded, report.bound("p"), report.bound("q")
(False, 1, None)
>>> w = report.place("q").witness
>>> w.prefix, w.pump
([], ['t'])
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from petrikit.analysis.budget import Budget
from petrikit.analysis.coverability import minimal_coverability_set
from petrikit.analysis.pumping import Witness, find_pumps
from petrikit.analysis.structural import state_equation_bounds, structural_boundedness
from petrikit.core.petri.matrices import is_small, lp_trusted, steps
from petrikit.core.petri.net import Net
from petrikit.errors import PetriError, TokenOverflowError

if TYPE_CHECKING:
    from petrikit.analysis.reachability import ReachabilityGraph
    from petrikit.analysis.unfolding import Unfolding

__all__ = [
    "BoundednessReport",
    "PlaceBound",
    "Witness",
    "boundedness",
    "is_bounded",
    "is_k_bounded",
    "is_safe",
    "place_bounds",
]


@dataclass(frozen=True)
class PlaceBound:
    place: str
    bound: int | None           # None: unbounded (or not decided, see ``decided``)
    exact: bool                 # the bound is attained by a reachable marking
    method: str
    decided: bool = True
    witness: Witness | None = None


@dataclass
class BoundednessReport:
    net: Net
    places: list[PlaceBound]
    seconds: float
    methods: list[str] = field(default_factory=list)

    def _repr_html_(self) -> str:
        """A table of the bounds with their witnesses, in a notebook (petrikit.view.svg)."""
        from petrikit.view.svg import report_html

        return report_html(self)

    @property
    def bounded(self) -> bool | None:
        if any(p.decided and p.bound is None for p in self.places):
            return False
        if all(p.decided for p in self.places):
            return True
        return None

    @property
    def safe(self) -> bool | None:
        """Every place holds at most one token (None when not decided)."""
        return self.k_bounded(1)

    def k_bounded(self, k: int) -> bool | None:
        if any(p.decided and (p.bound is None or (p.exact and p.bound > k))
               for p in self.places):
            return False
        if all(p.decided and p.bound is not None and p.bound <= k for p in self.places):
            return True
        return None

    def place(self, name: str) -> PlaceBound:
        for p in self.places:
            if p.place == name:
                return p
        raise KeyError(name)

    def bound(self, name: str) -> int | None:
        return self.place(name).bound

    @property
    def unbounded_places(self) -> list[str]:
        return [p.place for p in self.places if p.decided and p.bound is None]


def _sample(net: Net, budget: Budget | None, states: int = 1 << 17) -> Any:
    """A breadth-first sample of the state space (states only), to read maxima off."""
    from types import SimpleNamespace

    from petrikit.analysis.reachability import reachability_graph

    try:
        return reachability_graph(net, max_states=states, edges=False, parents=False,
                                  budget=budget)
    except TokenOverflowError:
        # some marking would pass 2**63 - 1: only M0 is known to be reached
        return SimpleNamespace(place_maxima=net.initial_marking.counts.copy(),
                               complete=False)


def _attained_places(net: Net, bound: list[int | None], budget: Budget | None,
                     graph: Any = None) -> set[int]:
    """The places whose bound some reachable marking attains: read off a breadth-first
    sample of the state space first (``graph``, if one was taken already), then a
    best-first search per remaining place."""
    if budget is not None and budget.exhausted():
        return set()
    if graph is None:
        graph = _sample(net, budget)
    seen = graph.place_maxima.tolist()
    hit = {p for p, b in enumerate(bound) if b is not None and seen[p] >= b}
    if graph.complete:
        return hit
    rest = [p for p, b in enumerate(bound) if b is not None and p not in hit]
    for p in rest[:200]:
        if budget is not None and budget.exhausted():
            break
        b = bound[p]
        assert b is not None
        if _attained(net, p, b, budget=5_000):
            hit.add(p)
    return hit


def _attained(net: Net, place: int, target: int, budget: int = 20_000) -> bool:
    """Best-first search for a reachable marking with ``target`` tokens in ``place``."""
    st = steps(net)
    m0 = net.initial_marking.counts.astype(np.int64)
    if m0[place] >= target:
        return True
    seen = {m0.tobytes()}
    heap: list[tuple[int, int, bytes]] = [(-int(m0[place]), 0, m0.tobytes())]
    counter = 1
    while heap and len(seen) < budget:
        _, _, key = heapq.heappop(heap)
        m = np.frombuffer(key, dtype=np.int64)
        for t in np.flatnonzero(st.enabled(m)).tolist():
            try:
                m2 = st.fire(m, t)
            except TokenOverflowError:
                continue
            if m2[place] >= target:
                return True
            k2 = m2.tobytes()
            if k2 not in seen:
                seen.add(k2)
                heapq.heappush(heap, (-int(m2[place]), counter, k2))
                counter += 1
    return False


def _colored_lp(net: Net, started: float, note: str) -> BoundednessReport:
    """Colored nets whose arcs move fixed token numbers: bound the counts by LP."""
    bounds = state_equation_bounds(net)     # [None, ...] unless net.counts_exact
    places = [PlaceBound(p, b, False, "state equation (LP, token counts), upper bound")
              if b is not None else PlaceBound(p, None, False, "not decided", decided=False)
              for p, b in zip(net.place_names, bounds, strict=True)]
    methods = [note] + (["state equation (LP)"] if any(b is not None for b in bounds) else [])
    return BoundednessReport(net, places, time.perf_counter() - started, methods)


_LP_EACH = 64
"""Places above which check first reads attained bounds off a sample, to spare LPs."""


def boundedness(net: Net, *, graph: ReachabilityGraph | None = None,
                max_nodes: int = 2_000_000, witness_budget: int = 60_000,
                check_attained: bool = True, budget: Budget | None = None,
                tight: bool = True) -> BoundednessReport:
    """Decide boundedness place by place (see the module docs).

    With ``tight=False`` a structural proof that every place is bounded ends the
    work (one LP; its bounds may be loose), for when only the yes or no matters.

    Within ``budget`` (a :class:`~petrikit.analysis.budget.Budget`); a place not
    decided when it runs out is reported with ``decided=False``.
    """
    started = time.perf_counter()
    names = net.place_names
    n = len(names)
    if graph is not None and graph.complete:
        maxima = graph.place_maxima.tolist()
        return BoundednessReport(net, [PlaceBound(p, int(b), True, "state space")
                                       for p, b in zip(names, maxima, strict=True)],
                                 time.perf_counter() - started, ["state space"])
    if not net.is_plain:
        return _colored(net, graph, max_nodes, budget, started, tight=tight,
                        check_attained=check_attained, witness_budget=witness_budget)
    methods: list[str] = []
    bound: list[int | None] = [None] * n
    how: list[str] = [""] * n
    structural = structural_boundedness(net, budget)
    if structural.bounded and structural.bounds is not None:
        methods.append("structural boundedness (LP)")
        for p in range(n):
            bound[p] = structural.bounds[p]
            how[p] = "structural (LP)"
    attained: set[int] | None = None
    sample = None
    skip: set[int] = set()
    if structural.bounded and tight and check_attained and n > _LP_EACH:
        # many places, an LP each: a structural bound that a state of a breadth-first
        # sample attains is exact already (no LP can lower it), so that place needs none
        sample = _sample(net, budget)
        seen = sample.place_maxima.tolist()
        skip = {p for p in range(n) if bound[p] is not None and seen[p] >= bound[p]}
    tighten = [] if structural.bounded and not tight else \
        [p for p in range(n) if p not in skip]
    lp = state_equation_bounds(net, places=tighten, budget=budget) if tighten else []
    if any(b is not None for b in lp):
        methods.append("state equation (LP)")
    for p, b in zip(tighten, lp, strict=True):
        if b is not None and (bound[p] is None or b < bound[p]):  # type: ignore[operator]
            bound[p] = b
            how[p] = "state equation (LP)"

    if not lp_trusted(net) and any(b is None for b in bound):
        # counts too large for float LPs: exact P-invariants still bound places
        for p, b in _invariant_bounds(net, budget).items():
            if bound[p] is None or b < bound[p]:  # type: ignore[operator]
                bound[p] = b
                how[p] = "P-invariant (exact)"
        if "P-invariant (exact)" in how:
            methods.append("P-invariants (exact integers)")

    def finite(p: int, method: str) -> PlaceBound:
        nonlocal attained
        b = bound[p]
        assert b is not None
        if attained is None:
            attained = _attained_places(net, bound, budget, sample) if check_attained \
                else set()
        exact = p in attained
        return PlaceBound(names[p], b, exact, method + (", attained" if exact
                                                        else ", upper bound"))

    open_places = {p for p in range(n) if bound[p] is None}
    if not open_places:
        return BoundednessReport(net, [finite(p, how[p]) for p in range(n)],
                                 time.perf_counter() - started, methods)
    if net.has_inhibitors:
        # more tokens can disable a transition: neither a pump nor omega-acceleration
        # proves anything, and only a complete state space decides the open places
        methods.append(_NOT_MONOTONE)
        return BoundednessReport(net, [finite(p, how[p]) if bound[p] is not None else
                                       PlaceBound(names[p], None, False, "not decided",
                                                  decided=False) for p in range(n)],
                                 time.perf_counter() - started, methods)
    # a pumping sequence proves unboundedness at once, with its witness
    witnesses = find_pumps(net, wanted=open_places, budget=budget, max_nodes=witness_budget,
                           first=not tight)
    if witnesses:
        methods.append("pumping sequence (replayed)")
    undecided = open_places - set(witnesses)
    cover = None
    # once a pump has settled "unbounded", the coverability set only names more places:
    # skip it when only the yes or no is wanted, and keep it short otherwise
    if undecided and (budget is None or budget.exhausted() is None) and \
            (tight or not witnesses):
        nodes = max_nodes if not witnesses else min(max_nodes, 50_000)
        if budget is not None and budget.max_states is not None:
            nodes = min(nodes, budget.max_states)   # a node is a state it stores
        if witnesses:   # it only names more places: a share of the time, 10 s at most
            cover_budget: Budget | None = (budget or Budget()).slice(0.5, at_most=10.0)
        else:
            cover_budget = budget
        cover = minimal_coverability_set(net, max_nodes=nodes, budget=cover_budget)
        methods.append(cover.method + ("" if cover.complete else " (incomplete)"))
    places: list[PlaceBound] = []
    top = None
    if cover is not None and cover.complete:
        top = cover.bounds()
    for p in range(n):
        if p in witnesses:
            places.append(PlaceBound(names[p], None, False, "pumping sequence",
                                     witness=witnesses[p]))
        elif top is not None and top[p] is None:
            places.append(PlaceBound(names[p], None, False, "coverability (omega)"))
        elif top is not None:
            places.append(PlaceBound(names[p], top[p], True, "coverability"))
        elif bound[p] is not None:
            places.append(finite(p, how[p]))
        else:
            places.append(PlaceBound(names[p], None, False, "not decided", decided=False))
    return BoundednessReport(net, places, time.perf_counter() - started, methods)


def _colored(net: Net, graph: ReachabilityGraph | None, max_nodes: int,
             budget: Budget | None, started: float, **options: Any) -> BoundednessReport:
    """A colored net, by the road ``petrikit check`` takes: finite colors on the
    unfolding (the P/T methods and the C kernel); otherwise the token counts (the state
    equation, and a pump where the arcs move fixed numbers of tokens), and a state
    space only for what they leave open."""
    names = net.place_names

    def from_space(g: ReachabilityGraph) -> BoundednessReport:
        return BoundednessReport(net, [PlaceBound(p, int(b), True, "state space")
                                       for p, b in zip(names, g.place_maxima.tolist(),
                                                       strict=True)],
                                 time.perf_counter() - started, ["state space"])

    if graph is not None and graph.complete:
        return from_space(graph)
    if graph is None:
        from petrikit.analysis.unfolding import finite_unfolding

        unfolding = finite_unfolding(net, budget=budget)
        if unfolding is not None:
            inner = boundedness(unfolding.net, max_nodes=max_nodes, budget=budget, **options)
            places = [summed_over_colors(p, [inner.places[k] for k in g], unfolding)
                      for p, g in zip(names, unfolding.place_groups, strict=True)]
            return BoundednessReport(net, places, time.perf_counter() - started,
                                     [f"{m} (on the unfolding)" for m in inner.methods])
    counts = counts_bounds(net, budget, started)
    if counts.bounded is False or all(p.decided for p in counts.places):
        return counts
    if graph is None and (budget is None or budget.exhausted() is None):
        from petrikit.analysis.reachability import reachability_graph

        graph = reachability_graph(net, max_states=max_nodes, edges=False, parents=False,
                                   budget=budget)
        if graph.complete:
            return from_space(graph)
    if graph is None:
        return counts
    return BoundednessReport(net, counts.places, time.perf_counter() - started,
                             [f"state space (incomplete: {graph.reason})", *counts.methods])


def counts_bounds(net: Net, budget: Budget | None, started: float | None = None
                  ) -> BoundednessReport:
    """A colored net's token counts: bounded by the state equation where its arcs move
    fixed numbers of tokens, unbounded where a pump on the counts is replayed."""
    bounds = _colored_lp(net, time.perf_counter() if started is None else started,
                         "state equation (token counts)")
    pumps = {} if bounds.bounded else find_pumps(
        net, wanted={i for i, p in enumerate(bounds.places) if p.bound is None},
        budget=budget, max_nodes=20_000)
    return _with_pumps(bounds, pumps) if pumps else bounds


def summed_over_colors(place: str, parts: list[PlaceBound], unfolding: Unfolding) -> PlaceBound:
    """A colored place's bound from its colors' bounds: unbounded if one is, else at
    most their sum (attained only if one color carries it all)."""
    for part in parts:
        if part.decided and part.bound is None:
            witness = None if part.witness is None else \
                _colored_witness(part.witness, place, unfolding)
            return PlaceBound(place, None, False, f"{part.method} (color {part.place})",
                              witness=witness)
    if not all(part.decided for part in parts):
        return PlaceBound(place, None, False, "not decided", decided=False)
    total = sum(part.bound or 0 for part in parts)
    exact = (len(parts) <= 1 and all(part.exact for part in parts)) or total == 0
    methods = sorted({part.method for part in parts})
    return PlaceBound(place, total, exact, ", ".join(methods) + " (summed over colors)")


def _colored_witness(w: Witness, place: str, unfolding: Unfolding) -> Witness:
    """An unfolding's pump in the colored net's terms: its markings summed per colored
    place, so that "each round adds" counts the colored place's tokens."""
    owner = {unfolding.net.place_names[k]: unfolding.colored.place_names[c]
             for k, (c, _) in enumerate(unfolding.places)}

    def summed(marking: dict[str, int]) -> dict[str, int]:
        out: dict[str, int] = {}
        for name, count in marking.items():
            key = owner.get(name, name)
            out[key] = out.get(key, 0) + count
        return out

    return Witness(place, w.prefix, w.pump, summed(w.before), summed(w.after))




def _with_pumps(bounds: BoundednessReport, pumps: dict[int, Any]) -> BoundednessReport:
    places = []
    for i, p in enumerate(bounds.places):
        if i in pumps and not (p.decided and p.bound is None):
            places.append(PlaceBound(p.place, None, False, "pumping sequence (token counts)",
                                     witness=pumps[i]))
        else:
            places.append(p)
    return BoundednessReport(bounds.net, places, bounds.seconds,
                             [*bounds.methods, "pumping sequence (token counts, replayed)"])


def _invariant_bounds(net: Net, budget: Budget | None) -> dict[int, int]:
    """``M(p) <= y.M0 // y_p`` for every minimal P-invariant ``y`` with ``y_p > 0``,
    in Python integers (for nets whose counts no float LP can be trusted with)."""
    from petrikit.analysis.invariants import p_invariants

    if not is_small(net) or (budget is not None and budget.exhausted()):
        return {}
    share = (budget or Budget()).slice(0.2, at_most=5.0)
    try:
        invariants = p_invariants(net, budget=share)
    except (ArithmeticError, PetriError):
        return {}
    m0 = [int(x) for x in net.initial_marking.counts.tolist()]
    out: dict[int, int] = {}
    for y in invariants:
        total = sum(a * b for a, b in zip(y, m0, strict=True))
        for p, weight in enumerate(y):
            if weight > 0:
                b = total // weight
                out[p] = min(out.get(p, b), b)
    return out


_NOT_MONOTONE = ("pumping sequence and coverability skipped: with inhibitor arcs more "
                 "tokens can disable a transition")


def is_bounded(net: Net) -> bool | None:
    """True, False, or None when it could not be decided within the default budget."""
    return boundedness(net, check_attained=False).bounded


def is_k_bounded(net: Net, k: int) -> bool | None:
    return boundedness(net).k_bounded(k)


def is_safe(net: Net) -> bool | None:
    return boundedness(net).safe


def place_bounds(net: Net, *, budget: Budget | None = None) -> dict[str, int | None]:
    """Place name -> its exact bound, the most tokens some reachable marking puts there
    (None when unbounded or not decided).

    A bound that only an LP gives is an upper bound and may not be reached; then the
    state space is explored (within ``budget``) to find the exact one.  For upper
    bounds and how each was proved, see :func:`boundedness`.
    """
    report = boundedness(net, budget=budget)
    if report.bounded and not all(p.exact for p in report.places):
        from petrikit.analysis.reachability import reachability_graph

        graph = reachability_graph(net, edges=False, parents=False, budget=budget)
        if graph.complete:
            report = boundedness(net, graph=graph)
    return {p.place: p.bound if p.exact else None for p in report.places}
