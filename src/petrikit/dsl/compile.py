"""DSL AST -> core :class:`~petrikit.core.petri.net.Net`, with positioned checks.

Parameters are net constants (kept by name in inscriptions, guards and
delays); ``for`` variables are substituted by their values.  Places are added
in the order their declarations appear (loops expanded), then transitions in
theirs, so a transition may name a place declared further down.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

from petrikit.core.petri.colors import (
    BOOL,
    INT,
    REAL,
    STRING,
    UNIT,
    BoolColors,
    ColorSet,
    EnumColors,
    IntColors,
    Multiset,
    ProductColors,
    RealColors,
    StringColors,
    UnitColors,
)
from petrikit.core.petri.expr import (
    Const,
    Node,
    compile_expression,
    format_value,
    format_value_safe,
    substitute,
)
from petrikit.core.petri.net import Net, NetBuilder
from petrikit.dsl.transformer import (
    ArcSpec,
    ColorsetDecl,
    ForBlock,
    NameRef,
    NetDecl,
    ParamDecl,
    PlaceDecl,
    Pos,
    QueryDecl,
    Statement,
    TransitionDecl,
)
from petrikit.errors import DSLError, ExpressionError, NetStructureError, PetriError

__all__ = ["MAX_INSTANCES", "compile_net"]

MAX_INSTANCES = 1_000_000
_BASES: dict[str, ColorSet] = {"unit": UNIT, "bool": BOOL, "int": INT, "real": REAL,
                               "string": STRING}


def index_name(base: str, values: tuple[Any, ...]) -> str:
    """The instantiated name of ``base[v1, v2]``, e.g. ``fork[3]``."""
    if not values:
        return base
    return f"{base}[{', '.join(format_value(v) for v in values)}]"


class _Compiler:
    def __init__(self, statements: tuple[Statement, ...], *, name: str,
                 defines: Mapping[str, Any], source: str, filename: str | None) -> None:
        self.statements = statements
        self.default_name = name
        self.defines = dict(defines)
        self.source = source
        self.filename = filename
        self.params: dict[str, Any] = {}
        self.constants: dict[str, Any] = {}
        self.builder: NetBuilder | None = None
        self.where: dict[str, Pos] = {}

    def error(self, message: str, pos: Pos) -> DSLError:
        return DSLError(message, filename=self.filename, line=pos.line, column=pos.column,
                        source=self.source)

    # ---------------------------------------------------------- constants

    def constant(self, node: Node, pos: Pos, what: str, loop: Mapping[str, Any]) -> Any:
        if isinstance(node, Const):  # the common case, and cheap
            return node.value
        env = {**self.constants, **loop}
        missing = sorted(node.free_names() - env.keys())
        if missing:
            raise self.error(f"{what}: {', '.join(repr(m) for m in missing)} is not a "
                             "parameter, loop variable or enum member", pos)
        try:
            return compile_expression(node, env)({})
        except ExpressionError as err:
            raise self.error(f"{what}: {err}", pos) from None

    def whole(self, node: Node, pos: Pos, what: str, loop: Mapping[str, Any]) -> int:
        value = self.constant(node, pos, what, loop)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(f"{what} must be a whole number, got {format_value_safe(value)}", pos)
        return value

    # ---------------------------------------------------------- passes

    def compile(self) -> Net:
        top = [s for s in self.statements if not isinstance(s, ForBlock)]
        names = [s for s in top if isinstance(s, NetDecl)]
        if len(names) > 1:
            raise self.error("the net is named twice", names[1].pos)
        net_name = self.resolve(names[0].name, {}) if names else self.default_name
        self.check_nesting(self.statements)
        self.declare_params([s for s in top if isinstance(s, ParamDecl)])
        self.count_instances(self.statements, {}, 0)
        try:
            self.builder = NetBuilder(net_name, params=self.params)
        except NetStructureError as err:
            raise self.error(str(err), names[0].pos if names else Pos()) from None
        for statement in top:
            if isinstance(statement, ColorsetDecl):
                self.colorset(statement)
        for decl, loop in self.walk(self.statements, {}):
            if isinstance(decl, PlaceDecl):
                self.place(decl, loop)
        for decl, loop in self.walk(self.statements, {}):
            if isinstance(decl, TransitionDecl):
                self.transition(decl, loop)
        for statement in top:
            if isinstance(statement, QueryDecl):
                try:
                    self.builder.query(statement.name, statement.text)
                except NetStructureError as err:
                    raise self.error(str(err), statement.pos) from None
        try:
            return self.builder.build()
        except NetStructureError as err:
            pos = self.where.get(err.element or "", Pos())
            raise self.error(str(err), pos) from None

    def check_nesting(self, statements: tuple[Statement, ...], depth: int = 0) -> None:
        for s in statements:
            if isinstance(s, ForBlock):
                self.check_nesting(s.body, depth + 1)
            elif depth and isinstance(s, ParamDecl | ColorsetDecl | NetDecl | QueryDecl):
                kind = {ParamDecl: "param", ColorsetDecl: "colorset", NetDecl: "net",
                        QueryDecl: "query"}[type(s)]
                raise self.error(f"'{kind}' belongs at the top of the file, not inside a for "
                                 "loop", s.pos)

    def declare_params(self, decls: list[ParamDecl]) -> None:
        declared = [d.name for d in decls]
        unknown = sorted(set(self.defines) - set(declared))
        if unknown:
            known = ", ".join(declared) or "none"
            raise DSLError(f"-D {unknown[0]}: the net has no parameter {unknown[0]!r} "
                           f"(parameters: {known})", filename=self.filename)
        for d in decls:
            if d.name in self.params:
                raise self.error(f"parameter {d.name!r} is declared twice", d.pos)
            value = self.defines[d.name] if d.name in self.defines else \
                self.constant(d.value, d.pos, f"parameter {d.name!r}", {})
            if not isinstance(value, bool | int | float | str):
                raise self.error(f"parameter {d.name!r} must be a number, bool or text, got "
                                 f"{value!r}", d.pos)
            self.params[d.name] = value
            self.constants[d.name] = value

    def count_instances(self, statements: tuple[Statement, ...], loop: dict[str, Any],
                        total: int) -> int:
        """Declarations the loops expand to, refused past MAX_INSTANCES before any is
        built: the limit is on the product of nested ranges, not on each range."""
        for s in statements:
            if isinstance(s, PlaceDecl | TransitionDecl):
                total += 1
            elif isinstance(s, ForBlock):
                low, high = self.bounds(s, loop)
                if not any(isinstance(b, ForBlock) for b in s.body):   # O(1) for the innermost
                    total += (high - low + 1) * len(s.body)
                else:
                    for value in range(low, high + 1):
                        total = self.count_instances(s.body, {**loop, s.var: value}, total)
                        if total > MAX_INSTANCES:
                            break
            if total > MAX_INSTANCES:
                if loop:        # inside a loop: let the outermost one be named
                    return total
                what = "the loops expand to" if any(isinstance(x, ForBlock)
                                                    for x in statements) else "the net has"
                raise self.error(f"{what} more than {MAX_INSTANCES:,} places and "
                                 "transitions (the most one net may have)", s.pos)
        return total

    def bounds(self, s: ForBlock, loop: dict[str, Any]) -> tuple[int, int]:
        if s.var in self.constants or s.var in loop:
            raise self.error(f"loop variable {s.var!r} hides a parameter, enum member or "
                             "outer loop variable of that name", s.pos)
        low = self.whole(s.low, s.pos, f"the start of the range of {s.var!r}", loop)
        high = self.whole(s.high, s.pos, f"the end of the range of {s.var!r}", loop)
        if high < low:
            raise self.error(f"the range {low}..{high} of loop variable {s.var!r} is "
                             "empty", s.pos)
        if high - low + 1 > MAX_INSTANCES:
            raise self.error(f"the range {low}..{high} of loop variable {s.var!r} has "
                             f"{high - low + 1:,} values; at most {MAX_INSTANCES:,} are "
                             "allowed", s.pos)
        return low, high

    def walk(self, statements: tuple[Statement, ...],
             loop: dict[str, Any]
             ) -> Iterator[tuple[PlaceDecl | TransitionDecl, dict[str, Any]]]:
        for s in statements:
            if isinstance(s, ForBlock):
                low, high = self.bounds(s, loop)
                for value in range(low, high + 1):
                    yield from self.walk(s.body, {**loop, s.var: value})
            elif isinstance(s, PlaceDecl | TransitionDecl):
                yield s, loop

    # ---------------------------------------------------------- declarations

    def resolve(self, ref: NameRef, loop: Mapping[str, Any]) -> str:
        if ref.quoted or not ref.indices:
            return ref.base
        values = tuple(self.constant(i, ref.pos, f"index of {ref.base!r}", loop)
                       for i in ref.indices)
        return index_name(ref.base, values)

    def colorset(self, decl: ColorsetDecl) -> None:
        assert self.builder is not None
        cs: ColorSet
        try:
            if decl.kind == "enum":
                cs = EnumColors(decl.name, decl.data)
                for m in decl.data:
                    if m in self.constants:
                        raise self.error(f"enum member {m!r} is already a parameter or a member "
                                         "of another color set", decl.pos)
                    self.constants[m] = m
            elif decl.kind == "product":
                cs = ProductColors(decl.name, tuple(self.color_ref(n, decl.pos)
                                                    for n in decl.data))
            elif decl.kind == "named":
                cs = self.alias(decl.name, self.color_ref(decl.data[0], decl.pos), decl.pos)
            else:
                base, low, high = decl.data
                lo = None if low is None else self.constant(low, decl.pos, "lower bound", {})
                hi = None if high is None else self.constant(high, decl.pos, "upper bound", {})
                if base == "int":
                    for b in (lo, hi):
                        if b is not None and (isinstance(b, bool) or not isinstance(b, int)):
                            raise self.error(f"bounds of an int color set are whole numbers, "
                                             f"got {format_value_safe(b)}", decl.pos)
                    cs = IntColors(decl.name, lo, hi)
                elif base == "real":
                    for b in (lo, hi):
                        if b is not None and (isinstance(b, bool)
                                              or not isinstance(b, int | float)):
                            raise self.error(f"bounds of a real color set are numbers, got "
                                             f"{format_value_safe(b)}", decl.pos)
                    cs = RealColors(decl.name, None if lo is None else float(lo),
                                    None if hi is None else float(hi))
                else:
                    raise self.error(f"only int and real color sets take a range, not {base!r}",
                                     decl.pos)
            self.builder.colorset(decl.name, cs)
        except (NetStructureError, PetriError) as err:
            if isinstance(err, DSLError):
                raise
            raise self.error(str(err), decl.pos) from None

    def color_ref(self, name: str, pos: Pos) -> ColorSet:
        assert self.builder is not None
        if name in _BASES:
            return _BASES[name]
        known = self.builder._colorsets
        if name in known:
            return known[name]
        raise self.error(f"unknown color set {name!r} (known: "
                         f"{', '.join([*_BASES, *known])})", pos)

    def alias(self, name: str, base: ColorSet, pos: Pos) -> ColorSet:
        if isinstance(base, UnitColors):
            raise self.error("a named color set cannot be unit (plain places need no color)", pos)
        if isinstance(base, BoolColors):
            return BoolColors(name)
        if isinstance(base, IntColors):
            return IntColors(name, base.low, base.high)
        if isinstance(base, RealColors):
            return RealColors(name, base.low, base.high)
        if isinstance(base, StringColors):
            return StringColors(name)
        if isinstance(base, EnumColors):
            return EnumColors(name, base.members)
        if isinstance(base, ProductColors):
            return ProductColors(name, base.components)
        raise self.error(f"cannot name color set {base.describe()}", pos)

    def place(self, decl: PlaceDecl, loop: Mapping[str, Any]) -> None:
        assert self.builder is not None
        name = self.resolve(decl.name, loop)
        color = decl.color or "unit"
        tokens: Any = None
        if decl.initial is not None:
            value = self.constant(decl.initial, decl.pos, f"initial marking of {name!r}", loop)
            if color == "unit":
                tokens = value
            elif isinstance(value, Multiset):
                tokens = value.as_dict() if value else ()
            else:
                tokens = [value]
        try:
            self.builder.place(name, color=color, tokens=tokens,
                               annotations=self.annotations(decl.annotations, loop))
        except NetStructureError as err:
            raise self.error(str(err), decl.pos) from None
        self.where[name] = decl.pos

    def annotations(self, items: tuple[Any, ...], loop: Mapping[str, Any]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for a in items:
            if a.key in out:
                raise self.error(f"annotation {a.key!r} is given twice", a.pos)
            out[a.key] = self.constant(a.value, a.pos, f"annotation {a.key!r}", loop)
        return out

    def transition(self, decl: TransitionDecl, loop: Mapping[str, Any]) -> None:
        assert self.builder is not None
        name = self.resolve(decl.name, loop)
        seen: dict[str, Pos] = {}
        options: dict[str, Any] = {}
        inhibitors: list[ArcSpec] = []
        chooses: dict[str, str] = {}
        for clause in decl.clauses:
            if clause.kind == "inhibit":          # several 'unless' clauses add up
                inhibitors.extend(clause.value)
                continue
            if clause.kind == "choose":           # one per chosen variable
                var, colorset = clause.value
                if var in chooses:
                    raise self.error(f"transition {name!r} chooses {var!r} twice", clause.pos)
                chooses[var] = colorset
                continue
            if clause.kind in seen:
                raise self.error(f"transition {name!r} has two '{_CLAUSE[clause.kind]}' clauses",
                                 clause.pos)
            seen[clause.kind] = clause.pos
            if clause.kind == "guard":
                options["guard"] = substitute(clause.value, loop)
            elif clause.kind == "delay":
                options["after"] = substitute(clause.value, loop)
            elif clause.kind == "priority":
                options["priority"] = self.whole(clause.value, clause.pos,
                                                 f"priority of {name!r}", loop)
            else:
                event, fields = clause.value
                options["on"] = event
                options["fields"] = fields
        if "after" in options and "on" in options:
            raise self.error(f"transition {name!r} has both 'after' and 'on': a transition has "
                             "one trigger", seen["event"])
        if chooses:
            options["chooses"] = chooses
        try:
            self.builder.transition(name, annotations=self.annotations(decl.annotations, loop),
                                    **options)
        except NetStructureError as err:
            raise self.error(str(err), decl.pos) from None
        self.where[name] = decl.pos
        for arc in decl.inputs:
            self.arc(arc, name, loop, incoming=True)
        for arc in decl.outputs:
            self.arc(arc, name, loop, incoming=False)
        for arc in inhibitors:
            self.arc(arc, name, loop, incoming=True, inhibitor=True)

    def arc(self, arc: ArcSpec, transition: str, loop: Mapping[str, Any], *,
            incoming: bool, inhibitor: bool = False) -> None:
        assert self.builder is not None
        place = self.resolve(arc.place, loop)
        if place not in self.builder._places:
            hint = " (it is a transition)" if place in self.builder._transitions else ""
            raise self.error(f"transition {transition!r}: place {place!r} is not declared{hint}",
                             arc.pos)
        weight = 1 if arc.weight is None else self.whole(
            arc.weight, arc.pos, f"weight of the arc between {place!r} and {transition!r}", loop)
        if weight < 1:
            raise self.error(f"transition {transition!r}: the weight of the arc with {place!r} "
                             f"must be >= 1, got {weight}", arc.pos)
        inscription = None if arc.inscription is None else substitute(arc.inscription, loop)
        try:
            if inhibitor:
                if inscription is not None:
                    raise self.error(f"transition {transition!r}: 'unless {place}' counts the "
                                     "tokens of every color; it takes no inscription", arc.pos)
                self.builder.inhibitor(place, transition, weight=weight)
            elif incoming:
                self.builder.arc(place, transition, weight=weight, inscription=inscription)
            else:
                self.builder.arc(transition, place, weight=weight, inscription=inscription)
        except NetStructureError as err:
            raise self.error(str(err), arc.pos) from None


_CLAUSE = {"guard": "when", "delay": "after", "event": "on", "priority": "priority",
           "inhibit": "unless"}


def compile_net(statements: tuple[Statement, ...], *, name: str = "net",
                defines: Mapping[str, Any] | None = None, source: str = "",
                filename: str | None = None) -> Net:
    """Instantiate a parsed DSL file; ``defines`` override parameter values."""
    return _Compiler(statements, name=name, defines=defines or {}, source=source,
                     filename=filename).compile()
