"""Structural reductions: a smaller net that answers the same questions.

:func:`reduce` removes places and transitions by rules that keep what a class of
questions can see, and returns the reduced net with a report of what each rule
removed.  The engines then run on the smaller net; an answer found there holds for
the original, and a witness found there (a firing sequence of transitions that the
original has too) is replayed on the original before it is reported.

The first five rules and the last keep the reachability graph up to a bisimulation
that respects the question's atoms: each reduced marking stands for exactly the
original markings that agree with it on the kept places, with the same transitions
enabled.  So they are sound for reachability (``EF``, ``AG``, bounds of the atoms'
places), deadlock, CTL and LTL (with next).  ``no-op`` and ``agglomeration`` keep
less, and are used only where that is enough.  ``deadlock`` is the class of questions
that ask only whether a dead marking is reachable; a deadlock atom among others gets
the rules of ``ctl``.  They are:

``dead``
    transitions that can never fire because an input place can never be marked
    (a fixpoint from M0 over "some transition could put a token there", inhibitor
    arcs ignored, which only overestimates), and the places that can never hold a
    token.  ``fireable(t)`` of a dead transition is false.
``constant``
    a place every transition that touches it puts back what it takes (read arcs
    only): its count is M0 forever.  A transition needing more than M0 is dead; the
    others lose the arcs.
``sink``
    a place no transition takes from or tests: it never disables anything, so the
    markings that differ only there are bisimilar.
``parallel places``
    places with the same arcs to every transition: the one with more tokens at M0
    always holds more, so it never disables a transition the other does not.
``duplicate transitions``
    transitions with the same arcs (and inhibitor arcs): one is kept; the others'
    firings are the same edges.
``no-op`` (reachability only)
    a transition that puts back what it takes: firing it changes no marking, so the
    reachable markings do not change without it; a deadlock or a run could.
``agglomeration`` (reachability and deadlock only)
    a place p, empty at M0, that transitions t1 ... tk fill with one token each and
    one transition u empties, u taking nothing else: any run can fire u at once
    after each ti (its token is there, and more tokens earlier never disable
    anything without inhibitor arcs), so each ti becomes "ti then u" and p and u go.  The intermediate
    markings are lost, so the atoms must not see p, what u puts out, or a
    transition taking from those; a dead marking has p empty, so deadlocks stay.
    A witness is expanded back (:meth:`Reduction.expand`).
``implicit``
    a place whose tokens never disable a transition, shown by weights on the places
    around it that bound it from below (an LP, its answer checked in exact
    arithmetic: :mod:`petrikit.analysis.reduction.implicit`).  The markings without
    it are a bisimulation quotient, so it is sound for every class.

Places in the question's atoms (and in a bound) are never removed, and transitions
in its ``fireable`` atoms only when they are dead; the atoms are renumbered onto
the reduced net (:meth:`Reduction.query`).  Nets that are colored, timed,
synchronised or with priorities are not reduced (no rule is proved for them here):
:func:`reduce` returns the net itself with a note saying why.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> net = parse_net('''
... place p = 1
... place q
... place log
... place never
... transition go : p -> q + log
... transition back : q -> p
... transition stuck : never -> p
... ''')
>>> r = reduce(net, "reachability", keep_places={"p", "q"})
>>> r.net.place_names, r.net.transition_names
(('p', 'q'), ('go', 'back'))
>>> print(r.summary())
dead: 1 place, 1 transition; sink: 1 place
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.formula import (
    And,
    Const,
    Deadlock,
    Fireable,
    Formula,
    Le,
    Linear,
    Not,
    Or,
    Path,
    Query,
    Temporal,
    subformulas,
)
from petrikit.core.petri.net import Net, Place, Transition
from petrikit.core.petri.plain_parts import PlainParts, merge_rows

__all__ = ["CLASSES", "RULES", "Reduction", "atoms_of", "for_queries", "moved_query",
           "question_of", "reduce"]

Class = Literal["reachability", "deadlock", "ctl", "ltl"]
CLASSES: tuple[Class, ...] = ("reachability", "deadlock", "ctl", "ltl")
RULES = ("dead", "constant", "sink", "parallel places", "duplicate transitions", "no-op",
         "agglomeration", "implicit")
IMPLICIT_SECONDS = 1.0     # the most time the implicit-place LPs take in one reduction
_ONLY_FOR = {"no-op": ("reachability",), "agglomeration": ("reachability", "deadlock")}


@dataclass
class Reduction:
    """The reduced net and where its places and transitions came from."""

    original: Net
    net: Net
    question: str
    places: list[int]                 # reduced place i is original place places[i]
    transitions: list[int]            # reduced transition j is original transitions[j]
    removed: dict[str, list[int]] = field(default_factory=dict)   # rule -> [places, trans]
    note: str = ""
    fused: dict[int, list[int]] = field(default_factory=dict)   # original t -> its firings

    def expand(self, witness: Iterable[str]) -> list[str]:
        """A firing sequence of the reduced net as one of the original: a transition
        that agglomeration fused with others stands for all of them, in order."""
        names = self.original.transition_names
        out: list[str] = []
        for name in witness:
            t = self.original.transition_index(name)
            out.extend(names[k] for k in self.fused.get(t, [t]))
        return out

    @property
    def changed(self) -> bool:
        return len(self.places) < len(self.original.places) or \
            len(self.transitions) < len(self.original.transitions)

    def summary(self) -> str:
        """What each rule removed, in one line."""
        if self.note:
            return self.note
        parts = []
        for rule in RULES:
            n_p, n_t = self.removed.get(rule, [0, 0])
            if n_p or n_t:
                said = [f"{n} {what}{'' if n == 1 else 's'}" for n, what in
                        ((n_p, "place"), (n_t, "transition")) if n]
                parts.append(f"{rule}: {', '.join(said)}")
        return "; ".join(parts) or "nothing removed"

    def to_json(self) -> dict[str, object]:
        return {"question": self.question,
                "places": [len(self.original.places), len(self.net.places)],
                "transitions": [len(self.original.transitions), len(self.net.transitions)],
                "removed": {rule: {"places": n_p, "transitions": n_t}
                            for rule, (n_p, n_t) in self.removed.items() if n_p or n_t},
                "note": self.note or None}


def reduce(net: Net, question: Class = "reachability", *,
           keep_places: Iterable[str | int] = (),
           keep_transitions: Iterable[str | int] = ()) -> Reduction:
    """``net`` reduced by the rules sound for ``question`` (see the module docs),
    never removing ``keep_places`` nor (unless dead) ``keep_transitions``."""
    if question not in CLASSES:
        raise ValueError(f"unknown question {question!r}; reductions are made for "
                         f"{', '.join(CLASSES)}")
    identity = Reduction(net, net, question, list(range(len(net.places))),
                         list(range(len(net.transitions))))
    why = _not_reducible(net)
    if why:
        identity.note = f"not reduced: {why}"
        return identity
    places = {net.place_index(p) if isinstance(p, str) else int(p) for p in keep_places}
    trans = {net.transition_index(t) if isinstance(t, str) else int(t)
             for t in keep_transitions}
    work = _Work(net, places, trans)
    rules = [r for r in RULES if question in _ONLY_FOR.get(r, CLASSES)]
    while any(work.apply(rule) for rule in rules):
        pass
    return work.result(question)


def _not_reducible(net: Net) -> str:
    if not net.is_plain:
        return "a colored net (the rules are proved for place/transition nets)"
    if not net.is_autonomous:
        return "timed or synchronised transitions (the rules ignore time and events)"
    if len(set(net.priorities)) > 1:
        return "transitions with different priorities"
    return ""


class _Work:
    """The net as per-transition rows while rules remove parts of it."""

    def __init__(self, net: Net, keep_places: set[int], keep_transitions: set[int]) -> None:
        self.net = net
        self.keep_p = keep_places
        self.keep_t = keep_transitions
        self.m0 = [int(x) for x in net.initial_marking.counts.tolist()]
        n_t = len(net.transitions)
        self.pre: list[dict[int, int]] = [{} for _ in range(n_t)]
        self.post: list[dict[int, int]] = [{} for _ in range(n_t)]
        self.inh: list[dict[int, int]] = [{} for _ in range(n_t)]
        kinds: tuple[tuple[Literal["input", "output", "inhibitor"], list[dict[int, int]]],
                     ...] = (("input", self.pre), ("output", self.post),
                             ("inhibitor", self.inh))
        for kind, rows in kinds:
            ps, ts, ws = net.arc_arrays(kind)
            for p, t, w in zip(ps.tolist(), ts.tolist(), ws.tolist(), strict=True):
                row = rows[t]
                row[p] = min(row[p], w) if kind == "inhibitor" and p in row else \
                    row.get(p, 0) + w
        self.alive_t = [True] * n_t
        self.alive_p = [True] * len(net.places)
        self.touch: list[set[int]] = [set() for _ in net.places]   # transitions with arcs
        for t in range(n_t):
            for row in (self.pre[t], self.post[t], self.inh[t]):
                for p in row:
                    self.touch[p].add(t)
        self.removed: dict[str, list[int]] = defaultdict(lambda: [0, 0])
        self.fused: dict[int, list[int]] = {}     # t -> the original firings it stands for
        self.not_implicit: set[int] = set()       # places the LP found no certificate for
        self.lp_seconds = 0.0

    # ------------------------------------------------------------ bookkeeping

    def _drop_transition(self, t: int, rule: str) -> None:
        self.alive_t[t] = False
        self.removed[rule][1] += 1

    def _drop_place(self, p: int, rule: str) -> None:
        self.alive_p[p] = False
        self.removed[rule][0] += 1
        for t in self.touch[p]:
            self.pre[t].pop(p, None)
            self.post[t].pop(p, None)
            self.inh[t].pop(p, None)
        self.touch[p] = set()

    def _live(self) -> list[int]:
        return [t for t, ok in enumerate(self.alive_t) if ok]

    def _uses(self) -> tuple[dict[int, set[int]], dict[int, set[int]], dict[int, set[int]]]:
        """Per place: the live transitions taking from it, giving to it, testing it."""
        takes: dict[int, set[int]] = defaultdict(set)
        gives: dict[int, set[int]] = defaultdict(set)
        tests: dict[int, set[int]] = defaultdict(set)
        for t in self._live():
            for p in self.pre[t]:
                takes[p].add(t)
            for p in self.post[t]:
                gives[p].add(t)
            for p in self.inh[t]:
                tests[p].add(t)
        return takes, gives, tests

    def apply(self, rule: str) -> bool:
        before = (sum(self.alive_p), sum(self.alive_t))
        getattr(self, "_" + rule.replace(" ", "_").replace("-", "_"))()
        return (sum(self.alive_p), sum(self.alive_t)) != before

    # ------------------------------------------------------------ rules

    def _dead(self) -> None:
        live = self._live()
        markable = {p for p, ok in enumerate(self.alive_p) if ok and self.m0[p] > 0}
        waiting: dict[int, list[int]] = defaultdict(list)
        missing = {}
        ready = []
        for t in live:
            need = [p for p in self.pre[t] if p not in markable]
            missing[t] = len(need)
            for p in need:
                waiting[p].append(t)
            if not need:
                ready.append(t)
        fires = set()
        while ready:
            t = ready.pop()
            fires.add(t)
            for p in self.post[t]:
                if p not in markable:
                    markable.add(p)
                    for u in waiting.pop(p, ()):
                        missing[u] -= 1
                        if missing[u] == 0:
                            ready.append(u)
        for t in live:
            if t not in fires:
                self._drop_transition(t, "dead")
        for p, ok in enumerate(self.alive_p):
            if ok and p not in markable and p not in self.keep_p:
                self._drop_place(p, "dead")      # always empty, and now without arcs

    def _constant(self) -> None:
        takes, gives, tests = self._uses()
        for p, ok in enumerate(self.alive_p):
            if not ok or p in self.keep_p or tests.get(p):
                continue
            touching = takes.get(p, set()) | gives.get(p, set())
            if any(self.pre[t].get(p, 0) != self.post[t].get(p, 0) for t in touching):
                continue
            for t in touching:
                if self.alive_t[t] and self.pre[t][p] > self.m0[p]:
                    self._drop_transition(t, "constant")
            self._drop_place(p, "constant")

    def _sink(self) -> None:
        takes, _, tests = self._uses()
        for p, ok in enumerate(self.alive_p):
            if ok and p not in self.keep_p and not takes.get(p) and not tests.get(p):
                self._drop_place(p, "sink")

    def _parallel_places(self) -> None:
        columns: dict[int, list[tuple[int, int, int]]] = defaultdict(list)
        tested = set()
        for t in self._live():
            for p in set(self.pre[t]) | set(self.post[t]):
                columns[p].append((t, self.pre[t].get(p, 0), self.post[t].get(p, 0)))
            tested |= set(self.inh[t])
        groups: dict[tuple[tuple[int, int, int], ...], list[int]] = defaultdict(list)
        for p, ok in enumerate(self.alive_p):
            if ok and p not in tested and columns.get(p):
                groups[tuple(sorted(columns[p]))].append(p)
        for group in groups.values():
            if len(group) < 2:
                continue
            low = min(group, key=lambda p: (self.m0[p], p))
            for p in group:
                if p != low and p not in self.keep_p:
                    self._drop_place(p, "parallel places")

    def _duplicate_transitions(self) -> None:
        seen: dict[tuple[object, ...], list[int]] = defaultdict(list)
        for t in self._live():
            key = (tuple(sorted(self.pre[t].items())), tuple(sorted(self.post[t].items())),
                   tuple(sorted(self.inh[t].items())))
            seen[key].append(t)
        for group in seen.values():
            if len(group) < 2:
                continue
            kept = [t for t in group if t in self.keep_t] or group[:1]
            for t in group:
                if t not in kept:
                    self._drop_transition(t, "duplicate transitions")

    def _agglomeration(self) -> None:
        """A place p that transitions t1 ... tk fill (one token each) and one transition
        u empties, u taking nothing else: u may as well fire at once after each ti,
        so each ti becomes "ti then u" and p and u go.  For reachability the atoms
        must not look at what u puts out (the tokens arrive earlier) nor at u;
        deadlocks are kept, since a dead marking has p empty.  No inhibitor arcs (an
        earlier token could disable a transition)."""
        live = self._live()
        if any(self.inh[t] for t in live):
            return
        takes, gives, _ = self._uses()
        watched = set(self.keep_p)
        for k in self.keep_t:
            if self.alive_t[k]:
                watched |= set(self.pre[k])
        for p, ok in enumerate(self.alive_p):
            if not ok or p in self.keep_p or self.m0[p] or not gives.get(p) or \
                    len(takes.get(p, ())) != 1:
                continue
            (u,), producers = takes[p], sorted(gives[p])
            if u in producers or u in self.keep_t or self.pre[u] != {p: 1} or \
                    p in self.post[u] or (set(self.post[u]) | {p}) & watched or \
                    any(self.post[t].get(p) != 1 or p in self.pre[t] for t in producers):
                continue
            tail = self.fused.pop(u, [u])
            for t in producers:
                fused = dict(self.post[t])
                del fused[p]
                for q, w in self.post[u].items():
                    fused[q] = fused.get(q, 0) + w
                    gives.setdefault(q, set()).add(t)
                    self.touch[q].add(t)
                self.post[t] = fused
                self.fused[t] = self.fused.get(t, [t]) + tail
            for q in self.post[u]:
                gives[q].discard(u)
            self._drop_transition(u, "agglomeration")
            self._drop_place(p, "agglomeration")
            gives.pop(p, None)
            takes.pop(p, None)

    def _implicit(self) -> None:
        """Places whose tokens never disable a transition, by an LP certificate that
        is checked exactly (:mod:`.implicit`).  Not tested ones only: an inhibitor arc
        reads the count itself.  A place the LP fails on is not asked again in this
        reduction, and the LPs stop after :data:`IMPLICIT_SECONDS` in all."""
        from petrikit.analysis.reduction.implicit import is_implicit

        live = self._live()
        tested = {p for t in live for p in self.inh[t]}
        for p, ok in enumerate(self.alive_p):
            if self.lp_seconds >= IMPLICIT_SECONDS:
                return
            if not ok or p in self.keep_p or p in tested or p in self.not_implicit:
                continue
            started = time.perf_counter()
            found = is_implicit(p, self.pre, self.post, self.m0, live, self.touch,
                                seconds=IMPLICIT_SECONDS - self.lp_seconds)
            self.lp_seconds += time.perf_counter() - started
            if found:
                self._drop_place(p, "implicit")
            else:
                self.not_implicit.add(p)

    def _no_op(self) -> None:
        for t in self._live():
            if t not in self.keep_t and self.pre[t] == self.post[t]:
                self._drop_transition(t, "no-op")

    # ------------------------------------------------------------ the reduced net

    def result(self, question: str) -> Reduction:
        net = self.net
        places = [p for p, ok in enumerate(self.alive_p) if ok]
        trans = self._live()
        if len(places) == len(net.places) and len(trans) == len(net.transitions):
            return Reduction(net, net, question, places, trans, self._counts(), fused={})
        new_p = {p: i for i, p in enumerate(places)}
        rows: list[npt.NDArray[np.int64]] = []
        for table in (self.pre, self.post, self.inh):
            owner = [k for k, t in enumerate(trans) for _ in table[t]]
            at = [new_p[p] for t in trans for p in table[t]]
            weight = [w for t in trans for w in table[t].values()]
            rows.extend(merge_rows(len(trans), np.array(owner, dtype=np.int64),
                                   np.array(at, dtype=np.int64),
                                   np.array(weight, dtype=np.int64)))
        names = net.transition_names
        priority = net.priorities[0] if net.priorities else 0     # one for all: see above
        parts = PlainParts(tuple(names[t] for t in trans), np.zeros(len(trans), dtype=np.int64),
                           (Transition("t", priority=priority),), *rows)
        kept = tuple(Place(net.place_names[p], initial=self.m0[p]) for p in places)
        reduced = Net.from_rows(net.name, kept, parts)
        return Reduction(net, reduced, question, places, trans, self._counts(),
                         fused={t: ks for t, ks in self.fused.items() if len(ks) > 1})

    def _counts(self) -> dict[str, list[int]]:
        return {rule: list(self.removed.get(rule, [0, 0])) for rule in RULES}


# ---------------------------------------------------------------- questions


def atoms_of(queries: Iterable[Query]) -> tuple[set[int], set[int], bool]:
    """The places and transitions the queries' atoms name, and whether one asks about
    deadlocks (then no rule that changes which markings are dead may run)."""
    places: set[int] = set()
    trans: set[int] = set()
    dead = False
    for q in queries:
        places |= set(q.places)
        for f in subformulas(q.formula) if q.formula is not None else ():
            if isinstance(f, Le):
                places |= {p for p, _ in f.expr.terms}
            elif isinstance(f, Fireable):
                trans |= set(f.transitions)
            elif isinstance(f, Deadlock):
                dead = True
    return places, trans, dead


def question_of(queries: Iterable[Query]) -> Class:
    """The narrowest class of :data:`CLASSES` that covers every query: ``deadlock``
    only when every query asks just whether a dead marking is reachable; a deadlock
    atom among others gets the rules that keep everything (``ctl``)."""
    queries = list(queries)
    kinds = {q.kind for q in queries}
    if "CTL" in kinds:
        return "ctl"
    if "LTL" in kinds:
        return "ltl"
    if not atoms_of(queries)[2]:
        return "reachability"
    pure = all(q.kind in ("EF", "AG") and q.formula in (Deadlock(), Not(Deadlock()))
               for q in queries)
    return "deadlock" if pure else "ctl"


def for_queries(net: Net, queries: list[Query]) -> Reduction:
    """``net`` reduced for ``queries``: their atoms' places kept, their class's rules."""
    places, trans, _ = atoms_of(queries)
    return reduce(net, question_of(queries), keep_places=places, keep_transitions=trans)


def _moved(f: Formula, place: dict[int, int], trans: dict[int, int]) -> Formula:
    if isinstance(f, Le):
        return Le(Linear(tuple((place[p], c) for p, c in f.expr.terms), f.expr.constant))
    if isinstance(f, Fireable):
        kept = tuple(trans[t] for t in f.transitions if t in trans)
        return Fireable(kept) if kept else Const(False)      # the rest are dead
    if isinstance(f, Not):
        return Not(_moved(f.item, place, trans))
    if isinstance(f, And):
        return And(tuple(_moved(x, place, trans) for x in f.items))
    if isinstance(f, Or):
        return Or(tuple(_moved(x, place, trans) for x in f.items))
    if isinstance(f, Temporal):
        return Temporal(f.path, f.op, tuple(_moved(x, place, trans) for x in f.args))
    if isinstance(f, Path):
        return Path(f.op, tuple(_moved(x, place, trans) for x in f.args))
    return f                          # Const, Deadlock


def moved_query(reduction: Reduction, q: Query) -> Query:
    """``q`` over the reduced net (its atoms' places were kept)."""
    place = {p: i for i, p in enumerate(reduction.places)}
    trans = {t: j for j, t in enumerate(reduction.transitions)}
    formula = None if q.formula is None else _moved(q.formula, place, trans)
    return Query(q.kind, formula, tuple(place[p] for p in q.places), q.name, q.text)
