"""The safe expression language of arc inscriptions, guards and delays.

Text is parsed with lark (``expr.lark``, which the DSL grammar reuses) into a
small frozen AST, then compiled into Python closures.  Nothing ever reaches
``eval`` or ``exec``: the only operations an expression can perform are the
ones this module implements.

The language: numbers, ``"strings"``, ``true``/``false``, names (a variable, a
net parameter or an enum constant), ``+ - * / // %``, comparisons
``== != < <= > >=``, ``and or not``, ``if c then a else b``, tuples ``(a, b)``,
the functions ``min max abs round floor ceil``, ``succ pred ord`` on enumeration
members, and multiset terms for arcs: ``n'v`` is ``n`` copies of ``v``, ``a ++ b`` is
a multiset sum and ``diff(a, b)`` a difference.

Examples
--------
>>> e = parse_expression("if x == g then 2'r else 1'g")
>>> print(e)
if x == g then 2'r else 1'g
>>> sorted(e.free_names())
['g', 'r', 'x']
>>> f = compile_expression(e, constants={"g": "g", "r": "r"})
>>> f({"x": "g"})
Multiset({'r': 2})
>>> compile_expression(parse_expression("max(a, 2) * 1.5"))({"a": 4})
6.0
"""

from __future__ import annotations

import functools
import math
import operator
import pathlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import (
    LarkError,
    UnexpectedCharacters,
    UnexpectedEOF,
    UnexpectedInput,
    VisitError,
)

from petrikit.core.petri.colors import Multiset, sort_key
from petrikit.core.petri.lark_tables import cached_lalr
from petrikit.errors import EvaluationError, ExpressionError, ExpressionSyntaxError

__all__ = [
    "ENUM_ORDER",
    "FUNCTIONS",
    "BinOp",
    "Call",
    "Compare",
    "Cond",
    "Const",
    "Copies",
    "Evaluator",
    "ExpressionTransformer",
    "MSum",
    "Name",
    "Node",
    "TupleExpr",
    "UnaryOp",
    "compile_expression",
    "format_value",
    "parse_expression",
    "substitute",
]

Env = Mapping[str, Any]
Evaluator = Callable[[Env], Any]


# ---------------------------------------------------------------- the AST


class Node:
    """Base of the expression AST.  Nodes are frozen dataclasses."""

    def children(self) -> tuple[Node, ...]:
        return ()

    def walk(self) -> Iterator[Node]:
        yield self
        for child in self.children():
            yield from child.walk()

    def free_names(self) -> set[str]:
        """Every name the expression mentions (variables, parameters, constants)."""
        return {n.id for n in self.walk() if isinstance(n, Name)}

    def __str__(self) -> str:
        return _print(self, 0)


@dataclass(frozen=True, slots=True)
class Const(Node):
    value: Any


@dataclass(frozen=True, slots=True)
class Name(Node):
    id: str


@dataclass(frozen=True, slots=True)
class UnaryOp(Node):
    op: str  # "-" or "not"
    operand: Node

    def children(self) -> tuple[Node, ...]:
        return (self.operand,)


@dataclass(frozen=True, slots=True)
class BinOp(Node):
    op: str  # + - * / // % and or
    left: Node
    right: Node

    def children(self) -> tuple[Node, ...]:
        return (self.left, self.right)


@dataclass(frozen=True, slots=True)
class Compare(Node):
    op: str
    left: Node
    right: Node

    def children(self) -> tuple[Node, ...]:
        return (self.left, self.right)


@dataclass(frozen=True, slots=True)
class Cond(Node):
    test: Node
    then: Node
    orelse: Node

    def children(self) -> tuple[Node, ...]:
        return (self.test, self.then, self.orelse)


@dataclass(frozen=True, slots=True)
class Call(Node):
    function: str
    args: tuple[Node, ...]

    def children(self) -> tuple[Node, ...]:
        return self.args


@dataclass(frozen=True, slots=True)
class TupleExpr(Node):
    items: tuple[Node, ...]

    def children(self) -> tuple[Node, ...]:
        return self.items


