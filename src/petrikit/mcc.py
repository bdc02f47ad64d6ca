"""The Model Checking Contest's examinations, with the contest's input and output conventions.

This module sits at the application layer, beside the command line: it reads the
contest's directory (``model.pnml`` through :mod:`petrikit.io`, the property files
through :mod:`petrikit.io.properties`) and prints the contest's lines, so
that :mod:`petrikit.analysis` itself imports no I/O.

A contest run gives a directory holding ``model.pnml`` and the property
files, and names the examination (``BK_EXAMINATION``) and the time budget
(``BK_TIME_CONFINEMENT``, seconds).  :func:`run` answers the examination and
returns the lines a contest tool prints: ``STATE_SPACE ...``, ``FORMULA <id>
<answer> TECHNIQUES ...``, ``CANNOT_COMPUTE`` or ``DO_NOT_COMPETE``.  A line is
printed only for an answer that a method proved (see ``docs/analysis.md``);
what was not decided within the budget is left out.

Examples
--------
>>> import pathlib, tempfile
>>> from petrikit.dsl import parse_net
>>> from petrikit.io.pnml import save_pnml
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> save_pnml(parse_net("place p = 1\\nplace q\\ntransition t : p -> q"), folder / "model.pnml")
>>> for line in run(folder, "ReachabilityDeadlock").lines:
...     print(line)
FORMULA ReachabilityDeadlock TRUE TECHNIQUES EXPLICIT STUBBORN_SETS
>>> run(folder, "StateSpace").lines[0]
'STATE_SPACE STATES 2 TECHNIQUES DECISION_DIAGRAMS'
"""

from __future__ import annotations

import math
import os
import pathlib
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.analysis.budget import Budget
from petrikit.analysis.query.solve import QueryResult, Solver
from petrikit.analysis.unfolding import Unfolding, unfold
from petrikit.core.petri.formula import Deadlock, Fireable, Le, Linear, Or, Query
from petrikit.core.petri.net import Net
from petrikit.errors import MCCError, PetriError
from petrikit.io.pnml import load_pnml
from petrikit.io.properties import load_properties

__all__ = ["EXAMINATIONS", "GLOBAL", "PROPERTY_FILES", "TEMPORAL", "MCCError", "Outcome", "run",
           "working_seconds"]

TEMPORAL = ("CTLCardinality", "CTLFireability", "LTLCardinality", "LTLFireability")
PROPERTY_FILES = ("UpperBounds", "ReachabilityCardinality", "ReachabilityFireability",
                  *TEMPORAL)
GLOBAL = ("ReachabilityDeadlock", "OneSafe", "StableMarking", "QuasiLiveness", "Liveness")
EXAMINATIONS = ("StateSpace", *PROPERTY_FILES, *GLOBAL)
SCC_SECONDS_PER_EDGE = 2e-7      # scipy's strongly connected components, measured generously


@dataclass
class Outcome:
    """The lines to print, and what stands behind them."""

    examination: str
    lines: list[str] = field(default_factory=list)
    results: list[QueryResult] = field(default_factory=list)
    complete: bool = True
    seconds: float = 0.0
    note: str = ""

    def _repr_html_(self) -> str:
        """The result lines in a notebook (petrikit.view.reports)."""
        from petrikit.view.reports import outcome_html

        return outcome_html(self)

    def to_json(self) -> dict[str, Any]:
        return {"examination": self.examination, "lines": self.lines,
                "complete": self.complete, "seconds": round(self.seconds, 3),
                "note": self.note or None, "results": [r.to_json() for r in self.results]}


def _formula_line(ident: str, answer: str, techniques: tuple[str, ...]) -> str:
    return f"FORMULA {ident} {answer} TECHNIQUES {' '.join(techniques) or 'EXPLICIT'}"


