"""Every table the engine derives from a net, in one place.

:func:`compile_transition` splits a transition's arcs into plain and colored
inputs and outputs, turns input inscriptions into binding terms, compiles
guards, delays and output inscriptions, and checks that every variable they
use is bound by an input arc or an event field; it runs once, when a net is built.

:func:`tables` derives the rest, once per net on first use (``net.derived(tables)``):
the flat input arrays of the vectorized enabled check, each plain transition's net
change, the consumers of each place, the transitions whose enabling a firing may
change, and the compressed rows and priority groups that the token-game kernel and
its Python twin read.  The state-space kernel's packed layout depends on field
widths chosen per exploration and is built from these in ``analysis.reachability``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.expr import (
    Const,
    Copies,
    Evaluator,
    MSum,
    Name,
    Node,
    TupleExpr,
    compile_expression,
)
from petrikit.core.petri.marking import MAX_TOKENS
from petrikit.errors import NetStructureError

if TYPE_CHECKING:
    from petrikit.core.petri.net import Arc, Net

__all__ = ["CompiledTransition", "InputTerm", "NetTables", "compile_transition",
           "plain_transition", "tables"]


@dataclass(frozen=True, slots=True)
class InputTerm:
    """One term ``count'pattern`` of an input inscription, ready for binding."""

    count: Evaluator
    pattern: Node                 # a Name, a TupleExpr of patterns, or any expression
    binds: tuple[str, ...]        # variables this term can bind


class CompiledTransition(NamedTuple):
    """What the semantics needs of one transition, computed once at build time (a named
    tuple: immutable, and several times cheaper to make than a frozen dataclass, which
    matters for unfoldings of hundreds of thousands of transitions)."""

    index: int  # type: ignore[assignment]  # (shadows tuple.index, which nobody calls)
    name: str
    plain: bool                              # no colored arc, no variables
    inputs_plain: tuple[tuple[int, int], ...]    # (place, weight) for plain input places
    inputs_colored: tuple[tuple[int, int, tuple[InputTerm, ...], str], ...]
    outputs_plain: tuple[tuple[int, int], ...]
    outputs_colored: tuple[tuple[int, int, Evaluator, str], ...]
    guard: Evaluator | None
    guard_constant: bool | None              # a guard with no variables, decided once
    delay: Evaluator | None
    variables: tuple[str, ...]
    fields: tuple[str, ...]
    change: tuple[tuple[int, int], ...] = ()  # (place, net change) of plain arcs, non-zero only
    # (place, weight) of inhibitor arcs: enabled only while the place holds fewer tokens
    inhibitors: tuple[tuple[int, int], ...] = ()
    # (variable, values) for variables no input arc binds (Transition.chooses)
    chosen: tuple[tuple[str, tuple[Any, ...]], ...] = ()

    def inhibited(self, counts: Any) -> bool:
        """Whether an inhibitor arc holds the transition back in ``counts``."""
        return any(counts[p] >= w for p, w in self.inhibitors)


def _pattern_binds(node: Node, constants: Mapping[str, Any]) -> tuple[str, ...] | None:
    """Variables a pattern binds, or None when the node is an expression, not a pattern."""
    if isinstance(node, Name):
        return () if node.id in constants else (node.id,)
    if isinstance(node, TupleExpr):
        # an item that is an expression (``pred(i)`` in ``(pred(i), y)``) is compared
        # with the token once its variables are bound by other terms: see _pattern_checks
        out: list[str] = []
        for item in node.items:
            sub = _pattern_binds(item, constants)
            if sub is not None:
                out.extend(sub)
        return tuple(out)
    if isinstance(node, Const):
        return ()
    return None


def _pattern_checks(node: Node, constants: Mapping[str, Any]) -> list[Node]:
    """The items of a tuple pattern that are expressions (compared, not bound)."""
    if not isinstance(node, TupleExpr):
        return []
    out: list[Node] = []
    for item in node.items:
        if isinstance(item, TupleExpr):
            out.extend(_pattern_checks(item, constants))
        elif _pattern_binds(item, constants) is None:
            out.append(item)
    return out


def _input_terms(node: Node, constants: Mapping[str, Any]) -> list[tuple[Node, Node]]:
    if isinstance(node, MSum):
        return [pair for t in node.terms for pair in _input_terms(t, constants)]
    if isinstance(node, Copies):
        return [(node.count, node.value)]
    return [(Const(1), node)]


