"""Stubborn sets guided by a reachability question (partial-order reduction for ``EF φ``).

The kernel's deadlock-preserving stubborn sets start from one enabled transition.
For ``EF φ`` they start instead, in each state where φ is false, from an *up set*
of φ: transitions of which every firing sequence that makes φ true fires at least
one (Kristensen, Schmidt and Valmari, "Question-guided stubborn set methods for
state properties", 2006; LoLA and TAPAAL's ``verifypn`` do the same).  After the
usual closure, the first member on any path to a φ-state can be moved to the front
of that path, which makes it one step shorter; so the reduced space reaches a
φ-state exactly when the whole space does, with no cycle proviso.  ``AG φ`` is
``not EF not φ``.

:func:`goal_tables` compiles φ for the kernel: a tree of nodes (node 0 the root,
each node's children after it), in negation normal form:

======  ===============================  ==========================================
kind    true when                        up set when false
======  ===============================  ==========================================
AND     every child is                   that of one false child
OR      some child is                    the union of the children's
LEQ     ``sum(coef * M(p)) <= bound``    the transitions that lower the sum
FIRE    transition ``t`` is enabled      ``t`` (the closure adds what enables it)
NOTFIRE ``t`` is disabled                ``t`` (the closure adds what disables it)
DEAD    no transition is enabled         one enabled transition
ALIVE   some transition is               none (the state is dead)
======  ===============================  ==========================================
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from petrikit.core.petri.formula import (
    And,
    Const,
    Deadlock,
    Fireable,
    Formula,
    Le,
    Not,
    Or,
    negate,
)
from petrikit.core.petri.net import Net

__all__ = ["goal_tables"]

AND, OR, LEQ, FIRE, NOTFIRE, DEAD, ALIVE, TRUE, FALSE = range(9)
_INT64 = 2**63 - 1


def goal_tables(net: Net, target: Formula) -> tuple[npt.NDArray[np.int64], ...] | None:
    """The kernel's arrays for guiding the stubborn sets to ``target`` (a state
    formula), or None when it cannot be (a temporal operator, a number past int64)."""
    nodes: list[tuple[int, int]] = []              # (kind, arg)
    children: list[list[int]] = []
    terms: list[list[tuple[int, int]]] = []
    seeds: list[npt.NDArray[np.int64]] = []
    empty = np.zeros(0, dtype=np.int64)

    def node(kind: int, arg: int = 0) -> int:
        nodes.append((kind, arg))
        children.append([])
        terms.append([])
        seeds.append(empty)
        return len(nodes) - 1

    def junction(kind: int, parts: list[Formula]) -> int | None:
        if len(parts) == 1:
            return add(parts[0])
        i = node(kind)
        for part in parts:
            c = add(part)
            if c is None:
                return None
            children[i].append(c)
        return i

    def add(f: Formula) -> int | None:
        if isinstance(f, Const):
            return node(TRUE if f.value else FALSE)
        if isinstance(f, And):
            return junction(AND, list(f.items))
        if isinstance(f, Or):
            return junction(OR, list(f.items))
        if isinstance(f, Le):
            bound = -f.expr.constant
            if abs(bound) > _INT64 or any(abs(c) > _INT64 for _, c in f.expr.terms):
                return None
            i = node(LEQ, bound)
            terms[i] = list(f.expr.terms)
            seeds[i] = _lowering(net, f.expr.terms)
            return i
        if isinstance(f, Fireable):
            return _fire_nodes(FIRE, OR, f.transitions)
        if isinstance(f, Deadlock):
            return node(DEAD)
        if isinstance(f, Not):
            inner = f.item
            if isinstance(inner, Fireable):
                return _fire_nodes(NOTFIRE, AND, inner.transitions)
            if isinstance(inner, Deadlock):
                return node(ALIVE)
            pushed = negate(inner)
            if isinstance(pushed, Not):        # a temporal operator: not a state formula
                return None
            return add(pushed)
        return None

    def _fire_nodes(kind: int, join: int, transitions: tuple[int, ...]) -> int:
        if not transitions:                  # fireable() of nothing is false
            return node(FALSE if kind == FIRE else TRUE)
        if len(transitions) == 1:
            return node(kind, transitions[0])
        i = node(join)
        for t in transitions:
            children[i].append(node(kind, t))
        return i

    if add(target) is None:
        return None

    def csr(rows: list[Any]) -> tuple[npt.NDArray[np.int64], list[Any]]:
        ptr = np.zeros(len(rows) + 1, dtype=np.int64)
        ptr[1:] = np.cumsum([len(r) for r in rows])
        return ptr, [x for r in rows for x in r]

    kind = np.array([k for k, _ in nodes], dtype=np.int64)
    arg = np.array([a for _, a in nodes], dtype=np.int64)
    c_ptr, child = csr(children)
    t_ptr, flat_terms = csr(terms)
    s_ptr = np.zeros(len(nodes) + 1, dtype=np.int64)
    s_ptr[1:] = np.cumsum([len(s) for s in seeds])
    return (kind, arg, c_ptr, np.array(child, dtype=np.int64), t_ptr,
            np.array([p for p, _ in flat_terms], dtype=np.int64),
            np.array([c for _, c in flat_terms], dtype=np.int64),
            s_ptr, np.concatenate(seeds) if seeds else empty)


def _lowering(net: Net, terms: tuple[tuple[int, int], ...]) -> npt.NDArray[np.int64]:
    """The transitions whose firing lowers ``sum(coef * M(p))``."""
    if not terms:
        return np.zeros(0, dtype=np.int64)
    change, largest = net.derived(_change_by_transition)
    places = np.array([p for p, _ in terms], dtype=np.int64)
    coefs = np.array([c for _, c in terms], dtype=object)
    if largest * int(np.abs(coefs).max()) * len(terms) >= 2**62:
        # the sums could pass int64: every transition may lower it, which is sound
        return np.arange(change.shape[0], dtype=np.int64)
    effect = change[:, places] @ coefs.astype(np.int64)
    return np.flatnonzero(effect < 0).astype(np.int64)


def _change_by_transition(net: Net) -> tuple[sp.csc_array, int]:
    """Each transition's change of each place's count (transitions × places, exact
    integers: the LP's float incidence would not do), and the largest in absolute
    value."""
    change = sp.csc_array((net.post_sparse - net.pre_sparse).T)
    return change, int(abs(change).max()) if change.nnz else 0
