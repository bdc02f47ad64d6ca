"""The whole `petrikit check` report: one call, one JSON-ready object.

:func:`check` runs the cheap proofs first (LP bounds, invariants), then the
state space within a budget, then reads every property off it.  The JSON
layout is documented in ``docs/analysis.md``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from petrikit.analysis.boundedness import BoundednessReport, boundedness
from petrikit.analysis.invariants import p_invariants, t_invariants
from petrikit.analysis.properties import BehaviourReport, analyse
from petrikit.analysis.reachability import (
    DEFAULT_MAX_STATES,
    Progress,
    ReachabilityGraph,
    reachability_graph,
)
from petrikit.core.petri.net import Net
from petrikit.io.jsonout import jsonable, marking_json

__all__ = ["CheckReport", "check", "state_space_summary"]

# an unbounded net's state space is infinite: look for deadlocks in this many states only
UNBOUNDED_BUDGET = 1_000_000


@dataclass
class CheckReport:
    net: Net
    bounds: BoundednessReport
    behaviour: BehaviourReport | None
    graph: ReachabilityGraph | None
    invariants: dict[str, Any]
    seconds: float

    def properties(self) -> dict[str, bool | None]:
        b = self.behaviour
        deadlock_free = None
        if b is not None:
            deadlock_free = b.deadlock_free
        return {
            "bounded": self.bounds.bounded,
            "safe": self.bounds.safe,
            "deadlock_free": deadlock_free,
            "quasi_live": b.quasi_live if b else None,
            "live": b.live if b else None,
            "reversible": b.reversible if b else None,
        }

    def to_json(self) -> dict[str, Any]:
        net = self.net
        out: dict[str, Any] = {"net": net.name, "places": len(net.places),
                               "transitions": len(net.transitions)}
        out.update(self.properties())
        out["place_bounds"] = {p.place: (p.bound if p.bound is not None else
                                         ("inf" if p.decided else None))
                               for p in self.bounds.places}
        out["bounds"] = {p.place: {"bound": p.bound if p.bound is not None else
                                   ("inf" if p.decided else None),
                                   "exact": p.exact, "method": p.method}
                         for p in self.bounds.places}
        out["witnesses"] = {p.place: p.witness.to_dict() for p in self.bounds.places
                            if p.witness is not None}
        out["state_space"] = state_space_summary(self.graph) if self.graph else None
        b = self.behaviour
        if b is not None and b.deadlocks and self.graph is not None:
            out["deadlock"] = {"trace": b.deadlock_trace,
                               "marking": marking_json(self.graph.marking(b.deadlocks[0])),
                               "count": len(b.deadlocks)}
        else:
            out["deadlock"] = None
        out["home_states"] = b.home_states if b else None
        out["dead_transitions"] = b.dead_transitions if b and b.quasi_live is not None else None
        out["not_live"] = b.not_live if b and b.live is not None else None
        out["invariants"] = self.invariants
        out["methods"] = self.bounds.methods
        out["seconds"] = round(self.seconds, 6)
        plain: dict[str, Any] = jsonable(out)
        return plain


def state_space_summary(graph: ReachabilityGraph) -> dict[str, Any]:
    return {"complete": graph.complete, "reason": graph.reason, "states": graph.n_states,
            "edges": graph.n_edges, "max_tokens_in_place": graph.max_tokens_in_place,
            "max_tokens_per_marking": graph.max_tokens_per_marking,
            "seconds": round(graph.seconds, 6), "engine": graph.engine}


def _invariants(net: Net) -> dict[str, Any]:
    if not net.counts_exact:
        return {"p": None, "t": None, "p_covered": None, "t_covered": None}
    try:
        ps, ts = p_invariants(net), t_invariants(net)
    except ArithmeticError as err:
        return {"p": None, "t": None, "p_covered": None, "t_covered": None, "note": str(err)}
    p_cover = all(any(y[i] for y in ps) for i in range(len(net.places)))
    t_cover = all(any(x[j] for x in ts) for j in range(len(net.transitions)))
    names_p, names_t = net.place_names, net.transition_names
    return {"p": len(ps), "t": len(ts), "p_covered": p_cover, "t_covered": t_cover,
            "p_invariants": [{names_p[i]: v for i, v in enumerate(y) if v} for y in ps[:20]],
            "t_invariants": [{names_t[i]: v for i, v in enumerate(x) if v} for x in ts[:20]]}


def check(net: Net, *, max_states: int = DEFAULT_MAX_STATES,
          progress: Progress | None = None) -> CheckReport:
    """Boundedness, invariants, and (within ``max_states``) every behavioural property."""
    started = time.perf_counter()
    if net.is_plain:
        bounds = boundedness(net, max_nodes=min(max_states, 2_000_000))
        budget = max_states if bounds.bounded is not False else min(max_states,
                                                                     UNBOUNDED_BUDGET)
        graph = reachability_graph(net, max_states=budget, edges=True, parents=True,
                                   progress=progress)
        if graph.complete:
            bounds = boundedness(net, graph=graph)
    else:
        # colored: the state space is the only evidence; explore it once
        graph = reachability_graph(net, max_states=max_states, edges=True, parents=True,
                                   progress=progress)
        bounds = boundedness(net, graph=graph)
    behaviour = analyse(net, graph=graph)
    return CheckReport(net, bounds, behaviour, graph, _invariants(net),
                       time.perf_counter() - started)
