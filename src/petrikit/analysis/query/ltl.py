"""LTL formulas into generalized Büchi automata (the tableau of Gerth, Peled, Vardi, Wolper).

No maintained Python library translates LTL here (Spot, the reference, is not
on the package registries this project can reach, and ``ltlf2dfa`` handles
finite traces only and calls the external MONA tool), so the translation is
written out: the classic on-the-fly tableau ("Simple on-the-fly automatic
verification of linear temporal logic", 1995), on the formula in negation
normal form, after a few rewrites that keep the automaton small (``F F a = F
a``, ``G G a = G a``, ``X true = true``, state subformulas as single atoms).

The automaton is state-labelled: a node holds the literals (state formulas)
that the marking read at its position must satisfy, and the formulas the rest
of the run owes (``next``).  Runs are the contest's *maximal* runs, which may
end in a dead marking: ``X φ`` then needs a next position (strong next; its
negation is the weak ``WX not φ``, true at the end), ``φ U ψ`` needs ψ before
the end, ``φ R ψ`` (and so ``G``) is satisfied by an end.  A node whose
``next`` holds only weak obligations (:attr:`Automaton.final`) may be the last
position of a finite run.  :func:`translate` builds the automaton;
:mod:`.lasso` searches its product with a state space.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from petrikit.core.petri.formula import (
    And,
    Const,
    Formula,
    Not,
    Or,
    Path,
    is_state,
    junction,
    negate,
)

__all__ = ["MAX_NODES", "Automaton", "AutomatonTooLarge", "accepting_components", "nnf",
           "reduce", "translate"]

MAX_NODES = 20_000      # tableau nodes; past it the translation gives up (an honest unknown)


class AutomatonTooLarge(Exception):
    """The tableau passed :data:`MAX_NODES` nodes."""


@dataclass(frozen=True)
class _WX(Formula):
    """Weak next: true at the last position of a finite run."""

    item: Formula


@dataclass(frozen=True)
class Automaton:
    """A generalized Büchi automaton with labels on its nodes.

    ``labels[q]`` is the tuple of state formulas node ``q`` requires; ``initial``
    the nodes a run may start in; ``edges[q]`` the nodes that may follow ``q``;
    ``accepting`` one tuple of nodes per acceptance set (a run must visit each
    infinitely often); ``final`` the nodes that may end a finite run."""

    labels: tuple[tuple[Formula, ...], ...]
    initial: tuple[int, ...]
    edges: tuple[tuple[int, ...], ...]
    accepting: tuple[tuple[int, ...], ...]
    final: tuple[int, ...]

    @property
    def size(self) -> int:
        return len(self.labels)


def _simplify(f: Formula) -> Formula:
    """Rewrites that shrink the tableau, bottom up, meaning-preserving on maximal runs."""
    if isinstance(f, Path):
        args = tuple(_simplify(x) for x in f.args)
        a = args[0]
        if f.op in ("F", "G") and isinstance(a, Const):
            return a                                        # F true, G false, ...
        if f.op in ("F", "G") and isinstance(a, Path) and a.op == f.op:
            return a                                        # F F a = F a
        if f.op == "U" and isinstance(args[1], Const) and args[1].value:
            return args[1]
        return Path(f.op, args)
    if isinstance(f, Not):
        return Not(_simplify(f.item))
    if isinstance(f, And | Or):
        return junction(type(f), (_simplify(x) for x in f.items))
    return f


def nnf(f: Formula, negated: bool = False) -> Formula:
    """Negation normal form over X, WX, U, R, and/or, and state formulas as atoms."""
    if is_state(f):
        return negate(f) if negated else f
    if isinstance(f, Not):
        return nnf(f.item, not negated)
    if isinstance(f, And | Or):
        flip = isinstance(f, And) == negated
        items = tuple(nnf(x, negated) for x in f.items)
        return Or(items) if flip else And(items)
    if isinstance(f, _WX):
        return Path("X", (nnf(f.item, True),)) if negated else _WX(nnf(f.item))
    assert isinstance(f, Path)
    op, args = f.op, f.args
    if op == "X":
        return _WX(nnf(args[0], True)) if negated else Path("X", (nnf(args[0]),))
    if op == "F":                                       # F a = true U a
        return nnf(Path("U", (Const(True), args[0])), negated)
    if op == "G":                                       # G a = false R a
        return nnf(Path("R", (Const(False), args[0])), negated)
    if op == "W":                                       # a W b = b R (a or b)
        return nnf(Path("R", (args[1], Or((args[0], args[1])))), negated)
    a, b = nnf(args[0], negated), nnf(args[1], negated)
    if op == "U":                                       # not (a U b) = not a R not b
        return Path("R", (a, b)) if negated else Path("U", (a, b))
    return Path("U", (a, b)) if negated else Path("R", (a, b))


@dataclass
class _Node:
    incoming: set[int]
    new: list[Formula]
    old: set[Formula]
    nxt: set[Formula]
    strong: set[Formula]        # the part of nxt that needs a next position


def translate(f: Formula, budget: Any = None) -> Automaton:
    """The generalized Büchi automaton of the path formula ``f`` (see the module).

    Raises :class:`AutomatonTooLarge` past :data:`MAX_NODES` nodes, or when ``budget``
    (polled as the tableau grows) is spent."""
    g = nnf(_simplify(f))
    done: list[_Node] = []
    index: dict[tuple[frozenset[Formula], frozenset[Formula], frozenset[Formula]], int] = {}
    INIT = -1
    stack = [_Node({INIT}, [g], set(), set(), set())]
    steps = 0
    while stack:
        steps += 1
        if budget is not None and steps % 512 == 0 and budget.exhausted():
            raise AutomatonTooLarge(f"not built within the budget ({budget.exhausted()})")
        node = stack.pop()
        if not node.new:
            key = (frozenset(node.old), frozenset(node.nxt), frozenset(node.strong))
            if key in index:
                done[index[key]].incoming |= node.incoming
                continue
            index[key] = len(done)
            done.append(node)
            if len(done) > MAX_NODES:
                raise AutomatonTooLarge(f"more than {MAX_NODES:,} nodes")
            stack.append(_Node({index[key]}, list(node.nxt), set(), set(), set()))
            continue
        eta = node.new.pop()
        if eta in node.old:
            stack.append(node)
            continue
        if isinstance(eta, Const):
            if eta.value:
                stack.append(node)
            continue
        if is_state(eta):
            if negate(eta) in node.old or Not(eta) in node.old:
                continue                                # a literal and its negation
            node.old.add(eta)
            stack.append(node)
            continue
        node.old.add(eta)
        if isinstance(eta, And):
            node.new.extend(x for x in eta.items if x not in node.old)
            stack.append(node)
        elif isinstance(eta, Or):
            for x in eta.items:
                stack.append(_copy(node, new=[x]))
        elif isinstance(eta, _WX):
            node.nxt.add(eta.item)
            stack.append(node)
        elif isinstance(eta, Path) and eta.op == "X":
            node.nxt.add(eta.args[0])
            node.strong.add(eta.args[0])
            stack.append(node)
        elif isinstance(eta, Path) and eta.op == "U":
            a, b = eta.args
            stack.append(_copy(node, new=[a], nxt={eta}, strong={eta}))
            stack.append(_copy(node, new=[b]))
        elif isinstance(eta, Path) and eta.op == "R":
            a, b = eta.args
            stack.append(_copy(node, new=[b], nxt={eta}))
            stack.append(_copy(node, new=[a, b]))
        else:
            raise TypeError(f"not an LTL formula in normal form: {eta!r}")
    return _automaton(done, g)


def _copy(node: _Node, *, new: list[Formula], nxt: set[Formula] | None = None,
          strong: set[Formula] | None = None) -> _Node:
    return _Node(set(node.incoming), [*node.new, *new], set(node.old),
                 node.nxt | (nxt or set()), node.strong | (strong or set()))


def _untils(f: Formula) -> list[Path]:
    out: list[Path] = []
    stack = [f]
    while stack:
        g = stack.pop()
        if isinstance(g, Path):
            if g.op == "U" and g not in out:
                out.append(g)
            stack.extend(g.args)
        elif isinstance(g, And | Or):
            stack.extend(g.items)
        elif isinstance(g, _WX):
            stack.append(g.item)
    return out


def _automaton(nodes: list[_Node], g: Formula) -> Automaton:
    labels = tuple(tuple(sorted((x for x in n.old if is_state(x)), key=repr)) for n in nodes)
    initial = tuple(i for i, n in enumerate(nodes) if -1 in n.incoming)
    succ: list[list[int]] = [[] for _ in nodes]
    for j, n in enumerate(nodes):
        for i in n.incoming:
            if i >= 0:
                succ[i].append(j)
    accepting = tuple(
        tuple(i for i, n in enumerate(nodes) if u not in n.old or u.args[1] in n.old)
        for u in _untils(g))
    final = tuple(i for i, n in enumerate(nodes) if not n.strong)
    return reduce(Automaton(labels, initial, tuple(tuple(sorted(s)) for s in succ),
                            accepting, final))


def reduce(aut: Automaton) -> Automaton:
    """The same language with fewer nodes: nodes that no run from an initial node
    passes through on its way to acceptance are dropped, then bisimilar nodes (same
    label, same acceptance sets, same ending, successors in the same classes) merged."""
    k = aut.size
    if k == 0:
        return aut
    useful = _useful(aut)
    if not useful:
        return Automaton((), (), (), tuple(() for _ in aut.accepting), ())
    member = [tuple(q in set(acc) for acc in aut.accepting) for q in range(k)]
    final = set(aut.final)
    cls = {q: (aut.labels[q], member[q], q in final) for q in useful}
    while True:
        ids = {sig: i for i, sig in enumerate(sorted(set(cls.values()), key=repr))}
        now = {q: ids[cls[q]] for q in useful}
        refined = {q: (now[q], frozenset(now[r] for r in aut.edges[q] if r in useful))
                   for q in useful}
        if len(set(refined.values())) == len(set(now.values())):
            break
        cls = refined  # type: ignore[assignment]
    order = sorted(set(now.values()))
    rep = {c: min(q for q in useful if now[q] == c) for c in order}
    new = {c: i for i, c in enumerate(order)}
    labels = tuple(aut.labels[rep[c]] for c in order)
    edges = tuple(tuple(sorted({new[now[r]] for r in aut.edges[rep[c]] if r in useful}))
                  for c in order)
    initial = tuple(sorted({new[now[q]] for q in aut.initial if q in useful}))
    accepting = tuple(tuple(sorted({new[now[q]] for q in acc if q in useful}))
                      for acc in aut.accepting)
    finals = tuple(sorted({new[now[q]] for q in aut.final if q in useful}))
    return Automaton(labels, initial, edges, accepting, finals)


def accepting_components(aut: Automaton) -> tuple[Any, Any]:
    """The automaton's strongly connected components (one id per node), and which
    nodes lie in one that has a cycle and meets every acceptance set: where an
    accepting run can stay forever."""
    import numpy as np
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    k = aut.size
    rows = [q for q in range(k) for _ in aut.edges[q]]
    cols = [r for q in range(k) for r in aut.edges[q]]
    graph = sp.csr_array((np.ones(len(rows)), (rows, cols)), shape=(k, k))
    _, comp = connected_components(graph, directed=True, connection="strong")
    good = np.zeros(k, dtype=bool)
    for c in set(comp.tolist()):
        members = {q for q in range(k) if comp[q] == c}
        cyclic = any(r in members for q in members for r in aut.edges[q])
        if cyclic and all(members & set(acc) for acc in aut.accepting):
            good[list(members)] = True
    return comp.astype(np.int64), good


def _useful(aut: Automaton) -> set[int]:
    """Nodes reachable from an initial node that reach a final node or a cycle meeting
    every acceptance set."""
    k = aut.size
    _, cyclic = accepting_components(aut)
    good = set(aut.final) | {q for q in range(k) if cyclic[q]}
    # backward from the good nodes, forward from the initial ones
    back = set(good)
    changed = True
    while changed:
        changed = False
        for q in range(k):
            if q not in back and any(r in back for r in aut.edges[q]):
                back.add(q)
                changed = True
    fwd = {q for q in aut.initial if q in back}
    stack = list(fwd)
    while stack:
        q = stack.pop()
        for r in aut.edges[q]:
            if r in back and r not in fwd:
                fwd.add(r)
                stack.append(r)
    return fwd
