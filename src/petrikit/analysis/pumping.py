"""Unboundedness with proof: search for a pumping sequence.

A place/transition net is unbounded exactly when some firing sequence
``σ1 σ2`` leads ``M0 –σ1→ M1 –σ2→ M2`` with ``M2 >= M1`` and ``M2 != M1``
(Karp and Miller): ``σ2`` is enabled again at ``M2`` (it only needs what it
needed at ``M1``), so it can be repeated for ever and every place where
``M2 > M1`` grows without end.

:func:`find_pumps` looks for such sequences depth first, which reaches large
markings fast: along the current path it compares each new marking with the last
128 markings before it (16 on a net too large for dense matrices, where each
comparison costs a row of the places).  Transitions that add tokens are tried first.
Every sequence it returns has been replayed with the engine's own firing rule
(twice round the pump), so a witness is a proof, whatever search found it; a
search that finds none proves nothing, and the coverability set decides.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> net = parse_net("place idle = 1\\nplace buf\\ntransition produce : idle -> idle + buf")
>>> [(w.place, w.prefix, w.pump) for w in find_pumps(net).values()]
[('buf', [], ['produce'])]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.analysis.budget import Budget
from petrikit.core.petri.matrices import is_small, steps
from petrikit.core.petri.net import Net
from petrikit.core.petri.semantics import fire_sequence
from petrikit.errors import TokenOverflowError

__all__ = ["Witness", "find_pumps", "replay_pump", "value_oblivious"]

_WINDOW = 128   # path markings each new marking is compared with
I64 = npt.NDArray[np.int64]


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


def replay_pump(net: Net, prefix: list[str], pump: list[str]) -> set[int] | None:
    """Fire ``prefix`` then ``pump`` twice from M0; the places the pump grows, or None
    when the sequence is not a pumping sequence (not enabled, or it loses tokens)."""
    from petrikit.errors import PetriError

    if not pump:
        return None
    try:
        start = fire_sequence(net, net.initial_marking, prefix)
        end = fire_sequence(net, start, pump)
    except PetriError:
        return None
    a, b = start.counts, end.counts
    grown = {int(p) for p in np.flatnonzero(b > a)}
    if not grown or not (b >= a).all():
        return None
    try:
        again = fire_sequence(net, end, pump)
    except TokenOverflowError:
        # the second pass would pass 2**63 - 1 tokens: the counts cannot hold it, but
        # M0 -prefix-> M -pump-> M' >= M, M' > M is the proof (monotonicity), and the
        # overflow itself shows how far the pump goes
        return grown
    except PetriError:
        return None
    c = again.counts
    if not (c >= b).all() or grown != {int(p) for p in np.flatnonzero(c > b)}:
        return None
    return grown


def value_oblivious(net: Net) -> bool:
    """Does a colored net fire exactly as its token-count skeleton does?

    True when no transition has a guard or event fields, every colored input arc
    is one fresh variable (any token binds it), and every output is a plain
    token, or integer arithmetic (``+ - *``) of bound variables and integer
    constants into an unrestricted ``int`` place.  Then every firing sequence of
    the skeleton is one of the colored net, so a skeleton pump proves the colored
    net's counts unbounded.
    """
    from petrikit.core.petri.colors import IntColors
    from petrikit.core.petri.expr import BinOp, Const, Name, UnaryOp

    if not net.counts_exact:
        return False
    colors = {p.name: p.color for p in net.places}

    def arithmetic(node: object, bound: set[str]) -> bool:
        if isinstance(node, Name):
            return node.id in bound
        if isinstance(node, Const):
            return isinstance(node.value, int) and not isinstance(node.value, bool)
        if isinstance(node, UnaryOp):
            return node.op == "-" and arithmetic(node.operand, bound)
        if isinstance(node, BinOp):
            return node.op in ("+", "-", "*") and arithmetic(node.left, bound) \
                and arithmetic(node.right, bound)
        return False

    for t in net.transitions:
        ct = net.compiled[net.transition_index(t.name)]
        if t.guard is not None or ct.fields:
            return False
        bound: set[str] = set()
        source: dict[str, str] = {}
        arcs = [a for a in net.arcs if a.transition == t.name]
        for place, weight, terms, *_ in ct.inputs_colored:
            # exactly one term binding one fresh variable: a pattern naming a constant
            # or an enum value would select tokens by value
            if weight != 1 or len(terms) != 1 or not isinstance(terms[0].pattern, Name) \
                    or len(terms[0].binds) != 1 or terms[0].binds[0] in bound:
                return False
            var = terms[0].binds[0]
            arc = next(a for a in arcs if a.kind == "input" and a.place == net.place_names[place])
            if not isinstance(arc.inscription, Name):
                return False
            bound.add(var)
            source[var] = net.place_names[place]
        for a in arcs:
            if a.kind != "output" or a.inscription is None:
                continue
            node = a.inscription
            if isinstance(node, Name) and node.id in bound and \
                    colors[source[node.id]] == colors[a.place]:
                continue
            c = colors[a.place]
            if not (isinstance(c, IntColors) and c.low is None and c.high is None
                    and arithmetic(node, bound)
                    and all(isinstance(colors[source[v]], IntColors) for v in
                            node.free_names() if v in source)):
                return False
    return True


def find_pumps(net: Net, *, wanted: set[int] | None = None, budget: Budget | None = None,
               max_nodes: int = 60_000, first: bool = False) -> dict[int, Witness]:
    """Witnesses of unboundedness, one per place they prove unbounded.

    ``wanted`` restricts the search to pumps that grow one of these places
    (default: any place); it stops once each wanted place has a witness, or
    after ``max_nodes`` markings in all, or when ``budget`` runs out (with
    ``first``, after the first pump: enough to prove the net unbounded).  Depth-first
    rounds with a growing depth limit (128, 1,024, 8,192) keep witnesses short;
    each prefix is then shortened to the nearest marking, in breadth-first order,
    from which its pump can start.
    """
    if (not net.is_plain and not value_oblivious(net)) or net.has_inhibitors:
        return {}       # with inhibitor arcs a pump that fired once may not fire again
    targets = set(range(len(net.places))) if wanted is None else set(wanted)
    found: dict[int, Witness] = {}
    for depth, share in ((128, 0.25), (1024, 0.35), (8192, 0.4)):
        if targets <= set(found) or (budget is not None and budget.exhausted()):
            break
        more = _depth_first(net, targets - set(found), budget, int(max_nodes * share), depth,
                            first)
        for p, w in more.items():
            found.setdefault(p, w)
        if first and found:
            break
    return _shortened(net, found, budget)


def _needs(net: Net, pump: list[str]) -> I64:
    """The least marking that enables the whole sequence ``pump``."""
    st = steps(net)
    n_p = len(net.places)
    need = np.zeros(n_p, dtype=np.int64)
    change = np.zeros(n_p, dtype=np.int64)
    for name in pump:
        t = net.transition_index(name)
        places, weights = st.inputs(t)
        need[places] = np.maximum(need[places], weights - change[places])
        change = change + st.change(t, n_p)
    return need


def _shortened(net: Net, found: dict[int, Witness], budget: Budget | None,
               sample: int = 1 << 17) -> dict[int, Witness]:
    """Give each witness the shortest prefix (within a breadth-first sample) that
    reaches a marking enabling its pump; replayed again before it is kept."""
    long = {p: w for p, w in found.items() if len(w.prefix) > 8}
    if not long or not net.is_plain or (budget is not None and budget.exhausted()):
        return found
    from petrikit.analysis.reachability import reachability_graph

    try:
        graph = reachability_graph(net, max_states=sample, edges=False, parents=True,
                                   budget=budget)
    except TokenOverflowError:
        return found            # the sample would pass 2**63 - 1: keep the prefixes found
    out = dict(found)
    shorter: dict[tuple[str, ...], tuple[list[str], set[int]] | None] = {}
    for p, w in long.items():
        key = tuple(w.pump)
        if key not in shorter:
            shorter[key] = _shorter_prefix(net, graph, w)
        better = shorter[key]
        if better is not None and p in better[1]:
            out[p] = _witness(net, p, better[0], w.pump)
    return out


def _shorter_prefix(net: Net, graph: Any, w: Witness) -> tuple[list[str], set[int]] | None:
    """The first state of ``graph`` that enables ``w.pump``: its trace, if shorter than
    ``w.prefix`` and still a pumping sequence, with the places the pump then grows."""
    need = _needs(net, w.pump)
    ok = np.ones(graph.n_states, dtype=bool)
    for q in np.flatnonzero(need).tolist():          # only the places the pump needs
        ok &= graph.column(q) >= need[q]
    hits = np.flatnonzero(ok)
    if not len(hits):
        return None
    prefix = graph.trace_to(int(hits[0]))
    if len(prefix) >= len(w.prefix):
        return None
    grown = replay_pump(net, prefix, w.pump)
    return None if grown is None else (prefix, grown)


def _nonzero(names: tuple[str, ...], counts: list[int]) -> dict[str, int]:
    return {q: int(v) for q, v in zip(names, counts, strict=True) if v}


def _witness(net: Net, p: int, prefix: list[str], pump: list[str]) -> Witness:
    start = fire_sequence(net, net.initial_marking, prefix)
    end = fire_sequence(net, start, pump)
    names = net.place_names
    return Witness(names[p], prefix, pump, _nonzero(names, start.counts.tolist()),
                   _nonzero(names, end.counts.tolist()))


class _Path:
    """The markings along the current path, in one matrix that grows by doubling."""

    def __init__(self, m0: I64) -> None:
        self.rows = np.empty((64, len(m0)), dtype=np.int64)
        self.rows[0] = m0
        self.size = 1

    def append(self, m: I64) -> None:
        if self.size == len(self.rows):
            self.rows = np.concatenate([self.rows, np.empty_like(self.rows)])
        self.rows[self.size] = m
        self.size += 1

    def pop(self) -> None:
        self.size -= 1


class _Enabling:
    """Which transitions the marking at the top of the path enables, kept up to date
    as the search steps down and back: a step changes a few places, so only their arcs
    are tested again (a full test reads every input arc of the net, which on tens of
    thousands of transitions is most of the search's time)."""

    INCREMENTAL_ARCS = 4096     # fewer input arcs: a full test is cheaper than the updates

    def __init__(self, st: Any, m0: I64) -> None:
        self.st = st
        self.full = len(st.in_place) <= self.INCREMENTAL_ARCS
        self.short = m0[st.in_place] < st.in_weight           # per input arc
        self.blocked = np.bincount(st.in_owner[self.short],
                                   minlength=st.n_transitions).astype(np.int64)
        order = np.argsort(st.in_place, kind="stable")
        n_p = len(m0)
        self.arc_ptr = np.searchsorted(st.in_place[order], np.arange(n_p + 1))
        self.arc_of = order

    def step(self, m: I64, t: int) -> None:
        """The marking became ``m`` by firing ``t`` (or by undoing it)."""
        st = self.st
        if self.full:
            return
        places = st.change_place[st.change_ptr[t]: st.change_ptr[t + 1]]
        if not len(places):
            return
        arcs = np.concatenate([self.arc_of[self.arc_ptr[p]: self.arc_ptr[p + 1]]
                               for p in places.tolist()])
        if not len(arcs):
            return
        now = m[st.in_place[arcs]] < st.in_weight[arcs]
        diff = now.astype(np.int64) - self.short[arcs]
        moved = diff != 0
        if moved.any():
            np.add.at(self.blocked, st.in_owner[arcs[moved]], diff[moved])
            self.short[arcs] = now

    def enabled(self, m: I64) -> npt.NDArray[np.bool_]:
        """The transitions ``m`` (the marking at the top of the path) enables."""
        if self.full:
            full: npt.NDArray[np.bool_] = self.st.enabled(m)
            return full
        out: npt.NDArray[np.bool_] = self.blocked == 0
        return out


def _depth_first(net: Net, targets: set[int], budget: Budget | None, max_nodes: int,
                 max_depth: int, first: bool = False) -> dict[int, Witness]:
    st = steps(net)
    names, places = net.transition_names, net.place_names
    # try the transitions that add the most tokens first: pumps are found sooner
    order = np.argsort(-st.gains(), kind="stable")
    window = _WINDOW if is_small(net) else 16   # comparisons cost window x places
    m0 = net.initial_marking.counts.astype(np.int64)
    path = _Path(m0)
    via: list[int] = []                          # transition fired at each depth
    choices: list[npt.NDArray[np.int64]] = []    # the untried transitions at each depth
    seen = {m0.tobytes()}
    found: dict[int, Witness] = {}
    nodes = 1
    live = _Enabling(st, m0)
    choices.append(order[live.enabled(m0)[order]])
    while choices and nodes < max_nodes and not targets <= set(found) and \
            not (first and found):
        if budget is not None and nodes % 256 == 0 and budget.exhausted():
            break
        depth = len(choices) - 1
        if not len(choices[-1]) or depth >= max_depth:
            choices.pop()              # path, choices and via grow and shrink together
            path.pop()
            if via:
                live.step(path.rows[path.size - 1], via.pop())   # back to the parent
            continue
        t, choices[-1] = int(choices[-1][0]), choices[-1][1:]
        try:
            m = st.fire(path.rows[depth], t)
        except TokenOverflowError:
            continue                   # past what a count holds: no marking to go on from
        key = m.tobytes()
        if key in seen:
            continue
        seen.add(key)
        nodes += 1
        # the last markings of the path only: pumps are short, and comparing with the
        # whole of a deep path would make each step cost its depth
        low = max(0, depth + 1 - window)
        below = path.rows[low: depth + 1]
        covered = np.flatnonzero((below <= m).all(axis=1))
        # the latest ancestor that m covers gives the shortest pump
        for i in reversed(covered.tolist()):
            a = low + i
            gain = {int(p) for p in np.flatnonzero(m > below[i])} & targets
            if not gain or gain <= set(found):
                continue
            seq = [names[x] for x in [*via, t]]
            prefix, pump = seq[:a], seq[a:]
            grown = replay_pump(net, prefix, pump)
            if grown is None:  # pragma: no cover - the path is a real firing sequence
                continue
            before, after = _nonzero(places, below[i].tolist()), _nonzero(places, m.tolist())
            for p in sorted(grown & targets):
                found.setdefault(p, Witness(places[p], prefix, pump, before, after))
            break
        path.append(m)
        via.append(t)
        live.step(m, t)
        choices.append(order[live.enabled(m)[order]])
    return found