def _shown(constants: Mapping[str, Any]) -> list[str]:
    return [c for c in constants if not c.startswith("#")]     # not the internal tables


def compile_transition(net: Net, index: int, arcs: list[Arc]) -> CompiledTransition:
    t = net.transitions[index]
    if t.guard is None and t.trigger.kind == "immediate" and not t.chooses and \
            all(a.inscription is None for a in arcs):
        return _compile_plain(net, index, arcs)
    constants = net._constants
    pidx = net._place_index
    in_plain: list[tuple[int, int]] = []
    in_colored: list[tuple[int, int, tuple[InputTerm, ...], str]] = []
    out_plain: list[tuple[int, int]] = []
    out_colored: list[tuple[int, int, Evaluator, str]] = []
    bound: list[str] = list(t.trigger.fields)
    deferred: list[tuple[str, Node]] = []   # (where, node) checked once all binders are known

    for a in arcs:
        if a.kind != "input":
            continue
        p = pidx[a.place]
        if a.inscription is None:
            in_plain.append((p, a.weight))
            continue
        where = f"transition {t.name!r}, {a}"
        terms = []
        for count_node, pattern in _input_terms(a.inscription, constants):
            binds = _pattern_binds(pattern, constants)
            deferred.append((where, count_node))
            if binds is None:
                deferred.append((where, pattern))
                binds = ()
            else:
                for name in binds:
                    if name not in bound:
                        bound.append(name)
                # parts of a tuple pattern that are expressions still need their variables
                deferred.extend((where, item) for item in _pattern_checks(pattern, constants))
            terms.append(InputTerm(compile_expression(count_node, constants), pattern, binds))
        in_colored.append((p, a.weight, tuple(terms), where))
    for a in arcs:
        if a.kind != "output":
            continue
        p = pidx[a.place]
        if a.inscription is None:
            out_plain.append((p, a.weight))
            continue
        where = f"transition {t.name!r}, {a}"
        deferred.append((where, a.inscription))
        out_colored.append((p, a.weight, compile_expression(a.inscription, constants), where))
    chosen = _chosen(net, t, bound)
    bound.extend(var for var, _ in chosen)
    guard = delay = None
    guard_constant: bool | None = None
    if t.guard is not None:
        deferred.append((f"transition {t.name!r} guard", t.guard))
        guard = compile_expression(t.guard, constants)
        if not (t.guard.free_names() - set(constants)):
            value = guard({})
            if not isinstance(value, bool):
                raise NetStructureError(f"transition {t.name!r}: guard {t.guard} is "
                                        f"{value!r}, not true or false", element=t.name)
            guard_constant = value
    if t.trigger.delay is not None:
        deferred.append((f"transition {t.name!r} delay", t.trigger.delay))
        delay = compile_expression(t.trigger.delay, constants)
    known = set(bound) | set(constants) if deferred else set()
    for where, node in deferred:
        missing = sorted(node.free_names() - known)
        if missing:
            names = ", ".join(repr(m) for m in missing)
            raise NetStructureError(
                f"{where}: variable {names} is bound by no input arc"
                + (" or event field" if t.trigger.kind == "on" else "")
                + (f"; known constants: {', '.join(sorted(_shown(constants)))}"
                   if _shown(constants) else ""),
                element=t.name)
    plain = not in_colored and not out_colored and not bound and not chosen and (
        t.guard is None or guard_constant is not None)
    return CompiledTransition(
        inhibitors=tuple((pidx[a.place], a.weight) for a in arcs if a.kind == "inhibitor"),
        change=_net_change(in_plain, out_plain),
        index=index, name=t.name, plain=plain,
        inputs_plain=tuple(in_plain), inputs_colored=tuple(in_colored),
        outputs_plain=tuple(out_plain), outputs_colored=tuple(out_colored),
        guard=guard, guard_constant=guard_constant, delay=delay,
        variables=tuple(bound), fields=t.trigger.fields, chosen=chosen)


