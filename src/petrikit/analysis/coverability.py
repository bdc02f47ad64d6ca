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

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from petrikit.analysis.budget import Budget
from petrikit.core.petri.net import Net
from petrikit.errors import CoverabilityError

__all__ = ["OMEGA", "CoverabilitySet", "KarpMillerTree", "karp_miller",
           "minimal_coverability_set"]

OMEGA = np.int64(1 << 62)
"""Stands for omega in ``markings`` where the counts are int64; ``omega`` is the mask
that says which entries are omega (a finite count may be as large as OMEGA)."""
I64 = npt.NDArray[np.int64]
Array = npt.NDArray[Any]
T = TypeVar("T")

_FAST_LIMIT = 1 << 40
"""Weights and initial counts below this run on int64 with OMEGA for omega: a finite
count then stays below 2**61 or the run restarts exactly (Python integers, omega as
infinity), so no count is ever read as omega and no sum wraps."""
_FAST_CEILING = 1 << 61


class _TooLarge(Exception):
    """A finite count reached the int64 run's ceiling: redo the run exactly."""


@dataclass
class CoverabilitySet:
    """Omega-markings, one row each; ``omega`` marks the entries that are omega.

    ``markings`` is int64 (omega entries hold ``OMEGA``) unless a count passed
    2**61, when it holds Python integers (omega entries hold ``OMEGA`` too).
    """

    net: Net
    markings: Array
    method: str
    seconds: float
    complete: bool = True
    nodes: int = 0
    omega: npt.NDArray[np.bool_] | None = None

    def __post_init__(self) -> None:
        if self.omega is None:
            self.omega = np.asarray(self.markings >= OMEGA, dtype=bool) \
                if self.markings.dtype != object else np.zeros(self.markings.shape, bool)

    @property
    def omega_places(self) -> tuple[str, ...]:
        assert self.omega is not None
        if not len(self.markings):
            return ()
        mask = [bool(x) for x in np.asarray(self.omega.any(axis=0)).tolist()]
        return tuple(n for n, m in zip(self.net.place_names, mask, strict=True) if m)

    @property
    def bounded(self) -> bool:
        return not self.omega_places

    def bounds(self) -> list[int | None]:
        """Per place: its bound (the largest finite value), or None when unbounded."""
        assert self.omega is not None
        if not len(self.markings):
            return [0] * len(self.net.places)
        out: list[int | None] = []
        for p in range(len(self.net.places)):
            if self.omega[:, p].any():
                out.append(None)
            else:
                out.append(max(int(v) for v in self.markings[:, p].tolist()))
        return out

    def markings_text(self) -> list[str]:
        assert self.omega is not None
        out = []
        for row, om in zip(self.markings.tolist(), self.omega.tolist(), strict=True):
            parts = [f"{n}={'ω' if o else v}"
                     for n, v, o in zip(self.net.place_names, row, om, strict=True) if v]
            out.append(" ".join(parts) or "(empty)")
        return out


@dataclass
class KarpMillerTree:
    """Nodes (omega-markings), their parents and the transition leading to each."""

    net: Net
    markings: Array
    parents: list[int]
    via: list[int]
    complete: bool
    seconds: float
    accelerated: list[tuple[int, int]] = field(default_factory=list)  # (ancestor, node) pairs
    omega: npt.NDArray[np.bool_] | None = None

    def __post_init__(self) -> None:
        if self.omega is None:
            self.omega = np.asarray(self.markings >= OMEGA, dtype=bool)

    def coverability_set(self) -> CoverabilitySet:
        assert self.omega is not None
        rows, omega = _maximal(self.markings, self.omega)
        return CoverabilitySet(self.net, rows, "karp-miller", self.seconds,
                               self.complete, len(self.parents), omega)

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


class _Domain:
    """The arithmetic of one run: int64 with ``OMEGA`` (fast), or Python integers with
    ``math.inf`` for omega (exact, for nets whose counts come near 2**62)."""

    def __init__(self, net: Net, exact: bool) -> None:
        self.exact = exact
        pre, inc = net.pre.T.copy(), net.incidence.T.copy()
        m0 = net.initial_marking.counts.astype(np.int64)
        if exact:
            self.omega: Any = math.inf
            self.pre = pre.astype(object)
            self.inc = inc.astype(object)
            self.m0 = m0.astype(object)
        else:
            self.omega = OMEGA
            self.pre, self.inc, self.m0 = pre, inc, m0

    @staticmethod
    def fast_enough(net: Net) -> bool:
        values = [net.initial_marking.counts, net.pre, net.post]
        return all(not v.size or int(np.abs(v).max()) < _FAST_LIMIT for v in values)

    def successors(self, m: Array) -> tuple[npt.NDArray[np.intp], Array]:
        enabled = np.flatnonzero((m >= self.pre).all(axis=1))
        succ = m + self.inc[enabled]
        is_omega = m >= self.omega
        succ[:, is_omega] = self.omega
        if not self.exact and len(succ) and \
                (succ[:, ~is_omega] >= _FAST_CEILING).any():
            raise _TooLarge
        return enabled, succ

    def key(self, m: Array) -> Any:
        return tuple(m.tolist()) if self.exact else m.tobytes()

    def result(self, rows: Array) -> tuple[Array, npt.NDArray[np.bool_]]:
        """Rows as reported: omega entries hold OMEGA, with the mask beside them."""
        if not self.exact:
            return rows, np.asarray(rows >= OMEGA, dtype=bool)
        omega = np.zeros(rows.shape, dtype=bool)
        out = rows.copy()
        for i, row in enumerate(rows.tolist()):
            for j, v in enumerate(row):
                if v == math.inf:
                    omega[i, j] = True
                    out[i, j] = int(OMEGA)
        return out, omega