def working_seconds(timeout: float | None = None) -> float | None:
    """The time to work: ``timeout`` (else ``BK_TIME_CONFINEMENT``) less a tenth, so that
    the answers are printed before the contest's clock runs out; None without either."""
    if timeout is None and os.environ.get("BK_TIME_CONFINEMENT"):
        try:
            timeout = float(os.environ["BK_TIME_CONFINEMENT"])
        except ValueError:
            raise MCCError("BK_TIME_CONFINEMENT must be a number of seconds, got "
                           f"{os.environ['BK_TIME_CONFINEMENT']!r}") from None
    if timeout is not None and not (math.isfinite(timeout) and timeout > 0):
        raise MCCError(f"the time confinement must be a positive number of seconds, got "
                       f"{timeout!r}")
    return None if timeout is None else max(timeout * 0.9, 0.1)


def run(directory: str | pathlib.Path = ".", examination: str | None = None, *,
        timeout: float | None = None, budget: Budget | None = None,
        jobs: int | None = None, reduce: bool = True, por: bool = True) -> Outcome:
    """Answer one examination on the model in ``directory``.

    ``examination`` and ``timeout`` default to ``BK_EXAMINATION`` and
    ``BK_TIME_CONFINEMENT``; the work stops a little before the time is up
    (90 %), so that the answers are printed in time.  ``jobs`` is the number of
    worker processes (default: every core; ignored when ``budget`` is given, whose
    own ``jobs`` counts).  ``reduce=False`` turns the structural reductions off,
    ``por=False`` the stubborn sets.
    """
    started = time.perf_counter()
    exam = examination or os.environ.get("BK_EXAMINATION")
    if not exam:
        raise MCCError("no examination: give one or set BK_EXAMINATION")
    if exam not in EXAMINATIONS:
        raise MCCError(f"unknown examination {exam!r}; petrikit answers "
                       f"{', '.join(EXAMINATIONS)}")
    if budget is None:
        budget = Budget(timeout=working_seconds(timeout), jobs=jobs)
    folder = pathlib.Path(directory)
    model = folder / "model.pnml"
    if not model.is_file():
        raise MCCError(f"{folder}: no model.pnml")
    unfolding = None
    try:
        net = load_pnml(model, ids=True)
        if not net.is_plain:        # a -COL- model: analysed as its P/T unfolding
            unfolding = unfold(net, budget=budget.slice(0.5))
            net = unfolding.net
    except PetriError as err:
        out = Outcome(exam, ["CANNOT_COMPUTE"], complete=False, note=str(err))
        out.seconds = time.perf_counter() - started
        return out
    if exam in PROPERTY_FILES:
        xml = folder / f"{exam}.xml"
        if not xml.is_file():
            raise MCCError(f"{folder}: no {exam}.xml")
        queries = load_properties(xml, net, skip_unsupported=True, unfolding=unfolding,
                                  ltl=exam.startswith("LTL"))
        known = _on_quotient_queries(net, budget, unfolding, queries) \
            if unfolding is not None and not exam.startswith(("CTL", "LTL")) else {}
        rest = [q for k, q in enumerate(queries) if k not in known]
        outcome = _properties(net, exam, rest, budget, Methods(reduce, por)) if rest \
            else Outcome(exam)
        if known:
            outcome = _merged(exam, queries, known, outcome)
    elif exam == "StateSpace":
        outcome = _state_space(net, budget, unfolding)
    else:
        groups = _Groups.of(net, unfolding)
        quotient = _on_quotient(net, exam, budget, unfolding, groups=groups) \
            if unfolding is not None else None
        outcome = quotient or _global(net, exam, budget, groups, Methods(reduce, por))
    outcome.seconds = time.perf_counter() - started
    if not outcome.lines:
        outcome.lines = ["CANNOT_COMPUTE"]
        outcome.complete = False
    return outcome


@dataclass(frozen=True)
class Methods:
    """The solver's switches a run was given (``reduce``, ``por``)."""

    reduce: bool = True
    por: bool = True

    def solver(self, net: Net, budget: Budget, **options: Any) -> Solver:
        return Solver(net, budget, reduce=self.reduce, por=self.por, **options)


EVERY_METHOD = Methods()