def _chosen(net: Net, t: Any, bound: list[str]) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    """The values each of the transition's chosen variables ranges over."""
    from petrikit.core.petri.net import BUILTIN_COLORS

    out = []
    for var, name in t.chooses:
        if var in bound:
            raise NetStructureError(f"transition {t.name!r}: choose {var} in {name}: {var} is "
                                    "bound by an input arc or event field already",
                                    element=t.name)
        color = net._colorsets.get(name) or BUILTIN_COLORS[name]
        values = color.values()
        if values is None or len(values) > MAX_CHOSEN:
            raise NetStructureError(f"transition {t.name!r}: choose {var} in {name}: "
                                    f"{color.describe()} has no finite set of at most "
                                    f"{MAX_CHOSEN:,} values to choose from", element=t.name)
        out.append((var, tuple(values)))
    return tuple(out)


MAX_CHOSEN = 100_000


def _compile_plain(net: Net, index: int, arcs: list[Arc]) -> CompiledTransition:
    """An immediate transition with weights only (what unfoldings are made of): nothing to
    bind or compile, so the general path's checks would only cost time."""
    pidx = net._place_index
    sides: dict[str, list[tuple[int, int]]] = {"input": [], "output": [], "inhibitor": []}
    for a in arcs:
        sides[a.kind].append((pidx[a.place], a.weight))
    return plain_transition(index, net.transitions[index].name, sides["input"],
                            sides["output"], sides["inhibitor"])


def plain_transition(index: int, name: str, inputs: Iterable[tuple[int, int]],
                     outputs: Iterable[tuple[int, int]],
                     inhibitors: Iterable[tuple[int, int]] = ()) -> CompiledTransition:
    """The compiled form of an immediate transition with (place, weight) arcs only."""
    ins, outs = tuple(inputs), tuple(outputs)
    return CompiledTransition(index, name, True, ins, (), outs, (), None, None, None, (), (),
                              _net_change(ins, outs), tuple(inhibitors))


def _net_change(inputs: Iterable[tuple[int, int]], outputs: Iterable[tuple[int, int]]
                ) -> tuple[tuple[int, int], ...]:
    """(place, net change) of plain arcs, by place, the zero changes left out."""
    change: dict[int, int] = {}
    for p, w in inputs:
        change[p] = change.get(p, 0) - w
    for p, w in outputs:
        change[p] = change.get(p, 0) + w
    return tuple(sorted((p, d) for p, d in change.items() if d))


# ---------------------------------------------------------------- derived tables

Ints = npt.NDArray[np.int64]


