"""Parse tree -> DSL AST.  Every statement and arc keeps its source position.

Expression subtrees become the core's expression AST
(:mod:`petrikit.core.petri.expr`), so the DSL and the engine share one
language.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from lark import Token, v_args

from petrikit.core.petri.expr import Const, ExpressionTransformer, Node

__all__ = [
    "Annotation",
    "ArcSpec",
    "ColorsetDecl",
    "ForBlock",
    "NameRef",
    "NetDecl",
    "ParamDecl",
    "PlaceDecl",
    "Pos",
    "QueryDecl",
    "Statement",
    "ToDSL",
    "TransitionDecl",
]


@dataclass(frozen=True, slots=True)
class Pos:
    """1-based line and column of a construct in its source."""

    line: int = 0
    column: int = 0



@dataclass(frozen=True, slots=True)
class NameRef:
    """``fork[i + 1]`` (``base`` with index expressions) or a quoted ``"any name"``."""

    base: str
    indices: tuple[Node, ...] = ()
    quoted: bool = False
    pos: Pos = field(default=Pos(), compare=False)


@dataclass(frozen=True, slots=True)
class Annotation:
    key: str
    value: Node
    pos: Pos = field(default=Pos(), compare=False)


@dataclass(frozen=True, slots=True)
class NetDecl:
    name: NameRef
    pos: Pos = field(default=Pos(), compare=False)


@dataclass(frozen=True, slots=True)
class QueryDecl:
    name: str
    text: str
    pos: Pos = field(default=Pos(), compare=False)


@dataclass(frozen=True, slots=True)
class ParamDecl:
    name: str
    value: Node
    pos: Pos = field(default=Pos(), compare=False)


@dataclass(frozen=True, slots=True)
class ColorsetDecl:
    """``kind`` is ``enum`` (data: members), ``named`` (data: base), ``ranged``
    (data: base, low, high) or ``product`` (data: component names)."""

    name: str
    kind: str
    data: tuple[Any, ...]
    pos: Pos = field(default=Pos(), compare=False)


@dataclass(frozen=True, slots=True)
class PlaceDecl:
    name: NameRef
    color: str | None
    initial: Node | None
    annotations: tuple[Annotation, ...]
    pos: Pos = field(default=Pos(), compare=False)


@dataclass(frozen=True, slots=True)
class ArcSpec:
    weight: Node | None
    place: NameRef
    inscription: Node | None
    pos: Pos = field(default=Pos(), compare=False)


@dataclass(frozen=True, slots=True)
class Clause:
    kind: str          # guard | delay | event | priority | inhibit | choose
    value: Any
    pos: Pos = field(default=Pos(), compare=False)


@dataclass(frozen=True, slots=True)
class TransitionDecl:
    name: NameRef
    clauses: tuple[Clause, ...]
    inputs: tuple[ArcSpec, ...]
    outputs: tuple[ArcSpec, ...]
    annotations: tuple[Annotation, ...]
    pos: Pos = field(default=Pos(), compare=False)


@dataclass(frozen=True, slots=True)
class ForBlock:
    var: str
    low: Node
    high: Node
    body: tuple[Statement, ...]
    pos: Pos = field(default=Pos(), compare=False)


Statement = (NetDecl | ParamDecl | ColorsetDecl | PlaceDecl | TransitionDecl | ForBlock
             | QueryDecl)


def _s(tok: Token | None) -> str:
    return str(tok)


@v_args(inline=True)
class ToDSL(ExpressionTransformer):
    """Extends the expression transformer with the DSL's statements.

    It runs inside the LALR parser (``Lark(transformer=...)``), so no parse
    tree is built; positions come from the keyword and name tokens.
    """

    def start(self, *children: Any) -> tuple[Statement, ...]:
        return tuple(c for c in children if c is not None)

    def empty(self) -> None:
        return None

    def net_decl(self, kw: Token, name: NameRef) -> NetDecl:
        return NetDecl(name, _pos(kw))

    def query_decl(self, kw: Token, name: Token, text: Token) -> QueryDecl:
        value = self.string(text)
        assert isinstance(value, Const)
        return QueryDecl(_s(name), value.value, _pos(kw))

    def param_decl(self, kw: Token, name: Token, value: Node) -> ParamDecl:
        return ParamDecl(_s(name), value, _pos(kw))

    def colorset_decl(self, kw: Token, name: Token,
                      kind_data: tuple[str, tuple[Any, ...]]) -> ColorsetDecl:
        kind, data = kind_data
        return ColorsetDecl(_s(name), kind, data, _pos(kw))

    def enum_type(self, *members: Token | None) -> tuple[str, tuple[Any, ...]]:
        return "enum", tuple(_s(m) for m in members if m is not None)

    def named_type(self, base: Token) -> tuple[str, tuple[Any, ...]]:
        return "named", (_s(base),)

    def ranged_type(self, base: Token, low: Node | None,
                    high: Node | None) -> tuple[str, tuple[Any, ...]]:
        return "ranged", (_s(base), low, high)

    def product_type(self, *parts: Token) -> tuple[str, tuple[Any, ...]]:
        return "product", tuple(_s(p) for p in parts if p.type == "NAME")

    def bound(self, value: Node) -> Node:
        return value

    def place_decl(self, kw: Token, name: NameRef, color: Token | None, initial: Node | None,
                   annotations: tuple[Annotation, ...] | None) -> PlaceDecl:
        return PlaceDecl(name, None if color is None else _s(color), initial,
                         annotations or (), _pos(kw))

    def transition_decl(self, kw: Token, name: NameRef, *rest: Any) -> TransitionDecl:
        *clauses, inputs, outputs, annotations = rest
        return TransitionDecl(name, tuple(clauses), inputs or (), outputs or (),
                              annotations or (), _pos(kw))

    def guard(self, kw: Token, value: Node) -> Clause:
        return Clause("guard", value, _pos(kw))

    def delay(self, kw: Token, value: Node) -> Clause:
        return Clause("delay", value, _pos(kw))

    def priority(self, kw: Token, value: Node) -> Clause:
        return Clause("priority", value, _pos(kw))

    def inhibit(self, kw: Token, arcs: tuple[ArcSpec, ...]) -> Clause:
        return Clause("inhibit", arcs, _pos(kw))

    def choose(self, kw: Token, var: Token, colorset: Token) -> Clause:
        return Clause("choose", (_s(var), _s(colorset)), _pos(kw))

    def event(self, kw: Token, name: Token, fields: tuple[str, ...] | None) -> Clause:
        return Clause("event", (_s(name), fields or ()), _pos(kw))

    def event_fields(self, *names: Token | None) -> tuple[str, ...]:
        return tuple(_s(n) for n in names if n is not None)

    def arcs(self, *arcs: ArcSpec | Token) -> tuple[ArcSpec, ...]:
        return tuple(a for a in arcs if isinstance(a, ArcSpec))

    def arc(self, weight: tuple[Node, Pos | None] | None, place: NameRef,
            inscription: Node | None) -> ArcSpec:
        if weight is None:
            return ArcSpec(None, place, inscription, place.pos)
        node, pos = weight
        return ArcSpec(node, place, inscription, pos or place.pos)

    def weight_number(self, tok: Token) -> tuple[Node, Pos | None]:
        return self.number(tok), _pos(tok)

    def weight_name(self, tok: Token) -> tuple[Node, Pos | None]:
        return self.name(tok), _pos(tok)

    def weight_expr(self, value: Node) -> tuple[Node, Pos | None]:
        return value, None

    def inscription(self, value: Node) -> Node:
        return value

    def plain_name(self, base: Token, index: tuple[Node, ...] | None) -> NameRef:
        return NameRef(_s(base), index or (), False, _pos(base))

    def quoted_name(self, tok: Token) -> NameRef:
        text = self.string(tok)
        assert isinstance(text, Const)
        return NameRef(text.value, (), True, _pos(tok))

    def index(self, *values: Node) -> tuple[Node, ...]:
        return values

    def annotations(self, *items: Annotation) -> tuple[Annotation, ...]:
        return items

    def annotation(self, key: Token, value: Node) -> Annotation:
        return Annotation(_s(key), value, _pos(key))

    def for_block(self, kw: Token, var: Token, low: Node, high: Node, *body: Any) -> ForBlock:
        return ForBlock(_s(var), low, high, tuple(b for b in body if b is not None), _pos(kw))


def _pos(tok: Token) -> Pos:
    return Pos(tok.line or 0, tok.column or 0)