def _properties(net: Net, exam: str, queries: list[Query], budget: Budget,
                methods: Methods = EVERY_METHOD) -> Outcome:
    results = methods.solver(net, budget).solve(queries)
    out = Outcome(exam, results=results)
    for r in results:
        if r.value is None:
            out.complete = False
            continue
        out.lines.append(_formula_line(r.query.name, r.answer_text(), r.techniques))
    return out


def _state_space(net: Net, budget: Budget, unfolding: Unfolding | None = None) -> Outcome:
    from petrikit.analysis.reachability import reachability_graph

    out = Outcome("StateSpace")
    symbolic = _symbolic_state_space(net, budget)
    if symbolic is not None:
        return symbolic
    if unfolding is not None:
        quotient = _symmetric_state_space(net, budget, unfolding)
        if quotient is not None:
            return quotient
    if net.is_plain:
        from petrikit.analysis.pumping import find_pumps
        from petrikit.analysis.structural import structural_boundedness

        # an unbounded net has no finite state space: say so early, with the proof
        if not structural_boundedness(net, budget).bounded:
            pumps = find_pumps(net, budget=budget.slice(0.2, at_most=10.0), first=True)
            if pumps:
                w = next(iter(pumps.values()))
                out.complete = False
                out.note = (f"unbounded: place {w.place} grows by repeating "
                            f"[{' '.join(w.pump)}] after [{' '.join(w.prefix)}]")
                return out
    graph = reachability_graph(net, edges=False, parents=False, budget=budget)
    if not graph.complete:
        out.complete = False
        out.note = f"state space incomplete ({graph.reason})"
        return out
    out.lines = _state_space_lines(graph.n_states, graph.n_edges, graph, ("EXPLICIT",))
    return out


SYMBOLIC_SHARE = 0.5
"""The part of the budget the decision diagrams get before explicit exploration (which
cannot list past about 10^8 markings in a contest's hour on this machine anyway)."""


def _symbolic_state_space(net: Net, budget: Budget) -> Outcome | None:
    """The state space counted on decision diagrams (:mod:`petrikit.analysis.symbolic`)
    within :data:`SYMBOLIC_SHARE` of the budget; None when the engine refuses the net
    (a place without a bound) or stops, leaving it to explicit exploration."""
    space = _diagram(net, budget)
    if space is None:
        return None
    out = Outcome("StateSpace")
    out.lines = _state_space_lines(space.states, space.edges, space, ("DECISION_DIAGRAMS",))
    out.note = f"{space.nodes:,} decision-diagram nodes"
    return out


def _diagram(net: Net, budget: Budget) -> Any:
    """The reachable set as a decision diagram within :data:`SYMBOLIC_SHARE` of the
    budget, or None (refused, or unfinished)."""
    from petrikit.analysis.symbolic import finished_space

    return finished_space(net, budget.slice(SYMBOLIC_SHARE), then=budget)


def _state_space_lines(states: int, edges: int, graph: Any, techniques: tuple[str, ...]
                       ) -> list[str]:
    tech = "TECHNIQUES " + " ".join(techniques)
    return [f"STATE_SPACE STATES {states} {tech}",
            f"STATE_SPACE TRANSITIONS {edges} {tech}",
            f"STATE_SPACE MAX_TOKEN_IN_PLACE {graph.max_tokens_in_place} {tech}",
            f"STATE_SPACE MAX_TOKEN_PER_MARKING {graph.max_tokens_per_marking} {tech}"]


def _symmetric_state_space(net: Net, budget: Budget, unfolding: Unfolding
                           ) -> Outcome | None:
    """The state space counted on its quotient by a symmetry of the colored model
    (:mod:`petrikit.analysis.symmetry`): each class's size is its markings, each of its
    markings has the class's out-degree, and the bounds are the same in a class.  None
    when the model has no symmetry or the quotient is not finished."""
    from petrikit.analysis.symmetry import find_symmetry, whole_space

    sym = find_symmetry(unfolding)
    graph = _quotient(net, budget, sym) if sym is not None else None
    if sym is None or graph is None:
        return None
    states, edges = whole_space(sym, graph)
    out = Outcome("StateSpace")
    out.lines = _state_space_lines(states, edges, graph, _SYMMETRIC)
    out.note = (f"{graph.n_states:,} classes of markings under the {sym.kind} symmetry of "
                f"sort {sym.sort} ({len(sym.blocks)} colors)")
    return out


