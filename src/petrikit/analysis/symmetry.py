"""Symmetries of a colored net, found from the net, for exploring one marking per class.

A sort (an enumeration) is used *symmetrically* when renaming its colors maps the net
onto itself: no guard or arc names one of its constants, compares its values by
order (``<``, ``ord``) or computes with them, the initial marking is the same for
every color, and no place's color set holds the sort twice.  Then every permutation
of its colors is a symmetry (``permute``).  Where ``successor`` / ``predecessor``
step through it, only the rotations of its cyclic order are (``rotate``).

On the unfolding a symmetry moves *blocks* of places: block ``c`` holds the places
whose color has the sort's ``c``-th value (``Fork[p3]``, ``Eat[p3]`` ...), all blocks
alike.  The C kernel stores the least marking of each class (blocks sorted, or the
least rotation), so the explored space is the quotient: its markings are the
classes, and a class's size is the number of distinct markings it stands for
(:func:`class_sizes`).  Whatever does not tell the colors of the sort apart is the
same on the quotient: deadlocks, the bounds of colored places (summed over their
colors), one-safeness, which colored transitions can fire, the number of reachable
markings (summed class sizes).  Firing sequences are not: a step of the quotient is
a firing up to a renaming, so no witness is read off it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.colors import ColorSet, EnumColors, ProductColors, sort_key
from petrikit.core.petri.expr import (
    BinOp,
    Call,
    Compare,
    Const,
    Copies,
    MSum,
    Name,
    Node,
)
from petrikit.core.petri.net import BUILTIN_COLORS
from petrikit.core.petri.unfolding import Unfolding, variable_colors

__all__ = ["Symmetry", "class_sizes", "find_symmetry", "out_degrees", "whole_space"]

MAX_BLOCKS = 4096


@dataclass(frozen=True)
class Symmetry:
    """Blocks of unfolded places that a renaming of one sort's colors moves."""

    sort: str
    kind: Literal["permute", "rotate"]
    blocks: npt.NDArray[np.int64]          # colors x places per block: unfolded places


def find_symmetry(unfolding: Unfolding) -> Symmetry | None:
    """The largest sort the net uses symmetrically, with its blocks; None when none is."""
    net = unfolding.colored
    candidates = {c.name: c for p in net.places for c in _sorts_of(p.color)
                  if isinstance(c, EnumColors) and len(c.members) >= 2}
    for sort in sorted(candidates.values(), key=lambda c: (-len(c.members), c.name)):
        kind = _usage(net, sort)
        if kind is None:
            continue
        blocks = _blocks(unfolding, sort)
        if blocks is None or len(blocks) > MAX_BLOCKS:
            continue
        m0 = np.asarray(unfolding.net.initial_marking.counts)[blocks]
        if not (m0 == m0[0]).all():
            continue                    # the initial marking tells the colors apart
        return Symmetry(sort.name, kind, blocks)
    return None


def _sorts_of(color: ColorSet) -> Iterator[ColorSet]:
    yield color
    if isinstance(color, ProductColors):
        for c in color.components:
            yield from _sorts_of(c)


def _slot(color: ColorSet, sort: EnumColors) -> int | Literal[False] | None:
    """Where ``sort`` is in a place's color: -1 (the whole color), a component index,
    None (nowhere), or False (twice, or inside a nested product: not handled)."""
    if color == sort:
        return -1
    if isinstance(color, ProductColors):
        spots = [k for k, c in enumerate(color.components) if c == sort]
        nested = any(isinstance(c, ProductColors) and any(x == sort for x in _sorts_of(c))
                     for c in color.components)
        if nested or len(spots) > 1:
            return False
        return spots[0] if spots else None
    return None


