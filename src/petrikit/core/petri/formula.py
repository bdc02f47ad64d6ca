"""Query objects: state formulas over a net's markings, and the questions asked of them.

One representation for everything a user or the Model Checking Contest asks:

- :class:`Query` is ``EF φ`` (some reachable marking satisfies φ), ``AG φ``
  (every one does) or ``bound(p, q, ...)`` (the most tokens those places hold
  together in a reachable marking);
- state formulas are :class:`Le` (``lhs <= rhs`` between linear sums of token
  counts and integers), :class:`Fireable` (one of these transitions is
  enabled), :class:`Deadlock`, :class:`Const`, and :class:`And`, :class:`Or`,
  :class:`Not` over them;
- temporal formulas add :class:`Temporal` (a CTL operator: ``EX``, ``AF``,
  ``E[φ U ψ]`` ..., a state formula itself, so they nest freely) and
  :class:`Path` (an LTL operator, ``X F G U R W``, inside one ``A``); a
  :class:`Query` of kind ``"CTL"`` holds a state formula with Temporal nodes,
  one of kind ``"LTL"`` a path formula that every maximal run must satisfy.
  :func:`classify` turns a parsed formula into the simplest query that means
  the same (``EF φ`` and ``AG φ`` go to the reachability engine).

Places and transitions are held by index, so formulas are cheap to evaluate
over many markings at once (:func:`evaluate`, one boolean per row of a count
matrix).  Comparisons other than ``<=`` are normalised on construction
(:func:`compare`): the counts are integers, so ``a < b`` is ``a <= b - 1``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.net import Net
from petrikit.errors import TemporalError

__all__ = [
    "And", "Const", "Deadlock", "Fireable", "Formula", "Le", "Linear", "Not", "Or", "Path",
    "Quantified", "Query", "Temporal", "TemporalError", "classify", "compare", "evaluate",
    "is_state", "junction", "negate", "subformulas",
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


@dataclass(frozen=True)
class Temporal(Formula):
    """A CTL operator: ``path`` (``E`` some maximal run, ``A`` every one) joined to
    ``op`` over state formulas: ``EX φ``, ``AF φ``, ``E[φ U ψ]`` (args ``(φ, ψ)``) ..."""

    path: Literal["A", "E"]
    op: Literal["X", "F", "G", "U"]
    args: tuple[Formula, ...]


@dataclass(frozen=True)
class Path(Formula):
    """An LTL operator over path formulas: ``X F G`` (one arg), ``U R W`` (two)."""

    op: Literal["X", "F", "G", "U", "R", "W"]
    args: tuple[Formula, ...]


@dataclass(frozen=True)
class Quantified(Formula):
    """``A π`` or ``E π`` over a path formula, as parsed; :func:`classify` resolves it
    into a :class:`Temporal` node (CTL) or an LTL query, or refuses it (CTL*)."""

    path: Literal["A", "E"]
    item: Formula


Kind = Literal["EF", "AG", "bound", "CTL", "LTL"]


@dataclass(frozen=True)
class Query:
    """``EF formula``, ``AG formula``, ``bound`` of the sum of ``places``, a ``CTL``
    state formula (true when the initial marking satisfies it), or an ``LTL`` path
    formula (true when every maximal run from the initial marking satisfies it)."""

    kind: Kind
    formula: Formula | None = None
    places: tuple[int, ...] = ()
    name: str = ""
    text: str = ""


def is_state(f: Formula) -> bool:
    """Is ``f`` free of temporal operators (a formula about one marking)?"""
    if isinstance(f, Not):
        return is_state(f.item)
    if isinstance(f, And | Or):
        return all(is_state(x) for x in f.items)
    return isinstance(f, Const | Le | Fireable | Deadlock)


def _has_path(f: Formula) -> bool:
    if isinstance(f, Path):
        return True
    if isinstance(f, Not):
        return _has_path(f.item)
    if isinstance(f, And | Or):
        return any(_has_path(x) for x in f.items)
    return False            # a quantified formula is a state formula: its paths are its own


def _ctl(f: Formula) -> Formula:
    """Resolve every ``A``/``E`` in ``f`` into CTL nodes; a path operator left outside
    one (or an ``E`` over more than one operator) is refused."""
    if isinstance(f, Not):
        return Not(_ctl(f.item))
    if isinstance(f, And):
        return And(tuple(_ctl(x) for x in f.items))
    if isinstance(f, Or):
        return Or(tuple(_ctl(x) for x in f.items))
    if isinstance(f, Temporal):
        return Temporal(f.path, f.op, tuple(_ctl(x) for x in f.args))
    if isinstance(f, Quantified):
        body = f.item
        if not _has_path(body):
            return _ctl(body)                       # A φ = E φ = φ for a state formula
        if isinstance(body, Path) and not any(_has_path(x) for x in body.args):
            args = tuple(_ctl(x) for x in body.args)
            if body.op in ("X", "F", "G", "U"):
                return Temporal(f.path, body.op, args)
            a, b = args                              # R and W in CTL terms
            if body.op == "W":                       # φ W ψ = φ U ψ or G φ
                if f.path == "E":
                    return Or((Temporal("E", "U", (a, b)), Temporal("E", "G", (a,))))
                # A[φ W ψ]: no run reaches (not φ and not ψ) through (not ψ) states
                return Not(Temporal("E", "U", (Not(b), And((Not(a), Not(b))))))
            # φ R ψ = ψ W (φ and ψ)
            return _ctl(Quantified(f.path, Path("W", (b, And((a, b))))))
        raise TemporalError(
            f"{'E' if f.path == 'E' else 'A'} over a path formula with more than one "
            "temporal operator is CTL*, which petrikit does not answer: in CTL each of "
            "X F G U follows its own A or E; an LTL formula is one A around the whole "
            "(A and E bind like not: write A (φ and ψ) to put both under one A)")
    if isinstance(f, Path):
        raise TemporalError(f"the path operator {f.op} is outside any A or E: in CTL "
                            "each of X F G U follows A or E; an LTL formula is one A "
                            "around the whole formula")
    return f


def _path_only(f: Formula) -> Formula:
    """An LTL body: path operators over state formulas; a nested A or E is refused."""
    if isinstance(f, Quantified):
        if not _has_path(f.item):
            return _path_only(f.item)
        raise TemporalError("an A or E inside an LTL formula mixes CTL and LTL (CTL*), "
                            "which petrikit does not answer")
    if isinstance(f, Temporal):
        raise TemporalError("a CTL operator inside an LTL formula mixes CTL and LTL "
                            "(CTL*), which petrikit does not answer")
    if isinstance(f, Path):
        return Path(f.op, tuple(_path_only(x) for x in f.args))
    if isinstance(f, Not):
        return Not(_path_only(f.item))
    if isinstance(f, And):
        return And(tuple(_path_only(x) for x in f.items))
    if isinstance(f, Or):
        return Or(tuple(_path_only(x) for x in f.items))
    return f


def classify(f: Formula, *, ltl: bool = False) -> tuple[Kind, Formula]:
    """The simplest query kind meaning ``f``: ``EF``/``AG`` with a state formula,
    ``CTL`` with Temporal nodes, or ``LTL`` with the path formula under the one ``A``.

    A formula that is a single ``A``/``E`` and one operator over state formulas is
    CTL (``A G p`` is ``AG p``; on maximal runs the two logics agree there), except
    ``A X φ`` when ``ltl`` says the formula is LTL: at a dead marking CTL's ``AX`` holds
    and LTL's ``X`` depends on how a finite run is read.  A path formula with no
    quantifier at all is read as LTL under ``A``."""
    top = f
    if _has_path(top):              # a bare path formula: LTL, under A
        top = Quantified("A", top)
    if isinstance(top, Quantified) and top.path == "A" and _has_path(top.item):
        body = top.item
        simple = isinstance(body, Path) and not any(_has_path(x) for x in body.args) \
            and not (ltl and body.op == "X")
        nested = any(isinstance(x, Quantified | Temporal) for x in subformulas(body))
        if not simple and not nested:
            return "LTL", _path_only(body)
    g = _ctl(top)
    if isinstance(g, Temporal) and all(is_state(x) for x in g.args):
        if g.path == "E" and g.op == "F":
            return "EF", g.args[0]
        if g.path == "A" and g.op == "G":
            return "AG", g.args[0]
    return "CTL", g


def subformulas(f: Formula) -> list[Formula]:
    """``f`` and every formula inside it (operands of every operator, atoms last)."""
    out = [f]
    stack = [f]
    while stack:
        g = stack.pop()
        kids: tuple[Formula, ...] = ()
        if isinstance(g, Not | Quantified):
            kids = (g.item,)
        elif isinstance(g, And | Or):
            kids = g.items
        elif isinstance(g, Temporal | Path):
            kids = g.args
        out.extend(kids)
        stack.extend(kids)
    return out


def junction(kind: type[And | Or], items: Iterable[Formula]) -> Formula:
    """``And``/``Or`` of ``items`` with constants folded and repeats dropped: a false
    conjunct (true disjunct) decides it, the neutral constant is left out."""
    unit = kind is And
    kept: list[Formula] = []
    for x in items:
        if isinstance(x, Const):
            if x.value != unit:
                return Const(not unit)
            continue
        if x not in kept:
            kept.append(x)
    if not kept:
        return Const(unit)
    return kept[0] if len(kept) == 1 else kind(tuple(kept))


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

    from petrikit.core.petri.matrices import steps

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