def _quotient(net: Net, budget: Budget, sym: Any, *, edges: bool = False) -> Any:
    """The quotient of a symmetric colored model's state space by ``sym``, when it is
    finished within half the budget; else None."""
    from petrikit.analysis.reachability import reachability_graph

    graph = reachability_graph(net, edges=edges, parents=False, budget=budget.slice(0.5),
                               symmetry=sym)
    return graph if graph.complete else None


def _on_quotient(net: Net, exam: str, budget: Budget, unfolding: Unfolding,
                 groups: _Groups) -> Outcome | None:
    """A global examination answered on the quotient (:func:`_quotient`): dead
    markings, colored places' sums and which colored transitions fire do not tell the
    symmetric sort's colors apart, and the quotient is a bisimulation for them, so
    ``AG EF fireable(t)`` (Liveness) is read off its terminal components as on the
    whole graph.  None when there is no finished quotient."""
    from petrikit.analysis.properties import analyse
    from petrikit.analysis.symmetry import find_symmetry

    sym = find_symmetry(unfolding)
    graph = _quotient(net, budget, sym, edges=exam == "Liveness") if sym is not None else None
    if sym is None or graph is None:
        return None
    if exam == "Liveness":
        value = analyse(net, graph=graph, groups=groups.transitions).live
        if value is None:
            return None
    elif exam == "ReachabilityDeadlock":
        value = len(graph.dead) > 0
    elif exam == "QuasiLiveness":
        value = all(bool(graph.fired[g].any()) for g in groups.transitions)
    else:
        low, high = _group_extremes(graph, groups)
        value = bool((high <= 1).all()) if exam == "OneSafe" else bool((low == high).any())
    out = Outcome(exam, note=f"{graph.n_states:,} classes of markings under the {sym.kind} "
                             f"symmetry of sort {sym.sort}")
    out.lines = [_formula_line(exam, "TRUE" if value else "FALSE", _SYMMETRIC)]
    return out


_SYMMETRIC = ("EXPLICIT", "SYMMETRIES")


def _on_quotient_queries(net: Net, budget: Budget, unfolding: Unfolding,
                         queries: list[Query]) -> dict[int, QueryResult]:
    """The queries a renaming of the symmetric sort's colors leaves alone (bounds of
    place sets and EF / AG formulas whose atoms it maps onto themselves), answered on
    the finished quotient; by index.  Empty when there is none."""
    from petrikit.analysis.symmetry import find_symmetry
    from petrikit.core.petri.formula import evaluate

    sym = find_symmetry(unfolding)
    if sym is None:
        return {}
    asked = {k: q for k, q in enumerate(queries) if _symmetric_query(unfolding, q, sym)}
    if not asked:
        return {}
    graph = _quotient(net, budget, sym)
    if graph is None:
        return {}
    out: dict[int, QueryResult] = {}
    for k, q in asked.items():
        if q.kind == "bound":
            total = np.zeros(graph.n_states, dtype=np.int64)
            for p in q.places:
                total += graph.column(p)
            value: Any = int(total.max(initial=0))
        else:
            assert q.formula is not None
            holds = evaluate(q.formula, net, graph.column, graph.n_states)
            value = bool(holds.any()) if q.kind == "EF" else bool(holds.all())
        out[k] = QueryResult(q, value, techniques=_SYMMETRIC)
    return out


