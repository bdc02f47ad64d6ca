"""Parse tree -> DSL AST.  Every statement and arc keeps its source position.

Expression subtrees become the core's expression AST
(:mod:`petrikit.core.petri.expr`), so the DSL and the engine share one
language.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from lark import Token, Tree, v_args
from lark.tree import Meta

from petrikit.core.petri.expr import Node, _ToAST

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
    "Statement",
    "ToDSL",
    "TransitionDecl",
]


@dataclass(frozen=True, slots=True)
class Pos:
    """1-based line and column of a construct in its source."""

    line: int = 0
    column: int = 0

    @classmethod
    def of(cls, meta: Meta) -> Pos:
        if getattr(meta, "empty", True):
            return cls()
        return cls(meta.line, meta.column)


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
    kind: str          # guard | delay | event | priority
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


Statement = NetDecl | ParamDecl | ColorsetDecl | PlaceDecl | TransitionDecl | ForBlock


def _s(tok: Token | None) -> str:
    return str(tok)


@v_args(inline=True)
class ToDSL(_ToAST):
    """Extends the expression transformer with the DSL's statements."""

    @v_args(meta=True)
    def start(self, meta: Meta, children: list[Any]) -> tuple[Statement, ...]:
        return tuple(c for c in children if c is not None)

    @v_args(meta=True)
    def empty(self, meta: Meta, children: list[Any]) -> None:
        return None

    @v_args(meta=True)
    def net_decl(self, meta: Meta, children: list[Any]) -> NetDecl:
        return NetDecl(children[0], Pos.of(meta))

    @v_args(meta=True)
    def param_decl(self, meta: Meta, children: list[Any]) -> ParamDecl:
        return ParamDecl(_s(children[0]), children[1], Pos.of(meta))

    @v_args(meta=True)
    def colorset_decl(self, meta: Meta, children: list[Any]) -> ColorsetDecl:
        kind, data = children[1]
        return ColorsetDecl(_s(children[0]), kind, data, Pos.of(meta))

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

    @v_args(meta=True)
    def place_decl(self, meta: Meta, children: list[Any]) -> PlaceDecl:
        name, color, initial, annotations = children
        return PlaceDecl(name, None if color is None else _s(color), initial,
                         annotations or (), Pos.of(meta))

    @v_args(meta=True)
    def transition_decl(self, meta: Meta, children: list[Any]) -> TransitionDecl:
        name, *rest = children
        annotations = rest.pop()
        outputs = rest.pop()
        inputs = rest.pop()
        return TransitionDecl(name, tuple(rest), inputs or (), outputs or (), annotations or (),
                              Pos.of(meta))

    @v_args(meta=True)
    def guard(self, meta: Meta, children: list[Any]) -> Clause:
        return Clause("guard", children[0], Pos.of(meta))

    @v_args(meta=True)
    def delay(self, meta: Meta, children: list[Any]) -> Clause:
        return Clause("delay", children[0], Pos.of(meta))

    @v_args(meta=True)
    def priority(self, meta: Meta, children: list[Any]) -> Clause:
        return Clause("priority", children[0], Pos.of(meta))

    @v_args(meta=True)
    def event(self, meta: Meta, children: list[Any]) -> Clause:
        name, fields = children
        return Clause("event", (_s(name), fields or ()), Pos.of(meta))

    def event_fields(self, *names: Token | None) -> tuple[str, ...]:
        return tuple(_s(n) for n in names if n is not None)

    def arcs(self, *arcs: ArcSpec | Token) -> tuple[ArcSpec, ...]:
        return tuple(a for a in arcs if isinstance(a, ArcSpec))

    @v_args(meta=True)
    def arc(self, meta: Meta, children: list[Any]) -> ArcSpec:
        weight, place, inscription = children
        return ArcSpec(weight, place, inscription, Pos.of(meta))

    def weight_number(self, tok: Token) -> Node:
        return self.number(tok)

    def weight_name(self, tok: Token) -> Node:
        return self.name(tok)

    def weight_expr(self, value: Node) -> Node:
        return value

    def inscription(self, value: Node) -> Node:
        return value

    @v_args(meta=True)
    def plain_name(self, meta: Meta, children: list[Any]) -> NameRef:
        base, index = children
        return NameRef(_s(base), index or (), False, Pos.of(meta))

    @v_args(meta=True)
    def quoted_name(self, meta: Meta, children: list[Any]) -> NameRef:
        text = self.string(children[0])
        return NameRef(text.value, (), True, Pos.of(meta))  # type: ignore[attr-defined]

    def index(self, *values: Node) -> tuple[Node, ...]:
        return values

    @v_args(meta=True)
    def annotations(self, meta: Meta, children: list[Any]) -> tuple[Annotation, ...]:
        return tuple(children)

    @v_args(meta=True)
    def annotation(self, meta: Meta, children: list[Any]) -> Annotation:
        return Annotation(_s(children[0]), children[1], Pos.of(meta))

    @v_args(meta=True)
    def for_block(self, meta: Meta, children: list[Any]) -> ForBlock:
        var, low, high, *body = children
        return ForBlock(_s(var), low, high, tuple(b for b in body if b is not None), Pos.of(meta))


def is_tree(value: Any) -> bool:
    return isinstance(value, Tree)