@dataclass(frozen=True, slots=True)
class Copies(Node):
    """``count'value``: a multiset of ``count`` copies of ``value``."""

    count: Node
    value: Node

    def children(self) -> tuple[Node, ...]:
        return (self.count, self.value)


@dataclass(frozen=True, slots=True)
class MSum(Node):
    """``a ++ b ++ ...``: the multiset sum of its terms."""

    terms: tuple[Node, ...] = field(default=())

    def children(self) -> tuple[Node, ...]:
        return self.terms


# ---------------------------------------------------------------- printing

# Precedence levels, loosest first; printing adds parentheses only where needed,
# so ``parse(str(e)) == e`` holds for every AST the parser produces.
_LEVEL = {"cond": 0, "msum": 1, "or": 2, "and": 3, "not": 4, "cmp": 5, "add": 6, "mul": 7,
          "neg": 8, "copies": 9, "atom": 10}


def substitute(node: Node, values: Mapping[str, Any]) -> Node:
    """Replace the names in ``values`` (loop variables, known values) by constants."""
    if not values:
        return node
    if isinstance(node, Name):
        return Const(values[node.id]) if node.id in values else node
    if isinstance(node, Const):
        return node
    if isinstance(node, UnaryOp):
        return UnaryOp(node.op, substitute(node.operand, values))
    if isinstance(node, BinOp):
        return BinOp(node.op, substitute(node.left, values), substitute(node.right, values))
    if isinstance(node, Compare):
        return Compare(node.op, substitute(node.left, values), substitute(node.right, values))
    if isinstance(node, Cond):
        return Cond(substitute(node.test, values), substitute(node.then, values),
                    substitute(node.orelse, values))
    if isinstance(node, Call):
        return Call(node.function, tuple(substitute(a, values) for a in node.args))
    if isinstance(node, TupleExpr):
        return TupleExpr(tuple(substitute(i, values) for i in node.items))
    if isinstance(node, Copies):
        return Copies(substitute(node.count, values), substitute(node.value, values))
    if isinstance(node, MSum):
        return MSum(tuple(substitute(t, values) for t in node.terms))
    raise TypeError(f"not an expression node: {node!r}")