def _symmetric_query(unfolding: Unfolding, q: Query, sym: Any) -> bool:
    """Does a renaming of the symmetric sort's colors leave the query alone?  Its sums
    weigh every color of a place alike, and a fireability atom asks for whole colored
    transitions (a renaming maps a binding onto another of the same transition)."""
    from petrikit.core.petri.formula import Fireable, Le, subformulas

    if q.kind == "bound":
        return _invariant(q.places, sym)
    if q.kind not in ("EF", "AG") or q.formula is None:
        return False
    groups = unfolding.transition_groups
    origin = unfolding.origin.tolist()
    for f in subformulas(q.formula):
        if isinstance(f, Le) and not _invariant_weights(dict(f.expr.terms), sym):
            return False
        if isinstance(f, Fireable) and not set(f.transitions) >= {
                u for t in f.transitions for u in groups[origin[t]]}:
            return False
    return True


def _invariant_weights(weights: dict[int, int], sym: Any) -> bool:
    """Are the weights the same down each column of the symmetry's blocks?"""
    for column in np.asarray(sym.blocks).T.tolist():
        if len({weights.get(p, 0) for p in column}) > 1:
            return False
    return True


def _merged(exam: str, queries: list[Query], known: dict[int, QueryResult],
            rest: Outcome) -> Outcome:
    """One outcome in the property file's order: the quotient's answers and the rest."""
    others = iter(rest.results)
    results = [known[k] if k in known else next(others) for k in range(len(queries))]
    out = Outcome(exam, results=results, complete=rest.complete, note=rest.note)
    for r in results:
        if r.value is not None:
            out.lines.append(_formula_line(r.query.name, r.answer_text(), r.techniques))
    return out


def _invariant(places: Iterable[int], sym: Any) -> bool:
    """Does a renaming of the symmetric sort's colors map this set of places onto
    itself (each column of blocks wholly in it or wholly out)?"""
    return _invariant_weights(dict.fromkeys(places, 1), sym)


@dataclass(frozen=True)
class _Groups:
    """The model's places and transitions as groups of the analysed net's: singletons
    for a P/T model, a colored place's or transition's unfolded ones for a -COL- model
    (the contest asks the global examinations of the colored net)."""

    places: list[list[int]]
    transitions: list[list[int]]

    @classmethod
    def of(cls, net: Net, unfolding: Unfolding | None) -> _Groups:
        if unfolding is None:
            return cls([[p] for p in range(len(net.places))],
                       [[t] for t in range(len(net.transitions))])
        return cls(unfolding.place_groups, unfolding.transition_groups)

    @property
    def singletons(self) -> bool:
        return all(len(g) == 1 for g in self.places + self.transitions)


Answer = tuple[bool, tuple[str, ...]]


def _global(net: Net, exam: str, budget: Budget, groups: _Groups,
            methods: Methods = EVERY_METHOD) -> Outcome:
    """One examination about the whole net.  The exploration and the structural
    methods of its decider race in two workers (:mod:`petrikit.analysis.portfolio`)
    when the budget allows more than one job, and run in turn when it does not."""
    from petrikit.analysis.portfolio import Technique, jobs_of, race

    answer: Answer | None
    out = Outcome(exam)
    if exam == "ReachabilityDeadlock":
        r = methods.solver(net, budget).solve(
            [Query("EF", Deadlock(), name=exam)])[0]
        answer = None if r.value is None else (bool(r.value), r.techniques)
    else:
        decide = {"OneSafe": _one_safe, "StableMarking": _stable,
                  "QuasiLiveness": _quasi_live, "Liveness": _live}[exam]
        if jobs_of(budget) == 1:
            answer = decide(net, budget, groups, explore=True, structural=True, methods=methods)
        else:
            def part(explore: bool) -> Technique:
                def run(b: Budget, emit: Any) -> None:
                    found = decide(net, b, groups, explore=explore, structural=not explore,
                                   methods=methods)
                    if found is not None:
                        emit(exam, found)
                return Technique("explicit" if explore else "structural", run)

            outcome = race([part(True), part(False)], [exam], budget)
            answer = outcome.answers.get(exam)
            out.note = "; ".join(outcome.notes)
    if answer is None:
        out.complete = False
    else:
        out.lines = [_formula_line(exam, "TRUE" if answer[0] else "FALSE", answer[1])]
    return out