def _fast_then_exact(net: Net, run: Callable[[_Domain], T]) -> T:
    """``run`` on int64 when the net's numbers allow, again on Python integers when a
    count reaches the int64 run's ceiling (or the numbers are too large to start with)."""
    if _Domain.fast_enough(net):
        try:
            return run(_Domain(net, False))
        except _TooLarge:
            pass
    return run(_Domain(net, True))


def _accelerate(new: Array, ancestors: Array, omega: Any = OMEGA) -> Array:
    """Put omega where ``new`` strictly exceeds an ancestor it covers."""
    if not len(ancestors):
        return new
    covered = (ancestors <= new).all(axis=1) & (ancestors < new).any(axis=1)
    if covered.any():
        grow = (ancestors[covered] < new).any(axis=0)
        new = new.copy()
        new[grow] = omega
    return new


def _maximal(markings: Array, omega: npt.NDArray[np.bool_]) -> tuple[Array, Any]:
    """The maximal elements of a set of omega-markings (and their omega masks)."""
    if not len(markings):
        return markings, omega
    # compare with omega as infinity, exactly, whatever the dtype
    rows = [tuple(math.inf if o else v for v, o in zip(r, om, strict=True))
            for r, om in zip(markings.tolist(), omega.tolist(), strict=True)]
    order = sorted(set(rows), key=lambda r: [(-1, 0) if v == math.inf else (0, v) for v in r])
    keep = [m for m in order
            if not any(o != m and all(a >= b for a, b in zip(o, m, strict=True))
                       for o in order)]
    index = {r: i for i, r in enumerate(rows)}
    picked = [index[r] for r in keep]
    return markings[picked], omega[picked]


def karp_miller(net: Net, *, max_nodes: int = 1_000_000) -> KarpMillerTree:
    """The Karp-Miller coverability tree (nodes whose marking repeats are not expanded)."""
    _check(net)
    started = time.perf_counter()
    return _fast_then_exact(net, lambda dom: _karp_miller(net, dom, max_nodes, started))


def _karp_miller(net: Net, dom: _Domain, max_nodes: int, started: float) -> KarpMillerTree:
    m0 = dom.m0
    labels: list[Array] = [m0]
    parents, via = [-1], [-1]
    ancestors_of: list[list[int]] = [[]]
    seen: set[Any] = {dom.key(m0)}
    accelerated: list[tuple[int, int]] = []
    stack = [0]
    complete = True
    while stack:
        n = stack.pop()
        enabled, succ = dom.successors(labels[n])
        chain = ancestors_of[n] + [n]
        anc = np.array([labels[a] for a in chain], dtype=m0.dtype)
        for t, m in zip(enabled.tolist(), succ, strict=True):
            before = m
            m = _accelerate(m, anc, dom.omega)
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
            key = dom.key(m)
            if key not in seen:
                seen.add(key)
                stack.append(k)
    rows, omega = dom.result(np.array(labels, dtype=m0.dtype))
    return KarpMillerTree(net, rows, parents, via, complete,
                          time.perf_counter() - started, accelerated, omega)


def _conservative(net: Net) -> bool:
    """Is there y >= 1 with y^T W = 0 (every transition keeps a positive weighted sum)?"""
    from scipy.optimize import linprog

    from petrikit.core.petri.matrices import incidence, lp_trusted

    if not lp_trusted(net):
        return False        # "not conservative" only costs the faster path
    from petrikit.analysis.invariants import positive_invariant

    if positive_invariant(net) is not None:     # exact, and no LP to set up
        return True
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
    from petrikit.core.petri.matrices import is_small

    if not is_small(net):   # the construction compares dense markings: not for nets this size
        empty = np.zeros((0, len(net.places)), dtype=np.int64)
        return CoverabilitySet(net, empty, "minimal coverability set (not tried: net too "
                               "large)", time.perf_counter() - started, False, 0,
                               np.zeros(empty.shape, bool))
    if _conservative(net):
        from petrikit.analysis.reachability import reachability_graph

        graph = reachability_graph(net, max_states=max_nodes, edges=False, parents=False,
                                   budget=budget)
        counts = graph.counts()
        return CoverabilitySet(net, counts, "reachability set (conservative net)",
                               time.perf_counter() - started, graph.complete, graph.n_states,
                               np.zeros(counts.shape, bool))
    return _fast_then_exact(net, lambda dom: _mp(net, dom, max_nodes=max_nodes,
                                                 started=started, budget=budget))


class _Antichain:
    """The active nodes: their markings in one growing matrix, with a liveness mask.

    Both questions MP asks of every successor -- is it covered by an active node,
    which active nodes does it cover -- are one vectorised comparison over the
    matrix; deactivating a node clears its mask bit, nothing is rebuilt.
    """

    def __init__(self, n_places: int, dtype: Any = np.int64) -> None:
        self.rows = np.zeros((1024, n_places), dtype=dtype)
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

    def markings(self) -> Array:
        return self.rows[: self.used][self.alive[: self.used]].copy()


def _mp(net: Net, dom: _Domain, *, max_nodes: int, started: float,
        budget: Budget | None = None) -> CoverabilitySet:
    m0 = dom.m0
    labels: list[Array] = [m0]
    parent: list[int] = [-1]
    children: list[list[int]] = [[]]
    active = _Antichain(len(net.places), m0.dtype)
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
        _, succ = dom.successors(labels[n])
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
            m = _accelerate(m, np.array([labels[a] for a in chain], dtype=m0.dtype),
                            dom.omega)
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
    rows, omega = dom.result(active.markings())
    method = "minimal coverability set (MP algorithm" + (", exact integers)" if dom.exact
                                                         else ")")
    return CoverabilitySet(net, rows, method, time.perf_counter() - started, complete,
                           len(labels), omega)