def format_value(value: Any) -> str:
    """A token value as expression text (``true``, ``"text"``, ``(1, 2)``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(value, tuple):
        if not value:
            return "()"
        inner = ", ".join(format_value(v) for v in value)
        return f"({inner},)" if len(value) == 1 else f"({inner})"
    if isinstance(value, float):
        if math.isinf(value) or math.isnan(value):
            raise ExpressionError(f"{value!r} cannot be written as an expression")
        text = repr(value)
        return text if ("." in text or "e" in text) else text + ".0"
    return repr(value)


def _level(node: Node) -> int:
    if isinstance(node, Cond):
        return _LEVEL["cond"]
    if isinstance(node, MSum):
        return _LEVEL["msum"]
    if isinstance(node, BinOp):
        if node.op == "or":
            return _LEVEL["or"]
        if node.op == "and":
            return _LEVEL["and"]
        return _LEVEL["add"] if node.op in "+-" else _LEVEL["mul"]
    if isinstance(node, UnaryOp):
        return _LEVEL["not"] if node.op == "not" else _LEVEL["neg"]
    if isinstance(node, Compare):
        return _LEVEL["cmp"]
    if isinstance(node, Copies):
        return _LEVEL["copies"]
    if isinstance(node, Const) and (
        isinstance(node.value, int | float) and not isinstance(node.value, bool) and node.value < 0
    ):
        return _LEVEL["neg"]
    return _LEVEL["atom"]


def _wrap(node: Node, minimum: int) -> str:
    text = _print(node, minimum)
    return f"({text})" if _level(node) < minimum else text


def _print(node: Node, _: int) -> str:
    if isinstance(node, Const):
        return format_value(node.value)
    if isinstance(node, Name):
        return node.id
    if isinstance(node, Cond):
        return (f"if {_wrap(node.test, 0)} then {_wrap(node.then, 0)} "
                f"else {_wrap(node.orelse, 0)}")
    if isinstance(node, MSum):
        return " ++ ".join(_wrap(t, _LEVEL["or"]) if i else _wrap(t, _LEVEL["msum"])
                           for i, t in enumerate(node.terms))
    if isinstance(node, BinOp):
        level = _level(node)
        # left-associative: the right operand needs a strictly tighter level
        return f"{_wrap(node.left, level)} {node.op} {_wrap(node.right, level + 1)}"
    if isinstance(node, Compare):
        level = _LEVEL["cmp"]
        return f"{_wrap(node.left, level + 1)} {node.op} {_wrap(node.right, level + 1)}"
    if isinstance(node, UnaryOp):
        if node.op == "not":
            return f"not {_wrap(node.operand, _LEVEL['not'])}"
        return f"-{_wrap(node.operand, _LEVEL['neg'])}"
    if isinstance(node, Copies):
        return f"{_wrap(node.count, _LEVEL['atom'])}'{_wrap(node.value, _LEVEL['atom'])}"
    if isinstance(node, Call):
        return f"{node.function}({', '.join(_wrap(a, 0) for a in node.args)})"
    if isinstance(node, TupleExpr):
        if not node.items:
            return "()"
        inner = ", ".join(_wrap(i, 0) for i in node.items)
        return f"({inner},)" if len(node.items) == 1 else f"({inner})"
    raise TypeError(f"not an expression node: {node!r}")


# ---------------------------------------------------------------- parsing


_UNESCAPE = {'"': '"', "\\": "\\", "n": "\n", "t": "\t"}


def _unquote(text: str) -> str:
    out: list[str] = []
    chars = iter(text[1:-1])
    for ch in chars:
        out.append(_UNESCAPE[next(chars)] if ch == "\\" else ch)
    return "".join(out)


MAX_DIGITS = 4300
"""The longest integer literal read: Python's own limit for converting text to int."""


def _number(text: str) -> int | float:
    if any(c in text for c in ".eE"):
        return float(text)
    if len(text) > MAX_DIGITS:
        raise ExpressionSyntaxError(f"a whole number of {len(text)} digits is too long "
                                    f"(at most {MAX_DIGITS})")
    return int(text)


@v_args(inline=True)
class ExpressionTransformer(Transformer[Token, Node]):
    """The parse tree of an expression as AST nodes; the DSL's transformer extends it."""

    def number(self, tok: Token) -> Node:
        where = {"line": getattr(tok, "line", 0) or 0, "column": getattr(tok, "column", 0) or 0}
        try:
            value = _number(str(tok))
        except ExpressionSyntaxError as err:
            raise ExpressionSyntaxError(str(err), text=str(tok)[:40], **where) from None
        if isinstance(value, float) and not math.isfinite(value):
            raise ExpressionSyntaxError(f"the number {tok} is too large", text=str(tok),
                                        **where)
        return Const(value)

    def string(self, tok: Token) -> Node:
        return Const(_unquote(str(tok)))

    def true(self) -> Node:
        return Const(True)

    def false(self) -> Node:
        return Const(False)

    def unit(self) -> Node:
        return TupleExpr(())

    def name(self, tok: Token) -> Node:
        return Name(str(tok))

    def call(self, fn: Token, *args: Node | None) -> Node:
        return Call(str(fn), tuple(a for a in args if a is not None))

    def tuple(self, *items: Node | None) -> Node:
        return TupleExpr(tuple(i for i in items if i is not None))

    def positive(self, _sign: Token, operand: Node) -> Node:
        return operand

    def negate(self, _sign: Token, operand: Node) -> Node:
        if isinstance(operand, Const) and isinstance(operand.value, int | float) \
                and not isinstance(operand.value, bool) and operand.value > 0:
            return Const(-operand.value)
        return UnaryOp("-", operand)

    def not_(self, operand: Node) -> Node:
        return UnaryOp("not", operand)

    def binop(self, left: Node, op: Token, right: Node) -> Node:
        return BinOp(str(op), left, right)

    def or_(self, left: Node, right: Node) -> Node:
        return BinOp("or", left, right)

    def and_(self, left: Node, right: Node) -> Node:
        return BinOp("and", left, right)

    def compare(self, left: Node, op: Token, right: Node) -> Node:
        return Compare(str(op), left, right)

    def cond(self, test: Node, then: Node, orelse: Node) -> Node:
        return Cond(test, then, orelse)

    def copies(self, count: Node, value: Node) -> Node:
        return Copies(count, value)

    def msum(self, left: Node, *rest: Node) -> Node:
        # all the terms of a chain at once: a marking of 20,000 terms made pairwise
        # took seconds (each step copied the terms so far)
        terms = left.terms if isinstance(left, MSum) else (left,)
        return MSum((*terms, *rest))


