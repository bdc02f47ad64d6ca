"""Query objects: state formulas over a net's markings, and the questions asked of them.

One representation for everything a user or the Model Checking Contest asks:

- :class:`Query` is ``EF φ`` (some reachable marking satisfies φ), ``AG φ``
  (every one does) or ``bound(p, q, ...)`` (the most tokens those places hold
  together in a reachable marking);
- state formulas are :class:`Le` (``lhs <= rhs`` between linear sums of token
  counts and integers), :class:`Fireable` (one of these transitions is
  enabled), :class:`Deadlock`, :class:`Const`, and :class:`And`, :class:`Or`,
  :class:`Not` over them.

Places and transitions are held by index, so formulas are cheap to evaluate
over many markings at once (:func:`evaluate`, one boolean per row of a count
matrix).  Comparisons other than ``<=`` are normalised on construction
(:func:`compare`): the counts are integers, so ``a < b`` is ``a <= b - 1``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.net import Net

__all__ = [
    "And", "Const", "Deadlock", "Fireable", "Formula", "Le", "Linear", "Not", "Or", "Query",
    "compare", "evaluate", "negate",
]


@dataclass(frozen=True)
class Linear:
    """``sum(coef * M(place)) + constant``, places by index (sorted, no zero coefficient)."""

    terms: tuple[tuple[int, int], ...]
    constant: int = 0

    @staticmethod
    def of(terms: dict[int, int], constant: int = 0) -> Linear:
        return Linear(tuple(sorted((p, c) for p, c in terms.items() if c)), constant)

    def minus(self, other: Linear) -> Linear:
        acc = dict(self.terms)
        for p, c in other.terms:
            acc[p] = acc.get(p, 0) - c
        return Linear.of(acc, self.constant - other.constant)

    def value(self, columns: Callable[[int], npt.NDArray[np.int64]], n: int
              ) -> npt.NDArray[Any]:
        """The expression in every state, exactly: int64 when no sum can pass 2**63 - 1,
        Python integers otherwise (counts near 2**63 and constants past it are legal)."""
        cols = [(c, columns(p)) for p, c in self.terms]
        reach = abs(self.constant) + sum(abs(c) * (int(col.max()) if len(col) else 0)
                                         for c, col in cols)
        if reach < 2**63 and all(abs(c) < 2**63 for c, _ in cols):
            out = np.full(n, self.constant, dtype=np.int64)
            for c, col in cols:
                out += c * col
            return out
        exact = np.full(n, self.constant, dtype=object)
        for c, col in cols:
            exact += c * col.astype(object)
        return exact


class Formula:
    """A state formula (immutable)."""


@dataclass(frozen=True)
class Const(Formula):
    value: bool


@dataclass(frozen=True)
class Le(Formula):
    """``expr <= 0`` with ``expr`` linear in the token counts."""

    expr: Linear


@dataclass(frozen=True)
class Fireable(Formula):
    """At least one of ``transitions`` is enabled."""

    transitions: tuple[int, ...]


@dataclass(frozen=True)
class Deadlock(Formula):
    """No transition is enabled."""


@dataclass(frozen=True)
class Not(Formula):
    item: Formula


@dataclass(frozen=True)
class And(Formula):
    items: tuple[Formula, ...]


@dataclass(frozen=True)
class Or(Formula):
    items: tuple[Formula, ...]


Kind = Literal["EF", "AG", "bound"]


@dataclass(frozen=True)
class Query:
    """``EF formula``, ``AG formula``, or ``bound`` of the sum of ``places``."""

    kind: Kind
    formula: Formula | None = None
    places: tuple[int, ...] = ()
    name: str = ""
    text: str = ""


def compare(lhs: Linear, op: str, rhs: Linear) -> Formula:
    """``lhs op rhs`` for op in ``<= < >= > == !=``, as :class:`Le` atoms."""
    if op == "<=":
        return Le(lhs.minus(rhs))
    if op == "<":
        return Le(lhs.minus(rhs).minus(Linear((), -1)))
    if op == ">=":
        return Le(rhs.minus(lhs))
    if op == ">":
        return Le(rhs.minus(lhs).minus(Linear((), -1)))
    if op == "==":
        return And((Le(lhs.minus(rhs)), Le(rhs.minus(lhs))))
    if op == "!=":
        return Or((compare(lhs, "<", rhs), compare(lhs, ">", rhs)))
    raise ValueError(f"unknown comparison {op!r}")


def negate(f: Formula) -> Formula:
    """``not f``, pushed down to the atoms (negation normal form)."""
    if isinstance(f, Const):
        return Const(not f.value)
    if isinstance(f, Not):
        return f.item
    if isinstance(f, And):
        return Or(tuple(negate(x) for x in f.items))
    if isinstance(f, Or):
        return And(tuple(negate(x) for x in f.items))
    if isinstance(f, Le):            # not (e <= 0)  <=>  e >= 1  <=>  -e + 1 <= 0
        return Le(Linear((), 1).minus(f.expr))
    return Not(f)


def evaluate(f: Formula, net: Net, columns: Callable[[int], npt.NDArray[np.int64]],
             n: int, *, enabled: Callable[[int], npt.NDArray[np.bool_]] | None = None
             ) -> npt.NDArray[np.bool_]:
    """``f`` in each of ``n`` markings; ``columns(p)`` gives place ``p``'s counts in them.

    ``enabled(t)`` says where transition ``t`` is enabled; by default it is read off
    the counts (``M >= pre``, and below each inhibitor arc's weight), which is right
    for place/transition nets only.
    """
    cache: dict[int, npt.NDArray[np.int64]] = {}

    def col(p: int) -> npt.NDArray[np.int64]:
        if p not in cache:
            cache[p] = columns(p)
        return cache[p]

    from petrikit.analysis._matrices import steps

    st = steps(net)

    def by_counts(t: int) -> npt.NDArray[np.bool_]:
        ok = np.ones(n, dtype=bool)
        places, weights = st.inputs(t)
        for p, w in zip(places.tolist(), weights.tolist(), strict=True):
            ok &= col(p) >= w
        places, weights = st.inhibitors(t)
        for p, w in zip(places.tolist(), weights.tolist(), strict=True):
            ok &= col(p) < w
        return ok

    if enabled is None:
        enabled = by_counts

    def ev(g: Formula) -> npt.NDArray[np.bool_]:
        if isinstance(g, Const):
            return np.full(n, g.value, dtype=bool)
        if isinstance(g, Le):
            return g.expr.value(col, n) <= 0
        if isinstance(g, Fireable):
            out = np.zeros(n, dtype=bool)
            for t in g.transitions:
                out |= enabled(t)
            return out
        if isinstance(g, Deadlock):
            out = np.ones(n, dtype=bool)
            for t in range(len(net.transitions)):
                out &= ~enabled(t)
            return out
        if isinstance(g, Not):
            return ~ev(g.item)
        if isinstance(g, And):
            out = np.ones(n, dtype=bool)
            for x in g.items:
                out &= ev(x)
            return out
        if isinstance(g, Or):
            out = np.zeros(n, dtype=bool)
            for x in g.items:
                out |= ev(x)
            return out
        raise TypeError(f"not a state formula: {g!r}")

    return ev(f)
