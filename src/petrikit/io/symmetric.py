"""Symmetric nets (ISO/IEC 15909-2 PNML, the Model Checking Contest's ``-COL-`` models)
read as petrikit colored nets.

Sorts become color sets: cyclic and finite enumerations (their constants are the
members, in order), finite integer ranges, ``bool``, products, and ``dot`` (a place of sort dot
is a plain place).  Variables, guards and multiset terms map onto petrikit's safe
expression language: ``numberof`` is ``n'v``, ``add`` is ``++``, ``all`` lists every
member, ``tuple`` is a tuple, ``successor`` / ``predecessor`` are ``succ`` / ``pred``,
``equality`` / ``inequality`` and the order relations are comparisons (of ``ord(x)``,
the declared position, for enumeration members), ``subtract`` is ``diff``, ``scalarproduct`` is ``n'm``,
``and`` / ``or`` / ``not`` are themselves.  Nothing is evaluated but these terms.  A
construct petrikit does not support (partitions, lists, strings, unbounded integers)
is refused with its element name.

Names: places and transitions keep their PNML ids (the MCC's property files refer to
ids); enumeration constants and variables become identifiers derived from their ids.
"""

from __future__ import annotations

import itertools
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable
from typing import Any

from petrikit.core.petri.colors import (
    BOOL,
    UNIT,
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
    compile_expression,
)
from petrikit.core.petri.net import BUILTIN_COLORS, Net, NetBuilder, expression_constants
from petrikit.dsl.printer import RESERVED
from petrikit.errors import ExpressionError, InterchangeError, NetStructureError
from petrikit.io.xml import child, children, local

__all__ = ["SYMMETRIC_TYPES", "from_symmetric"]

SYMMETRIC_TYPES = ("symmetricnet", "hlcorestructure")
"""Net types (the end of the type URI) read as symmetric nets."""

_MAX_MEMBERS = 100_000      # values a term may list (all, a tuple's combinations)
_MAX_SORT = 10**12          # values a sort may have: the unfolding lists only those used
MAX_MARKED_COLORS = 2_000_000
"""The most (place, color) pairs an initial marking may mark: a colored state larger than
this is beyond what the colored engine explores and what the unfolding lists."""


def _structure(elem: ET.Element | None) -> ET.Element | None:
    """The single term inside a ``<structure>`` (of a type, marking, inscription...)."""
    if elem is None:
        return None
    structure = child(elem, "structure")
    if structure is None:
        return None
    terms = children(structure)
    return terms[0] if terms else None


def _identifier(text: str, taken: set[str]) -> str:
    base = re.sub(r"\W", "_", text, flags=re.ASCII) or "c"
    if base[0].isdigit():
        base = "c" + base
    if base in RESERVED:            # "if" or "place" would not read back as a name
        base += "_"
    name, k = base, 1
    while name in taken:
        k += 1
        name = f"{base}_{k}"
    taken.add(name)
    return name


