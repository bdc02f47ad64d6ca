"""Net -> canonical DSL text.  ``parse_net(print_net(net)) == net`` for every net.

The canonical form lists the net name, parameters, color sets, places and
transitions in definition order, one declaration per line, with loops
expanded (a net does not remember how it was written).
"""

from __future__ import annotations

import re
from typing import Any

from petrikit.core.petri.colors import (
    BoolColors,
    ColorSet,
    EnumColors,
    IntColors,
    Multiset,
    ProductColors,
    RealColors,
    StringColors,
)
from petrikit.core.petri.expr import Const, Copies, MSum, Name, Node, TupleExpr, format_value
from petrikit.core.petri.net import Arc, Net, Place, Transition
from petrikit.errors import DSLError

__all__ = ["RESERVED", "format_name", "print_net"]

RESERVED = frozenset({
    "net", "param", "colorset", "place", "transition", "for", "in", "when", "after", "on",
    "priority", "with", "enum", "if", "then", "else", "and", "or", "not", "true", "false",
    "query", "unless", "choose",
})
_IDENT = re.compile(r"[A-Za-z_][A-Za-z_0-9]*\Z")
_INDEXED = re.compile(r"([A-Za-z_][A-Za-z_0-9]*)\[(-?\d+(?:, -?\d+)*)\]\Z")


def _ident(name: str) -> bool:
    return bool(_IDENT.match(name)) and name not in RESERVED


def format_name(name: str) -> str:
    """A place, transition or net name as DSL text: bare, indexed, or quoted."""
    if _ident(name):
        return name
    m = _INDEXED.match(name)
    if m and _ident(m.group(1)):
        return name
    return format_value(name)


def _value_node(value: Any, color: ColorSet) -> Node:
    if isinstance(color, EnumColors) and isinstance(value, str) and _ident(value):
        return Name(value)
    if isinstance(color, ProductColors) and isinstance(value, tuple):
        return TupleExpr(tuple(_value_node(v, c)
                               for v, c in zip(value, color.components, strict=True)))
    return Const(value)


def _tokens(ms: Multiset, color: ColorSet) -> str:
    terms: list[Node] = []
    for value, n in ms.items():
        node = _value_node(value, color)
        terms.append(node if n == 1 else Copies(Const(n), node))
    return str(terms[0] if len(terms) == 1 else MSum(tuple(terms)))


def _color_decl(cs: ColorSet) -> str:
    if isinstance(cs, EnumColors):
        bad = [m for m in cs.members if not _ident(m)]
        if bad:
            raise DSLError(f"enum member {bad[0]!r} of {cs.name!r} is not a DSL name")
        return f"enum {{ {', '.join(cs.members)} }}"
    if isinstance(cs, IntColors | RealColors):
        base = "int" if isinstance(cs, IntColors) else "real"
        if cs.low is None and cs.high is None:
            return base
        low = "" if cs.low is None else format_value(cs.low)
        high = "" if cs.high is None else format_value(cs.high)
        return f"{base} {low}..{high}".rstrip()
    if isinstance(cs, BoolColors):
        return "bool"
    if isinstance(cs, StringColors):
        return "string"
    if isinstance(cs, ProductColors):
        return " * ".join(c.name for c in cs.components)
    raise DSLError(f"color set {cs.describe()} cannot be written in the DSL")


def _annotations(items: tuple[tuple[str, Any], ...]) -> str:
    if not items:
        return ""
    parts = []
    for key, value in items:
        if not _ident(key):
            raise DSLError(f"annotation key {key!r} is not a DSL name")
        if value is None:
            raise DSLError(f"annotation {key!r} is None, which the DSL cannot write")
        parts.append(f"{key} = {format_value(value)}")
    return " with " + ", ".join(parts)


def _place(p: Place) -> str:
    line = f"place {format_name(p.name)}"
    if not p.color.is_unit:
        line += f" : {p.color.name}"
        if isinstance(p.initial, Multiset) and p.initial:
            line += f" = {_tokens(p.initial, p.color)}"
    elif p.initial:
        line += f" = {p.initial}"
    return line + _annotations(p.annotations)


def _arc(a: Arc) -> str:
    text = format_name(a.place)
    if a.weight != 1:
        text = f"{a.weight} {text}"
    if a.inscription is not None:
        text += f"({a.inscription})"
    return text


def _transition(t: Transition, arcs: list[Arc]) -> str:
    line = f"transition {format_name(t.name)}"
    for var, colorset in t.chooses:
        line += f" choose {var} in {colorset}"
    if t.guard is not None:
        line += f" when {t.guard}"
    if t.trigger.kind == "after":
        line += f" after {t.trigger.delay}"
    elif t.trigger.kind == "on":
        line += f" on {t.trigger.event}"
        if t.trigger.fields:
            line += f"({', '.join(t.trigger.fields)})"
    if t.priority:
        line += f" priority {t.priority}"
    inhibitors = " + ".join(_arc(a) for a in arcs if a.kind == "inhibitor")
    if inhibitors:
        line += f" unless {inhibitors}"
    inputs = " + ".join(_arc(a) for a in arcs if a.kind == "input")
    outputs = " + ".join(_arc(a) for a in arcs if a.kind == "output")
    line += f" : {inputs} -> {outputs}".rstrip() if inputs else f" : -> {outputs}".rstrip()
    return line + _annotations(t.annotations)


def print_net(net: Net) -> str:
    """The canonical DSL text of ``net`` (ends with a newline).

    >>> from petrikit import NetBuilder
    >>> b = NetBuilder("tiny", params={"N": 2})
    >>> b.place("p", tokens=2); b.place("q"); b.transition("t", after="N")
    >>> b.arc("p", "t", weight=2); b.arc("t", "q")
    >>> print(print_net(b.build()), end="")
    net tiny
    <BLANKLINE>
    param N = 2
    <BLANKLINE>
    place p = 2
    place q
    <BLANKLINE>
    transition t after N : 2 p -> q
    """
    out = [f"net {format_name(net.name)}"]
    if net.params:
        out.append("")
        out.extend(f"param {k} = {format_value(v)}" for k, v in net.params.items())
    if net.colorsets:
        out.append("")
        out.extend(f"colorset {k} = {_color_decl(v)}" for k, v in net.colorsets.items())
    if net.places:
        out.append("")
        out.extend(_place(p) for p in net.places)
    if net.transitions:
        out.append("")
        by_transition: dict[str, list[Arc]] = {t.name: [] for t in net.transitions}
        for a in net.arcs:
            by_transition[a.transition].append(a)
        out.extend(_transition(t, by_transition[t.name]) for t in net.transitions)
    if net.queries:
        out.append("")
        out.extend(f"query {name} = {format_value(text)}" for name, text in net.queries)
    return "\n".join(out) + "\n"
