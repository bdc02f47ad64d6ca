"""The whole `petrikit check` report: one call, one JSON-ready object.

:func:`check` runs the cheap proofs first (LP bounds, invariants), then the
state space within a budget, then reads every property off it.  The JSON
layout is documented in ``docs/analysis.md``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from petrikit.analysis.boundedness import (
    BoundednessReport,
    PlaceBound,
    boundedness,
    summed_over_colors,
)
from petrikit.analysis.budget import Budget, BudgetExhausted
from petrikit.analysis.invariants import p_invariants, t_invariants
from petrikit.analysis.properties import BehaviourReport, analyse
from petrikit.analysis.reachability import (
    Progress,
    ReachabilityGraph,
    reachability_graph,
)
from petrikit.analysis.unfolding import Unfolding, finite_unfolding
from petrikit.core.petri.jsonout import jsonable, marking_json, marking_text
from petrikit.core.petri.marking import Marking
from petrikit.core.petri.net import Net
from petrikit.errors import TokenOverflowError

__all__ = ["PROPERTIES", "CheckReport", "check", "colored_maxima", "state_space_summary"]

PROPERTIES = ("bounded", "safe", "deadlock_free", "quasi_live", "live", "reversible")

# an unbounded net's state space is infinite: look for deadlocks in this many states only
UNBOUNDED_BUDGET = 1_000_000
COLORED_UNBOUNDED_BUDGET = 20_000        # colored states are explored in Python
COLORED_FIRST_LOOK = 1_000               # ... of which a first look, often enough
INVARIANT_SECONDS = 10.0
FIRST_LOOK = 1 << 16                     # markings listed before a decision diagram
SYMBOLIC_SECONDS = 60.0                  # the diagram's time without a deadline
TRACE_SECONDS = 30.0                     # at most, for a trace to a deadlock on it


@dataclass
class CheckReport:
    net: Net
    bounds: BoundednessReport
    behaviour: BehaviourReport | None
    graph: ReachabilityGraph | None
    invariants: dict[str, Any]
    seconds: float
    wanted: tuple[str, ...] = PROPERTIES
    stopped: str | None = None          # why the budget stopped a method, if it did
    proved: dict[str, bool] = field(default_factory=dict)   # decided without the graph
    unfolding: Unfolding | None = None  # the graph is of this unfolding of ``net``
    notes: list[str] = field(default_factory=list)   # workers that failed, and so on
    # decided on a decision diagram when the explicit space was cut short
    symbolic: dict[str, Any] | None = None

    def properties(self) -> dict[str, bool | None]:
        b = self.behaviour
        deadlock_free = None
        if b is not None:
            deadlock_free = b.deadlock_free
        live = b.live if b else None
        if live is None and b is not None and (b.deadlocks or b.quasi_live is False) and \
                len(self.net.transitions):
            live = False                # a deadlock, or a transition that never fires
        if deadlock_free is None:
            deadlock_free = self.proved.get("deadlock_free")
        on_diagram = self.symbolic or {}
        if deadlock_free is None:
            deadlock_free = on_diagram.get("deadlock_free")
        if live is None:
            live = on_diagram.get("live")
        safe = self.bounds.safe
        if safe is None and any(p.exact and p.bound is not None and p.bound > 1
                                for p in self.bounds.places):
            safe = False                # a reachable marking holds two tokens in a place
        # a property decided on the way (a deadlock found while bounds were asked for)
        # is shown decided: only what was asked for must be, for the report to be complete
        return {
            "bounded": self.bounds.bounded,
            "safe": safe,
            "deadlock_free": deadlock_free,
            "quasi_live": b.quasi_live if b and b.quasi_live is not None else
            on_diagram.get("quasi_live"),
            "live": live,
            "reversible": b.reversible if b and b.reversible is not None else
            on_diagram.get("reversible"),
        }

    def deadlock_marking(self) -> Marking | None:
        """The dead marking the shortest trace ends in (colored, for a colored net), or
        None without one."""
        b = self.behaviour
        if b is None or not b.deadlocks or self.graph is None:
            return None
        dead = self.graph.marking(b.deadlocks[0])
        return self.unfolding.colored_marking(dead) if self.unfolding is not None else dead

    def bound_rows(self) -> list[tuple[str, str, str]]:
        """Per place: its name, its bound as text (``unbounded``, ``?``, ``3 (at most)``)
        and how it is known."""
        return [(p.place, "unbounded" if p.decided and p.bound is None else (
                 "?" if p.bound is None else str(p.bound) + ("" if p.exact else " (at most)")),
                 p.method) for p in self.bounds.places]

    def summary(self, data: dict[str, Any] | None = None) -> list[str]:
        """The report as lines of text, what ``petrikit check`` prints around the table of
        bounds (the first line, the state space, is where the table goes): the notebook
        display and the command line show the same words."""
        data = self.to_json() if data is None else data
        net = self.net
        lines = [(f"{net.name}: {len(net.places)} places, {len(net.transitions)} "
                  f"transitions, {len(net.arcs)} arcs")]
        space = data["state_space"]
        if space is not None:
            flag = "complete" if space["complete"] else f"incomplete ({space['reason']})"
            most = "at most" if space["complete"] else "the explored states hold up to"
            lines.append(f"state space: {space['states']:,} states, {space['edges']:,} "
                         f"edges, {flag}, {space['seconds']:.2f} s; {most} "
                         f"{space['max_tokens_in_place']} tokens in a place, "
                         f"{space['max_tokens_per_marking']} in a marking; engine: "
                         f"{space['engine']}")
        if data.get("decision_diagram"):
            d = data["decision_diagram"]
            lines.append(f"decision diagram: {d['states']:,} states, {d['edges']:,} edges, "
                         f"complete, {d['nodes']:,} nodes, {d['seconds']:.2f} s; the "
                         f"behaviour below is read off it")
        for p in self.bounds.places:
            if p.witness is not None:
                w = p.witness
                lines.append(
                    f"witness that {p.place} is unbounded: fire "
                    f"[{' '.join(w.prefix) or 'nothing'}] from M0, then repeat "
                    f"[{' '.join(w.pump)}]: each round adds "
                    f"{w.after.get(p.place, 0) - w.before.get(p.place, 0)} token(s)")
        shown = [("bounded", data["bounded"]), ("safe", data["safe"]),
                 ("deadlock-free", data["deadlock_free"]), ("quasi-live", data["quasi_live"]),
                 ("live", data["live"]), ("reversible", data["reversible"])]
        lines.append("  ".join(f"{name}: {yes_no(v)}" for name, v in shown))
        dead = self.deadlock_marking()
        if data["deadlock"] and dead is not None:
            d = data["deadlock"]
            lines.append(f"deadlock ({d['count']} in all), shortest trace: "
                         f"{' '.join(d['trace']) or '(M0 itself)'} -> "
                         f"{marking_text(dead, net=self.net)}")
        elif data["deadlock"]:
            d = data["deadlock"]
            tokens = ", ".join(f"{p}: {n}" for p, n in d["marking"].items())
            trace = "no trace within the budget" if d["trace"] is None else \
                "shortest trace: " + (" ".join(d["trace"]) or "(M0 itself)")
            lines.append(f"deadlock ({d['count']:,} in all), {trace} -> {{{tokens}}}")
        if data["not_live"]:
            lines.append(f"not live: {', '.join(data['not_live'][:10])}"
                         + (" ..." if len(data["not_live"]) > 10 else ""))
        if data["dead_transitions"]:
            lines.append(f"never fire: {', '.join(data['dead_transitions'][:10])}")
        inv = data["invariants"]
        if inv.get("p") is not None:
            lines.append(f"invariants: {inv['p']} minimal P-invariants (cover every place: "
                         f"{yes_no(inv['p_covered'])}), {inv['t']} minimal T-invariants "
                         f"(cover every transition: {yes_no(inv['t_covered'])})")
        return lines

    def __repr__(self) -> str:
        decided = ", ".join(f"{k.replace('_', '-')}: {yes_no(v)}"
                            for k, v in self.properties().items() if k in self.wanted)
        states = f", {self.graph.n_states:,} states" if self.graph is not None else ""
        return f"<CheckReport {self.net.name}: {decided}{states}>"

    def _repr_html_(self) -> str:
        """The report as a table in a notebook (petrikit.view.reports)."""
        from petrikit.view.reports import check_html

        return check_html(self)

    @property
    def complete(self) -> bool:
        """Every property asked for was decided."""
        props = self.properties()
        return all(props[k] is not None for k in self.wanted)

    def to_json(self) -> dict[str, Any]:
        net = self.net
        out: dict[str, Any] = {"net": net.name, "places": len(net.places),
                               "transitions": len(net.transitions),
                               "complete": self.complete, "stopped": self.stopped}
        out.update(self.properties())
        # only a bound a reachable marking attains is "the" bound; an LP's upper bound
        # is in "bounds", marked exact: false
        out["place_bounds"] = {p.place: ((p.bound if p.exact else None)
                                         if p.bound is not None else
                                         ("inf" if p.decided else None))
                               for p in self.bounds.places}
        out["bounds"] = {p.place: {"bound": p.bound if p.bound is not None else
                                   ("inf" if p.decided else None),
                                   "exact": p.exact, "method": p.method}
                         for p in self.bounds.places}
        out["witnesses"] = {p.place: p.witness.to_dict() for p in self.bounds.places
                            if p.witness is not None}
        # a complete graph of an unfolding has made the colored bounds already
        known = [p.bound or 0 for p in self.bounds.places] \
            if self.unfolding is not None and self.graph and self.graph.complete else None
        out["state_space"] = state_space_summary(self.graph, self.unfolding, known) \
            if self.graph else None
        b = self.behaviour
        dead = self.deadlock_marking()
        if b is not None and dead is not None:
            out["deadlock"] = {"trace": b.deadlock_trace, "marking": marking_json(dead),
                               "count": len(b.deadlocks)}
        elif self.symbolic is not None and self.symbolic.get("deadlock"):
            out["deadlock"] = self.symbolic["deadlock"]
        else:
            out["deadlock"] = None
        out["home_states"] = b.home_states if b else None
        out["dead_transitions"] = b.dead_transitions if b and b.quasi_live is not None else None
        out["not_live"] = b.not_live if b and b.live is not None else None
        out["invariants"] = self.invariants
        out["methods"] = self.bounds.methods + (
            ["deadlock freedom: state equation (ILP)"] if self.proved.get("deadlock_free")
            else [])
        if self.symbolic is not None:
            out["decision_diagram"] = self.symbolic["summary"]
            out["methods"].append("behaviour: decision diagrams")
        if self.notes:
            out["notes"] = self.notes
        out["seconds"] = round(self.seconds, 6)
        plain: dict[str, Any] = jsonable(out)
        return plain


def yes_no(value: bool | None) -> str:
    """A decided property as ``yes`` or ``no``, an undecided one as ``not decided``."""
    return "not decided" if value is None else ("yes" if value else "no")


def state_space_summary(graph: ReachabilityGraph, unfolding: Unfolding | None = None,
                        maxima: list[int] | None = None) -> dict[str, Any]:
    """The JSON summary of a state space; of a colored net's ``unfolding``, it names
    the unfolding as the engine and counts a place's tokens over all its colors (from
    ``maxima``, per colored place, when the caller has them: see :func:`colored_maxima`)."""
    out: dict[str, Any] = {"complete": graph.complete, "reason": graph.reason, "states": graph.n_states,
           "edges": graph.n_edges, "max_tokens_in_place": graph.max_tokens_in_place,
           "max_tokens_per_marking": graph.max_tokens_per_marking,
           "seconds": round(graph.seconds, 6), "engine": graph.engine}
    if unfolding is not None:
        out["engine"] = through_unfolding(unfolding, graph.engine)
        if unfolding.pruned_places is not None:
            # what the fixpoint over the colors left out: never there, never fired
            out["unfolding_left_out"] = {"colors": unfolding.pruned_places,
                                         "candidate_bindings": unfolding.pruned}
        if maxima is None:
            maxima = colored_maxima(graph, unfolding)
        # two counts, both named: a colored place's tokens over all its colors (what the
        # net's own places hold), and one unfolded place's (one color; the Model
        # Checking Contest's MAX_TOKEN_IN_PLACE)
        out["max_tokens_in_unfolded_place"] = out["max_tokens_in_place"]
        out["max_tokens_in_place"] = max(maxima, default=0)
    return out


def through_unfolding(unfolding: Unfolding, engine: str) -> str:
    """The engine's name when it ran on a colored net's unfolding."""
    return (f"unfolding ({len(unfolding.net.places):,} places, "
            f"{len(unfolding.net.transitions):,} transitions) + {engine}")


def colored_maxima(graph: ReachabilityGraph, unfolding: Unfolding) -> list[int]:
    """Per colored place, the most tokens over all its colors in the explored states of
    its ``unfolding``: a place with at most one color ever marked has the kernel's own
    maximum; the others' columns are read and summed a chunk of states at a time
    (never all the counts at once), all such places in one pass."""
    place_max = graph.place_maxima.tolist()
    out = [max((place_max[q] for q in group), default=0) for group in unfolding.place_groups]
    summed = [(i, [q for q in group if place_max[q]])
              for i, group in enumerate(unfolding.place_groups)]
    summed = [(i, marked) for i, marked in summed if len(marked) > 1]
    if not summed:
        return out
    read = [q for _, marked in summed for q in marked]
    starts = np.cumsum([0] + [len(marked) for _, marked in summed[:-1]])
    best = np.zeros(len(summed), dtype=np.int64)
    chunk = max(1, (1 << 22) // len(read))          # some 32 MB of counts at a time
    for a in range(0, graph.n_states, chunk):
        sums = np.add.reduceat(graph.columns(read, a, a + chunk), starts, axis=1)
        best = np.maximum(best, sums.max(axis=0))
    for (i, _), b in zip(summed, best.tolist(), strict=True):
        out[i] = b
    return out


def _invariants(net: Net, budget: Budget | None) -> dict[str, Any]:
    from petrikit.core.petri.matrices import is_small

    none: dict[str, Any] = {"p": None, "t": None, "p_covered": None, "t_covered": None}
    if not net.counts_exact:
        return none
    if not is_small(net):
        return {**none, "note": "not computed: the net is too large for exact elimination"}
    try:
        ps = p_invariants(net, budget=budget)
        ts = t_invariants(net, budget=budget)
    except ArithmeticError as err:
        return {**none, "note": str(err)}
    except BudgetExhausted as err:
        return {**none, "note": f"not computed within the budget ({err.reason})"}
    p_cover = all(any(y[i] for y in ps) for i in range(len(net.places)))
    t_cover = all(any(x[j] for x in ts) for j in range(len(net.transitions)))
    names_p, names_t = net.place_names, net.transition_names
    return {"p": len(ps), "t": len(ts), "p_covered": p_cover, "t_covered": t_cover,
            "p_invariants": [{names_p[i]: v for i, v in enumerate(y) if v} for y in ps[:20]],
            "t_invariants": [{names_t[i]: v for i, v in enumerate(x) if v} for x in ts[:20]]}


def check(net: Net, *, max_states: int | None = None, progress: Progress | None = None,
          budget: Budget | None = None,
          wanted: tuple[str, ...] | list[str] | None = None,
          on_bounds: Callable[[BoundednessReport], object] | None = None) -> CheckReport:
    """Boundedness, invariants, and every behavioural property the budget allows.

    ``wanted`` names the properties to decide (from :data:`PROPERTIES`; default
    all, with invariants); methods that only serve the others are skipped.
    ``on_bounds`` hears the boundedness verdict as soon as there is one, before the
    state space is explored for the rest (``petrikit check`` prints it at once).
    """
    started = time.perf_counter()
    budget = budget if budget is not None else Budget(max_states=max_states)
    if max_states is not None and budget.max_states is None:
        budget.max_states = max_states
    chosen = tuple(PROPERTIES if wanted is None else
                   [w.replace("-", "_") for w in wanted])
    unknown = [w for w in chosen if w not in PROPERTIES]
    if unknown:
        raise ValueError(f"unknown property {unknown[0]!r}; choose from {', '.join(PROPERTIES)}")
    full = wanted is None
    if not net.is_plain:
        # finite colors: the unfolding runs on the P/T methods and the C kernel
        unfolding = finite_unfolding(net, budget=budget)
        if unfolding is not None:
            inner = check(unfolding.net, progress=progress, budget=budget, wanted=wanted,
                          on_bounds=on_bounds)
            return _in_colored_terms(net, unfolding, inner, time.perf_counter() - started)
    behavioural = {"deadlock_free", "quasi_live", "live", "reversible"} & set(chosen)
    graph: ReachabilityGraph | None = None
    symbolic: dict[str, Any] | None = None
    proved: dict[str, bool] = {}
    beside: dict[Any, Any] = {}           # what the workers beside the exploration found
    side_notes: list[str] = []
    if net.is_plain:
        # a full check explores anyway, and a complete state space makes exact bounds
        # (an LP per place) needless: it settles the yes or no first (one LP, or a
        # pump) and leaves the LPs for a state space cut short; asked for "safe" alone,
        # the LPs may spare the exploration, so they come first
        tight_first = "safe" in chosen and not full
        bounds = boundedness(net, budget=budget, check_attained=tight_first,
                             tight=tight_first)
        settled = bounds.bounded is not None and (
            "safe" not in chosen or bounds.safe is not None)
        explore = bool(behavioural) or not settled or full
        if on_bounds is not None and bounds.bounded is not None and explore:
            on_bounds(bounds)
        # with more than one job, what does not need the state space runs beside it
        side = _beside_the_exploration(net, budget, full, chosen) if explore else None
        if explore and budget.exhausted() is None:
            # an unbounded net has no end; nor may a net with inhibitor arcs that
            # nothing proved bounded (boundedness is undecidable for them)
            cap = UNBOUNDED_BUDGET if bounds.bounded is False or (
                bounds.bounded is None and net.has_inhibitors) else None
            if bounds.bounded is True and behavioural:
                # past a first look, a bounded net's behaviour may be read off a decision
                # diagram at once, where listing the markings would fill the memory
                graph = _explore(net, FIRST_LOOK, progress, budget)
                if graph is not None and not graph.complete:
                    symbolic = _on_a_diagram(net, budget.slice(0.5, at_most=None if
                                             budget.remaining() is not None else
                                             SYMBOLIC_SECONDS), behavioural)
                    if symbolic is not None and behavioural <= set(symbolic):
                        graph = None          # every behavioural question is answered
                    else:
                        graph = None          # the rest from the markings, listed
                        if symbolic is not None and not behavioural & set(symbolic):
                            symbolic = None
                if graph is None and symbolic is None:
                    graph = _explore(net, cap, progress, budget.slice(0.75)
                                     if budget.remaining() is not None else budget)
            else:
                # with a deadline, the bounds keep a share of the time in case it is cut
                # short
                graph = _explore(net, cap, progress, budget.slice(0.75)
                                 if budget.remaining() is not None else budget)
        if side is not None:
            if graph is not None and graph.complete:   # the space says both exactly
                side.drop("bounds")
                side.drop("deadlock_free")
            found = side.collect()
            side.stop()
            beside = found.answers
            side_notes.extend(found.notes)
        if graph is not None and graph.complete:
            bounds = boundedness(net, graph=graph)
        elif full and "bounds" in beside:
            places, methods, seconds = beside["bounds"]
            bounds = BoundednessReport(net, places, seconds, methods)
        elif full and budget.exhausted() is None:
            bounds = boundedness(net, budget=budget, check_attained=True, tight=True)
    else:
        # colored: a pump on the token counts (value-oblivious nets) proves unboundedness
        # at once; otherwise the state space is the evidence, explored once
        from petrikit.analysis.boundedness import counts_bounds

        bounds = counts_bounds(net, budget)
        if on_bounds is not None and bounds.bounded is not None:
            on_bounds(bounds)
        explore = bool(behavioural) or bounds.bounded is None or full
        if bounds.bounded is False:
            # an infinite state space: a part of it can only show a deadlock, or every
            # transition firing; the state equation may settle deadlocks without it
            if "deadlock_free" in chosen and _no_deadlock(net, budget):
                proved["deadlock_free"] = True
            explore = explore and ("quasi_live" in chosen or "deadlock_free" not in proved)
        if explore:
            cap = COLORED_UNBOUNDED_BUDGET if bounds.bounded is False else None
            graph = None
            if cap is not None:
                # all a part of an infinite space can show is a deadlock and which
                # transitions fire: a first look often shows both, and then the rest
                # of the cap (seconds in Python) would show nothing more
                graph = _explore(net, COLORED_FIRST_LOOK, progress, budget)
                if graph is None or not graph.fired.all() or (
                        "deadlock_free" in chosen and "deadlock_free" not in proved and
                        not len(graph.dead)):
                    graph = None
            if graph is None:
                graph = _explore(net, cap, progress, budget)
            if graph is not None and graph.complete:
                bounds = boundedness(net, graph=graph)
    behaviour = analyse(net, graph=graph) if graph is not None else None
    if "deadlock_free" in chosen and "deadlock_free" not in proved and (
            behaviour is None or behaviour.deadlock_free is None) and (
            beside.get("deadlock_free") or _no_deadlock(net, budget)):
        proved["deadlock_free"] = True      # none in what was explored, none at all
    # the minimal invariants can be exponentially many: a share of the time, 10 s at most
    invariants = beside["invariants"] if "invariants" in beside else \
        _invariants(net, budget.slice(0.25, at_most=INVARIANT_SECONDS)) \
        if full and budget.exhausted() is None else (
        {"p": None, "t": None, "p_covered": None, "t_covered": None} | (
            {"note": "not computed within the budget"} if full else {}))
    stopped = budget.exhausted()
    if stopped is None and graph is not None and not graph.complete:
        stopped = graph.reason
    if stopped is None and explore and graph is None and symbolic is None:
        stopped = "token overflow"      # see _explore: no state space to read
    return CheckReport(net, bounds, behaviour, graph, invariants,
                       time.perf_counter() - started, chosen, stopped, proved,
                       notes=side_notes, symbolic=symbolic)


def _on_a_diagram(net: Net, budget: Budget, wanted: set[str]) -> dict[str, Any] | None:
    """The behavioural properties in ``wanted`` read off the reachable set's decision
    diagram (:mod:`petrikit.analysis.symbolic`), for a bounded net whose explicit space
    the budget cut short; None when the engine refuses the net or does not finish.  What
    the budget stops on the way is left out."""
    from petrikit.analysis.symbolic import SymbolicStopped, finished_space

    space = finished_space(net, budget)
    if space is None:
        return None
    out: dict[str, Any] = {}
    try:
        out["summary"] = space.summary()
        transitions = range(len(net.transitions))
        if wanted & {"deadlock_free", "live"}:
            dead = space.dead()
            out["deadlock_free"] = dead == 0
            if dead:
                trace = space.trace_within(dead, budget.slice(0.3, at_most=TRACE_SECONDS))
                out["deadlock"] = {"count": space.count(dead), "trace": trace,
                                   "marking": space.marking_in(space.trace_end(dead)
                                                               if trace is not None else dead)}
        if wanted & {"quasi_live", "live"}:
            out["quasi_live"] = all(space.enabling(t) != 0 for t in transitions)
        if "live" in wanted:
            out["live"] = out["deadlock_free"] and out["quasi_live"] and \
                all(space.live([t]) for t in transitions)
        if "reversible" in wanted:
            # a reachable dead marking other than M0 never leads back to M0
            dead = space.dead()
            out["reversible"] = False if dead and dead != space.initial_marking() \
                else space.reversible()
    except SymbolicStopped:
        pass
    return out


def _in_colored_terms(net: Net, unfolding: Unfolding, inner: CheckReport,
                      seconds: float) -> CheckReport:
    """The unfolding's report said of the colored net: a place's bound is over all its
    colors, a transition is dead or live as the group of its bindings is."""
    graph = inner.graph
    groups = unfolding.place_groups
    if graph is not None and graph.complete:
        places = [PlaceBound(p, b, True, "state space (unfolding)") for p, b in
                  zip(net.place_names, colored_maxima(graph, unfolding), strict=True)]
    else:
        places = [summed_over_colors(p, [inner.bounds.places[k] for k in g], unfolding)
                  for p, g in zip(net.place_names, groups, strict=True)]
    bounds = BoundednessReport(net, places, inner.bounds.seconds,
                               [f"{m} (on the unfolding)" for m in inner.bounds.methods])
    behaviour = None
    if graph is not None:
        behaviour = analyse(unfolding.net, graph=graph, group_names=net.transition_names,
                            groups=unfolding.transition_groups)
    return CheckReport(net, bounds, behaviour, graph, inner.invariants, seconds,
                       inner.wanted, inner.stopped, inner.proved, unfolding)


def _beside_the_exploration(net: Net, budget: Budget, full: bool,
                            chosen: tuple[str, ...]) -> Any:
    """Workers for what ``check`` needs besides the state space, started before it is
    explored: the tight bounds (for a space cut short), the state equation and
    siphons on deadlocks, the invariants.  None with one job (they run after it)."""
    from petrikit.analysis.portfolio import Background, Technique, jobs_of

    if jobs_of(budget) < 2:
        return None

    def bounds(b: Budget, emit: Any) -> None:
        report = boundedness(net, budget=b, check_attained=True, tight=True)
        emit("bounds", (report.places, report.methods, report.seconds))

    def deadlock_free(b: Budget, emit: Any) -> None:
        emit("deadlock_free", _no_deadlock(net, b))

    def invariants(b: Budget, emit: Any) -> None:
        emit("invariants", _invariants(net, b.slice(0.25, at_most=INVARIANT_SECONDS)))

    # the invariants first (always wanted); deadlocks and bounds count only if the
    # exploration is cut short
    techniques = ([Technique("invariants", invariants)] if full else []) + \
        ([Technique("deadlock_free", deadlock_free)] if "deadlock_free" in chosen else []) + \
        ([Technique("bounds", bounds)] if full else [])
    if not techniques:
        return None
    return Background(techniques, [t.name for t in techniques], budget)   # key = name


def _explore(net: Net, cap: int | None, progress: Progress | None,
             budget: Budget) -> ReachabilityGraph | None:
    """The state space, or None when a reachable count would pass 2**63 - 1: then the
    answers that need it stay unknown, and what else was proved is still reported."""
    try:
        return reachability_graph(net, max_states=cap, edges=True, parents=True,
                                  progress=progress, budget=budget)
    except TokenOverflowError:
        return None


def _no_deadlock(net: Net, budget: Budget) -> bool:
    """Does the state equation rule out every deadlock?"""
    from petrikit.core.petri.matrices import lp_trusted

    if budget.exhausted() is not None or not lp_trusted(net):
        return False
    from petrikit.analysis.query import Solver
    from petrikit.core.petri.formula import Deadlock, Query

    [dead] = Solver(net, budget.slice(0.5)).solve([Query("EF", Deadlock())], explore=False)
    return dead.value is False