def _usage(net: Any, sort: EnumColors) -> Literal["permute", "rotate"] | None:
    """How the net uses ``sort``: symmetrically (every permutation), by rotation only
    (successor or predecessor steps through it), or not symmetrically (None)."""
    for p in net.places:
        if _slot(p.color, sort) is False:
            return None
    members = set(sort.members)
    stepped = False
    for index, t in enumerate(net.transitions):
        typed = _variable_sorts(net, index)
        ours = {v for v, c in typed.items() if c == sort}
        nodes: list[Node] = [a.inscription for a in net.arcs_of(index)
                             if a.inscription is not None]
        if t.guard is not None:
            nodes.append(t.guard)
        for node in nodes:
            verdict = _scan(node, ours, members, set(typed))
            if verdict is None:
                return None
            stepped |= verdict
    return "rotate" if stepped else "permute"


def _variable_sorts(net: Any, index: int) -> dict[str, ColorSet]:
    """Each variable of a transition with the color set its input pattern reads (or the
    set it is chosen from)."""
    out = variable_colors(net, index)
    for var, name in net.transitions[index].chooses:
        out[var] = net.colorsets.get(name) or BUILTIN_COLORS[name]
    return out


_ORDER = {"<", "<=", ">", ">="}
_STEPS = {"succ", "pred"}
_EQUIVARIANT_CALLS = {"diff"}


def _mentions(node: Node, ours: set[str]) -> bool:
    if isinstance(node, Name):
        return node.id in ours
    return any(_mentions(c, ours) for c in node.children())


def _scan(node: Node, ours: set[str], members: set[str], variables: set[str]) -> bool | None:
    """None when ``node`` tells the sort's colors apart; else whether it steps through
    them (successor / predecessor of one of ``ours``)."""
    if isinstance(node, Name):
        if node.id in members and node.id not in variables:
            return None                              # a constant of the sort
        return False
    if isinstance(node, MSum) and _every_member_once(node, members):
        return False                                 # all of the sort: the same renamed
    if isinstance(node, Compare) and node.op in _ORDER and \
            (_mentions(node.left, ours) or _mentions(node.right, ours)):
        return None
    if isinstance(node, Call) and node.function not in _STEPS | _EQUIVARIANT_CALLS and \
            any(_mentions(a, ours) for a in node.args):
        return None                                  # ord() and anything else
    if isinstance(node, BinOp) and node.op not in ("and", "or") and \
            (_mentions(node.left, ours) or _mentions(node.right, ours)):
        return None                                  # arithmetic on the colors
    stepped = isinstance(node, Call) and node.function in _STEPS and \
        any(_mentions(a, ours) for a in node.args)
    for child in node.children():
        verdict = _scan(child, ours, members, variables)
        if verdict is None:
            return None
        stepped |= verdict
    return stepped


def _every_member_once(node: MSum, members: set[str]) -> bool:
    names = [item.value.id for item in node.terms
             if isinstance(item, Copies) and item.count == Const(1)
             and isinstance(item.value, Name)]
    return len(names) == len(node.terms) == len(members) and set(names) == members


def _blocks(unfolding: Unfolding, sort: EnumColors) -> npt.NDArray[np.int64] | None:
    """Per color of ``sort`` (in declaration order), its unfolded places, in one order
    for every block; None when the blocks differ (a pruned color breaks the symmetry)."""
    net = unfolding.colored
    position = {m: i for i, m in enumerate(sort.members)}
    rows: list[list[tuple[Any, int]]] = [[] for _ in sort.members]
    for k, (p, value) in enumerate(unfolding.places):
        slot = _slot(net.places[p].color, sort)
        if slot is None:
            continue
        if slot == -1:
            color, rest = value, ()
        else:
            color, rest = value[slot], value[:slot] + value[slot + 1:]
        rows[position[color]].append(((p, sort_key(rest)), k))
    for row in rows:
        row.sort(key=lambda x: x[0])
    shape = [key for key, _ in rows[0]]
    if not shape or any([key for key, _ in row] != shape for row in rows):
        return None
    return np.array([[k for _, k in row] for row in rows], dtype=np.int64)


