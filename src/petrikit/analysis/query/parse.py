"""petrikit's readable query language, parsed with lark into :mod:`petrikit.core.petri.formula` objects.

Grammar (``query.lark``), loosest binding first::

    query  := f | bound(p, q, ...)
    f      := f <-> f | f -> f | f or f | f and f | f U f | f R f | f W f
            | not f | EX f | AX f | EF f | AF f | EG f | AG f     (CTL)
            | X f | F f | G f                                  (LTL path operators)
            | A f | E f | A[f U f] | E[f U f]                  (path quantifiers)
            | ( f ) | true | false | deadlock | fireable(t, ...) | sum CMP sum | sum
    sum    := term (+|- term)*      term := 3 | 2 * p | p | tokens(p, q)
    CMP    := <= < >= > == !=

The temporal prefixes (``EX``, ``AG``, ``A``, ``F`` ...) reach as far right as
they can, as ``EF`` and ``AG`` always did: ``EF p and q`` is ``EF (p and q)``,
``A G p -> F q`` is ``A G (p -> F q)``; parenthesize to end one earlier
(``(EF p) and (AG q)``).  ``not`` binds to what follows it.

``AG EF home`` is CTL (every operator right after its ``A``/``E``); ``A G (p
>= 1 -> F q >= 1)`` is LTL (one ``A`` around a path formula; a path formula
with no ``A`` at all is read the same way); a formula that is neither (``E (F p
and G q)``) is CTL*, and is refused by name (see :func:`petrikit.core.petri.formula.classify`).
A sum alone is ``sum >= 1`` (``AG EF home``: the place ``home`` can always be
marked again).  ``->`` and the binary path operators group to the right.  A place named like
an operator (``A E X F G U R W``, ``EF`` ...) is written in double quotes.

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
petrikit.errors.QueryError: query:1:4: unknown place 'r'
"""

from __future__ import annotations

import functools
import pathlib
from typing import Any

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, VisitError

from petrikit.analysis.unfolding import Unfolding, resolve
from petrikit.core.petri.formula import (
    And,
    Const,
    Deadlock,
    Fireable,
    Formula,
    Linear,
    Not,
    Or,
    Path,
    Quantified,
    Query,
    TemporalError,
    classify,
    compare,
)
from petrikit.core.petri.lark_tables import cached_lalr
from petrikit.core.petri.net import Net
from petrikit.errors import QueryError

__all__ = ["MAX_QUERY_CHARS", "QueryError", "parse_query"]

MAX_QUERY_CHARS = 1_000_000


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

    def marked(self, items: list[Linear]) -> Formula:
        """A bare sum is a truth value: it holds a token (``p`` is ``p >= 1``)."""
        return compare(items[0], ">=", Linear((), 1))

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

    def implies(self, items: list[Formula]) -> Formula:
        return items[0] if len(items) == 1 else Or((Not(items[0]), items[1]))

    def iff(self, items: list[Formula]) -> Formula:
        if len(items) == 1:
            return items[0]
        a, b = items
        return Or((And((a, b)), And((Not(a), Not(b)))))

    def binary(self, items: list[Any]) -> Formula:
        if len(items) == 1:
            return items[0]  # type: ignore[no-any-return]
        return Path(str(items[1]), (items[0], items[2]))  # type: ignore[arg-type]

    def ctl(self, items: list[Any]) -> Formula:
        word = str(items[0])
        return Quantified(word[0], Path(word[1], (items[1],)))  # type: ignore[arg-type]

    def path(self, items: list[Any]) -> Formula:
        return Path(str(items[0]), (items[1],))  # type: ignore[arg-type]

    def quantified(self, items: list[Any]) -> Formula:
        return Quantified(str(items[0]), items[1])  # type: ignore[arg-type]

    def bracketed(self, items: list[Any]) -> Formula:
        body = items[1]
        if not (isinstance(body, Path) and body.op == "U"):
            raise self._fail(items[0], f"{items[0]}[...] holds an until: "
                                       f"{items[0]}[φ U ψ]")
        return Quantified(str(items[0]), body)  # type: ignore[arg-type]

    def formula(self, items: list[Formula]) -> Query:
        try:
            kind, f = classify(items[0])
        except TemporalError as err:
            raise QueryError(f"{self.where}: not supported: {err}") from None
        return Query(kind, f)

    def bound(self, items: list[list[Token]]) -> Query:
        return Query("bound", None, tuple(sorted({p for t in items[0] for p in self._place(t)})))


_READABLE = {"INT": "a number", "NAME": "a name", "STRING": "a quoted name", "LPAR": "'('",
             "RPAR": "')'", "COMMA": "','", "$END": "the end", "CMP": "a comparison",
             "SIGN": "'+' or '-'", "STAR": "'*'", "BOUND": "bound", "NOT": "not",
             "AND": "and", "OR": "or", "CTL": "a CTL operator", "PATHOP": "X, F or G",
             "QUANT": "A or E", "BINOP": "U, R or W", "LSQB": "'['", "RSQB": "']'",
             "IMPLIES": "'->'", "IFF": "'<->'", "__ANON_0": "'->'", "__ANON_1": "'<->'"}


def _after_operator(text: str, pos: int | None) -> bool:
    """Does the word before ``pos`` read as an operator (a place named ``X``, say)?"""
    words = text[: pos or 0].split()
    return bool(words) and words[-1] in {"A", "E", "X", "F", "G", "U", "R", "W", "EX", "AX",
                                         "EF", "AF", "EG", "AG"}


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
        if tok is not None and tok.type == "CMP" and _after_operator(text, err.pos_in_stream):
            hint += ("; a place named like an operator (A E X F G U R W, EF ...) is "
                     "written in double quotes")
        line, column = err.line, err.column
        if tok is None or tok.type == "$END":       # point just past the text
            line = text.count("\n") + 1
            column = len(text.rsplit("\n", 1)[-1]) + 1
        raise QueryError(f"{where}:{line}:{column}: unexpected {shown}{hint}") from None
    except RecursionError:
        raise QueryError(f"{where}: the query is nested too deeply") from None
    return Query(q.kind, q.formula, q.places, name, text)
