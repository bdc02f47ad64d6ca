"""A petrikit colored net as a symmetric net (ISO/IEC 15909-2), the part of a PNML file
that other tools (the MCC's model checkers, GreatSPN, ITS-Tools) read.

What the standard can say, petrikit writes: enumerations (as cyclic ones, since
``succ`` / ``pred`` wrap around), finite integer ranges, ``bool``, products and
plain places (sort ``dot``); variables bound by input arcs; multiset terms built from
``n'v``, ``++``, tuples, enumeration members, range and boolean constants, ``succ`` /
``pred``, ``diff`` (as ``subtract``); guards of ``== !=``, order on integer ranges
and, through ``ord``, on enumerations, ``and or not``.  An
inscription that chooses with ``if c then a else b`` makes one transition per choice
(``t_1`` with ``c`` added to its guard, ``t_2`` with ``not c``), which has the same
reachability graph.  Net parameters
named in an inscription are written as their values.

What it cannot say (unbounded or real colors, arithmetic, ``if``, functions,
counts that depend on a binding, order on enumerations, event fields) makes
:func:`symmetric_part` raise :class:`Inexpressible` with the reason; the PNML writer
then gives the net no standard part at all rather than a wrong one.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from petrikit.core.petri.colors import (
    BOOL,
    UNIT,
    BoolColors,
    ColorSet,
    EnumColors,
    IntColors,
    Multiset,
    ProductColors,
)
from petrikit.core.petri.expr import (
    BinOp,
    Call,
    Compare,
    Cond,
    Const,
    Copies,
    MSum,
    Name,
    Node,
    TupleExpr,
    UnaryOp,
)
from petrikit.core.petri.net import Arc, Net, Transition

__all__ = ["SYMMETRIC_NET", "Inexpressible", "symmetric_part"]

SYMMETRIC_NET = "http://www.pnml.org/version-2009/grammar/symmetricnet"

_RELATION = {"==": "equality", "!=": "inequality", "<": "lessthan", "<=": "lessthanorequal",
             ">": "greaterthan", ">=": "greaterthanorequal"}


class Inexpressible(Exception):
    """The net says something a symmetric net cannot; the message says what."""


class _Writer:
    def __init__(self, net: Net, q: str, ids: dict[str, str]) -> None:
        self.net = net
        self.q = q
        self.ids = ids                               # place/transition name -> XML id
        self.sort_ids: dict[int, str] = {}           # id(color set) -> namedsort id
        self.sorts: list[tuple[str, ColorSet]] = []
        self.member_ids: dict[tuple[str, str], str] = {}   # (sort id, member) -> feconstant id
        self.variables: dict[tuple[str, str], str] = {}    # (name, sort id) -> variabledecl id
        self.taken = set(ids.values())
        self.dot_id: str | None = None
        # the ids, names and labels of the file the net was read from, where it was one
        origin = net.origin or {}
        self.origin: dict[str, Any] = dict(origin) if origin.get("format") == "symmetricnet" \
            else {}

    def kept(self, section: str, key: Any) -> Any:
        """What the file the net was read from had for ``key`` (None: nothing)."""
        return self.origin.get(section, {}).get(key)

    def reuse(self, ident: str | None, base: str) -> str:
        """The id the file had, if it is still free; else a fresh one from ``base``."""
        if ident and ident not in self.taken:
            self.taken.add(ident)
            return ident
        return self.fresh(base)

    def label(self, parent: ET.Element, text: str | None) -> None:
        """A label's human-readable text, as the file had it."""
        if text:
            ET.SubElement(parent, f"{self.q}text").text = text

    def el(self, parent: ET.Element, tag: str, **attrs: str) -> ET.Element:
        return ET.SubElement(parent, f"{self.q}{tag}", attrs)

    def fresh(self, base: str) -> str:
        ident, k = base, 1
        while ident in self.taken:
            k += 1
            ident = f"{base}_{k}"
        self.taken.add(ident)
        return ident

    # ------------------------------------------------------------ sorts

    def declare(self) -> None:
        for name, cs in self.net.colorsets.items():
            if isinstance(cs, EnumColors | ProductColors) or (
                    isinstance(cs, IntColors) and name == cs.name and cs.low is not None):
                self.named(cs)

    def named(self, cs: ColorSet) -> str:
        if id(cs) in self.sort_ids:
            return self.sort_ids[id(cs)]
        if isinstance(cs, IntColors) and (cs.low is None or cs.high is None):
            raise Inexpressible(f"the color set {cs.describe()} is not a finite range")
        if isinstance(cs, ProductColors):
            for part in cs.components:
                self.sort_ref(ET.Element("x"), part)        # refuse before declaring
        elif not isinstance(cs, EnumColors | IntColors):
            raise Inexpressible(f"the color set {cs.describe()} has no symmetric-net sort")
        kept = self.kept("sorts", cs.name) or (None, None)
        ident = self.reuse(kept[0], f"sort_{cs.name}")
        self.sort_ids[id(cs)] = ident
        self.sorts.append((ident, cs))
        if isinstance(cs, EnumColors):
            members = self.kept("members", cs.name) or {}
            for member in cs.members:
                self.member_ids[ident, member] = self.reuse(
                    (members.get(member) or (None, None))[0], f"{cs.name}_{member}")
        return ident

    def sort_ref(self, parent: ET.Element, cs: ColorSet) -> None:
        if cs is UNIT or cs.is_unit:
            dot = self.dot_sort()
            if dot is None:
                self.el(parent, "dot")
            else:           # the file named the dot sort: refer to it as it did
                self.el(parent, "usersort", declaration=dot)
        elif isinstance(cs, BoolColors):
            self.el(parent, "bool")
        else:
            self.el(parent, "usersort", declaration=self.named(cs))

    def dot_sort(self) -> str | None:
        """The id of the named sort of ``dot`` the file declared, if it did (declared
        again when first used)."""
        kept = self.kept("sorts", UNIT.name)
        if kept is None:
            return None
        if self.dot_id is None:
            self.dot_id = self.reuse(kept[0], "sort_dot")
        return self.dot_id

    def declarations(self, net_elem: ET.Element) -> None:
        body = self.el(self.el(self.el(net_elem, "declaration"), "structure"), "declarations")
        if self.dot_id is not None:
            name = (self.kept("sorts", UNIT.name) or (None, None))[1] or "Dot"
            self.el(self.el(body, "namedsort", id=self.dot_id, name=name), "dot")
        for ident, cs in self.sorts:
            name = (self.kept("sorts", cs.name) or (None, None))[1] or cs.name
            decl = self.el(body, "namedsort", id=ident, name=name)
            if isinstance(cs, EnumColors):
                enum = self.el(decl, "cyclicenumeration")
                members = self.kept("members", cs.name) or {}
                for member in cs.members:
                    shown = (members.get(member) or (None, None))[1] or member
                    self.el(enum, "feconstant", id=self.member_ids[ident, member], name=shown)
            elif isinstance(cs, IntColors):
                self.el(decl, "finiteintrange", start=str(cs.low), end=str(cs.high))
            else:
                assert isinstance(cs, ProductColors)
                product = self.el(decl, "productsort")
                for part in cs.components:
                    self.sort_ref(product, part)
        for (name, sort), ident in self.variables.items():
            shown = (self.kept("variables", name) or (None, None))[1] or name
            decl = self.el(body, "variabledecl", id=ident, name=shown)
            self.el(decl, "usersort", declaration=sort) if sort not in ("dot", "bool") else \
                self.el(decl, sort)

    def sort_key(self, cs: ColorSet) -> str:
        if cs.is_unit:
            return "dot"
        if isinstance(cs, BoolColors):
            return "bool"
        return self.named(cs)

    # ------------------------------------------------------------ terms

    def term(self, parent: ET.Element, node: Node, cs: ColorSet,
             types: dict[str, ColorSet]) -> None:
        """One color of ``cs`` as a term."""
        if isinstance(node, Name):
            if node.id in types:
                if types[node.id] != cs:
                    raise Inexpressible(f"{node.id} is a {types[node.id].name} where a "
                                        f"{cs.name} is expected")
                self.variable(parent, node.id, cs)
                return
            if node.id in self.net.params:
                self.literal(parent, self.net.params[node.id], cs)
                return
            if isinstance(cs, EnumColors) and node.id in cs.members:
                self.literal(parent, node.id, cs)
                return
            raise Inexpressible(f"{node.id} is not a variable or a member of {cs.name}")
        if isinstance(node, Const):
            self.literal(parent, node.value, cs)
        elif isinstance(node, TupleExpr) and isinstance(cs, ProductColors) \
                and len(node.items) == len(cs.components):
            tup = self.el(parent, "tuple")
            for item, part in zip(node.items, cs.components, strict=True):
                self.term(self.el(tup, "subterm"), item, part, types)
        elif isinstance(node, Call) and node.function in ("succ", "pred") \
                and isinstance(cs, EnumColors) and len(node.args) == 1:
            step = self.el(parent, "successor" if node.function == "succ" else "predecessor")
            self.term(self.el(step, "subterm"), node.args[0], cs, types)
        else:
            raise Inexpressible(f"{node} has no symmetric-net term of sort {cs.name}")

    def variable(self, parent: ET.Element, name: str, cs: ColorSet) -> None:
        key = (name, self.sort_key(cs))
        if key not in self.variables:
            kept = self.kept("variables", name) or (None, None)
            self.variables[key] = self.reuse(kept[0], f"var_{name}")
        self.el(parent, "variable", refvariable=self.variables[key])

    def literal(self, parent: ET.Element, value: Any, cs: ColorSet) -> None:
        if not cs.contains(value):
            raise Inexpressible(f"{value!r} is not a color of {cs.name}")
        if cs.is_unit:
            self.el(parent, "dotconstant")
        elif isinstance(cs, BoolColors):
            self.el(parent, "booleanconstant", value="true" if value else "false")
        elif isinstance(cs, EnumColors):
            self.el(parent, "useroperator", declaration=self.member_ids[self.named(cs), value])
        elif isinstance(cs, IntColors):
            const = self.el(parent, "finiteintrangeconstant", value=str(value))
            self.el(const, "finiteintrange", start=str(cs.low), end=str(cs.high))
        else:
            assert isinstance(cs, ProductColors)
            tup = self.el(parent, "tuple")
            for item, part in zip(value, cs.components, strict=True):
                self.literal(self.el(tup, "subterm"), item, part)

    def multiset(self, parent: ET.Element, node: Node, cs: ColorSet, times: int,
                 types: dict[str, ColorSet]) -> None:
        """``times`` copies of the multiset ``node`` of colors of ``cs``."""
        if isinstance(node, Call) and node.function == "diff" and len(node.args) == 2:
            if times != 1:
                raise Inexpressible(f"{times} copies of {node}: the standard scales no "
                                    "difference")
            subtract = self.el(parent, "subtract")
            for side in node.args:
                self.multiset(self.el(subtract, "subterm"), side, cs, 1, types)
            return
        parts = _summands(node)
        holder = self.el(parent, "add") if len(parts) > 1 else parent
        for count, value in parts:
            sub = self.el(holder, "subterm") if len(parts) > 1 else holder
            self.copies(sub, count * times, lambda at, v=value: self.term(at, v, cs, types))

    def copies(self, parent: ET.Element, count: int, write: Any) -> None:
        numberof = self.el(parent, "numberof")
        const = self.el(self.el(numberof, "subterm"), "numberconstant", value=str(count))
        self.el(const, "positive" if count else "natural")
        write(self.el(numberof, "subterm"))

    def marking(self, parent: ET.Element, tokens: Multiset, cs: ColorSet) -> None:
        values = cs.values() if not (cs.is_unit or isinstance(cs, BoolColors)) else None
        if values is not None and len(values) == len(tokens.items()) and all(
                count == 1 and cs.contains(v) for v, count in tokens.items()):
            # one token of every color: the standard's <all>, as the contest writes it
            self.sort_ref(self.el(parent, "all"), cs)
            return
        items = tokens.items()
        holder = self.el(parent, "add") if len(items) > 1 else parent
        for value, count in items:
            sub = self.el(holder, "subterm") if len(items) > 1 else holder
            self.copies(sub, count, lambda at, v=value: self.literal(at, v, cs))

    def guard(self, parent: ET.Element, node: Node, types: dict[str, ColorSet]) -> None:
        if isinstance(node, BinOp) and node.op in ("and", "or"):
            both = self.el(parent, node.op)
            for side in (node.left, node.right):
                self.guard(self.el(both, "subterm"), side, types)
        elif isinstance(node, UnaryOp) and node.op == "not":
            self.guard(self.el(self.el(parent, "not"), "subterm"), node.operand, types)
        elif isinstance(node, Const) and isinstance(node.value, bool):
            self.literal(parent, node.value, BOOL)
        elif isinstance(node, Compare) and node.op in _RELATION:
            left, right = node.left, node.right
            by_position = all(isinstance(x, Call) and x.function == "ord" and len(x.args) == 1
                              for x in (left, right))
            if by_position:         # ord(x) < ord(y): the standard's order on members
                left, right = left.args[0], right.args[0]    # type: ignore[attr-defined]
            cs = _sort_of(left, types) or _sort_of(right, types)
            if cs is None:
                raise Inexpressible(f"the guard {node} compares no variable")
            if node.op not in ("==", "!=") and not isinstance(cs, IntColors) and not (
                    by_position and isinstance(cs, EnumColors)):
                raise Inexpressible(f"the guard {node} orders {cs.name} by name, which the "
                                    "standard orders by position (write ord(x) < ord(y))")
            relation = self.el(parent, _RELATION[node.op])
            for side in (left, right):
                self.term(self.el(relation, "subterm"), side, cs, types)
        else:
            raise Inexpressible(f"the guard {node} has no symmetric-net counterpart")

    # ------------------------------------------------------------ the net

    def types_of(self, t: Transition, arcs: Sequence[Arc]) -> dict[str, ColorSet]:
        """The sort of each variable, from the input arcs that bind it (or the color
        set it is chosen from: a free variable, as the standard has them)."""
        if t.trigger.fields:
            raise Inexpressible(f"transition {t.name!r} binds event fields")
        from petrikit.core.petri.net import BUILTIN_COLORS

        types: dict[str, ColorSet] = {var: self.net.colorsets.get(name) or BUILTIN_COLORS[name]
                                      for var, name in t.chooses}
        for a in arcs:
            if a.kind == "input" and a.inscription is not None:
                cs = self.net.place(a.place).color
                for _, pattern in _summands(a.inscription):
                    _bind(pattern, cs, types, self.net)
        return types

    def write(self, page: ET.Element, net_elem: ET.Element) -> None:
        net = self.net
        if net.has_inhibitors:
            raise Inexpressible("symmetric nets have no inhibitor arcs")
        self.declare()
        for place in net.places:
            elem = self.el(page, "place", id=self.ids[place.name])
            ET.SubElement(self.el(elem, "name"), f"{self.q}text").text = \
                self.kept("nodes", place.name) or place.name
            type_label, marking_label = self.kept("labels", place.name) or (None, None)
            kind = self.el(elem, "type")
            self.label(kind, type_label)
            self.sort_ref(self.el(kind, "structure"), place.color)
            tokens = place.initial if isinstance(place.initial, Multiset) else \
                Multiset({(): place.initial}) if place.initial else Multiset()
            if tokens:
                initial = self.el(elem, "hlinitialMarking")
                self.label(initial, marking_label)
                self.marking(self.el(initial, "structure"), tokens, place.color)
        arc_elems: list[tuple[Arc, dict[str, ColorSet], str | None]] = []
        for i, t in enumerate(net.transitions):
            types = self.types_of(t, net.arcs_of(i))
            variants = _variants(net.arcs_of(i))
            for k, (conditions, arcs) in enumerate(variants):
                tid = self.ids[t.name] if len(variants) == 1 else \
                    self.fresh(f"{self.ids[t.name]}_{k + 1}")
                elem = self.el(page, "transition", id=tid)
                whole = len(variants) == 1      # the transition as the file had it
                ET.SubElement(self.el(elem, "name"), f"{self.q}text").text = \
                    (self.kept("nodes", t.name) or t.name) if whole else tid
                guard = _conjunction([*([t.guard] if t.guard is not None else []),
                                      *conditions])
                if guard is not None:
                    condition = self.el(elem, "condition")
                    self.label(condition, self.kept("labels", t.name) if whole else None)
                    self.guard(self.el(condition, "structure"), guard, types)
                arc_elems.extend((a, types, tid if not whole else None) for a in arcs)
        for k, (a, types, split) in enumerate(arc_elems):
            pid, tid = self.ids[a.place], split or self.ids[a.transition]
            src, dst = (pid, tid) if a.kind == "input" else (tid, pid)
            # the file's id, name and text of this arc (one of them, if it had several
            # between the same two nodes, which petrikit reads as one)
            kept = (self.kept("arcs", (a.place, a.transition) if a.kind == "input"
                              else (a.transition, a.place)) or [None])[0] if not split else None
            ident, name, text = kept or (None, None, None)
            elem = self.el(page, "arc", id=self.reuse(ident, f"arc{k}"), source=src, target=dst)
            if name:
                ET.SubElement(self.el(elem, "name"), f"{self.q}text").text = name
            cs = net.place(a.place).color
            inscription = self.el(elem, "hlinscription")
            self.label(inscription, text)
            at = self.el(inscription, "structure")
            if a.inscription is None:
                if not cs.is_unit:
                    raise Inexpressible(f"arc {a} to the colored place {a.place!r} has no "
                                        "inscription")
                self.copies(at, a.weight, lambda where: self.el(where, "dotconstant"))
            else:
                self.multiset(at, a.inscription, cs, a.weight, types)
        self.declarations(net_elem)


