"""An explored state space as the temporal checkers see it: known edges, and what is unknown.

A :class:`Space` is read off a :class:`~petrikit.analysis.reachability.ReachabilityGraph`,
complete or not.  Its states are all the explored markings; a state is *known*
when all of its successors are (it was expanded, or it is dead); the edges are
those of the known states, in both directions (CSR), so that both the forward
and the backward searches of the fixpoints are vectorized.  State formulas are
evaluated on every state at once (:meth:`Space.atoms`), with a mask of the
states where the value is certain: every state of a place/transition net, only
the expanded ones of a colored net whose enabling depends on bindings.

The checkers are three-valued over it: ``sure`` (the formula holds, whatever the
unexplored rest of the space does) and ``maybe`` (it may hold).  On a complete
space the two agree.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.formula import Formula, evaluate
from petrikit.core.petri.net import Net

__all__ = ["Bools", "Space", "Stopped"]


class Stopped(Exception):
    """The budget ran out inside a check; the formula stays undecided."""

Bools = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]


def gather(offsets: Ints, values: Ints, nodes: Ints) -> tuple[Ints, Ints]:
    """The values of the CSR rows ``nodes``, concatenated, and for each the row it came
    from (one numpy pass; no loop over the nodes)."""
    starts = offsets[nodes]
    lengths = offsets[nodes + 1] - starts
    total = int(lengths.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    row = np.repeat(np.arange(len(nodes)), lengths)
    base = np.repeat(starts - np.concatenate(([0], np.cumsum(lengths)[:-1])), lengths)
    return values[base + np.arange(total)], nodes[row]


@dataclass
class Space:
    """The known part of a state space (see the module's text)."""

    net: Net
    graph: Any
    n: int
    src: Ints                      # known edges: src[i] -> dst[i]
    dst: Ints
    known: Bools                   # all successors of the state are among the edges
    dead: Bools                    # known to have no successor
    certain: Bools                 # where state formulas can be evaluated
    complete: bool
    budget: Any = None             # polled by the fixpoints' loops (see check)
    _fwd: tuple[Ints, Ints] | None = None
    _bwd: tuple[Ints, Ints] | None = None
    _cache: dict[Formula, Bools] = field(default_factory=dict)
    _columns: dict[int, Ints] = field(default_factory=dict)
    labels: dict[Formula, tuple[Bools, Bools]] = field(default_factory=dict)  # by ctl

    def check(self) -> None:
        """Raise :class:`~petrikit.analysis.budget.BudgetExceeded`-like ``Stopped`` when
        the budget is spent, so that no fixpoint runs past it."""
        if self.budget is not None:
            why = self.budget.exhausted()
            if why:
                raise Stopped(why)

    @classmethod
    def of(cls, net: Net, graph: Any, budget: Any = None) -> Space:
        n = graph.n_states
        offsets = np.asarray(graph.offsets, dtype=np.int64)
        n_known_edges = int(offsets[min(graph.expanded, n)])
        counts = np.diff(offsets[: n + 1])
        src = np.repeat(np.arange(n, dtype=np.int64), counts)[:n_known_edges]
        dst = np.asarray(graph.targets[:n_known_edges], dtype=np.int64)
        expanded = np.zeros(n, dtype=bool)
        expanded[: graph.expanded] = True
        if graph.complete:
            expanded[:] = True
        plain = net.is_plain
        certain = np.ones(n, dtype=bool) if plain else expanded.copy()
        space = cls(net, graph, n, src, dst, expanded, np.zeros(n, dtype=bool),
                    certain, bool(graph.complete), budget)
        # the explorer's own word, for what it expanded; an unexpanded marking is not
        # known to be dead (reading it off the counts costs a pass per transition, and
        # leaving it unknown only leaves answers out)
        space.dead[np.asarray(graph.dead, dtype=np.int64)] = True
        space.dead &= expanded
        space.known = expanded | space.dead
        return space

    # ------------------------------------------------------------ state formulas

    def evaluate(self, f: Formula) -> Bools:
        """A state formula in every state (right where :attr:`certain`)."""
        if f in self._cache:
            return self._cache[f]
        enabled = None
        if not self.net.is_plain:
            from petrikit.analysis.query.solve import _edge_enabling

            enabled = _edge_enabling(self.graph)
        cols = self._columns        # each place's counts unpacked once per space

        def column(p: int) -> Ints:
            if p not in cols:
                cols[p] = self.graph.column(p)
            return cols[p]

        value = evaluate(f, self.net, column, self.n, enabled=enabled)
        self._cache[f] = value
        return value

    def atoms(self, f: Formula) -> tuple[Bools, Bools]:
        """``(sure, maybe)`` for a state formula."""
        value = self.evaluate(f)
        if self.net.is_plain:
            return value, value
        return value & self.certain, value | ~self.certain

    # ------------------------------------------------------------ edges

    def forward(self) -> tuple[Ints, Ints]:
        """(offsets, successor) by source state, in the graph's own edge order."""
        if self._fwd is None:
            # the edges are the graph's own, grouped by source already: no sort
            offsets = np.minimum(np.asarray(self.graph.offsets[: self.n + 1], dtype=np.int64),
                                 len(self.src))
            self._fwd = (offsets, self.dst)
        return self._fwd

    def backward(self) -> tuple[Ints, Ints]:
        """(offsets, predecessor) by target state."""
        if self._bwd is None:
            # scipy's COO to CSR is a counting sort, linear in the edges (argsort is not)
            import scipy.sparse as sp

            m = sp.csr_array((np.ones(len(self.src), dtype=np.int8), (self.dst, self.src)),
                             shape=(self.n, self.n))
            self._bwd = (m.indptr.astype(np.int64), m.indices.astype(np.int64))
        return self._bwd

    def trace(self, path: list[int]) -> list[str]:
        """Transition names along a path of states (each step an edge of the space)."""
        offsets, succ = self.forward()
        names = self.net.transition_names
        out = []
        for a, b in itertools.pairwise(path):
            lo, hi = int(offsets[a]), int(offsets[a + 1])
            k = int(np.flatnonzero(succ[lo:hi] == b)[0])
            out.append(names[int(self.graph.labels[lo + k])])     # edge k of state a
        return out