@functools.cache
def _parser() -> Lark:
    grammar = (pathlib.Path(__file__).parent / "expr.lark").read_text()
    return cached_lalr(grammar, "expr", propagate_positions=False)


def _describe_token(err: UnexpectedInput) -> str:
    tok = getattr(err, "token", None)
    if tok is None or getattr(tok, "type", "") == "$END":
        return "end of expression"
    return repr(str(tok))


def parse_expression(text: str) -> Node:
    """Parse expression text into an AST.

    Raises
    ------
    ExpressionSyntaxError
        With the 1-based line and column of the problem.
    """
    if not isinstance(text, str):
        raise ExpressionSyntaxError(f"an expression must be text, got {type(text).__name__}")
    if len(text) <= 200:
        # the trees are immutable: a net builder's many "d", "0.0" and "d * r" arcs share
        # one parse (a learned net has thousands, and learning builds nets repeatedly)
        return _parse_short(text)
    return _parse(text)


@functools.lru_cache(maxsize=4096)
def _parse_short(text: str) -> Node:
    return _parse(text)


def _parse(text: str) -> Node:
    try:
        tree = _parser().parse(text)
    except UnexpectedCharacters as err:
        raise ExpressionSyntaxError(
            f"unexpected character {text[err.pos_in_stream or 0]!r} in expression {text!r}",
            text=text, line=err.line, column=err.column) from None
    except UnexpectedEOF as err:
        raise ExpressionSyntaxError(f"expression {text!r} ends too early", text=text,
                                    line=err.line, column=err.column) from None
    except UnexpectedInput as err:
        if getattr(getattr(err, "token", None), "type", "") == "$END":
            raise ExpressionSyntaxError(f"expression {text!r} ends too early", text=text,
                                        line=getattr(err, "line", 0),
                                        column=getattr(err, "column", 0)) from None
        raise ExpressionSyntaxError(
            f"unexpected {_describe_token(err)} in expression {text!r}", text=text,
            line=getattr(err, "line", 0), column=getattr(err, "column", 0)) from None
    except LarkError as err:  # pragma: no cover - lark raises only the above for parse errors
        raise ExpressionSyntaxError(f"cannot parse expression {text!r}: {err}", text=text) from None
    return ast_from_tree(tree)


def ast_from_tree(tree: Any) -> Node:
    """Turn a lark tree of the expression rules (also inside the DSL) into an AST."""
    if isinstance(tree, Node):
        return tree
    try:
        result = ExpressionTransformer().transform(tree)
    except VisitError as err:
        if isinstance(err.orig_exc, ExpressionSyntaxError):
            raise err.orig_exc from None
        raise
    if not isinstance(result, Node):  # a bare parenthesised atom comes back as a Tree
        raise ExpressionSyntaxError(f"cannot read expression tree {tree!r}")
    return result


# ---------------------------------------------------------------- evaluation


def _round(x: Any, digits: Any = None) -> Any:
    return round(x) if digits is None else round(x, digits)


ENUM_ORDER = "#enum-order"
"""The constants' key (no expression can name it) of member -> (successor, predecessor,
position) over every enumeration of a net, which ``succ``, ``pred`` and ``ord`` read."""