_MAX_VARIANTS = 64


def _variants(arcs: Sequence[Arc]) -> list[tuple[list[Node], list[Arc]]]:
    """A transition whose inscriptions choose with ``if`` as one transition per choice:
    the choice's conditions (to add to the guard) and its arcs without ``if``.  Every
    binding satisfies exactly one choice's conditions, so the behaviour is the same."""
    variants: list[tuple[list[Node], list[Arc]]] = [([], [])]
    for a in arcs:
        options = [([], None)] if a.inscription is None else _choices(a.inscription)
        variants = [(conds + more, [*done, replace(a, inscription=node)])
                    for conds, done in variants for more, node in options]
        if len(variants) > _MAX_VARIANTS:
            raise Inexpressible(f"transition {a.transition!r} chooses among more than "
                                f"{_MAX_VARIANTS} inscriptions with if")
    return variants


def _choices(node: Node) -> list[tuple[list[Node], Any]]:
    if isinstance(node, Cond):
        return [([node.test, *c], n) for c, n in _choices(node.then)] + \
               [([UnaryOp("not", node.test), *c], n) for c, n in _choices(node.orelse)]
    if isinstance(node, Copies):
        return [(c, Copies(node.count, n)) for c, n in _choices(node.value)]
    if isinstance(node, MSum):
        out: list[tuple[list[Node], list[Node]]] = [([], [])]
        for term in node.terms:
            out = [(c + more, [*done, n]) for c, done in out for more, n in _choices(term)]
        return [(c, MSum(tuple(terms))) for c, terms in out]
    return [([], node)]


