"""CTL on an explored state space: the usual fixpoints, vectorized, three-valued.

:func:`label` gives, for a CTL state formula, two boolean arrays over the
states of a :class:`~.space.Space`: ``sure`` (holds whatever the unexplored
part of the space holds) and ``maybe`` (may hold).  On a complete space they
agree, and that is global model checking; on a partial one, a formula whose
``sure`` or ``not maybe`` covers the initial marking is decided from the part
explored so far (``EF`` needs only a witness, ``AG`` a counterexample, and so
on down the nesting), which is how most formulas are answered without the
whole space.

The operators, on maximal runs (a run is infinite, or ends in a dead marking):

- ``EX φ``: some successor satisfies φ; false in a dead marking;
- ``E[φ U ψ]``: least fixpoint, a backward breadth-first search from ψ
  through φ states;
- ``EG φ``: greatest fixpoint, the φ states from which a φ run goes on
  forever or ends in a dead φ marking; computed by peeling off the φ states
  all of whose successors have been peeled (each edge is looked at once);
- ``AX``, ``AF``, ``AG``, ``A[φ U ψ]``, ``EF`` by the dualities
  (``AF φ = not EG not φ``, ``A[φ U ψ] = not (E[not ψ U not φ and not ψ] or
  EG not ψ)``).

Unknown states (not expanded) are pessimistic for ``sure`` (no successor is
known) and optimistic for ``maybe`` (any successor might exist).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from petrikit.analysis.query.space import Bools, Space, gather
from petrikit.core.petri.formula import And, Formula, Not, Or, Temporal, is_state

__all__ = ["Explained", "explain", "label"]


def label(f: Formula, space: Space) -> tuple[Bools, Bools]:
    """``(sure, maybe)`` of the CTL state formula ``f`` in every state of ``space``
    (subformulas labelled once per space, for all the formulas asked of it)."""
    return _label(f, space, space.labels)


def _label(f: Formula, space: Space, memo: dict[Formula, tuple[Bools, Bools]]
           ) -> tuple[Bools, Bools]:
    if f in memo:
        return memo[f]
    space.check()
    if is_state(f):
        out = space.atoms(f)
    elif isinstance(f, Not):
        sure, maybe = _label(f.item, space, memo)
        out = (~maybe, ~sure)
    elif isinstance(f, And | Or):
        parts = [_label(x, space, memo) for x in f.items]
        op = np.logical_and if isinstance(f, And) else np.logical_or
        sure, maybe = parts[0][0].copy(), parts[0][1].copy()
        for s, m in parts[1:]:
            op(sure, s, out=sure)
            op(maybe, m, out=maybe)
        out = (sure, maybe)
    elif isinstance(f, Temporal):
        args = [_label(x, space, memo) for x in f.args]
        sure = _temporal(f, [a[0] for a in args], space, optimistic=False)
        if space.complete:            # nothing unknown: the two sides are one
            out = (sure, sure)
        else:
            out = (sure, _temporal(f, [a[1] for a in args], space, optimistic=True))
    else:
        raise TypeError(f"not a CTL formula: {f!r}")
    memo[f] = out
    return out


def _temporal(f: Temporal, args: list[Bools], space: Space, *, optimistic: bool) -> Bools:
    """One operator on one side (sure: optimistic False; maybe: True).  The A operators
    are the E ones on the negated arguments, whose other side is the one to use: the
    caller has passed the arguments of *this* side, so negate them and flip."""
    if f.path == "E":
        if f.op == "X":
            return ex(args[0], space, optimistic)
        if f.op == "F":
            return eu(np.ones(space.n, dtype=bool), args[0], space, optimistic)
        if f.op == "G":
            return eg(args[0], space, optimistic)
        return eu(args[0], args[1], space, optimistic)
    # A-operators: dual of E on the complemented arguments, on the other side
    flip = not optimistic
    if f.op == "X":
        return ~ex(~args[0], space, flip)
    if f.op == "G":
        return ~eu(np.ones(space.n, dtype=bool), ~args[0], space, flip)
    if f.op == "F":
        return ~eg(~args[0], space, flip)
    a, b = args
    return ~(eu(~b, ~a & ~b, space, flip) | eg(~b, space, flip))


def _kernel() -> Any:
    """The C loops of ``_statespace`` (None without a compiler: numpy does the same)."""
    from petrikit.analysis.reachability import _statespace

    return _statespace if hasattr(_statespace, "reach_back") else None


def ex(z: Bools, space: Space, optimistic: bool) -> Bools:
    """Some successor in ``z`` (unknown states: ``optimistic``)."""
    out = np.zeros(space.n, dtype=bool)
    out[space.src[z[space.dst]]] = True
    if optimistic:
        out |= ~space.known
    return out


def eu(a: Bools, b: Bools, space: Space, optimistic: bool) -> Bools:
    """``E[a U b]``: backward search from ``b`` through ``a`` states."""
    seeds = b.copy()
    if optimistic:
        seeds |= a & ~space.known
    out = seeds.copy()
    offsets, pred = space.backward()
    kernel = _kernel()
    if kernel is not None:           # the same search in C, each edge looked at once
        space.check()
        z = out.view(np.uint8)
        kernel.reach_back(offsets, pred, np.ascontiguousarray(a).view(np.uint8), z)
        return out
    owner = np.empty(space.n, dtype=np.int64)     # one survivor per state: no sort
    frontier = np.flatnonzero(seeds)
    while len(frontier):
        space.check()
        found, _ = gather(offsets, pred, frontier)
        found = found[a[found] & ~out[found]]
        if not len(found):
            break
        places = np.arange(len(found))
        owner[found] = places
        found = found[owner[found] == places]
        out[found] = True
        frontier = found
    return out


def eg(a: Bools, space: Space, optimistic: bool) -> Bools:
    """``EG a``: the ``a`` states with an ``a`` run that never stops, ends in a dead
    marking, or (optimistic) reaches an unknown state."""
    alive = a.copy()
    keep = a & space.dead          # a maximal run may end here
    if optimistic:
        keep |= a & ~space.known
    # distinct successors inside `a`, per state: the backward lists hold each
    # predecessor once, so parallel edges (two transitions to one marking) must count
    # once here too, or a state whose only successor dies would stay alive
    offsets, pred = space.backward()           # each (predecessor, state) pair once
    target = np.repeat(np.arange(space.n, dtype=np.int64), np.diff(offsets))
    inside = a[pred] & a[target]
    count = np.bincount(pred[inside], minlength=space.n)
    kernel = _kernel()
    if kernel is not None:
        space.check()
        count = np.ascontiguousarray(count, dtype=np.int64)
        kernel.peel(offsets, pred, np.ascontiguousarray(keep).view(np.uint8),
                    alive.view(np.uint8), count)
        return alive
    frontier = np.flatnonzero(alive & (count == 0) & ~keep)
    while len(frontier):
        space.check()
        alive[frontier] = False
        found, _ = gather(offsets, pred, frontier)
        found = found[alive[found]]
        if not len(found):
            break
        states, times = np.unique(found, return_counts=True)
        count[states] -= times
        frontier = states[(count[states] == 0) & ~keep[states]]
    return alive


# ---------------------------------------------------------------- witnesses


@dataclass(frozen=True)
class Explained:
    """A run that shows the answer: ``prefix`` (transition names from M0), then
    ``cycle`` repeated forever (None: the run ends, in a dead marking when ``dead``)."""

    prefix: list[str]
    cycle: list[str] | None = None
    dead: bool = False


def explain(f: Formula, space: Space, value: bool, start: int = 0,
            depth: int = 0) -> Explained | None:
    """A witness (value True) or counterexample (False) for ``f`` at state ``start``,
    when its shape gives one: a path for EF, E[U], EX and their duals, a lasso for EG
    and its duals.  A path goes on with the run that shows its end's formula, when
    that is temporal too (``EF EG p``: the path to a ``EG p`` state, then the lasso)."""
    memo = space.labels
    want = value
    g = f
    while isinstance(g, Not):
        g, want = g.item, not want
    if not isinstance(g, Temporal) or (g.path == "E") != want:
        return None                  # E false or A true: no single run shows it
    args = [_label(x, space, memo) for x in g.args]
    # the run shows E op(args) when want, E op'(not args) (the A formula's failure) else
    pos = [a[0] if want else ~a[1] for a in args]
    ones = np.ones(space.n, dtype=bool)
    if g.op == "X":
        return _then(_step(space, pos[0], start), g.args[0], space, want, depth)
    if g.op == "F" and want:
        return _then(_path(space, ones, pos[0], start), g.args[0], space, want, depth)
    if g.op == "G" and not want:
        return _then(_path(space, ones, pos[0], start), g.args[0], space, want, depth)
    if g.op in ("F", "G"):            # EG true, AF false: a lasso
        return _lasso(space, eg(pos[0], space, False), start)
    if want:
        return _then(_path(space, pos[0], pos[1], start), g.args[1], space, want, depth)
    # A[φ U ψ] fails: a path through (not ψ) to (not φ and not ψ), or a (not ψ) lasso
    through = _path(space, pos[1], pos[0] & pos[1], start)
    return through[0] if through else _lasso(space, eg(pos[1], space, False), start)


def _then(found: tuple[Explained, int] | None, f: Formula, space: Space, want: bool,
          depth: int) -> Explained | None:
    """A path to a state where ``f`` has value ``want``, continued by the run that
    shows it there (when ``f`` is temporal and gives one)."""
    if found is None:
        return None
    head, end = found
    if depth >= 20:
        return head
    tail = explain(f, space, want, end, depth + 1)
    if tail is None:
        return head
    return Explained([*head.prefix, *tail.prefix], tail.cycle, tail.dead)


def _path(space: Space, allowed: Bools, target: Bools, start: int = 0
          ) -> tuple[Explained, int] | None:
    """A shortest path from ``start`` through ``allowed`` states to a ``target`` state,
    and the state it ends in."""
    if target[start]:
        return Explained([]), start
    if not allowed[start]:
        return None
    offsets, succ = space.forward()
    parent = np.full(space.n, -1, dtype=np.int64)
    parent[start] = start
    frontier = np.array([start], dtype=np.int64)
    while len(frontier):
        found, came = gather(offsets, succ, frontier)
        fresh = parent[found] < 0
        found, came = found[fresh], came[fresh]
        if not len(found):
            return None
        found, first = np.unique(found, return_index=True)
        parent[found] = came[first]
        hit = found[target[found]]
        if len(hit):
            end = int(hit[0])
            return Explained(space.trace(_back(parent, end, start))), end
        frontier = found[allowed[found]]
    return None


def _back(parent: np.ndarray, s: int, start: int) -> list[int]:
    path = [s]
    while s != start:
        s = int(parent[s])
        path.append(s)
    return path[::-1]


def _step(space: Space, target: Bools, start: int = 0) -> tuple[Explained, int] | None:
    offsets, succ = space.forward()
    nxt = succ[int(offsets[start]):int(offsets[start + 1])]
    hit = nxt[target[nxt]]
    if not len(hit):
        return None
    return Explained(space.trace([start, int(hit[0])])), int(hit[0])


def _lasso(space: Space, inside: Bools, start: int = 0) -> Explained | None:
    """A run from ``start`` that stays in ``inside`` (an ``EG`` set) forever: walk
    inside it to a dead state or back to a state already on the walk."""
    if not inside[start]:
        return None
    offsets, succ = space.forward()
    on_walk: dict[int, int] = {start: 0}
    walk = [start]
    s = start
    while True:
        if space.dead[s]:
            return Explained(space.trace(walk), dead=True)
        nxt = succ[int(offsets[s]):int(offsets[s + 1])]
        nxt = nxt[inside[nxt]]
        if not len(nxt):
            return None          # only possible on a partial space
        back = [int(x) for x in nxt if int(x) in on_walk]
        if back:
            loop_at = on_walk[back[0]]
            names = space.trace([*walk, back[0]])
            return Explained(names[:loop_at], names[loop_at:])
        s = int(nxt[0])
        on_walk[s] = len(walk)
        walk.append(s)