class _Reader:
    def __init__(self, net_elem: ET.Element, source: str,
                 positions: dict[int, tuple[int, int]] | None = None) -> None:
        self.net_elem = net_elem
        self.source = source
        self.positions = positions or {}
        self.sorts: dict[str, ColorSet] = {}          # sort id -> color set
        self.constants: dict[str, str] = {}           # feconstant id -> member name
        self.variables: dict[str, str] = {}           # variable id -> name
        self.variable_sorts: dict[str, ColorSet] = {}
        # a user sort may be named like a built-in one ("bool"): its color set is renamed
        self.taken: set[str] = set(BUILTIN_COLORS)
        self.declared: dict[str, ET.Element] = {}     # sort id -> namedsort / partition
        self.resolving: list[str] = []                # sorts being resolved, for cycles
        self.partitions: dict[str, list[tuple[str, list[Node]]]] = {}   # id -> elements
        self.entries = 0                              # (place, color) pairs marked so far
        self.computed: dict[str, Any] = {}            # initial markings, by term
        # what the file calls things, for writing it back the same (Net.origin)
        self.origin: dict[str, Any] = {"format": "symmetricnet", "sorts": {},
                                       "members": {}, "variables": {}, "nodes": {},
                                       "arcs": {}, "labels": {}}

    def fail(self, elem: ET.Element, message: str) -> InterchangeError:
        at = self.positions.get(id(elem))
        where = f"{self.source}:{at[0]}:{at[1]}" if at else self.source
        return InterchangeError(f"{where}: <{local(elem.tag)}>: {message}")

    # ------------------------------------------------------------ declarations

    def declarations(self) -> None:
        # sorts may be used before they are declared: each is resolved when first used
        for decl in self.net_elem.iter():
            if local(decl.tag) in ("namedsort", "partition"):
                ident = decl.get("id") or ""
                if not ident and local(decl.tag) == "partition":
                    continue                # the body of a named sort: read with it
                if not ident:
                    raise self.fail(decl, "a sort declaration needs an id")
                if ident in self.declared:
                    raise self.fail(decl, f"sort {ident!r} is declared twice")
                self.declared[ident] = decl
        for ident, decl in self.declared.items():
            self.named_sort(ident, decl)
        for decl in self.net_elem.iter():
            if local(decl.tag) == "variabledecl":
                ident = decl.get("id") or ""
                body = children(decl)
                if not ident or len(body) != 1:
                    raise self.fail(decl, "a variable needs an id and a sort")
                name = decl.get("name") or ident
                self.variables[ident] = _identifier(name if name.isidentifier() else ident,
                                                    self.taken)
                self.variable_sorts[ident] = self.sort(body[0], ident)
                self.origin["variables"][self.variables[ident]] = (ident, decl.get("name"))

    def named_sort(self, ident: str, user: ET.Element) -> ColorSet:
        """The sort declared as ``ident`` (``user`` refers to it), resolved once."""
        if ident in self.sorts:
            return self.sorts[ident]
        decl = self.declared.get(ident)
        if decl is None:
            raise self.fail(user, f"undeclared sort {ident!r}")
        if ident in self.resolving:
            cycle = " -> ".join([*self.resolving[self.resolving.index(ident):], ident])
            raise self.fail(decl, f"the declaration of sort {ident!r} refers to itself "
                                  f"({cycle})")
        self.resolving.append(ident)
        try:
            name = decl.get("name") or ident
            if local(decl.tag) == "partition":
                color = self.partition(decl, ident, name)
            else:
                body = children(decl)
                if len(body) != 1:
                    raise self.fail(decl, "a named sort needs one sort")
                if local(body[0].tag) == "partition":
                    color = self.partition(body[0], ident, name)
                else:
                    color = self.sort(body[0], name)
        finally:
            self.resolving.pop()
        self.sorts[ident] = color
        self.origin["sorts"].setdefault(color.name, (ident, decl.get("name")))
        return color

    def partition(self, decl: ET.Element, ident: str, name: str) -> ColorSet:
        """A partition of a finite sort into named elements: an enumeration of the
        elements, in their order (``ltp`` and ``gtp`` compare positions), and for
        ``partitionelementof`` the base values of each."""
        bases = [k for k in children(decl) if local(k.tag) != "partitionelement"]
        if len(bases) != 1:
            raise self.fail(decl, "a partition needs one sort to divide")
        base = self.sort(bases[0], "base")
        values = base.values()
        if values is None:
            raise self.fail(decl, "a partition of a sort without a finite set of values")
        elements: list[tuple[str, list[Node]]] = []
        seen: dict[Any, str] = {}
        for pe in children(decl, "partitionelement"):
            pid = pe.get("id") or ""
            if not pid:
                raise self.fail(pe, "a partition element has no id")
            label = pe.get("name") or ""
            member = _identifier(label if label.isidentifier() and label.isascii()
                                 and label not in self.taken else pid, self.taken)
            self.constants[pid] = member
            terms = [self.term(t) for t in children(pe)]
            for t in terms:
                value = t.value if isinstance(t, Const) else getattr(t, "id", None)
                if value not in values:
                    raise self.fail(pe, f"{t} is not a value of the partitioned sort")
                if value in seen:
                    raise self.fail(pe, f"{t} is in partition elements {seen[value]!r} and "
                                        f"{member!r}")
                seen[value] = member
            elements.append((member, terms))
        if not elements:
            raise self.fail(decl, "a partition without elements")
        missing = [v for v in values if v not in seen]
        if missing:
            raise self.fail(decl, f"value {missing[0]!r} is in no partition element")
        self.partitions[ident] = elements
        return EnumColors(_identifier(name, self.taken), tuple(m for m, _ in elements))

    def sort(self, elem: ET.Element, name: str) -> ColorSet:
        kind = local(elem.tag)
        label = _identifier(name, self.taken) if kind != "usersort" else name
        if kind in ("cyclicenumeration", "finiteenumeration"):
            members = []
            for c in children(elem, "feconstant"):
                ident = c.get("id") or ""
                if not ident:
                    raise self.fail(c, "a constant has no id")
                name = c.get("name") or ""
                self.constants[ident] = _identifier(
                    name if name.isidentifier() and name.isascii() and name not in self.taken
                    else ident,
                    self.taken)
                members.append(self.constants[ident])
                self.origin["members"].setdefault(label, {})[self.constants[ident]] = (
                    ident, c.get("name"))
            if not members:
                raise self.fail(elem, "an enumeration without constants")
            return EnumColors(label, tuple(members))
        if kind == "finiteintrange":
            try:
                low, high = int(elem.get("start", "")), int(elem.get("end", ""))
            except ValueError:
                raise self.fail(elem, "start and end must be whole numbers") from None
            if high < low or high - low >= _MAX_SORT:
                raise self.fail(elem, f"the range {low}..{high} is empty or has more than "
                                      f"{_MAX_SORT:,} values")
            return IntColors(label, low, high)
        if kind == "productsort":
            parts = tuple(self.sort(c, c.get("declaration") or "part") for c in children(elem))
            if not parts:
                raise self.fail(elem, "an empty product")
            size = 1
            for part in parts:
                size *= part.cardinality() or _MAX_SORT
            if size > _MAX_SORT:
                raise self.fail(elem, f"the product has {size:,} values, more than "
                                      f"{_MAX_SORT:,}")
            return ProductColors(label, parts)
        if kind == "dot":
            return UNIT
        if kind == "bool":
            return BOOL
        if kind == "usersort":
            return self.named_sort(elem.get("declaration") or "", elem)
        raise self.fail(elem, "this sort is not supported (petrikit reads enumerations, "
                              "finite integer ranges, bool, products and dot)")

    # ------------------------------------------------------------ terms

    def term(self, elem: ET.Element) -> Node:
        kind = local(elem.tag)
        build = _TERMS.get(kind)
        if build is None:
            raise self.fail(elem, "this term is not supported")
        return build(self, elem)

    def subterms(self, elem: ET.Element) -> list[Node]:
        out = []
        for sub in children(elem, "subterm"):
            inner = children(sub)
            if len(inner) != 1:
                raise self.fail(sub, "a subterm holds one term")
            out.append(self.term(inner[0]))
        return out

    def numberof(self, elem: ET.Element) -> Node:
        return self._copies(elem, "numberof needs a count and a term")

    def _copies(self, elem: ET.Element, needs: str) -> Node:
        """``n'x``: a count and what it counts (numberof, scalarproduct)."""
        parts = self.subterms(elem)
        if len(parts) != 2:
            raise self.fail(elem, needs)
        return Copies(parts[0], parts[1])

    def numberconstant(self, elem: ET.Element) -> Node:
        text = elem.get("value", "")
        if not text.isascii() or not text.isdigit() or len(text) > 18:
            raise self.fail(elem, f"value {text!r} is not a whole number petrikit reads")
        return Const(int(text))

    def variable(self, elem: ET.Element) -> Node:
        ref = elem.get("refvariable") or ""
        if ref not in self.variables:
            raise self.fail(elem, f"undeclared variable {ref!r}")
        return Name(self.variables[ref])

    def useroperator(self, elem: ET.Element) -> Node:
        ref = elem.get("declaration") or ""
        if ref not in self.constants:
            raise self.fail(elem, f"undeclared constant {ref!r}")
        return Name(self.constants[ref])       # an enumeration member, printed bare

    def all_(self, elem: ET.Element) -> Node:
        sorts = children(elem)
        if len(sorts) != 1:
            raise self.fail(elem, "all needs a sort")
        color = self.sort(sorts[0], "all")
        size = color.cardinality()
        if size is None or size > _MAX_MEMBERS:
            raise self.fail(elem, f"all of {color.describe()}: more than {_MAX_MEMBERS:,} "
                                  "values to list")
        values = color.values()
        assert values is not None
        return MSum(tuple(Copies(Const(1), self.literal(v)) for v in values))

    def literal(self, value: Any) -> Node:
        """A value as a term: enumeration members by name, tuples item by item."""
        if isinstance(value, tuple):
            return TupleExpr(tuple(self.literal(v) for v in value))
        if isinstance(value, str):
            return Name(value)
        return Const(value)

    def add(self, elem: ET.Element) -> Node:
        parts = self.subterms(elem)
        if not parts:
            raise self.fail(elem, "add of nothing")
        return parts[0] if len(parts) == 1 else MSum(tuple(parts))

    def tuple_(self, elem: ET.Element) -> Node:
        parts = self.subterms(elem)
        spread = [_spread(p) for p in parts]
        if all(s is None for s in spread):
            return TupleExpr(tuple(parts))
        # components that are multisets (all, add, numberof): the tuple is the
        # multiset of every combination, counts multiplied
        choices = [s if s is not None else [(1, p)] for s, p in zip(spread, parts, strict=True)]
        combos = 1
        for c in choices:
            combos *= len(c)
        if combos > _MAX_MEMBERS:
            raise self.fail(elem, f"the tuple stands for {combos:,} combinations, more than "
                                  f"{_MAX_MEMBERS:,}")
        out = []
        for combo in itertools.product(*choices):
            count = 1
            for n, _ in combo:
                count *= n
            out.append(Copies(Const(count), TupleExpr(tuple(v for _, v in combo))))
        return out[0] if len(out) == 1 else MSum(tuple(out))

    def step(self, elem: ET.Element) -> Node:
        parts = self.subterms(elem)
        if len(parts) != 1:
            raise self.fail(elem, "takes one term")
        return Call("succ" if local(elem.tag) == "successor" else "pred", (parts[0],))

    def dotconstant(self, elem: ET.Element) -> Node:
        del elem
        return Const(())

    def finiteintrangeconstant(self, elem: ET.Element) -> Node:
        try:
            return Const(int(elem.get("value", "")))
        except ValueError:
            raise self.fail(elem, "the value is not a whole number") from None

    def booleanconstant(self, elem: ET.Element) -> Node:
        return Const(elem.get("value", "").strip().lower() == "true")

    def compare(self, elem: ET.Element) -> Node:
        parts = self.subterms(elem)
        if len(parts) != 2:
            raise self.fail(elem, "a comparison needs two terms")
        op = _COMPARE[local(elem.tag)]
        if op not in ("==", "!=") and any(self._enumerated(part) for part in parts):
            # enumerations are ordered as declared; petrikit's < on members compares
            # their names, ord() their positions
            return _by_position(op, parts[0], parts[1])
        return Compare(op, parts[0], parts[1])

    def scalarproduct(self, elem: ET.Element) -> Node:
        return self._copies(elem, "scalarproduct needs a count and a multiset")

    def subtract(self, elem: ET.Element) -> Node:
        parts = self.subterms(elem)
        if len(parts) < 2:
            raise self.fail(elem, "subtract needs two terms")
        out = parts[0]
        for part in parts[1:]:
            out = Call("diff", (out, part))
        return out

    def partitionelementof(self, elem: ET.Element) -> Node:
        ref = elem.get("refpartition") or ""
        if ref not in self.partitions:
            self.named_sort(ref, elem)
        if ref not in self.partitions:
            raise self.fail(elem, f"{ref!r} is not a partition")
        parts = self.subterms(elem)
        if len(parts) != 1:
            raise self.fail(elem, "takes one term")
        elements = self.partitions[ref]
        out: Node = Name(elements[-1][0])
        for member, values in reversed(elements[:-1]):
            test = _joined("or", [Compare("==", parts[0], v) for v in values])
            out = Cond(test, Name(member), out)
        return out

    def partition_order(self, elem: ET.Element) -> Node:
        parts = self.subterms(elem)
        if len(parts) != 2:
            raise self.fail(elem, "a comparison needs two terms")
        return _by_position("<" if local(elem.tag) == "ltp" else ">", parts[0], parts[1])

    def _enumerated(self, node: Node) -> bool:
        if isinstance(node, Name):
            return isinstance(self._sort_of(node.id), EnumColors) or \
                node.id in self.constants.values()
        return isinstance(node, Call) and node.function in ("succ", "pred")

    def logic(self, elem: ET.Element) -> Node:
        parts = self.subterms(elem)
        kind = local(elem.tag)
        if kind == "not":
            if len(parts) != 1:
                raise self.fail(elem, "not takes one term")
            return UnaryOp("not", parts[0])
        return _joined(kind, parts)

    def _sort_of(self, variable_name: str) -> ColorSet | None:
        for ident, name in self.variables.items():
            if name == variable_name:
                return self.variable_sorts[ident]
        return None

    # ------------------------------------------------------------ the net

    def read(self) -> Net:
        self.declarations()
        name = self._text(child(self.net_elem, "name")) or self.net_elem.get("id") or "net"
        b = NetBuilder(_identifier(name, set()))
        page = next((e for e in self.net_elem.iter() if local(e.tag) == "page"), None)
        self.origin["net"] = (self.net_elem.get("id"), self._text(child(self.net_elem, "name")),
                              None if page is None else page.get("id"))
        sorts = [*self.sorts.values(), *self.variable_sorts.values()]
        for cs in {id(c): c for c in sorts}.values():
            if cs is not UNIT and cs is not BOOL:
                try:
                    b.colorset(cs.name, cs)
                except NetStructureError as err:
                    raise InterchangeError(f"{self.source}: {err}") from None
        places: dict[str, ColorSet] = {}
        for elem in self.net_elem.iter():
            if local(elem.tag) == "place":
                self.place(b, elem, places)
        guards: dict[str, Node | None] = {}
        for elem in self.net_elem.iter():
            if local(elem.tag) == "transition":
                ident = elem.get("id") or ""
                if not ident:
                    raise self.fail(elem, "a transition has no id")
                if ident in guards or ident in places:
                    raise self.fail(elem, f"id {ident!r} is used twice")
                condition = _structure(child(elem, "condition"))
                guards[ident] = self.term(condition) if condition is not None else None
                self.origin["nodes"][ident] = self._text(child(elem, "name"))
                self.origin["labels"][ident] = self._text(child(elem, "condition"))
        weights, found = self.arcs(places, set(guards))
        free = self.free_variables(guards, found)
        try:
            for ident, guard in guards.items():
                b.transition(ident, guard=guard, chooses=free.get(ident))
            for (src, dst), w in weights.items():
                b.arc(src, dst, weight=w)
            for (src, dst), terms in found.items():
                b.arc(src, dst, inscription=terms[0] if len(terms) == 1 else MSum(tuple(terms)))
            return b.build().with_origin(self.origin)
        except (NetStructureError, ExpressionError) as err:
            raise InterchangeError(f"{self.source}: {err}") from None

    def free_variables(self, guards: dict[str, Node | None],
                       found: dict[tuple[str, str], list[Node]]) -> dict[str, dict[str, str]]:
        """Per transition, the variables that its guard or output arcs use and no input
        arc binds, with their sorts' color sets: in a symmetric net such a variable
        ranges over its whole sort."""
        names = set(self.variables.values())
        sort_of = {self.variables[i]: self.variable_sorts[i] for i in self.variables}
        bound: dict[str, set[str]] = {t: set() for t in guards}
        used: dict[str, set[str]] = {t: set() for t in guards}
        for t, g in guards.items():
            if g is not None:
                used[t] |= g.free_names() & names
        for (src, dst), terms in found.items():
            incoming = dst in guards
            t = dst if incoming else src
            for term in terms:
                (bound if incoming else used)[t] |= term.free_names() & names
        out: dict[str, dict[str, str]] = {}
        for t in guards:
            free = sorted(used[t] - bound[t])
            if free:
                out[t] = {v: sort_of[v].name for v in free}
        return out

    @staticmethod
    def _text(elem: ET.Element | None) -> str | None:
        if elem is None:
            return None
        text = child(elem, "text")
        return (text.text or "").strip() if text is not None else None

    def place(self, b: NetBuilder, elem: ET.Element, places: dict[str, ColorSet]) -> None:
        ident = elem.get("id") or ""
        if not ident:
            raise self.fail(elem, "a place has no id")
        sort_elem = _structure(child(elem, "type"))
        color = self.sort(sort_elem, ident) if sort_elem is not None else UNIT
        places[ident] = color
        self.origin["nodes"][ident] = self._text(child(elem, "name"))
        self.origin["labels"][ident] = (self._text(child(elem, "type")),
                                        self._text(child(elem, "hlinitialMarking")))
        initial = _structure(child(elem, "hlinitialMarking"))
        tokens: Any = None
        if initial is not None:
            value = self.constant_value(initial)
            if color is UNIT:
                tokens = value.size if isinstance(value, Multiset) else 1
            else:
                tokens = value.as_dict() if isinstance(value, Multiset) else [value]
                self.entries += len(tokens)
                if self.entries > MAX_MARKED_COLORS:
                    raise self.fail(initial, f"the initial marking gives more than "
                                             f"{MAX_MARKED_COLORS:,} (place, color) pairs; "
                                             "petrikit does not read nets this large")
        try:
            b.place(ident, color=color if color is not UNIT else "unit", tokens=tokens)
        except NetStructureError as err:
            raise InterchangeError(f"{self.source}: {err}") from None

    def constant_value(self, elem: ET.Element) -> Any:
        node = self.term(elem)
        # the same marking on many places is computed once; keyed by its repr, since
        # Const(False) == Const(0) (False == 0 in Python) but the markings differ
        key = repr(node)
        if key in self.computed:
            return self.computed[key]
        constants = expression_constants({}, self.sorts.values())
        try:
            value = compile_expression(node, constants)({})
            self.computed[key] = value
            return value
        except ExpressionError as err:
            raise self.fail(elem, f"cannot compute the marking: {err}") from None

    def arcs(self, places: dict[str, ColorSet], transitions: set[str]
             ) -> tuple[dict[tuple[str, str], int], dict[tuple[str, str], list[Node]]]:
        """The arcs: weights of those to plain places, terms of those to colored ones."""
        found: dict[tuple[str, str], list[Node]] = {}
        weights: dict[tuple[str, str], int] = {}
        for elem in self.net_elem.iter():
            if local(elem.tag) != "arc":
                continue
            src, dst = elem.get("source") or "", elem.get("target") or ""
            if (src in places) == (dst in places) or not ({src, dst} & transitions):
                raise self.fail(elem, f"arc {elem.get('id')!r} must join a place and a "
                                      "transition")
            place = src if src in places else dst
            key = (src, dst)
            self.origin["arcs"].setdefault(key, []).append(
                (elem.get("id"), self._text(child(elem, "name")),
                 self._text(child(elem, "hlinscription"))))
            term_elem = _structure(child(elem, "hlinscription"))
            if places[place] is UNIT:
                weights[key] = weights.get(key, 0) + (
                    self.dot_weight(term_elem) if term_elem is not None else 1)
            else:
                if term_elem is None:
                    raise self.fail(elem, f"arc {elem.get('id')!r} to a colored place has no "
                                          "inscription")
                found.setdefault(key, []).append(self.term(term_elem))
        return weights, found

    def dot_weight(self, elem: ET.Element) -> int:
        value = self.constant_value(elem)
        if isinstance(value, Multiset):
            return value.size
        return 1