@dataclass(frozen=True)
class NetTables:
    """Tables derived from a net's compiled transitions (see the module docs).

    Arrays ending in ``_ptr`` are compressed rows: the entries of transition ``t`` are
    ``[ptr[t], ptr[t + 1])`` of the arrays that follow them.  What only the runner and
    the token game read (who reads a place, whose enabling a firing changes) is made
    on first use: it grows with transitions times the readers of their places, which
    an unfolding of 100,000 transitions makes tens of millions, and the state-space
    kernel needs none of it.
    """

    # the enabled check: one entry per input arc, plain or colored (a colored arc
    # needs at least its weight in tokens of some value)
    in_place: npt.NDArray[np.intp]
    in_weight: Ints
    in_owner: npt.NDArray[np.intp]
    # the inhibitor check: one entry per inhibitor arc (the place must hold fewer), as
    # compressed rows for the kernels and with each entry's transition for numpy
    inh_ptr: Ints
    inh_place: Ints
    inh_weight: Ints
    inh_owner: npt.NDArray[np.intp]
    never: npt.NDArray[np.bool_]          # a guard that is constantly false
    colored: tuple[int, ...]              # transitions with colored arcs or variables
    # compressed rows: plain inputs and net changes (plain arcs)
    in_ptr: Ints
    plain_place: Ints
    plain_weight: Ints
    d_ptr: Ints
    d_place: Ints
    d_val: Ints
    # priority groups: positions sorted by priority (highest first), then definition order
    trans_at: Ints
    pos_of: Ints
    group_of: Ints
    group_start: Ints
    _net: Net | None = field(repr=False, compare=False, default=None)
    _n_places: int = field(repr=False, compare=False, default=0)

    @property
    def _compiled(self) -> tuple[CompiledTransition, ...]:
        return self._net.compiled if self._net is not None else ()

    @cached_property
    def gain_limits(self) -> tuple[tuple[tuple[int, int], ...], ...]:
        """Per transition: (place, most tokens it may hold before firing) for each place
        it adds to; a count above that would pass 2**63 - 1 (a short loop, cheaper than
        a vectorized test on the small arrays of one firing)."""
        return gain_limits(self.d_ptr, self.d_place, self.d_val)

    @cached_property
    def delta(self) -> tuple[tuple[npt.NDArray[np.intp], Ints], ...]:
        """Per transition: the places whose count changes and by how much."""
        ptr = self.d_ptr.tolist()
        places = self.d_place.astype(np.intp)
        return tuple((places[ptr[t]:ptr[t + 1]], self.d_val[ptr[t]:ptr[t + 1]])
                     for t in range(len(ptr) - 1))

    @cached_property
    def _readers(self) -> tuple[list[set[int]], list[list[int]]]:
        """Per place: the transitions whose enabling reads it (input or inhibitor
        arcs), and those of them that read it as a count (plain inputs, inhibitors)."""
        readers: list[set[int]] = [set() for _ in range(self._n_places)]
        counted: list[list[int]] = [[] for _ in range(self._n_places)]
        for ct in self._compiled:
            for p, _w in (*ct.inputs_plain, *ct.inhibitors):
                readers[p].add(ct.index)
                counted[p].append(ct.index)
            for p, *_rest in ct.inputs_colored:
                readers[p].add(ct.index)
        return readers, counted

    @cached_property
    def consumers(self) -> tuple[tuple[int, ...], ...]:
        """Per place: the transitions with an input (or inhibitor) arc from it."""
        return tuple(tuple(sorted(c)) for c in self._readers[0])

    @cached_property
    def affected(self) -> tuple[tuple[int, ...], ...]:
        """Per transition: those whose enabling may change when it fires (itself too)."""
        readers = self._readers[0]
        out = []
        for ct in self._compiled:
            touched = {p for p, _ in ct.inputs_plain} | {p for p, _ in ct.outputs_plain}
            touched |= {p for p, *_ in ct.inputs_colored} | {p for p, *_ in ct.outputs_colored}
            out.append(tuple(sorted({u for p in touched for u in readers[p]} | {ct.index})))
        return tuple(out)

    @cached_property
    def _reread(self) -> tuple[Ints, Ints]:
        counted = self._readers[1]
        a_ptr, a_t = [0], []
        for ct in self._compiled:
            a_t.extend(sorted({u for p, _ in ct.change for u in counted[p]}))
            a_ptr.append(len(a_t))
        return np.array(a_ptr, dtype=np.int64), np.array(a_t, dtype=np.int64)

    @property
    def a_ptr(self) -> Ints:
        """The token game's rows of the transitions that read a place whose count a
        transition changes (with :attr:`a_t`)."""
        return self._reread[0]

    @property
    def a_t(self) -> Ints:
        return self._reread[1]


def tables(net: Net) -> NetTables:
    """The derived tables of ``net``; use ``net.derived(tables)`` to build them once.

    A place/transition net's are read off its rows (``net.rows``), however it was made;
    a colored net's off its compiled transitions, since only the plain arcs of those
    move a fixed number of tokens of no particular value."""
    if net.is_plain:
        return _tables_of_rows(net)
    cts = net._compiled
    in_place: list[int] = []
    in_weight: list[int] = []
    in_owner: list[int] = []
    for ct in cts:
        for p, w in ct.inputs_plain:
            in_place.append(p)
            in_weight.append(w)
            in_owner.append(ct.index)
        for p, w, _terms, _where in ct.inputs_colored:
            in_place.append(p)
            in_weight.append(w)
            in_owner.append(ct.index)
    h_ptr = [0]
    for ct in cts:
        h_ptr.append(h_ptr[-1] + len(ct.inhibitors))
    h_place = [p for ct in cts for p, _ in ct.inhibitors]
    h_weight = [w for ct in cts for _, w in ct.inhibitors]
    h_owner = [ct.index for ct in cts for _ in ct.inhibitors]
    in_ptr, d_ptr = [0], [0]
    plain_place: list[int] = []
    plain_weight: list[int] = []
    d_place: list[int] = []
    d_val: list[int] = []
    for ct in cts:
        plain_place.extend(p for p, _ in ct.inputs_plain)
        plain_weight.extend(w for _, w in ct.inputs_plain)
        in_ptr.append(len(plain_place))
        d_place.extend(p for p, _ in ct.change)
        d_val.extend(d for _, d in ct.change)
        d_ptr.append(len(d_place))
    trans_at, pos_of, group_of, group_start = _priority_groups(
        np.array([t.priority for t in net.transitions], dtype=np.int64))

    def ints(values: list[int]) -> Ints:
        return np.array(values, dtype=np.int64)

    return NetTables(
        in_place=np.array(in_place, dtype=np.intp), in_weight=ints(in_weight),
        in_owner=np.array(in_owner, dtype=np.intp),
        inh_ptr=ints(h_ptr), inh_place=ints(h_place), inh_weight=ints(h_weight),
        inh_owner=np.array(h_owner, dtype=np.intp),
        never=np.array([ct.guard_constant is False for ct in cts], dtype=bool),
        colored=tuple(ct.index for ct in cts if not ct.plain),
        in_ptr=ints(in_ptr), plain_place=ints(plain_place), plain_weight=ints(plain_weight),
        d_ptr=ints(d_ptr), d_place=ints(d_place), d_val=ints(d_val),
        trans_at=trans_at, pos_of=pos_of, group_of=group_of, group_start=group_start,
        _net=net, _n_places=len(net.places))


