"""Behavioural properties read off a complete reachability graph.

- deadlocks: states where no transition is enabled, with a shortest trace;
- quasi-liveness: every transition can fire at least once;
- liveness: from every reachable state every transition can still fire
  later, i.e. every terminal strongly connected component (scipy's csgraph)
  contains an edge of every transition;
- reversibility: M0 can be reached again from everywhere (one SCC);
- home states: states reachable from everywhere (the unique terminal SCC);
- shortest firing sequence to a target marking, or to one covering a
  partial target.

A property of an incomplete graph is not decided: the functions return
``None`` there rather than guess.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> net = parse_net("place a = 1\\nplace b\\ntransition t : a -> b\\ntransition u : b -> a")
>>> report = analyse(net)
>>> report.deadlock_free, report.live, report.reversible
(True, True, True)
>>> shortest_sequence(net, {"b": 1})
['t']
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.analysis.reachability import (
    DEFAULT_MAX_STATES,
    AnalysisError,
    ReachabilityGraph,
    reachability_graph,
)
from petrikit.core.petri.net import Net

__all__ = [
    "BehaviourReport",
    "analyse",
    "deadlocks",
    "shortest_sequence",
    "strongly_connected",
]


def strongly_connected(graph: ReachabilityGraph) -> tuple[int, npt.NDArray[np.int32]]:
    """Number of strongly connected components and the component of every state."""
    from scipy.sparse.csgraph import connected_components

    n, labels = connected_components(graph.adjacency(), directed=True, connection="strong")
    return int(n), labels


def _edge_sources(graph: ReachabilityGraph) -> npt.NDArray[np.int64]:
    assert graph.offsets is not None
    return np.repeat(np.arange(graph.n_states, dtype=np.int64), np.diff(graph.offsets))


@dataclass
class BehaviourReport:
    """What the complete state space says; ``None`` where it was not complete."""

    graph: ReachabilityGraph
    deadlocks: list[int]
    deadlock_trace: list[str] | None
    quasi_live: bool | None
    live: bool | None
    reversible: bool | None
    home_states: int | None          # how many states are reachable from every state
    initial_is_home: bool | None
    components: int | None
    dead_transitions: list[str] = field(default_factory=list)
    not_live: list[str] = field(default_factory=list)

    def _repr_html_(self) -> str:
        """A table with the shortest deadlock trace, in a notebook (petrikit.view.svg)."""
        from petrikit.view.svg import report_html

        return report_html(self)

    @property
    def deadlock_free(self) -> bool | None:
        if self.deadlocks:
            return False
        return True if self.graph.complete else None


def deadlocks(graph: ReachabilityGraph) -> list[int]:
    """States with no enabled transition, in breadth-first order (the first is nearest)."""
    return [int(i) for i in graph.dead]


def analyse(net: Net, *, graph: ReachabilityGraph | None = None,
            max_states: int = DEFAULT_MAX_STATES, progress: Any = None,
            groups: list[list[int]] | None = None,
            group_names: list[str] | tuple[str, ...] | None = None) -> BehaviourReport:
    """Explore (unless ``graph`` is given) and read off the properties above.

    ``groups`` asks quasi-liveness and liveness of groups of transitions instead (a
    colored transition is its unfolded ones: it fires when one of them does); with
    ``group_names`` the dead and not-live transitions are named by group too."""
    if graph is None:
        graph = reachability_graph(net, max_states=max_states, edges=True, parents=True,
                                   progress=progress)
    dead = deadlocks(graph)
    trace = graph.trace_to(dead[0]) if dead and graph.parents is not None else None
    names = net.transition_names
    if not graph.complete or graph.offsets is None:
        # what a partial graph still proves: every transition seen firing
        quasi_seen = True if len(names) and bool(graph.fired.all()) else None
        return BehaviourReport(graph, dead, trace, quasi_seen, None, None, None, None, None)
    quasi = bool(graph.fired.all()) if len(names) else True
    n_comp, comp = strongly_connected(graph)
    src = _edge_sources(graph)
    assert graph.targets is not None
    assert graph.labels is not None
    tgt = graph.targets.astype(np.int64)
    leaving = comp[src] != comp[tgt]
    terminal = np.ones(n_comp, dtype=bool)
    terminal[comp[src[leaving]]] = False
    inside = ~leaving & terminal[comp[src]]
    # which transitions occur inside each terminal component
    n_t = len(names)
    present = np.zeros((n_comp, max(n_t, 1)), dtype=bool)
    present[comp[src[inside]], graph.labels[inside].astype(np.int64)] = True
    term_ids = np.flatnonzero(terminal)
    live_each = present[term_ids].all(axis=0) if n_t else np.ones(0, dtype=bool)
    live = bool(live_each.all()) if n_t else True
    dead_names = [names[t] for t in np.flatnonzero(~graph.fired)]
    not_live = [names[t] for t in np.flatnonzero(~live_each)] if n_t else []
    if groups is not None:
        fired = [bool(graph.fired[g].any()) for g in groups]
        lives = [bool(present[np.ix_(term_ids, np.array(g, dtype=np.intp))]
                      .any(axis=1).all()) if g else False for g in groups]
        quasi, live = all(fired), all(lives)
        if group_names is not None:
            dead_names = [n for n, f in zip(group_names, fired, strict=True) if not f]
            not_live = [n for n, ok in zip(group_names, lives, strict=True) if not ok]
    home = int((terminal[comp]).sum()) if len(term_ids) == 1 else 0
    initial_home = bool(len(term_ids) == 1 and terminal[comp[0]])
    return BehaviourReport(
        graph, dead, trace, quasi, live, n_comp == 1, home, initial_home, n_comp,
        dead_transitions=dead_names, not_live=not_live)


def shortest_sequence(net: Net, target: Mapping[str, int], *, covering: bool = False,
                      max_states: int = DEFAULT_MAX_STATES) -> list[str] | None:
    """A shortest firing sequence from M0 to a marking that matches ``target``.

    Only the places named in ``target`` are constrained: they must hold
    exactly these counts, or at least these with ``covering=True``.  Returns
    None when no reachable marking qualifies.

    Raises
    ------
    AnalysisError
        When the exploration stopped early (``max_states``) without finding one.
    """
    index = [net.place_index(p) for p in target]
    want = np.array([target[p] for p in target], dtype=np.int64)
    graph = reachability_graph(net, max_states=max_states, edges=False, parents=True)
    chunk = 1 << 20
    for start in range(0, graph.n_states, chunk):
        block = graph.counts(start, start + chunk)[:, index]
        ok = (block >= want).all(axis=1) if covering else (block == want).all(axis=1)
        hits = np.flatnonzero(ok)
        if len(hits):
            return graph.trace_to(start + int(hits[0]))
    if not graph.complete:
        raise AnalysisError(f"no such marking among the first {graph.n_states:,} states; the "
                            f"exploration stopped early ({graph.reason})")
    return None
