"""Answering queries: each answer comes from a method that proves it, or stays unknown.

For ``EF φ`` (``AG φ`` is ``not EF not φ``), in this order:

1. *initial marking*: φ holds at M0, so EF φ is TRUE (empty witness);
1b. *quick look* (``EXPLICIT``): up to 65,536 markings explored for at most a
   second; when that is the whole space, it answers every query (on a net of
   thousands of transitions the LPs below can cost more than every marking);
2. *state equation* (``STATE_EQUATION``): φ is put in disjunctive normal form
   over linear constraints on the marking; every reachable marking satisfies
   ``M = M0 + W x`` with ``x`` a whole vector >= 0, so if no clause is
   feasible together with it (an LP, then the same with ``x`` integer through
   scipy's ``milp``, refined by trap constraints), no reachable marking
   satisfies φ: EF φ is FALSE;
3. *explicit* (``EXPLICIT``): the state space, explored once for all the
   queries within the budget, is searched breadth first; the first marking
   satisfying φ gives TRUE with a shortest witness; a complete space with none
   gives FALSE;
3a. *decision diagrams* (``DECISION_DIAGRAMS``), between the sample and the whole
   explicit space: the reachable set built by saturation
   (:mod:`petrikit.analysis.symbolic`) answers EF by intersection, with a shortest
   witness walked back through breadth-first layers when the budget allows, and a
   bound as the most of its sum; nets it refuses (a place without a bound) go on;
4. *random walk* (``RANDOM_WALK``): seeded random firing sequences from M0; a
   marking satisfying φ gives TRUE with that sequence as witness.

Every witness is replayed with the engine's firing rule before it is reported.

For ``bound(P)``: the state equation gives an upper bound of the sum (LP, then
ILP); the explored markings give a lower one; the answer is printed when they
meet, or when the state space is complete.  A pumping sequence that grows one
of the places proves the bound infinite.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.analysis.budget import Budget
from petrikit.core.petri.formula import (
    And,
    Const,
    Deadlock,
    Fireable,
    Formula,
    Le,
    Not,
    Or,
    Query,
    evaluate,
    negate,
)
from petrikit.core.petri.matrices import LP_LIMIT, incidence, lp_trusted, steps
from petrikit.core.petri.net import Net
from petrikit.errors import TokenOverflowError

__all__ = ["QueryResult", "Solver", "quick_look"]

MAX_CLAUSES = 256          # beyond this the DNF is not built (the LP step is skipped)
SAMPLE_STATES = 1 << 16    # the breadth-first sample explored before the whole space
GUIDED_SHARE = 0.4         # of the time left, for the queries' guided explorations
GUIDED_STATES = 1 << 21    # the most states of one, without a deadline
QUICK_SECONDS = 1.0        # the most the quick look before the LPs may take
MAX_TRAP_CUTS = 20         # trap constraints added to one integer state equation
INF = math.inf
SMALL_NET = 20_000         # places x transitions: the LPs are solved before any race
SIPHON_SECONDS = 10.0      # the most the siphon-trap argument takes for one net
LARGE_NET = 1_000_000      # places x transitions: the state equation gets a share ...
LARGE_NET_LP_SHARE = 0.05  # ... of the time left per question, when run in turn
SYMBOLIC_SHARE = 0.35      # of the time left, for building the decision diagram


@dataclass
class QueryResult:
    """The answer to one query: ``value`` is True/False, a bound (``math.inf`` when
    unbounded), or None when no method proved anything within the budget."""

    query: Query
    value: bool | int | float | None
    techniques: tuple[str, ...] = ()
    witness: list[str] | None = None
    note: str = ""
    seconds: float = 0.0
    cycle: list[str] | None = None      # a lasso's loop, fired forever after the witness
    ends_dead: bool = False             # the witness run ends in a dead marking
    pump: list[str] | None = None       # bound inf: the witness's last firings, repeated

    @property
    def kind(self) -> str:
        return self.query.kind

    def _repr_html_(self) -> str:
        """The answer in a notebook, as ``petrikit query`` prints it (petrikit.view.reports)."""
        from petrikit.view.reports import query_html

        return query_html(self)

    @property
    def name(self) -> str:
        return self.query.name or self.query.text

    def answer_text(self) -> str:
        v = self.value
        if v is None:
            return "unknown"
        if isinstance(v, bool):
            return "TRUE" if v else "FALSE"
        return "inf" if v == INF else str(int(v))

    def to_json(self) -> dict[str, Any]:
        v = self.value
        value: Any = v
        if v == INF and not isinstance(v, bool):
            value = "inf"
        out = {"name": self.query.name, "query": self.query.text, "kind": self.kind,
               "value": value, "techniques": list(self.techniques), "witness": self.witness,
               "note": self.note or None, "seconds": round(self.seconds, 6)}
        if self.kind in ("CTL", "LTL"):
            out["cycle"] = self.cycle
            out["ends_dead"] = self.ends_dead
        return out

    def text(self) -> str:
        label = self.query.name or self.query.text
        v = self.value
        how = f" ({', '.join(self.techniques)})" if self.techniques else ""
        line = f"{label}: {self.answer_text()}{how}"
        if self.witness is not None:
            called = "counterexample" if self.kind in ("CTL", "LTL") and not v else "witness"
            line += f"; {called}: {' '.join(self.witness) or '(M0 itself)'}"
            if self.cycle is not None:
                line += f", then [{' '.join(self.cycle)}] forever"
            elif self.ends_dead:
                line += ", then the run ends (dead marking)"
        if self.note:
            line += f"; {self.note}"
        return line


# ---------------------------------------------------------------- normal forms

Clause = list[tuple[dict[int, int], int]]      # rows "coef . M <= bound"


def _atoms_of_fireable(net: Net, t: int) -> list[tuple[dict[int, int], int]]:
    """``t`` enabled, as constraints ``-M(p) <= -w`` for each input place and
    ``M(q) <= w - 1`` for each inhibitor arc (enabling stays linear with them, so the
    state equation still decides what it decided: it over-approximates the reachable
    markings, and inhibitor arcs only take firings away)."""
    st = steps(net)
    places, weights = st.inputs(t)
    rows = [({int(p): -1}, -int(w)) for p, w in zip(places.tolist(), weights.tolist(),
                                                    strict=True)]
    places, weights = st.inhibitors(t)
    rows += [({int(p): 1}, int(w) - 1) for p, w in zip(places.tolist(), weights.tolist(),
                                                       strict=True)]
    return rows


def _dnf(f: Formula, net: Net) -> list[Clause] | None:
    """Disjunctive normal form over linear rows, or None when too large / not linear."""
    if isinstance(f, Const):
        return [[]] if f.value else []
    if isinstance(f, Le):
        return [[(dict(f.expr.terms), -f.expr.constant)]]
    if isinstance(f, Fireable):
        return [_atoms_of_fireable(net, t) for t in f.transitions]
    if isinstance(f, Not) and isinstance(f.item, Fireable | Deadlock):
        ts = f.item.transitions if isinstance(f.item, Fireable) else range(len(net.transitions))
        if isinstance(f.item, Deadlock):      # not deadlock: some transition enabled
            return [_atoms_of_fireable(net, t) for t in ts]
        # no listed transition enabled: for each, one input place short
        parts: list[list[Clause]] = []
        for t in ts:
            rows = _atoms_of_fireable(net, t)
            if not rows:
                return []                     # a transition without inputs is always enabled
            parts.append([[({p: -c for p, c in coef.items()}, -bound - 1)]
                          for coef, bound in rows])
        return _product(parts)
    if isinstance(f, Deadlock):
        return _dnf(Not(Fireable(tuple(range(len(net.transitions))))), net)
    if isinstance(f, Not):
        return _dnf(negate(f.item), net)
    if isinstance(f, Or):
        out: list[Clause] = []
        for x in f.items:
            sub = _dnf(x, net)
            if sub is None:
                return None
            out.extend(sub)
            if len(out) > MAX_CLAUSES:
                return None
        return out
    if isinstance(f, And):
        subs = []
        for x in f.items:
            sub = _dnf(x, net)
            if sub is None:
                return None
            subs.append(sub)
        return _product(subs)
    return None


def _product(parts: list[list[Clause]]) -> list[Clause] | None:
    size = 1
    for p in parts:
        size *= len(p)
        if size > MAX_CLAUSES:
            return None
    return [[row for clause in combo for row in clause] for combo in itertools.product(*parts)]


# ---------------------------------------------------------------- the solver


@dataclass
class Solver:
    """Answers queries about one net, sharing the state space and the LPs among them."""

    net: Net
    budget: Budget = field(default_factory=Budget)
    seed: int = 0
    walk_steps: int = 200_000
    structural: bool = True          # False: no LP and no pump search (the explorer's part)
    reduce: bool = True              # first shrink the net for the queries (see reduction)
    por: bool = True                 # stubborn sets when every query is about deadlocks
    listener: Callable[[int, tuple[Any, ...]], None] | None = None   # see _publish
    _graph: Any = None
    _sample: Any = None
    _every: list[QueryResult] = field(default_factory=list)
    _published: set[int] = field(default_factory=set)
    _stubborn: bool = False
    _space: Any = None          # the decision diagram (False: refused or unfinished)

    # -------------------------------------------------------- public

    def solve(self, queries: list[Query], *, explore: bool = True) -> list[QueryResult]:
        """Answer ``queries`` (cheap methods for all first, then the shared ones).

        With more than one job in the budget (``Budget.jobs``, every core by default)
        the exploration and the structural methods race in two worker processes
        (:mod:`petrikit.analysis.portfolio`); with one job they run in turn, here.
        """
        # a question about deadlocks only may explore stubborn successors alone
        self._stubborn = self.por and bool(queries) and all(
            q.kind in ("EF", "AG") and _target(q) == Deadlock() for q in queries)
        for kept in ("_graph", "_sample"):     # a stubborn space answers deadlocks only
            if getattr(getattr(self, kept), "stubborn", False) and not self._stubborn:
                setattr(self, kept, None)
        # every query settled at M0, or temporal: asked once (it reads M0 per query)
        trivial = bool(queries) and self._trivial(queries)
        if self.reduce and queries and explore and not trivial:
            reduced = self._on_reduced_net(queries, explore)
            if reduced is not None:
                return reduced
        if explore and self.structural and self.listener is None and queries \
                and not self.budget.exhausted() and not trivial:
            from petrikit.analysis.portfolio import jobs_of

            if jobs_of(self.budget) > 1:
                raced = self._prelude_then_race(queries)
                if raced is not None:
                    return raced
        started = time.perf_counter()
        every: list[QueryResult] = [QueryResult(q, None) for q in queries]
        self._every = every
        temporal = [r for r in every if r.kind in ("CTL", "LTL")]
        if temporal and explore and not self.budget.exhausted():
            from petrikit.analysis.query.temporal import solve_temporal

            solve_temporal(self, temporal)
            self._publish()
        results = [r for r in every if r.kind not in ("CTL", "LTL")]
        for r in results:
            if self.budget.exhausted():
                break
            self._cheap(r, lp=False)
        self._publish()
        if explore and any(r.value is None for r in results):
            # a small space is explored whole before any LP: on a net of thousands of
            # transitions one disjunctive integer program can cost more than every
            # marking (a quick look, a second at most, used only when it is complete)
            self._quick_look([r for r in results if r.value is None])
            self._publish()
        for r in results:
            if self.budget.exhausted() or not self.structural:
                break
            if r.value is None:
                self._cheap(r)
                self._publish()
        # a bound the state equation cannot cap may be infinite: look for a pump before
        # spending the budget on a state space that may have no end
        uncapped = [r for r in results if r.value is None and r.kind == "bound" and
                    (not lp_trusted(self.net) or self._bound_upper(r.query.places) is None)
                    ] if self.structural else []
        if uncapped and not self.budget.exhausted():
            self._unbounded(uncapped)
            self._publish()
        open_ = [r for r in results if r.value is None]
        if open_ and explore and self._graph is None and not self.budget.exhausted():
            # a small breadth-first sample first: witnesses and attained bounds are
            # usually near M0, and then the whole space is never needed
            from petrikit.analysis.reachability import reachability_graph

            sample = self._sample or reachability_graph(
                self.net, max_states=SAMPLE_STATES, edges=not self.net.is_plain,
                parents=True, budget=self.budget, stubborn=self._stubborn)
            if sample.complete:
                self._graph = sample
            self._explicit(open_, sample)
            self._publish()
        open_ = [r for r in results if r.value is None]
        if open_ and explore and self._graph is None and not self.budget.exhausted():
            # past the sample: decision diagrams, when the net suits them, hold the
            # whole space however many markings it has
            self._symbolic(open_)
            self._publish()
        open_ = [r for r in results if r.value is None]
        if open_ and explore and self._graph is None and not self.budget.exhausted():
            # the sample did not see the whole space: each question may need far less
            self._guided(open_)
            self._publish()
        open_ = [r for r in results if r.value is None]
        if open_ and explore and not self.budget.exhausted():
            self._explicit(open_, self.graph())
            self._publish()
        open_ = [r for r in results if r.value is None and r.kind != "bound"]
        if open_ and not self.budget.exhausted():
            self._random_walk(open_)
            self._publish()
        spent = time.perf_counter() - started
        for r in every:
            r.seconds = spent
            if r.value is None and not r.note:
                r.note = self._undecided()
        return every

    def _on_reduced_net(self, queries: list[Query], explore: bool
                        ) -> list[QueryResult] | None:
        """The queries answered on the net reduced for them (None when no rule removes
        anything).  A witness is replayed on this net before it is believed."""
        from petrikit.analysis.reduction import for_queries, moved_query

        # what a space small enough for the quick look settles is answered on the net
        # itself (the quick look's graph is kept for it; the caller leaves out what the
        # initial marking settles)
        if explore and not self.budget.exhausted() and quick_look(
                self.net, self.budget, edges=not self.net.is_plain, parents=True,
                stubborn=self._stubborn).complete:
            return None
        reduction = for_queries(self.net, queries)
        if not reduction.changed:
            return None
        inner = Solver(reduction.net, self.budget, seed=self.seed, walk_steps=self.walk_steps,
                       structural=self.structural, listener=self.listener, reduce=False,
                       por=self.por)
        results = inner.solve([moved_query(reduction, q) for q in queries], explore=explore)
        for q, r in zip(queries, results, strict=True):
            r.query = q
            if r.value is None:
                continue
            r.techniques = ("STRUCTURAL_REDUCTION", *r.techniques)
            if r.witness is not None:          # fused transitions stand for their firings
                r.witness = reduction.expand(r.witness)
                if q.kind in ("EF", "AG") and reduction.fused:
                    r.witness = _trimmed(self.net, r.witness, _target(q))
            if r.cycle is not None:
                r.cycle = reduction.expand(r.cycle)
            if r.pump is not None:
                r.pump = reduction.expand(r.pump)
                r.note = _pump_note(r.pump)
            if r.witness is not None and q.kind in ("EF", "AG") and not _replays(
                    self.net, r.witness, _target(q)):     # pragma: no cover - a defect
                r.value, r.witness = None, None
                r.note = "the reduced net's witness did not replay on the net: not believed"
        return results

    def _undecided(self) -> str:
        why = self.budget.exhausted()
        return f"not decided within the budget ({why})" if why else "not decided"

    def _trivial(self, queries: list[Query]) -> bool:
        """Nothing for a second worker: every query is settled at M0, or temporal (the
        temporal engines explore, and settle their atoms by the state equation
        themselves)."""
        return all(q.kind in ("CTL", "LTL") or (q.kind in ("EF", "AG") and
                                                 self._holds_at_m0(_target(q)))
                   for q in queries)

    def _publish(self) -> None:
        """Hand each newly decided answer to the listener (a portfolio worker sends it
        to the coordinator at once, so that a fast answer is not held back by the
        slow ones)."""
        if self.listener is None:
            return
        for k, r in enumerate(self._every):
            if r.value is not None and k not in self._published:
                self._published.add(k)
                self.listener(k, (r.value, r.techniques, r.witness, r.note, r.cycle,
                                  r.ends_dead, r.pump))

    def _prelude_then_race(self, queries: list[Query]) -> list[QueryResult] | None:
        """What is cheap and the same every time, here: the initial marking, the quick
        look, and on a small net the state equation.  Then the open queries race, or
        None when the quick look saw the whole space (the sequential path is quicker)."""
        started = time.perf_counter()
        every = [QueryResult(q, None) for q in queries]
        results = [r for r in every if r.kind not in ("CTL", "LTL")]
        for r in results:
            self._cheap(r, lp=False)
        self._quick_look([])
        if self._graph is not None:
            return None
        if len(self.net.places) * len(self.net.transitions) <= SMALL_NET:
            ahead = Solver(self.net, self.budget.slice(0.2))
            for r in results:
                if r.value is None and not ahead.budget.exhausted():
                    ahead._cheap(r)
        open_ = [k for k, r in enumerate(every) if r.value is None]
        if open_:
            raced = self._race([queries[k] for k in open_])
            for k, r in zip(open_, raced, strict=True):
                every[k] = r
        spent = time.perf_counter() - started
        for r in every:
            r.seconds = spent
        return every

    def _race(self, queries: list[Query]) -> list[QueryResult]:
        """The exploration (with the temporal engines) in one worker, the state
        equation, the pump search and the random walk in another; the first answer to
        each query wins."""
        from petrikit.analysis.portfolio import Technique, race

        started = time.perf_counter()

        def explicit(budget: Budget, emit: Callable[[Any, Any], None]) -> None:
            Solver(self.net, budget, seed=self.seed, walk_steps=self.walk_steps,
                   structural=False, listener=emit, reduce=False, por=self.por,
                   _sample=self._sample).solve(queries)

        def structural(budget: Budget, emit: Callable[[Any, Any], None]) -> None:
            Solver(self.net, budget, seed=self.seed, walk_steps=self.walk_steps,
                   listener=emit, reduce=False, por=self.por).solve(queries, explore=False)

        outcome = race([Technique("explicit", explicit), Technique("structural", structural)],
                       range(len(queries)), self.budget)
        spent = time.perf_counter() - started
        every = []
        for k, q in enumerate(queries):
            r = QueryResult(q, None, seconds=spent)
            if k in outcome.answers:
                (r.value, r.techniques, r.witness, r.note, r.cycle,
                 r.ends_dead, r.pump) = outcome.answers[k]
            else:
                r.note = self._undecided()
                if outcome.notes:
                    r.note += "; " + "; ".join(outcome.notes)
            every.append(r)
        return every

    def graph(self) -> Any:
        """The state space, explored once (breadth first, with parents, within budget)."""
        if self._graph is None:
            from petrikit.analysis.reachability import reachability_graph

            # most of what is left, so that reading the states and the random walks
            # still have time when the exploration does not finish
            self._graph = reachability_graph(self.net, edges=not self.net.is_plain,
                                             parents=True, budget=self.budget.slice(0.6),
                                             stubborn=self._stubborn)
        return self._graph

    # -------------------------------------------------------- methods

    def _quick_look(self, results: list[QueryResult]) -> None:
        if self._graph is not None:          # looked already, and it was the whole space
            self._explicit(results, self._graph)
            return
        if self._sample is not None or self.budget.exhausted():
            return
        quick = quick_look(self.net, self.budget, edges=not self.net.is_plain,
                           parents=True, stubborn=self._stubborn)
        if quick.complete:
            self._graph = quick
            self._explicit(results, quick)
        elif quick.reason == "max_states":
            self._sample = quick          # the sample below, already explored

    def _cheap(self, r: QueryResult, *, lp: bool = True) -> None:
        """The initial marking, then (with ``lp``) the state equation."""
        q = r.query
        if q.kind == "bound":
            if lp and lp_trusted(self.net):
                upper = self._bound_upper(q.places)
                at_m0 = int(self.net.initial_marking.counts[list(q.places)].sum())
                if upper is not None and at_m0 >= upper:
                    r.value, r.techniques = upper, ("STATE_EQUATION", "INITIAL_MARKING")
            return
        target = _target(q)
        if self._holds_at_m0(target):
            self._decide(r, target, [], ("INITIAL_MARKING",))
            return
        if not lp:
            return
        # a colored transition may be disabled by its guard whatever the counts, so
        # enabling is linear (M >= pre) only in place/transition nets
        linear = self.net.is_plain or not _uses_enabling(target) or self._oblivious()
        if lp_trusted(self.net) and linear and self._state_equation_refutes(target):
            self._decide(r, target, None, ("STATE_EQUATION",))
        elif target == Deadlock() and self._siphons_rule_out_deadlocks():
            self._decide(r, target, None, ("SIPHON_TRAP",))

    def _siphons_rule_out_deadlocks(self) -> bool:
        """Commoner's argument (see :mod:`petrikit.analysis.siphons`), within a quarter
        of the budget and :data:`SIPHON_SECONDS`; a proof is kept with the net."""
        from petrikit.analysis.siphons import applies, deadlock_free

        proved = self.net.derived(_siphon_memo)
        if not proved and not applies(self.net) and not self.budget.exhausted() and \
                deadlock_free(self.net, self.budget.slice(0.25, at_most=SIPHON_SECONDS)):
            proved.append(True)
        return bool(proved)

    def _oblivious(self) -> bool:
        """Colored, but enabled exactly when the counts allow (see pumping.value_oblivious)."""
        from petrikit.analysis.pumping import value_oblivious

        return bool(self.net.derived(value_oblivious))

    def _decide(self, r: QueryResult, target: Formula, witness: list[str] | None,
                techniques: tuple[str, ...]) -> None:
        """``target`` (φ for EF, ¬φ for AG) is reachable with ``witness``, or not (None)."""
        found = witness is not None
        r.value = found if r.kind == "EF" else not found
        r.techniques = techniques
        r.witness = witness

    def _holds_at_m0(self, f: Formula) -> bool:
        if not self.net.is_plain and _uses_enabling(f):
            return False            # colored enabling needs bindings: left to exploration
        return _holds(self.net, self.net.initial_marking.counts, f)

    def _state_equation_refutes(self, f: Formula, *, integer: bool = True) -> bool:
        """Does the state equation prove that no reachable marking satisfies ``f``?
        With ``integer`` False only the LP relaxation is solved (cheap on any net: the
        temporal engine asks it of many atoms)."""
        budget = self.budget
        if self.listener is None and \
                len(self.net.places) * len(self.net.transitions) > LARGE_NET:
            # one after another on a large net, an integer program may take what the
            # exploration needs: a share per question (a structural worker takes all)
            budget = budget.slice(LARGE_NET_LP_SHARE)
        clauses = _dnf(f, self.net)
        if clauses is None:         # too many clauses: one integer program with indicators
            return integer and _milp_refutes(self.net, f, budget)
        for clause in clauses:
            if budget.exhausted():
                return False
            if _feasible(self.net, clause, budget, integer=integer):
                return False
        return True

    def _explicit(self, results: list[QueryResult], graph: Any) -> None:
        """Read every open query off the explored states, one chunk of states at a time
        (each place's column is unpacked once per chunk for all the queries)."""
        n = graph.n_states
        chunk = 1 << 19
        enabled_all = None
        if not self.net.is_plain:
            enabled_all = _edge_enabling(graph)
        targets: dict[int, Formula] = {}
        best: dict[int, int] = {}
        for r in results:
            if r.kind == "bound":
                best[id(r)] = 0
            else:
                targets[id(r)] = _target(r.query)
        pending = list(results)
        finished = True
        found_by = ("EXPLICIT", "STUBBORN_SETS") if graph.stubborn else ("EXPLICIT",)
        for start in range(0, n, chunk):
            if not pending:
                break
            if self.budget.exhausted():
                finished = False
                break
            stop = min(n, start + chunk)
            cache: dict[int, npt.NDArray[np.int64]] = {}

            def col(p: int, a: int = start, b: int = stop,
                    cache: dict[int, npt.NDArray[np.int64]] = cache) -> npt.NDArray[np.int64]:
                if p not in cache:
                    cache[p] = graph.column(p, a, b)
                return cache[p]

            for r in list(pending):
                if r.kind == "bound":
                    total = np.zeros(stop - start, dtype=np.int64)
                    for p in r.query.places:
                        total += col(p)
                    best[id(r)] = max(best[id(r)], int(total.max()) if len(total) else 0)
                    continue
                target = targets[id(r)]
                size = stop - start
                enabled = None
                if enabled_all is not None and _uses_enabling(target):
                    size = max(0, min(stop, graph.expanded) - start)   # known when expanded
                    enabled = (lambda t, a=start, k=size: enabled_all(t)[a:a + k])
                if size <= 0:
                    continue
                def cut(p: int, k: int = size) -> npt.NDArray[np.int64]:
                    return col(p)[:k]

                mask = evaluate(target, self.net, cut, size, enabled=enabled)
                hits = np.flatnonzero(mask)
                if len(hits):
                    self._decide(r, target, graph.trace_to(start + int(hits[0])), found_by)
                    pending.remove(r)
        for r in pending:
            if r.kind == "bound":
                assert not graph.stubborn, "a stubborn graph answers deadlock questions only"
                if graph.complete and finished:
                    r.value, r.techniques = best[id(r)], ("EXPLICIT",)
                    continue
                upper = self._bound_upper(r.query.places) if lp_trusted(self.net) else None
                if upper is not None and best[id(r)] >= upper:
                    r.value, r.techniques = upper, ("STATE_EQUATION", "EXPLICIT")
            elif graph.complete and finished:
                self._decide(r, targets[id(r)], None, found_by)

    def _symbolic(self, results: list[QueryResult]) -> None:
        """Every open query read off the reachable set as a decision diagram
        (:mod:`petrikit.analysis.symbolic`, in :data:`SYMBOLIC_SHARE` of the time left):
        EF by intersection, with a shortest witness walked back through breadth-first
        layers when the budget allows one; a bound as the most of its sum.  Nothing when
        the engine refuses the net (a place without a bound) or stops."""
        from collections import Counter

        from petrikit.analysis.symbolic import SymbolicStopped

        space = self.symbolic()
        if space is None:
            return
        for r in results:
            if self.budget.exhausted():
                break
            try:
                if r.kind == "bound":
                    r.value = space.extremes(dict(Counter(r.query.places)))[1]
                    r.techniques = ("DECISION_DIAGRAMS",)
                    continue
                target = _target(r.query)
                node = space.satisfying(target)
            except SymbolicStopped:
                break
            if node == 0:
                self._decide(r, target, None, ("DECISION_DIAGRAMS",))
                continue
            # a share of the time: the breadth-first layers of an irregular space can
            # cost more than the whole reachable set, and the answer needs no witness
            witness = space.trace_within(node, self.budget.slice(0.2, at_most=30.0))
            if witness is not None and not _replays(self.net, witness, target):
                witness = None      # pragma: no cover - a defect; the set still proves it
            r.value = r.kind == "EF"
            r.techniques = ("DECISION_DIAGRAMS",)
            r.witness = witness

    def symbolic(self) -> Any:
        """The reachable set as a decision diagram, built once in
        :data:`SYMBOLIC_SHARE` of the time left; None when the engine refuses the net
        (colored, or a place without a bound) or does not finish."""
        if self._space is None:
            from petrikit.analysis.symbolic import finished_space

            self._space = False
            if not self.budget.exhausted():
                self._space = finished_space(self.net, self.budget.slice(SYMBOLIC_SHARE),
                                             then=self.budget) or False
        return self._space or None

    def _guided(self, results: list[QueryResult]) -> None:
        """Each open ``EF``/``AG`` query explored on its own, with stubborn sets guided
        by its formula (:mod:`petrikit.analysis.query.guided`), in :data:`GUIDED_SHARE`
        of the time left (or :data:`GUIDED_STATES` states each without a deadline),
        before the whole
        space is explored for what remains."""
        from petrikit.analysis.query.guided import goal_tables
        from petrikit.analysis.reachability import reachability_graph, stubborn_applies

        if not self.por or self._stubborn or stubborn_applies(self.net):
            return
        asked = [r for r in results if r.kind in ("EF", "AG") and r.value is None]
        left = self.budget.remaining()
        until = None if left is None else time.monotonic() + left * GUIDED_SHARE
        for i, r in enumerate(asked):
            if self.budget.exhausted():
                return
            goal = goal_tables(self.net, _target(r.query))
            if goal is None:
                continue
            seconds = None if until is None else max(1e-3, (until - time.monotonic())
                                                     / (len(asked) - i))
            graph = reachability_graph(self.net, max_states=GUIDED_STATES, edges=False,
                                       parents=True, stubborn=True, goal=goal,
                                       budget=self.budget.slice(1.0, at_most=seconds))
            self._explicit([r], graph)

    def _random_walk(self, results: list[QueryResult]) -> None:
        if not self.net.is_plain:
            return
        net = self.net
        st = steps(net)
        names = net.transition_names
        rng = np.random.default_rng(self.seed)
        targets = {id(r): _target(r.query) for r in results}
        pending = list(results)
        steps_done = 0
        batch = 512
        while pending and steps_done < self.walk_steps and not self.budget.exhausted():
            m = net.initial_marking.counts.astype(np.int64)
            trace: list[int] = []
            offset = 0                     # steps of this walk before the current block
            rows = [m]
            dead = False
            while not dead and len(trace) < 4096 and pending:
                enabled = np.flatnonzero(st.enabled(m))
                t = int(enabled[rng.integers(len(enabled))]) if len(enabled) else -1
                try:
                    m = st.fire(m, t) if t >= 0 else m
                except TokenOverflowError:
                    t = -1                      # past what a count holds: the walk ends
                if t >= 0:
                    trace.append(t)
                    rows.append(m)
                else:
                    dead = True
                if len(rows) < batch and not dead and len(trace) < 4096:
                    continue
                block = np.array(rows)
                def rows_of(p: int, b: npt.NDArray[np.int64] = block) -> npt.NDArray[np.int64]:
                    return b[:, p]

                for r in list(pending):
                    target = targets[id(r)]
                    mask = evaluate(target, net, rows_of, len(block))
                    hits = np.flatnonzero(mask)
                    if len(hits):
                        witness = [names[t] for t in trace[: offset + int(hits[0])]]
                        if _replays(net, witness, target):
                            self._decide(r, target, witness, ("RANDOM_WALK",))
                            pending.remove(r)
                            self._publish()
                offset += len(rows) - 1
                rows = [m]
                if self.budget.exhausted():
                    break
            steps_done += len(trace) + 1

    def _bound_upper(self, places: tuple[int, ...]) -> int | None:
        from petrikit.analysis.structural import linear_bound

        key = ("bound_upper", places)
        cache = self.net.derived(_query_bounds)
        if key not in cache:
            weights = np.zeros(len(self.net.places))
            weights[list(places)] = 1.0
            upper = linear_bound(self.net, weights, self.budget)
            if upper is not None and not self.budget.exhausted():
                better = _integer_bound(self.net, weights, self.budget)
                if better is not None:
                    upper = min(upper, better)
            cache[key] = upper
        value: int | None = cache[key]
        return value

    def _unbounded(self, results: list[QueryResult]) -> None:
        """Bounds that a replayed pumping sequence proves infinite."""
        from petrikit.analysis.pumping import find_pumps

        wanted = {p for r in results for p in r.query.places}
        pumps = find_pumps(self.net, wanted=wanted, max_nodes=2_000_000,
                           budget=self.budget.slice(0.3, at_most=20.0))
        for r in results:
            for p in r.query.places:
                w = pumps.get(p)
                if w is not None:
                    r.value, r.techniques = INF, ("PUMPING_SEQUENCE",)
                    r.witness = [*w.prefix, *w.pump]
                    r.pump = list(w.pump)
                    r.note = _pump_note(r.pump)
                    break


# ---------------------------------------------------------------- helpers


def quick_look(net: Net, budget: Budget, *, edges: bool = False, parents: bool = False,
               stubborn: bool = False) -> Any:
    """Up to :data:`SAMPLE_STATES` markings, for a tenth of the budget and at most
    :data:`QUICK_SECONDS`: when that is the whole space, it is cheaper than the LPs
    on a net of thousands of places and transitions.  ``stubborn``: for deadlock
    questions only (see :func:`~petrikit.analysis.reachability.reachability_graph`)."""
    from petrikit.analysis.reachability import reachability_graph

    memo = net.derived(_quick_memo)
    for (has_edges, has_parents, reduced), graph in memo.items():   # a complete one is kept
        if has_edges >= edges and has_parents >= parents and stubborn >= reduced:
            return graph
    graph = reachability_graph(net, max_states=SAMPLE_STATES, edges=edges, parents=parents,
                               budget=budget.slice(0.1, at_most=QUICK_SECONDS),
                               stubborn=stubborn)
    if graph.complete:
        memo[edges, parents, graph.stubborn] = graph
    return graph


def _quick_memo(net: Net) -> dict[tuple[bool, bool, bool], Any]:
    del net
    return {}


def _siphon_memo(net: Net) -> list[bool]:
    del net
    return []


def _pump_note(pump: list[str]) -> str:
    return f"repeat [{' '.join(pump)}] after the prefix"


def _trimmed(net: Net, witness: list[str], target: Formula) -> list[str]:
    """The shortest prefix of ``witness`` that reaches ``target`` (an expanded fused
    transition ends with firings its target may come before)."""
    from petrikit.core.petri.semantics import fire_sequence

    marking = net.initial_marking
    for k, name in enumerate(witness):
        if _holds(net, marking.counts, target):
            return witness[:k]
        marking = fire_sequence(net, marking, [name])
    return witness


def _target(q: Query) -> Formula:
    """What a reachable marking must satisfy: φ for ``EF φ``, ``not φ`` for ``AG φ``."""
    assert q.formula is not None
    return q.formula if q.kind == "EF" else negate(q.formula)


def _uses_enabling(f: Formula) -> bool:
    if isinstance(f, Fireable | Deadlock):
        return True
    if isinstance(f, Not):
        return _uses_enabling(f.item)
    if isinstance(f, And | Or):
        return any(_uses_enabling(x) for x in f.items)
    return False


def _edge_enabling(graph: Any) -> Any:
    """For colored nets: which expanded states have an edge of transition t."""
    offsets, labels = graph.offsets, graph.labels
    src = np.repeat(np.arange(graph.n_states), np.diff(offsets))
    cache: dict[int, npt.NDArray[np.bool_]] = {}

    def enabled(t: int) -> npt.NDArray[np.bool_]:
        if t not in cache:
            mask = np.zeros(graph.n_states, dtype=bool)
            mask[src[labels == t]] = True
            cache[t] = mask
        return cache[t]

    return enabled


def _replays(net: Net, witness: list[str], target: Formula) -> bool:
    from petrikit.core.petri.semantics import fire_sequence
    from petrikit.errors import PetriError

    try:
        m = fire_sequence(net, net.initial_marking, witness)
    except PetriError:
        return False
    return _holds(net, m.counts, target)


def _holds(net: Net, counts: npt.NDArray[np.int64], f: Formula) -> bool:
    """Does ``f`` hold in the one marking with these token counts?"""
    return bool(evaluate(f, net, lambda p: counts[p:p + 1].astype(np.int64), 1)[0])


def _system(net: Net, clause: Clause) -> tuple[Any, Any]:
    """Rows ``A x <= b`` over the firing counts x for ``M >= 0`` and the clause's rows,
    each relaxed by 1/2: the data are whole numbers, so the whole solutions are the
    same, and a solver's rounding cannot turn a feasible system infeasible."""
    import scipy.sparse as sp

    w, base, m0 = net.derived(_base_system)
    c = np.zeros((len(clause), len(net.places)))
    bounds = np.zeros(len(clause))
    for i, (coef, bound) in enumerate(clause):
        for p, k in coef.items():
            c[i, p] = k
        bounds[i] = bound
    rows = np.asarray((w.T @ c.T).T)
    a = sp.vstack([base, sp.csr_array(rows)], format="csr")
    return a, np.concatenate([m0 + 0.5, bounds - c @ m0 + 0.5])


def _base_system(net: Net) -> tuple[Any, Any, npt.NDArray[np.float64]]:
    """The incidence matrix, the rows of ``M >= 0`` over the firing counts, and M0."""
    w = incidence(net)
    return w, (-w).tocsr(), net.initial_marking.counts.astype(float)


def _too_large_for_lp(coef: dict[int, int], bound: int) -> bool:
    """Does an atom ``sum(coef * M) <= bound`` hold a number the LPs' floats misread?"""
    return abs(bound) >= LP_LIMIT or any(abs(k) >= LP_LIMIT for k in coef.values())


def _feasible(net: Net, clause: Clause, budget: Budget, *, integer: bool = True) -> bool:
    """Might some reachable marking satisfy ``clause``?  False only when proved not
    (by the LP; with ``integer``, then by the integer program refined by traps)."""
    from scipy.optimize import LinearConstraint, linprog, milp

    n_t = len(net.transitions)
    if n_t == 0:
        m0 = net.initial_marking.counts
        return all(sum(k * int(m0[p]) for p, k in coef.items()) <= bound
                   for coef, bound in clause)
    if any(_too_large_for_lp(coef, bound) for coef, bound in clause):
        return True                     # constants too large for the solver's floats
    a, b = _system(net, clause)
    from petrikit.analysis.structural import lp_options

    res = linprog(np.zeros(n_t), A_ub=a, b_ub=b, bounds=[(0, None)] * n_t, method="highs",
                  options=lp_options(budget))
    if res.status == 2:
        return False
    if res.status != 0 or not integer:
        return True                     # unbounded or numerical trouble: claim nothing
    # the integer state equation, refined by traps: a trap (every transition that takes
    # from it puts back into it) marked in M0 stays marked, so a solution that empties
    # one is spurious, and "the trap holds a token" is added as a cut
    import scipy.sparse as sp

    w = incidence(net)
    m0 = net.initial_marking.counts
    for _ in range(MAX_TRAP_CUTS + 1):
        left = budget.remaining()
        if left is not None and left <= 0.05:
            return True
        limit = 2.0 if left is None else max(0.05, min(2.0, left / 4))
        res = milp(np.zeros(n_t), constraints=[LinearConstraint(a, -np.inf, b)],
                   integrality=np.ones(n_t), bounds=None, options={"time_limit": limit})
        if res.status == 2:
            return False                # proved infeasible
        if res.status != 0 or res.x is None:
            return True
        marking = m0 + np.rint(w @ np.rint(res.x)).astype(np.int64)
        trap = _marked_trap_emptied(net, marking)
        if trap is None:
            return True
        row = np.zeros(len(net.places))
        row[trap] = -1.0                # -sum(M(trap)) <= -1, written over x
        a = sp.vstack([a, sp.csr_array((w.T @ row)[None, :])], format="csr")
        b = np.concatenate([b, [-1.0 - float(row @ m0) + 0.5]])
    return True


def _query_bounds(net: Net) -> dict[tuple[str, tuple[int, ...]], int | None]:
    """Bounds of place sums proved once, kept for every query of the net."""
    del net
    return {}


def _trap_tables(net: Net) -> tuple[list[list[int]], list[set[int]]]:
    """Per place the transitions that take from it; per transition its output places."""
    return net.derived(_build_trap_tables)


def _build_trap_tables(net: Net) -> tuple[list[list[int]], list[set[int]]]:
    consumers: list[list[int]] = [[] for _ in net.places]
    outputs: list[set[int]] = [set() for _ in net.transitions]
    r_in, c_in, _ = net.arc_arrays("input")
    for p, t in zip(r_in.tolist(), c_in.tolist(), strict=True):
        consumers[p].append(t)
    r_out, c_out, _ = net.arc_arrays("output")
    for p, t in zip(r_out.tolist(), c_out.tolist(), strict=True):
        outputs[t].add(p)
    return consumers, outputs


def _marked_trap_emptied(net: Net, marking: npt.NDArray[np.int64]) -> list[int] | None:
    """The largest trap among the places ``marking`` leaves empty, if M0 marks it."""
    consumers, outputs = _trap_tables(net)
    empty = set(np.flatnonzero(marking == 0).tolist())
    changed = True
    while changed:
        changed = False
        for p in list(empty):
            for t in consumers[p]:
                if outputs[t].isdisjoint(empty):     # t takes from p and gives nothing back
                    empty.discard(p)
                    changed = True
                    break
    if not empty or not any(net.initial_marking.counts[p] for p in empty):
        return None
    return sorted(empty)


# ---------------------------------------------------------------- indicator encoding

Tree = tuple[Any, ...]      # ("and", [..]) | ("or", [..]) | ("row", coef, bound) | ("const", b)


def _tree(f: Formula, net: Net) -> Tree:
    """``f`` in negation normal form over rows ``coef . M <= bound``."""
    if isinstance(f, Const):
        return ("const", f.value)
    if isinstance(f, Le):
        return ("row", dict(f.expr.terms), -f.expr.constant)
    if isinstance(f, Fireable):
        return ("or", [("and", [("row", c, b) for c, b in _atoms_of_fireable(net, t)])
                       for t in f.transitions])
    if isinstance(f, Deadlock):
        return _tree(Not(Fireable(tuple(range(len(net.transitions))))), net)
    if isinstance(f, Not):
        inner = f.item
        if isinstance(inner, Fireable | Deadlock):
            if isinstance(inner, Deadlock):
                return _tree(Fireable(tuple(range(len(net.transitions)))), net)
            return ("and", [("or", [("row", {p: -k for p, k in c.items()}, -b - 1)
                                    for c, b in _atoms_of_fireable(net, t)])
                            for t in inner.transitions])
        return _tree(negate(inner), net)
    if isinstance(f, And):
        return ("and", [_tree(x, net) for x in f.items])
    if isinstance(f, Or):
        return ("or", [_tree(x, net) for x in f.items])
    raise TypeError(f"not a state formula: {f!r}")


def _milp_refutes(net: Net, f: Formula, budget: Budget, max_binaries: int = 20_000) -> bool:
    """Is ``f`` infeasible with the integer state equation?  Disjunctions get one binary
    per alternative; a row that a binary may switch off is relaxed by a big-M taken
    from the places' state-equation bounds (so every place it reads must be bounded)."""
    from scipy.optimize import Bounds, LinearConstraint, milp

    from petrikit.analysis.structural import state_equation_bounds

    n_t, n_p = len(net.transitions), len(net.places)
    if n_t == 0 or not lp_trusted(net):
        return False
    ub = state_equation_bounds(net, budget=budget)
    w = incidence(net)
    m0 = net.initial_marking.counts.astype(float)
    rows: list[tuple[npt.NDArray[np.float64], dict[int, float], float]] = []
    n_bin = 0

    def add(node: Tree, act: int | None) -> bool:
        """Constrain ``node`` to hold when binary ``act`` is 1 (always when None)."""
        nonlocal n_bin
        kind = node[0]
        if kind == "const":
            if not node[1]:
                if act is None:
                    rows.append((np.zeros(n_t), {}, -1.0))          # 0 <= -1: infeasible
                else:
                    rows.append((np.zeros(n_t), {act: 1.0}, 0.0))   # b <= 0
            return True
        if kind == "and":
            return all(add(child, act) for child in node[1])
        if kind == "or":
            kids = []
            for child in node[1]:
                n_bin += 1
                if n_bin > max_binaries:
                    return False
                b = n_t + n_bin - 1
                kids.append(b)
                if not add(child, b):
                    return False
            # sum of the alternatives' binaries >= act (or >= 1)
            coefs = dict.fromkeys(kids, -1.0)
            if act is not None:
                coefs[act] = 1.0
            rows.append((np.zeros(n_t), coefs, 0.0 if act is not None else -1.0))
            return True
        if _too_large_for_lp(node[1], node[2]):
            return False            # constants too large for the solver's floats
        coef, bound = node[1], float(node[2])
        c = np.zeros(n_p)
        for p, k in coef.items():
            c[p] = k
        lhs = w.T @ c
        rhs = bound - float(c @ m0) + 0.5
        if act is None:
            rows.append((lhs, {}, rhs))
            return True
        top = 0.0
        for p, k in coef.items():
            if k > 0:
                if ub[p] is None:
                    return False                   # no big-M: the encoding is not sound
                top += k * float(ub[p])
        big = max(0.0, top - bound) + 1.0
        rows.append((lhs, {act: big}, rhs + big))     # c.M <= bound + big * (1 - b)
        return True

    if not add(_tree(f, net), None):
        return False
    import scipy.sparse as sp

    n_var = n_t + n_bin
    top = np.zeros((len(rows), n_var))
    b_top = np.zeros(len(rows))
    for i, (lhs, extra, rhs) in enumerate(rows):
        top[i, :n_t] = lhs
        for j, k in extra.items():
            top[i, j] = k
        b_top[i] = rhs
    # M >= 0 for every place, the binaries not involved
    nonneg = sp.hstack([-w, sp.csr_array((n_p, n_bin))], format="csr")
    a = sp.vstack([sp.csr_array(top), nonneg], format="csr")
    b = np.concatenate([b_top, m0 + 0.5])
    left = budget.remaining()
    limit = 5.0 if left is None else max(0.05, min(5.0, left / 4))
    upper = np.concatenate([np.full(n_t, np.inf), np.ones(n_bin)])
    res = milp(np.zeros(n_var), constraints=[LinearConstraint(a, -np.inf, b)],
               integrality=np.ones(n_var), bounds=Bounds(0, upper),
               options={"time_limit": limit})
    return bool(res.status == 2)


def _integer_bound(net: Net, weights: Any, budget: Budget) -> int | None:
    """The ILP maximum of ``weights . M`` over the integer state equation, if solved."""
    from scipy.optimize import Bounds, LinearConstraint, milp

    n_t = len(net.transitions)
    if n_t == 0 or not lp_trusted(net):
        return None
    w = incidence(net)
    m0 = net.initial_marking.counts.astype(float)
    left = budget.remaining()
    limit = 2.0 if left is None else max(0.05, min(2.0, left / 8))
    res = milp(-(w.T @ weights), constraints=[LinearConstraint(-w, -np.inf, m0 + 0.5)],
               integrality=np.ones(n_t), bounds=Bounds(0, np.inf),
               options={"time_limit": limit})
    if res.status != 0 or res.fun is None:
        return None
    dual = getattr(res, "mip_dual_bound", None)
    best = -float(dual) if dual is not None and np.isfinite(dual) else -float(res.fun)
    value = float(weights @ m0) + best
    if abs(value) >= LP_LIMIT:
        return None
    return math.floor(value + 1e-6 * max(1.0, abs(value)))