def _tables_of_rows(net: Net) -> NetTables:
    """The tables of a place/transition net, read off its compressed rows."""
    rows = net.rows
    n = len(rows)

    def owners(ptr: Ints) -> npt.NDArray[np.intp]:
        return np.repeat(np.arange(n, dtype=np.intp), np.diff(ptr))

    d_ptr, d_place, d_val = net.derived(_change_of_rows)
    trans_at, pos_of, group_of, group_start = _priority_groups(rows.priorities())
    # a guard in a net without variables is constant; only a net with guards compiles
    # them here (a net made from rows has none, and makes no objects for this)
    never = np.zeros(n, dtype=bool)
    if any(k.guard is not None for k in rows.kinds):
        never = np.array([ct.guard_constant is False for ct in net.compiled], dtype=bool)
    return NetTables(
        in_place=rows.in_place.astype(np.intp), in_weight=rows.in_weight,
        in_owner=owners(rows.in_ptr),
        inh_ptr=rows.inh_ptr, inh_place=rows.inh_place, inh_weight=rows.inh_weight,
        inh_owner=owners(rows.inh_ptr),
        never=never, colored=(),
        in_ptr=rows.in_ptr, plain_place=rows.in_place, plain_weight=rows.in_weight,
        d_ptr=d_ptr, d_place=d_place, d_val=d_val,
        trans_at=trans_at, pos_of=pos_of, group_of=group_of, group_start=group_start,
        _net=net, _n_places=len(net.places))


def _priority_groups(priorities: Ints) -> tuple[Ints, Ints, Ints, Ints]:
    """Positions sorted by priority (highest first, then definition order): the
    transition at each position, each transition's position, each position's group
    and where each group starts."""
    nt = len(priorities)
    order = np.argsort(-priorities, kind="stable").astype(np.int64)
    pos_of = np.empty(nt, dtype=np.int64)
    pos_of[order] = np.arange(nt, dtype=np.int64)
    at = priorities[order]
    new_group = np.zeros(nt, dtype=bool)
    new_group[1:] = at[1:] != at[:-1]
    group_of = np.cumsum(new_group).astype(np.int64)
    starts = np.concatenate([[0], np.flatnonzero(new_group), [nt]]).astype(np.int64) \
        if nt else np.array([0, 0], dtype=np.int64)
    return order, pos_of, group_of, starts


def _change_of_rows(net: Net) -> tuple[Ints, Ints, Ints]:
    """Each transition's net change as compressed rows (``net.rows.change()``), made once
    per net for the engine's tables and the analyses' matrices alike."""
    return net.rows.change()


def gain_limits(ptr: Ints, place: Ints, change: Ints) -> tuple[tuple[tuple[int, int], ...], ...]:
    """Per transition of change rows: (place, most tokens it may hold before firing) for
    each place it adds to; a count above that would pass 2**63 - 1 (a short loop,
    cheaper than a vectorized test on the small arrays of one firing)."""
    p, q, c = ptr.tolist(), place.tolist(), change.tolist()
    return tuple(tuple((q[k], MAX_TOKENS - c[k]) for k in range(p[t], p[t + 1]) if c[k] > 0)
                 for t in range(len(p) - 1))
