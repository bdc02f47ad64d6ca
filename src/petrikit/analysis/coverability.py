"""Coverability: Karp-Miller trees and the minimal coverability set, with omega.

A coverability set is a finite set of omega-markings (counts, or ``OMEGA`` for
"as many as you like") that covers every reachable marking and is itself
covered by the reachable markings' limits.  The places that carry ``OMEGA`` in
it are exactly the unbounded places.

- :func:`karp_miller` builds the Karp-Miller tree (with acceleration against
  every ancestor), the classic construction; it can grow very large.
- :func:`minimal_coverability_set` computes the minimal coverability set with
  the MP algorithm of Reynier and Servais (Karp-Miller with pruning: a new
  node covered by an active node is dropped, active nodes it covers are
  deactivated with their subtrees, and acceleration still looks at every
  ancestor).  When the net is conservative (some ``y > 0`` has
  ``y^T W = 0``), no reachable marking covers another, so the minimal
  coverability set *is* the reachability set, which the state-space kernel
  computes directly.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> net = parse_net("place p = 1\\nplace q\\ntransition t : p -> p + q")
>>> cs = minimal_coverability_set(net)
>>> cs.omega_places, cs.markings_text()
(('q',), ['p=1 q=ω'])
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from petrikit.analysis.budget import Budget
from petrikit.core.petri.net import Net
from petrikit.errors import PetriError

__all__ = ["OMEGA", "CoverabilitySet", "KarpMillerTree", "karp_miller",
           "minimal_coverability_set"]

OMEGA = np.int64(1 << 62)
I64 = npt.NDArray[np.int64]


class CoverabilityError(PetriError):
    """The coverability construction needs a place/transition net."""


@dataclass
class CoverabilitySet:
    """Omega-markings, one row each (``OMEGA`` where unbounded)."""

    net: Net
    markings: I64
    method: str
    seconds: float
    complete: bool = True
    nodes: int = 0

    @property
    def omega_places(self) -> tuple[str, ...]:
        if not len(self.markings):
            return ()
        hit = np.asarray(np.asarray(self.markings >= OMEGA).any(axis=0))
        mask = [bool(x) for x in hit.tolist()]
        return tuple(n for n, m in zip(self.net.place_names, mask, strict=True) if m)

    @property
    def bounded(self) -> bool:
        return not self.omega_places

    def bounds(self) -> list[int | None]:
        """Per place: its bound (the largest finite value), or None when unbounded."""
        if not len(self.markings):
            return [0] * len(self.net.places)
        top = self.markings.max(axis=0)
        return [None if v >= OMEGA else int(v) for v in top.tolist()]

    def markings_text(self) -> list[str]:
        out = []
        for row in self.markings.tolist():
            parts = [f"{n}={'ω' if v >= OMEGA else v}"
                     for n, v in zip(self.net.place_names, row, strict=True) if v]
            out.append(" ".join(parts) or "(empty)")
        return out


@dataclass
class KarpMillerTree:
    """Nodes (omega-markings), their parents and the transition leading to each."""

    net: Net
    markings: I64
    parents: list[int]
    via: list[int]
    complete: bool
    seconds: float
    accelerated: list[tuple[int, int]] = field(default_factory=list)  # (ancestor, node) pairs

    def coverability_set(self) -> CoverabilitySet:
        return CoverabilitySet(self.net, _maximal(self.markings), "karp-miller", self.seconds,
                               self.complete, len(self.parents))

    def path_to(self, node: int) -> list[str]:
        names = self.net.transition_names
        out = []
        while node > 0:
            out.append(names[self.via[node]])
            node = self.parents[node]
        return out[::-1]


def _check(net: Net) -> None:
    if not net.is_plain:
        raise CoverabilityError(f"coverability needs a place/transition net; {net.name!r} has "
                                "colors or variables (use the reachability graph instead)")
    if net.has_inhibitors:
        raise CoverabilityError(f"{net.name!r} has inhibitor arcs: more tokens can disable a "
                                "transition, so omega-acceleration would be unsound (use the "
                                "reachability graph instead)")


def _tables(net: Net) -> tuple[I64, I64]:
    return net.pre.T.copy(), net.incidence.T.copy()


def _successors(m: I64, pre: I64, inc: I64) -> tuple[npt.NDArray[np.intp], I64]:
    enabled = np.flatnonzero((m >= pre).all(axis=1))
    succ = m + inc[enabled]
    succ[:, m >= OMEGA] = OMEGA
    return enabled, succ


def _accelerate(new: I64, ancestors: I64) -> I64:
    """Put OMEGA where ``new`` strictly exceeds an ancestor it covers."""
    if not len(ancestors):
        return new
    covered = (ancestors <= new).all(axis=1) & (ancestors < new).any(axis=1)
    if covered.any():
        grow = (ancestors[covered] < new).any(axis=0)
        new = new.copy()
        new[grow] = OMEGA
    return new


def _maximal(markings: I64) -> I64:
    """The maximal elements of a set of omega-markings."""
    if not len(markings):
        return markings
    unique = np.unique(markings, axis=0)
    keep = []
    for i, m in enumerate(unique):
        dominated = (unique >= m).all(axis=1) & (unique > m).any(axis=1)
        if not dominated.any():
            keep.append(i)
    return unique[keep]


def karp_miller(net: Net, *, max_nodes: int = 1_000_000) -> KarpMillerTree:
    """The Karp-Miller coverability tree (nodes whose marking repeats are not expanded)."""
    _check(net)
    started = time.perf_counter()
    pre, inc = _tables(net)
    m0 = net.initial_marking.counts.astype(np.int64)
    labels: list[I64] = [m0]
    parents, via = [-1], [-1]
    ancestors_of: list[list[int]] = [[]]
    seen: set[bytes] = {m0.tobytes()}
    accelerated: list[tuple[int, int]] = []
    stack = [0]
    complete = True
    while stack:
        n = stack.pop()
        enabled, succ = _successors(labels[n], pre, inc)
        chain = ancestors_of[n] + [n]
        anc = np.array([labels[a] for a in chain])
        for t, m in zip(enabled.tolist(), succ, strict=True):
            before = m
            m = _accelerate(m, anc)
            if len(labels) >= max_nodes:
                complete = False
                stack = []
                break
            k = len(labels)
            labels.append(m)
            parents.append(n)
            via.append(t)
            ancestors_of.append(chain)
            if not np.array_equal(before, m):
                covered = np.flatnonzero((anc <= before).all(axis=1) & (anc < before).any(axis=1))
                accelerated.extend((chain[int(i)], k) for i in covered)
            key = m.tobytes()
            if key not in seen:
                seen.add(key)
                stack.append(k)
    return KarpMillerTree(net, np.array(labels), parents, via, complete,
                          time.perf_counter() - started, accelerated)


def _conservative(net: Net) -> bool:
    """Is there y >= 1 with y^T W = 0 (every transition keeps a positive weighted sum)?"""
    from scipy.optimize import linprog

    from petrikit.analysis._matrices import incidence

    w = incidence(net)
    n_p, n_t = w.shape
    if n_t == 0:
        return True
    res = linprog(np.ones(n_p), A_eq=w.T, b_eq=np.zeros(n_t), bounds=[(1, None)] * n_p,
                  method="highs")
    return bool(res.status == 0)


def minimal_coverability_set(net: Net, *, max_nodes: int = 2_000_000,
                             budget: Budget | None = None) -> CoverabilitySet:
    """The minimal coverability set (see the module docs for the method).

    ``complete`` is False when ``max_nodes`` or ``budget`` stopped it.
    """
    _check(net)
    started = time.perf_counter()
    from petrikit.analysis._matrices import is_small

    if not is_small(net):   # the construction compares dense markings: not for nets this size
        return CoverabilitySet(net, np.zeros((0, len(net.places)), dtype=np.int64),
                               "minimal coverability set (not tried: net too large)",
                               time.perf_counter() - started, False, 0)
    if _conservative(net):
        from petrikit.analysis.reachability import reachability_graph

        graph = reachability_graph(net, max_states=max_nodes, edges=False, parents=False,
                                   budget=budget)
        return CoverabilitySet(net, graph.counts(), "reachability set (conservative net)",
                               time.perf_counter() - started, graph.complete, graph.n_states)
    return _mp(net, max_nodes=max_nodes, started=started, budget=budget)


class _Antichain:
    """The active nodes: their markings in one growing matrix, with a liveness mask.

    Both questions MP asks of every successor -- is it covered by an active node,
    which active nodes does it cover -- are one vectorised comparison over the
    matrix; deactivating a node clears its mask bit, nothing is rebuilt.
    """

    def __init__(self, n_places: int) -> None:
        self.rows = np.zeros((1024, n_places), dtype=np.int64)
        self.node = np.zeros(1024, dtype=np.int64)      # tree node of each row
        self.alive = np.zeros(1024, dtype=bool)
        self.row_of: dict[int, int] = {}
        self.used = 0

    def add(self, node: int, m: I64) -> None:
        if self.used == len(self.rows):
            grow = len(self.rows)
            self.rows = np.vstack([self.rows, np.zeros_like(self.rows[:grow])])
            self.node = np.concatenate([self.node, np.zeros(grow, dtype=np.int64)])
            self.alive = np.concatenate([self.alive, np.zeros(grow, dtype=bool)])
        i = self.used
        self.used += 1
        self.rows[i] = m
        self.node[i] = node
        self.alive[i] = True
        self.row_of[node] = i

    def covers(self, m: I64) -> bool:
        live = self.alive[: self.used]
        return bool(((self.rows[: self.used] >= m).all(axis=1) & live).any())

    def covered_by(self, m: I64) -> list[int]:
        live = self.alive[: self.used]
        hit = np.flatnonzero((self.rows[: self.used] <= m).all(axis=1) & live)
        return [int(x) for x in self.node[hit]]

    def is_active(self, node: int) -> bool:
        i = self.row_of.get(node)
        return i is not None and bool(self.alive[i])

    def deactivate(self, node: int) -> None:
        i = self.row_of.get(node)
        if i is not None:
            self.alive[i] = False

    def markings(self) -> I64:
        return self.rows[: self.used][self.alive[: self.used]].copy()


def _mp(net: Net, *, max_nodes: int, started: float,
        budget: Budget | None = None) -> CoverabilitySet:
    pre, inc = _tables(net)
    m0 = net.initial_marking.counts.astype(np.int64)
    labels: list[I64] = [m0]
    parent: list[int] = [-1]
    children: list[list[int]] = [[]]
    active = _Antichain(len(net.places))
    active.add(0, m0)
    queue = [0]
    complete = True
    steps = 0
    while queue:
        steps += 1
        if budget is not None and steps % 128 == 0 and budget.exhausted():
            complete = False
            break
        n = queue.pop()
        if not active.is_active(n):
            continue
        _, succ = _successors(labels[n], pre, inc)
        for m in succ:
            if not active.is_active(n):
                break
            if active.covers(m):
                continue
            chain = []
            a = n
            while a >= 0:
                chain.append(a)
                a = parent[a]
            m = _accelerate(m, np.array([labels[a] for a in chain]))
            if active.covers(m):
                continue
            if len(labels) >= max_nodes:
                complete = False
                queue = []
                break
            k = len(labels)
            labels.append(m)
            parent.append(n)
            children.append([])
            children[n].append(k)
            # deactivate every active node the new one covers, with its subtree
            for c in active.covered_by(m):
                stack = [c]
                while stack:
                    x = stack.pop()
                    active.deactivate(x)
                    stack.extend(children[x])
            active.add(k, m)
            queue.append(k)
    return CoverabilitySet(net, active.markings(), "minimal coverability set (MP algorithm)",
                           time.perf_counter() - started, complete, len(labels))
