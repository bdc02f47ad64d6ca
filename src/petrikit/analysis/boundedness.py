"""Boundedness with evidence: per-place bounds, the method that proved each, witnesses.

:func:`boundedness` tries the cheap sound checks first and explores only when
it must:

1. *structural* (LP): ``y >= 1`` with ``y^T W <= 0`` proves every place
   bounded, for any initial marking;
2. *state equation* (LP): a finite maximum of ``M(p)`` over ``M = M0 + W x``
   proves ``p`` bounded by it;
3. *coverability*: the minimal coverability set decides every remaining
   place: an ``OMEGA`` proves it unbounded, a finite maximum is its exact
   bound;
4. for every unbounded place a *witness*: a firing sequence ``prefix`` from
   M0 to some M, and a sequence ``pump`` from M to M' >= M with
   M'(p) > M(p); firing ``prefix`` then ``pump`` as often as you like makes
   ``p`` grow without end.  Witnesses are replayed with :func:`fire` before
   they are reported.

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
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from petrikit.analysis.coverability import OMEGA, minimal_coverability_set
from petrikit.analysis.structural import state_equation_bounds, structural_boundedness
from petrikit.core.petri.net import Net
from petrikit.core.petri.semantics import fire_sequence

if TYPE_CHECKING:
    from petrikit.analysis.reachability import ReachabilityGraph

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
class Witness:
    """``prefix`` leads from M0 to ``before``; ``pump`` from there to ``after`` >= ``before``."""

    place: str
    prefix: list[str]
    pump: list[str]
    before: dict[str, int]
    after: dict[str, int]

    def to_dict(self) -> dict[str, object]:
        return {"place": self.place, "prefix": self.prefix, "pump": self.pump,
                "before": self.before, "after": self.after}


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


def _attained(net: Net, place: int, target: int, budget: int = 20_000) -> bool:
    """Best-first search for a reachable marking with ``target`` tokens in ``place``."""
    pre = net.pre.T
    inc = net.incidence.T
    m0 = net.initial_marking.counts.astype(np.int64)
    if m0[place] >= target:
        return True
    seen = {m0.tobytes()}
    heap: list[tuple[int, int, bytes]] = [(-int(m0[place]), 0, m0.tobytes())]
    counter = 1
    while heap and len(seen) < budget:
        _, _, key = heapq.heappop(heap)
        m = np.frombuffer(key, dtype=np.int64)
        for t in np.flatnonzero((m >= pre).all(axis=1)):
            m2 = m + inc[t]
            if m2[place] >= target:
                return True
            k2 = m2.tobytes()
            if k2 not in seen:
                seen.add(k2)
                heapq.heappush(heap, (-int(m2[place]), counter, k2))
                counter += 1
    return False


def _witnesses(net: Net, wanted: set[int], *, budget: int) -> dict[int, Witness]:
    """Breadth-first search over concrete markings; a marking that covers one of its
    ancestors, and exceeds it on a wanted place, gives that place's witness."""
    pre = net.pre.T
    inc = net.incidence.T
    names = net.transition_names
    places = net.place_names
    m0 = net.initial_marking.counts.astype(np.int64)
    nodes: list[np.ndarray] = [m0]
    parent = [-1]
    via = [-1]
    seen = {m0.tobytes()}
    found: dict[int, Witness] = {}
    queue = deque([0])

    def path(i: int) -> list[int]:
        out = []
        while i > 0:
            out.append(i)
            i = parent[i]
        return out[::-1]

    while queue and len(nodes) < budget and len(found) < len(wanted):
        n = queue.popleft()
        m = nodes[n]
        for t in np.flatnonzero((m >= pre).all(axis=1)).tolist():
            m2 = m + inc[t]
            k2 = m2.tobytes()
            if k2 in seen:
                continue
            seen.add(k2)
            k = len(nodes)
            nodes.append(m2)
            parent.append(n)
            via.append(t)
            queue.append(k)
            chain = [0, *path(n)]
            for a in chain:
                ma = nodes[a]
                if (ma <= m2).all():
                    gain = {int(p) for p in np.flatnonzero(m2 > ma)} & wanted
                    gain -= set(found)
                    if gain:
                        full = path(k)
                        cut = full.index(a) + 1 if a in full else 0
                        prefix = [names[via[i]] for i in full[:cut]]
                        pump = [names[via[i]] for i in full[cut:]]
                        before = dict(zip(places, ma.tolist(), strict=True))
                        after = dict(zip(places, m2.tolist(), strict=True))
                        for p in gain:
                            found[p] = Witness(places[p], prefix, pump,
                                               {k_: v for k_, v in before.items() if v},
                                               {k_: v for k_, v in after.items() if v})
    # replay every witness: it must really pump its place
    for p, w in list(found.items()):
        start = fire_sequence(net, net.initial_marking, w.prefix)
        end = fire_sequence(net, start, w.pump)
        again = fire_sequence(net, end, w.pump)
        ok = bool((end.counts >= start.counts).all()) and end.counts[p] > start.counts[p] \
            and again.counts[p] > end.counts[p]
        if not ok:  # pragma: no cover - would be a bug in the search above
            del found[p]
    return found


