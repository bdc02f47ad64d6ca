"""petrikit's readable query language, parsed with lark into :mod:`.formula` objects.

Grammar (``query.lark``)::

    EF state | AG state | bound(p, q, ...)
    state  := state or state | state and state | not state | ( state )
            | true | false | deadlock | fireable(t, ...) | sum CMP sum
    sum    := term (+|- term)*      term := 3 | 2 * p | p | tokens(p, q)
    CMP    := <= < >= > == !=

Names are place names (transition names inside ``fireable``); a name that is
not an identifier, or that is a keyword, is written in double quotes.  No text
ever reaches ``eval``: the parse tree is turned into formula objects.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> net = parse_net("place p = 1\\nplace q\\ntransition t : p -> q")
>>> parse_query("EF (q >= 1 and not fireable(t))", net).kind
'EF'
>>> parse_query("bound(p, q)", net).places
(0, 1)
>>> parse_query("EF r >= 1", net)
Traceback (most recent call last):
...
petrikit.analysis.query.parse.QueryError: query:1:4: unknown place 'r'
"""

from __future__ import annotations

import functools
import pathlib
from typing import Any

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, VisitError

from petrikit.analysis.query.formula import (
    And,
    Const,
    Deadlock,
    Fireable,
    Formula,
    Linear,
    Not,
    Or,
    Query,
    compare,
)
from petrikit.analysis.unfolding import Unfolding, resolve
from petrikit.core.petri.lark_tables import cached_lalr
from petrikit.core.petri.net import Net
from petrikit.errors import PetriError

__all__ = ["MAX_QUERY_CHARS", "QueryError", "parse_query"]

MAX_QUERY_CHARS = 1_000_000


class QueryError(PetriError, ValueError):
    """A query is malformed or names something the net does not have."""


@functools.cache
def _parser() -> Lark:
    grammar = (pathlib.Path(__file__).parent / "query.lark").read_text()
    return cached_lalr(grammar, "query", propagate_positions=False)


def _unquote(tok: Token) -> str:
    text = str(tok)
    return text[1:-1] if text.startswith('"') else text


class _Build(Transformer[Token, Any]):
    def __init__(self, net: Net, where: str, unfolding: Unfolding | None = None) -> None:
        super().__init__()
        self.net = net
        self.where = where
        # a colored net answered on its unfolding: a name stands for all its unfolded ones
        self.unfolding = unfolding

    def _fail(self, tok: Token, message: str) -> QueryError:
        return QueryError(f"{self.where}:{tok.line}:{tok.column}: {message}")

    def name(self, items: list[Token]) -> Token:
        return items[0]

    def names(self, items: list[Token]) -> list[Token]:
        return items

    def _place(self, tok: Token) -> list[int]:
        return self._resolve(tok, "place")

    def _transition(self, tok: Token) -> list[int]:
        return self._resolve(tok, "transition")

    def _resolve(self, tok: Token, kind: str) -> list[int]:
        name = _unquote(tok)
        found = resolve(self.net, self.unfolding, kind, name)
        if found is None:
            raise self._fail(tok, f"unknown {kind} {name!r}")
        return found

    def place(self, items: list[Token]) -> Linear:
        return Linear.of(dict.fromkeys(self._place(items[0]), 1))

    def tokens(self, items: list[list[Token]]) -> Linear:
        acc: dict[int, int] = {}
        for tok in items[0]:
            for p in self._place(tok):
                acc[p] = acc.get(p, 0) + 1
        return Linear.of(acc)

    def number(self, items: list[Token]) -> Linear:
        return Linear((), int(items[0]))

    def scaled(self, items: list[Any]) -> Linear:
        k, ref = int(items[0]), items[1]
        return Linear.of({p: c * k for p, c in ref.terms}, ref.constant * k)

    def sum(self, items: list[Any]) -> Linear:
        acc: Linear = items[0]
        for sign, term in zip(items[1::2], items[2::2], strict=True):
            acc = acc.minus(term) if str(sign) == "-" else acc.minus(
                Linear.of({p: -c for p, c in term.terms}, -term.constant))
        return acc

    @v_args(inline=True)
    def compare(self, lhs: Linear, op: Token, rhs: Linear) -> Formula:
        return compare(lhs, str(op), rhs)

    def true(self, _: list[Any]) -> Formula:
        return Const(True)

    def false(self, _: list[Any]) -> Formula:
        return Const(False)

    def deadlock(self, _: list[Any]) -> Formula:
        return Deadlock()

    def fireable(self, items: list[list[Token]]) -> Formula:
        found = tuple(sorted({u for t in items[0] for u in self._transition(t)}))
        return Fireable(found) if found else Const(False)   # no binding: never fires

    def negation(self, items: list[Formula]) -> Formula:
        return Not(items[0])

    def conj(self, items: list[Formula]) -> Formula:
        return items[0] if len(items) == 1 else And(tuple(items))

    def disj(self, items: list[Formula]) -> Formula:
        return items[0] if len(items) == 1 else Or(tuple(items))

    def ef(self, items: list[Formula]) -> Query:
        return Query("EF", items[0])

    def ag(self, items: list[Formula]) -> Query:
        return Query("AG", items[0])

    def bound(self, items: list[list[Token]]) -> Query:
        return Query("bound", None, tuple(sorted({p for t in items[0] for p in self._place(t)})))


_READABLE = {"INT": "a number", "NAME": "a name", "STRING": "a quoted name", "LPAR": "'('",
             "RPAR": "')'", "COMMA": "','", "$END": "the end", "CMP": "a comparison",
             "SIGN": "'+' or '-'", "STAR": "'*'", "EF": "EF", "AG": "AG", "BOUND": "bound",
             "NOT": "not", "AND": "and", "OR": "or"}


def parse_query(text: str, net: Net, *, name: str = "", where: str = "query",
                unfolding: Unfolding | None = None) -> Query:
    """Parse ``text`` against ``net``; errors say ``where:line:column: ...``.

    With an ``unfolding`` (``net`` is its P/T net) the text names the colored net's
    places and transitions: a place's tokens are summed over its colors, a transition
    is fireable when one of its bindings is."""
    if len(text) > MAX_QUERY_CHARS:
        raise QueryError(f"{where}: the query is longer than {MAX_QUERY_CHARS:,} characters")
    try:
        q: Query = _Build(net, where, unfolding).transform(_parser().parse(text))
    except VisitError as err:
        if isinstance(err.orig_exc, QueryError):
            raise err.orig_exc from None
        raise QueryError(f"{where}: {err.orig_exc}") from None
    except UnexpectedEOF:
        raise QueryError(f"{where}: the query ends too early") from None
    except UnexpectedCharacters as err:
        raise QueryError(f"{where}:{err.line}:{err.column}: unexpected character "
                         f"{text[err.pos_in_stream or 0]!r}") from None
    except UnexpectedInput as err:
        tok = getattr(err, "token", None)
        shown = "end of query" if tok is None or tok.type == "$END" else repr(str(tok))
        expected = sorted({_READABLE.get(e, e.lower()) for e in
                           getattr(err, "expected", ()) or ()})
        hint = f"; expected {', '.join(expected[:8])}" if expected else ""
        line, column = err.line, err.column
        if tok is None or tok.type == "$END":       # point just past the text
            line = text.count("\n") + 1
            column = len(text.rsplit("\n", 1)[-1]) + 1
        raise QueryError(f"{where}:{line}:{column}: unexpected {shown}{hint}") from None
    except RecursionError:
        raise QueryError(f"{where}: the query is nested too deeply") from None
    return Query(q.kind, q.formula, q.places, name, text)