_STEPS = {"succ": 0, "pred": 1, "ord": 2}


def _difference(a: Any, b: Any) -> Multiset:
    """``diff(a, b)``: the tokens of ``a`` less those of ``b`` (the symmetric nets'
    ``subtract``), which must all be in ``a``."""
    left, right = _as_multiset(a), _as_multiset(b)
    if not right <= left:
        raise TypeError(f"diff() takes away {right}, which is not all in {left}")
    return left - right

FUNCTIONS: dict[str, tuple[Callable[..., Any], int, int]] = {
    # name: (function, fewest arguments, most arguments)
    "min": (min, 1, 64),
    "max": (max, 1, 64),
    "abs": (abs, 1, 1),
    "round": (_round, 1, 2),
    "floor": (math.floor, 1, 1),
    "ceil": (math.ceil, 1, 1),
    "diff": (_difference, 2, 2),
}


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


MAX_INT_BITS = 4096
"""The widest integer a token value or an expression may hold (about 1,233 digits)."""

MAX_TEXT = 1 << 20
"""The longest text a token value or an expression may hold (a mebibyte of characters)."""


def _arith(symbol: str, fn: Callable[[Any, Any], Any]) -> Callable[[Any, Any], Any]:
    # values may not grow without limit (text doubled, integers squared at every firing):
    # every result is checked, so one operation costs at most twice the limit
    def apply(a: Any, b: Any) -> Any:
        if symbol == "+" and isinstance(a, str) and isinstance(b, str):
            if len(a) + len(b) > MAX_TEXT:
                raise ValueError(f"the text would be {len(a) + len(b):,} characters long, "
                                 f"more than {MAX_TEXT:,}")
            return a + b
        if not (_is_number(a) and _is_number(b)):
            raise TypeError(f"'{symbol}' needs numbers, got {format_value_safe(a)} and "
                            f"{format_value_safe(b)}")
        result = fn(a, b)
        if isinstance(result, int) and result.bit_length() > MAX_INT_BITS:
            raise ValueError(f"the result of '{symbol}' has {result.bit_length():,} bits, more "
                             f"than {MAX_INT_BITS:,}")
        return result

    return apply


_BINARY = {
    "+": _arith("+", operator.add),
    "-": _arith("-", operator.sub),
    "*": _arith("*", operator.mul),
    "/": _arith("/", operator.truediv),
    "//": _arith("//", operator.floordiv),
    "%": _arith("%", operator.mod),
}

_COMPARE: dict[str, Callable[[Any, Any], bool]] = {
    "==": operator.eq, "!=": operator.ne, "<": operator.lt,
    "<=": operator.le, ">": operator.gt, ">=": operator.ge,
}


def format_value_safe(v: Any) -> str:
    """A value for a message: as expression text, with huge texts and integers cut short
    (a message must not carry a megabyte of token value)."""
    if isinstance(v, str) and len(v) > 80:
        return format_value(v[:40]).rstrip('"') + f'..." ({len(v):,} characters)'
    if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 256:
        return f"an integer of {v.bit_length():,} bits"
    if isinstance(v, tuple) and v:
        inner = ", ".join(format_value_safe(x) for x in v)
        return f"({inner},)" if len(v) == 1 else f"({inner})"
    try:
        return format_value(v)
    except ExpressionError:
        return repr(v)


def _truth(v: Any, what: str) -> bool:
    if not isinstance(v, bool):
        raise TypeError(f"{what} must be true or false, got {format_value_safe(v)}")
    return v


def _as_multiset(v: Any) -> Multiset:
    return v if isinstance(v, Multiset) else Multiset(((v, 1),))


def _copies(n: Any, v: Any) -> Multiset:
    if not (isinstance(n, int) and not isinstance(n, bool)) or n < 0:
        raise TypeError(f"the count of n'v must be a whole number >= 0, got {format_value_safe(n)}")
    if isinstance(v, Multiset):
        return v.scale(n)
    return Multiset(((v, n),))