def _colored_lp(net: Net, started: float, note: str) -> BoundednessReport:
    """Colored nets whose arcs move fixed token numbers: bound the counts by LP."""
    bounds = state_equation_bounds(net)     # [None, ...] unless net.counts_exact
    places = [PlaceBound(p, b, False, "state equation (LP, token counts), upper bound")
              if b is not None else PlaceBound(p, None, False, "not decided", decided=False)
              for p, b in zip(net.place_names, bounds, strict=True)]
    methods = [note] + (["state equation (LP)"] if any(b is not None for b in bounds) else [])
    return BoundednessReport(net, places, time.perf_counter() - started, methods)


def boundedness(net: Net, *, graph: ReachabilityGraph | None = None,
                max_nodes: int = 2_000_000, witness_budget: int = 200_000,
                check_attained: bool = True) -> BoundednessReport:
    """Decide boundedness place by place (see the module docs)."""
    started = time.perf_counter()
    names = net.place_names
    n = len(names)
    if graph is not None and graph.complete:
        maxima = graph.place_maxima.tolist()
        return BoundednessReport(net, [PlaceBound(p, int(b), True, "state space")
                                       for p, b in zip(names, maxima, strict=True)],
                                 time.perf_counter() - started, ["state space"])
    if not net.is_plain:
        if graph is not None and not graph.complete:
            return _colored_lp(net, started, f"state space (incomplete: {graph.reason})")
        if graph is None:
            from petrikit.analysis.reachability import reachability_graph

            graph = reachability_graph(net, max_states=max_nodes, edges=False, parents=False)
        if graph.complete:
            maxima = graph.place_maxima.tolist()
            return BoundednessReport(net, [PlaceBound(p, int(b), True, "state space")
                                           for p, b in zip(names, maxima, strict=True)],
                                     time.perf_counter() - started, ["state space"])
        return _colored_lp(net, started, f"state space (incomplete: {graph.reason})")
    methods: list[str] = []
    bound: list[int | None] = [None] * n
    how: list[str] = [""] * n
    structural = structural_boundedness(net)
    if structural.bounded and structural.bounds is not None:
        methods.append("structural boundedness (LP)")
        for p in range(n):
            bound[p] = structural.bounds[p]
            how[p] = "structural (LP)"
    lp = state_equation_bounds(net)
    if any(b is not None for b in lp):
        methods.append("state equation (LP)")
    for p, b in enumerate(lp):
        if b is not None and (bound[p] is None or b < bound[p]):  # type: ignore[operator]
            bound[p] = b
            how[p] = "state equation (LP)"
    places: list[PlaceBound] = []
    if all(b is not None for b in bound):
        for p in range(n):
            b = bound[p]
            assert b is not None
            exact = check_attained and _attained(net, p, b)
            places.append(PlaceBound(names[p], b, exact, how[p] + (", attained" if exact
                                                                   else ", upper bound")))
        return BoundednessReport(net, places, time.perf_counter() - started, methods)
    cover = minimal_coverability_set(net, max_nodes=max_nodes)
    methods.append(cover.method)
    if not cover.complete:
        for p in range(n):
            if bound[p] is not None:
                places.append(PlaceBound(names[p], bound[p], False, how[p] + ", upper bound"))
            else:
                places.append(PlaceBound(names[p], None, False, "not decided", decided=False))
        return BoundednessReport(net, places, time.perf_counter() - started, methods)
    top = cover.markings.max(axis=0) if len(cover.markings) else np.zeros(n, dtype=np.int64)
    unbounded = {p for p in range(n) if top[p] >= OMEGA}
    witnesses = _witnesses(net, unbounded, budget=witness_budget) if unbounded else {}
    for p in range(n):
        if p in unbounded:
            places.append(PlaceBound(names[p], None, False, "coverability (omega)",
                                     witness=witnesses.get(p)))
        else:
            places.append(PlaceBound(names[p], int(top[p]), True, "coverability"))
    return BoundednessReport(net, places, time.perf_counter() - started, methods)


def is_bounded(net: Net) -> bool | None:
    """True, False, or None when it could not be decided within the default budget."""
    return boundedness(net, check_attained=False).bounded


def is_k_bounded(net: Net, k: int) -> bool | None:
    return boundedness(net).k_bounded(k)


def is_safe(net: Net) -> bool | None:
    return boundedness(net).safe


def place_bounds(net: Net) -> dict[str, int | None]:
    """Place name -> bound (None when unbounded or not decided)."""
    return {p.place: p.bound for p in boundedness(net).places}