def _weights(net: Net, group: list[int], sign: float = 1.0) -> npt.NDArray[np.float64]:
    weights = np.zeros(len(net.places))
    weights[group] = sign
    return weights


def _quick_graph(net: Net, budget: Budget) -> Any:
    """The whole state space when it is small enough to explore in a second (else None):
    cheaper than a per-place LP on a net of thousands of places."""
    from petrikit.analysis.query.solve import quick_look

    graph = quick_look(net, budget)
    return graph if graph.complete else None


def _group_extremes(graph: Any, groups: _Groups) -> tuple[Any, Any]:
    """Per group (a place, or a colored place's unfolded ones): the least and the most
    tokens it holds together in an explored marking."""
    if groups.singletons:
        return graph.place_minima, graph.place_maxima
    low = np.full(len(groups.places), np.iinfo(np.int64).max, dtype=np.int64)
    high = np.zeros(len(groups.places), dtype=np.int64)
    chunk = 1 << 18
    for a in range(0, graph.n_states, chunk):
        block = graph.counts(a, a + chunk)
        if len(block):
            sums = np.stack([block[:, g].sum(axis=1) for g in groups.places], axis=1)
            low = np.minimum(low, sums.min(axis=0))
            high = np.maximum(high, sums.max(axis=0))
    return low, high


# Each decider below takes ``explore`` (may it explore the state space?) and
# ``structural`` (may it solve LPs and look for pumps?): both for one job, one of them
# for each of the two racing workers.


def _one_safe(net: Net, budget: Budget, groups: _Groups, *, explore: bool = True,
              structural: bool = True, methods: Methods = EVERY_METHOD) -> Answer | None:
    from petrikit.analysis.structural import linear_bound, state_equation_bounds

    m0 = net.initial_marking.counts
    if any(int(m0[g].sum()) > 1 for g in groups.places):
        return False, ("INITIAL_MARKING",)
    quick = _quick_graph(net, budget) if groups.places and explore else None
    if quick is not None:
        _, high = _group_extremes(quick, groups)
        return bool((high <= 1).all()), ("EXPLICIT",)
    if net.counts_exact and structural:
        if groups.singletons:
            bounds = state_equation_bounds(net, budget=budget)
        else:
            bounds = [linear_bound(net, _weights(net, g), budget) for g in groups.places]
        if all(b is not None and b <= 1 for b in bounds):
            return True, ("STATE_EQUATION",)
    more = Or(tuple(Le(Linear(tuple((p, -1) for p in g), 2)) for g in groups.places if g))
    r = methods.solver(net, budget, structural=structural).solve(
        [Query("EF", more, name="OneSafe")], explore=explore)[0]
    if r.value is None:
        return None
    return (not r.value), r.techniques


def _stable(net: Net, budget: Budget, groups: _Groups, *, explore: bool = True,
            structural: bool = True, methods: Methods = EVERY_METHOD) -> Answer | None:
    from petrikit.analysis.reachability import reachability_graph
    from petrikit.core.petri.matrices import steps

    if not groups.places:
        return None
    quick = _quick_graph(net, budget) if explore else None
    if quick is not None:
        low, high = _group_extremes(quick, groups)
        return bool((low == high).any()), ("EXPLICIT",)
    # a place (or colored place) whose tokens no transition changes in all keeps them
    st = steps(net)
    n_p = len(net.places)
    totals = [st.change(t, n_p) for t in range(len(net.transitions))] \
        if len(net.transitions) * n_p <= 4_000_000 and structural else None
    if net.is_plain and totals is not None:
        for g in groups.places:
            if all(not int(row[g].sum()) for row in totals):
                return True, ("TOPOLOGICAL",)
    if net.counts_exact and len(groups.places) <= 2_000 and structural:
        from petrikit.analysis.structural import linear_bound

        m0 = net.initial_marking.counts
        for g in groups.places:
            if budget.exhausted():
                break
            start = int(m0[g].sum())
            if linear_bound(net, _weights(net, g), budget) != start:
                continue
            low = linear_bound(net, _weights(net, g, -1.0), budget)  # -(min of the sum)
            if low is not None and -low == start:
                return True, ("STATE_EQUATION",)
    if not explore:
        return None
    space = _diagram(net, budget)
    if space is not None:
        from petrikit.analysis.symbolic import SymbolicStopped

        try:
            for g in groups.places:
                low_sum, high_sum = space.extremes(dict.fromkeys(g, 1))
                if low_sum == high_sum:
                    return True, ("DECISION_DIAGRAMS",)
            return False, ("DECISION_DIAGRAMS",)
        except SymbolicStopped:
            pass
    graph = reachability_graph(net, edges=False, parents=False, budget=budget)
    low, high = _group_extremes(graph, groups)
    varies = low < high
    if bool(varies.all()):
        return False, ("EXPLICIT",)
    if graph.complete:
        return True, ("EXPLICIT",)
    return None