def _compare(a: Any, b: Any, op: str) -> bool:
    if _is_number(a) and _is_number(b):
        return _COMPARE[op](a, b)
    if type(a) is not type(b):
        if op in ("==", "!="):
            return (op == "!=")
        raise TypeError(f"cannot compare {format_value_safe(a)} {op} {format_value_safe(b)}")
    if op in ("==", "!="):
        return _COMPARE[op](a, b)
    return _COMPARE[op](sort_key(a), sort_key(b))


def compile_expression(node: Node, constants: Mapping[str, Any] | None = None) -> Evaluator:
    """Compile an AST into a closure ``f(env) -> value``.

    Names found in ``constants`` (net parameters, enum members) are folded in;
    every other name is a variable looked up in ``env`` when the closure runs.
    Sub-expressions made only of constants are computed once, here.

    Raises
    ------
    ExpressionError
        When a constant part cannot be computed (``1/0``) or a function is unknown.
    """
    evaluator = _Compiler(constants or {}, node).closure(node)
    return _guarded(evaluator, str(node))


Part = tuple[bool, Any]
"""A compiled sub-expression: ``(True, value)`` when constant, else ``(False, closure)``."""


class _Compiler:
    """Turns each kind of node into a :data:`Part`; constant parts are folded as they go."""

    def __init__(self, constants: Mapping[str, Any], root: Node) -> None:
        self.constants = constants
        self.root = root

    def closure(self, n: Node) -> Evaluator:
        return _as_closure(self.build(n))

    def build(self, n: Node) -> Part:
        method = _BUILDERS.get(type(n))
        if method is None:
            raise ExpressionError(f"not an expression node: {n!r}")
        return method(self, n)

    def const(self, n: Const) -> Part:
        return True, n.value

    def name(self, n: Name) -> Part:
        if n.id in self.constants:
            return True, self.constants[n.id]
        name = n.id

        def lookup(env: Env) -> Any:
            try:
                return env[name]
            except KeyError:
                raise EvaluationError(f"variable {name!r} has no value") from None

        return False, lookup

    def call(self, n: Call) -> Part:
        if n.function in _STEPS:
            return self.step(n)
        if n.function not in FUNCTIONS:
            raise ExpressionError(f"unknown function {n.function!r}; the functions are "
                                  f"{', '.join(sorted([*FUNCTIONS, *_STEPS]))}")
        fn, lo, hi = FUNCTIONS[n.function]
        if not lo <= len(n.args) <= hi:
            raise ExpressionError(f"{n.function}() takes {lo}..{hi} arguments, "
                                  f"got {len(n.args)}")
        return self.combine([self.build(a) for a in n.args], lambda *xs: fn(*xs))

    def step(self, n: Call) -> Part:
        """``succ(x)`` / ``pred(x)``: the next / previous member of x's enumeration, in
        declaration order and cyclic (the symmetric nets' successor and predecessor);
        ``ord(x)``: its position there, from 0 (the symmetric nets order enumerations
        so: ``x < y`` is ``ord(x) < ord(y)``)."""
        if len(n.args) != 1:
            raise ExpressionError(f"{n.function}() takes 1 argument, got {len(n.args)}")
        order: Mapping[Any, tuple[Any, Any, int]] = self.constants.get(ENUM_ORDER, {})
        which = _STEPS[n.function]
        name = n.function

        def move(x: Any) -> Any:
            try:
                return order[x][which]
            except (KeyError, TypeError):
                raise TypeError(f"{name}() needs a member of an enumeration, got "
                                f"{format_value_safe(x)}") from None

        return self.combine([self.build(n.args[0])], move)

    def tuple_(self, n: TupleExpr) -> Part:
        return self.combine([self.build(x) for x in n.items], lambda *xs: tuple(xs))

    def unary(self, n: UnaryOp) -> Part:
        if n.op == "not":
            return self.combine([self.build(n.operand)],
                                lambda x: not _truth(x, "the operand of not"))
        return self.combine([self.build(n.operand)], _negate)

    def binary(self, n: BinOp) -> Part:
        if n.op in ("and", "or"):
            return self.short_circuit(n)
        return self.combine([self.build(n.left), self.build(n.right)], _BINARY[n.op])

    def compare(self, n: Compare) -> Part:
        op = n.op
        return self.combine([self.build(n.left), self.build(n.right)],
                            lambda a, b: _compare(a, b, op))

    def copies(self, n: Copies) -> Part:
        return self.combine([self.build(n.count), self.build(n.value)], _copies)

    def msum(self, n: MSum) -> Part:
        return self.combine([self.build(t) for t in n.terms], _multiset_sum)

    def cond(self, n: Cond) -> Part:
        test, then, orelse = self.build(n.test), self.build(n.then), self.build(n.orelse)
        if test[0]:
            chosen = self.run_const(lambda: _truth(test[1], "the if condition"))
            return then if chosen else orelse
        tf, a, b = test[1], _as_closure(then), _as_closure(orelse)

        def pick(env: Env) -> Any:
            return a(env) if _truth(tf(env), "the if condition") else b(env)

        return False, pick

    def short_circuit(self, n: BinOp) -> Part:
        left, right = self.closure(n.left), self.closure(n.right)
        what = f"the operands of {n.op}"
        if n.op == "and":
            def both(env: Env) -> Any:
                return _truth(left(env), what) and _truth(right(env), what)
            return False, both

        def either(env: Env) -> Any:
            return _truth(left(env), what) or _truth(right(env), what)
        return False, either

    def combine(self, parts: list[Part], fn: Callable[..., Any]) -> Part:
        """``fn`` over compiled parts: computed now if all are constant."""
        if all(c for c, _ in parts):
            values = [v for _, v in parts]
            return True, self.run_const(lambda: fn(*values))
        closures = [_as_closure(p) for p in parts]
        if len(closures) == 1:
            (f0,) = closures
            return False, lambda env: fn(f0(env))
        if len(closures) == 2:
            f0, f1 = closures
            return False, lambda env: fn(f0(env), f1(env))
        return False, lambda env: fn(*[f(env) for f in closures])

    def run_const(self, fn: Callable[[], Any]) -> Any:
        try:
            return fn()
        except (TypeError, ValueError, ArithmeticError) as err:
            raise ExpressionError(f"cannot compute {self.root}: {err}") from None