def _conjunction(conditions: list[Node]) -> Node | None:
    out: Node | None = None
    for c in conditions:
        out = c if out is None else BinOp("and", out, c)
    return out


def _summands(node: Node) -> list[tuple[int, Node]]:
    """A multiset term as (constant count, single-color term) pairs."""
    if isinstance(node, MSum):
        return [pair for term in node.terms for pair in _summands(term)]
    if isinstance(node, Copies):
        if not (isinstance(node.count, Const) and isinstance(node.count.value, int)
                and not isinstance(node.count.value, bool) and node.count.value >= 0):
            raise Inexpressible(f"the count of {node} is not a whole-number constant")
        return [(node.count.value * k, v) for k, v in _summands(node.value)]
    return [(1, node)]


def _bind(pattern: Node, cs: ColorSet, types: dict[str, ColorSet], net: Net) -> None:
    if isinstance(pattern, Name) and pattern.id not in net.constants:
        if types.setdefault(pattern.id, cs) != cs:
            raise Inexpressible(f"the variable {pattern.id} is bound to two color sets")
    elif isinstance(pattern, TupleExpr) and isinstance(cs, ProductColors) \
            and len(pattern.items) == len(cs.components):
        for item, part in zip(pattern.items, cs.components, strict=True):
            _bind(item, part, types, net)


def _sort_of(node: Node, types: dict[str, ColorSet]) -> ColorSet | None:
    if isinstance(node, Name):
        return types.get(node.id)
    if isinstance(node, Call) and node.args:
        return _sort_of(node.args[0], types)
    return None


def symmetric_part(net: Net, page: ET.Element, net_elem: ET.Element, q: str,
                   ids: dict[str, str]) -> None:
    """Write ``net`` as a symmetric net into ``page`` (places, transitions, arcs) and
    ``net_elem`` (declarations); ``ids`` are the XML ids of places and transitions.

    Raises :class:`Inexpressible` (having written part of it: write into a scratch
    element) when the standard cannot say what the net does.
    """
    _Writer(net, q, ids).write(page, net_elem)