def _quasi_live(net: Net, budget: Budget, groups: _Groups, *, explore: bool = True,
                structural: bool = True, methods: Methods = EVERY_METHOD) -> Answer | None:
    if not groups.transitions:
        return True, ("TOPOLOGICAL",)
    if any(not g for g in groups.transitions):
        return False, ("TOPOLOGICAL",)       # a colored transition no binding allows
    quick = _quick_graph(net, budget) if explore else None
    if quick is not None:      # the whole space: a transition is quasi-live iff it fired
        fired = quick.fired
        return bool(all(fired[g].any() for g in groups.transitions)), ("EXPLICIT",)
    queries = [Query("EF", Fireable(tuple(g)), name=str(k))
               for k, g in enumerate(groups.transitions)]
    # one transition shown dead settles the examination: the rest are not asked
    enough = budget.slice(1.0)

    def heard(_: int, answer: tuple[Any, ...]) -> None:
        if answer[0] is False:
            enough.cancel("a dead transition was found")

    solver = methods.solver(net, enough, structural=structural, listener=heard)
    results = solver.solve(queries, explore=explore)
    if any(r.value is False for r in results):
        dead = next(r for r in results if r.value is False)
        return False, dead.techniques
    if all(r.value is True for r in results):
        used = sorted({t for r in results for t in r.techniques})
        return True, tuple(used)
    return None


def _live(net: Net, budget: Budget, groups: _Groups, *, explore: bool = True,
          structural: bool = True, methods: Methods = EVERY_METHOD) -> Answer | None:
    from petrikit.analysis.properties import analyse
    from petrikit.analysis.reachability import reachability_graph

    if not groups.transitions:
        return True, ("TOPOLOGICAL",)
    quasi = _quasi_live(net, budget.slice(0.3), groups, explore=explore,
                        structural=structural, methods=methods)
    if quasi is not None and not quasi[0]:
        return False, quasi[1]
    dead = methods.solver(net, budget.slice(0.3), structural=structural).solve(
        [Query("EF", Deadlock())], explore=explore)[0]
    if dead.value is True:
        return False, dead.techniques
    if not explore:
        return None
    space = _diagram(net, budget)
    if space is not None:
        from petrikit.analysis.symbolic import SymbolicStopped

        try:    # AG EF fireable, a backward fixpoint per transition (group)
            return all(space.live(g) for g in groups.transitions), ("DECISION_DIAGRAMS",)
        except SymbolicStopped:
            pass
    graph = reachability_graph(net, edges=True, parents=False, budget=budget)
    if not graph.complete:
        return None
    left = budget.remaining()
    if left is not None and left < graph.n_edges * SCC_SECONDS_PER_EDGE:
        return None      # the components cannot be interrupted: do not start them late
    report = analyse(net, graph=graph,
                     groups=None if groups.singletons else groups.transitions)
    if report.live is None:
        return None
    return report.live, ("EXPLICIT",)