def whole_space(sym: Symmetry, graph: Any) -> tuple[int, int]:
    """The markings and edges of the whole space, from its complete quotient ``graph``:
    each class stands for its size in markings, each with the class's out-degree (read
    off the quotient's edges where it kept them)."""
    counts = graph.counts()
    sizes = class_sizes(sym, counts).tolist()
    degree = out_degrees(graph.net, counts) if graph.offsets is None else \
        np.diff(np.asarray(graph.offsets, dtype=np.int64)[: graph.n_states + 1])
    return sum(sizes), sum(int(d) * c for d, c in zip(degree.tolist(), sizes, strict=True))


def out_degrees(net: Any, counts: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
    """How many transitions of a place/transition net (an unfolding) each marking (a
    row of ``counts``) enables: a class's markings all have its out-degree, so the
    whole space's edges are counted without keeping the quotient's."""
    tables = net.tables
    enabled = np.ones((len(counts), len(net.transitions)), dtype=bool)
    owner = np.repeat(np.arange(len(net.transitions)), np.diff(tables.in_ptr))
    for p, w, t in zip(tables.plain_place.tolist(), tables.plain_weight.tolist(),
                       owner.tolist(), strict=True):
        enabled[:, t] &= counts[:, p] >= w
    for p, w, t in zip(tables.inh_place.tolist(), tables.inh_weight.tolist(),
                       tables.inh_owner.tolist(), strict=True):
        enabled[:, t] &= counts[:, p] < w
    enabled[:, np.asarray(tables.never, dtype=bool)] = False
    degrees: npt.NDArray[np.int64] = enabled.sum(axis=1, dtype=np.int64)
    return degrees


def _row_ids(blocks: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
    """Each block row (states x colors x places) as one integer, equal exactly when the
    rows are: the counts as digits when they fit in 63 bits (no sort), else ranks."""
    states, n, k = blocks.shape
    base = int(blocks.max(initial=0)) + 1
    if base ** k < 2**62:
        ids = np.zeros((states, n), dtype=np.int64)
        for j in range(k):
            ids = ids * base + blocks[:, :, j]
        return ids
    _, inverse = np.unique(blocks.reshape(states * n, k), axis=0, return_inverse=True)
    return inverse.reshape(states, n).astype(np.int64)


def class_sizes(sym: Symmetry, counts: npt.NDArray[np.int64]) -> npt.NDArray[np.object_]:
    """How many markings each canonical marking (a row of ``counts``, over the
    unfolding's places) stands for: the group's order over the marking's stabilizer,
    as exact integers (``n!`` passes 2**63 from n = 21)."""
    blocks = counts[:, sym.blocks]                       # states x colors x places
    states, n, _ = blocks.shape
    out = np.empty(states, dtype=object)
    if states == 0:
        return out
    ids = _row_ids(blocks)
    if sym.kind == "rotate":
        fixed = np.ones(states, dtype=np.int64)
        for r in range(1, n):
            fixed += (ids == np.roll(ids, r, axis=1)).all(axis=1)
        out[:] = [n // int(f) for f in fixed.tolist()]
        return out
    # permutations: n! over the product of the factorials of equal rows' multiplicities
    ordered = np.sort(ids, axis=1)
    starts = np.ones((states, n), dtype=bool)
    starts[:, 1:] = ordered[:, 1:] != ordered[:, :-1]
    run_id = np.cumsum(starts, axis=1)                    # which run each spot is in
    lengths = np.zeros((states, n + 1), dtype=np.int64)
    np.add.at(lengths, (np.repeat(np.arange(states), n), run_id.ravel()), 1)
    lengths.sort(axis=1)                                  # a pattern, whatever the ids
    patterns, which = np.unique(lengths, axis=0, return_inverse=True)
    full = math.factorial(n)
    per = []
    for row in patterns.tolist():
        stab = 1
        for m in row:
            stab *= math.factorial(m)
        per.append(full // stab)
    out[:] = [per[w] for w in which.ravel().tolist()]
    return out