_BUILDERS: dict[type, Callable[[_Compiler, Any], Part]] = {
    Const: _Compiler.const, Name: _Compiler.name, Call: _Compiler.call,
    TupleExpr: _Compiler.tuple_, UnaryOp: _Compiler.unary, BinOp: _Compiler.binary,
    Compare: _Compiler.compare, Copies: _Compiler.copies, MSum: _Compiler.msum,
    Cond: _Compiler.cond,
}


def _as_closure(part: Part) -> Evaluator:
    is_const, v = part
    if is_const:
        return lambda env: v
    fn: Evaluator = v
    return fn


def _negate(x: Any) -> Any:
    if not _is_number(x):
        raise TypeError(f"'-' needs a number, got {format_value_safe(x)}")
    return -x


def _multiset_sum(*xs: Any) -> Multiset:
    # one multiset at the end: adding them one by one sorts n times (a place given all
    # 20,000 members of an enumeration would take minutes)
    merged: list[tuple[Any, int]] = []
    for x in xs:
        if isinstance(x, Multiset):
            merged.extend(x.items())
        else:
            merged.append((x, 1))
    return Multiset(merged)


def _guarded(evaluator: Evaluator, text: str) -> Evaluator:
    """Errors while evaluating become EvaluationErrors that quote the expression."""
    def guarded(env: Env) -> Any:
        try:
            return evaluator(env)
        except EvaluationError:
            raise
        except (TypeError, ValueError, ArithmeticError, RecursionError) as err:
            raise EvaluationError(f"{text}: {err}") from None

    return guarded