_TERMS: dict[str, Callable[[_Reader, ET.Element], Node]] = {
    "numberof": _Reader.numberof, "numberconstant": _Reader.numberconstant,
    "variable": _Reader.variable, "useroperator": _Reader.useroperator,
    "all": _Reader.all_, "add": _Reader.add, "tuple": _Reader.tuple_,
    "successor": _Reader.step, "predecessor": _Reader.step,
    "dotconstant": _Reader.dotconstant, "finiteintrangeconstant": _Reader.finiteintrangeconstant,
    "booleanconstant": _Reader.booleanconstant,
    "equality": _Reader.compare, "inequality": _Reader.compare,
    "lessthan": _Reader.compare, "lessthanorequal": _Reader.compare,
    "greaterthan": _Reader.compare, "greaterthanorequal": _Reader.compare,
    "and": _Reader.logic, "or": _Reader.logic, "not": _Reader.logic,
    "subtract": _Reader.subtract, "scalarproduct": _Reader.scalarproduct,
    "partitionelementof": _Reader.partitionelementof,
    "ltp": _Reader.partition_order, "gtp": _Reader.partition_order,
}

_COMPARE = {"equality": "==", "inequality": "!=", "lessthan": "<", "lessthanorequal": "<=",
            "greaterthan": ">", "greaterthanorequal": ">="}


def _joined(kind: str, parts: list[Node]) -> Node:
    """``and`` / ``or`` of the parts, left to right (of none: true / false)."""
    if not parts:
        return Const(kind == "and")
    out = parts[0]
    for p in parts[1:]:
        out = BinOp(kind, out, p)
    return out


def _by_position(op: str, left: Node, right: Node) -> Node:
    """``left op right`` on enumeration members by their declared positions."""
    return Compare(op, Call("ord", (left,)), Call("ord", (right,)))


def _spread(node: Node) -> list[tuple[int, Node]] | None:
    """A multiset term as (count, value term) pairs, or None for a single value.  A
    term this cannot spread (a count that is not a number, a difference) is a single
    value as far as this goes; the net's own checks then judge it."""
    if isinstance(node, Copies):
        inner = _spread(node.value) or [(1, node.value)]
        if not isinstance(node.count, Const) or not isinstance(node.count.value, int):
            return None
        return [(node.count.value * n, v) for n, v in inner]
    if isinstance(node, MSum):
        out: list[tuple[int, Node]] = []
        for item in node.terms:
            out.extend(_spread(item) or [(1, item)])
        return out
    return None


def from_symmetric(net_elem: ET.Element, source: str,
                   positions: dict[int, tuple[int, int]] | None = None) -> Net:
    """The petrikit colored net of a symmetric net's ``<net>`` element; ``positions``
    (element id to line and column, from the parser) puts them in error messages."""
    return _Reader(net_elem, source, positions).read()
