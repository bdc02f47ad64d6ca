"""Lark's parse errors -> :class:`DSLSyntaxError` in the user's terms.

The friendly messages come from a table of wrong snippets, matched with
lark's ``match_examples`` against the parser state of the real error (the
technique lark uses for its own grammar language).  A test walks the table
and checks that each snippet yields its own message.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from typing import Any

from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from petrikit.errors import DSLSyntaxError

__all__ = ["SYNTAX_EXAMPLES", "syntax_error"]

# message -> snippets that make that mistake.  "{transition}" is filled in.
SYNTAX_EXAMPLES: dict[str, list[str]] = {
    "expected '->' between the inputs and outputs of transition {transition}": [
        "transition t: a b",
        "transition t: a[1] b",
        "transition t: a[1]\n",
        "transition t: a[1](x) b",
        "transition t: 2 a b",
        'transition t: "a" b',
        "transition t: a + b c",
        "transition t: a(x) b",
        "transition t: a\n",
        "transition t: a place p",
    ],
    "expected ':' before the arcs of transition {transition}": [
        "transition t a -> b",
        "transition t[1] a -> b",
        "transition t[1] after 2 a -> b",
        'transition "t" a -> b',
        "transition t after 2 a -> b",
        "transition t a",
        "transition t when x > 1 a -> b",
        "transition t\n",
    ],
    "expected a place after '+' in transition {transition}": [
        "transition t: a + -> b",
        "transition t: a -> b + ",
        "transition t: a -> b + place p",
    ],
    "expected a place name in an arc of transition {transition} (a weight comes before "
    "the place: '2 p')": [
        "transition t: -> 2",
        "transition t: p 2 -> q",
        "transition t: -> q 3",
    ],
    "an inscription is not closed: expected ')'": [
        "transition t: p(x -> q",
        "transition t: p(x + 1 -> q",
        "transition t: -> q(x",
    ],
    "expected an expression after 'when', 'after' or 'priority'": [
        "transition t when : a -> b",
        "transition t after : a -> b",
        "transition t priority : a -> b",
    ],
    "expected an event name after 'on'": [
        "transition t on : a -> b",
        "transition t on 3 : a -> b",
    ],
    "expected '=' and a value in the parameter declaration": [
        "param N 5",
        "param N",
        "param N place p",
    ],
    "expected a name after 'param'": [
        "param = 5",
        "param 5 = 5",
    ],
    "a place needs a name": [
        "place = 3",
        "place : C",
        "place",
    ],
    "expected ':' and a color set, '=' and the initial tokens, or the next declaration": [
        "place p 3",
        "place p C",
        "place p = 1 2",
    ],
    "expected '..' between the bounds of the for range": [
        "for i in 1 3 { }",
        "for i in 1 { }",
    ],
    "expected 'in' after the loop variable": [
        "for i 1..3 { }",
        "for i = 1..3 { }",
    ],
    "expected '{' to open the body of the for loop": [
        "for i in 1..3 place p",
        "for i in 1..3",
    ],
    "a '{' is not closed: expected '}'": [
        "for i in 1..3 { place p",
        "for i in 1..3 { place p[i] transition t: p[i] -> ",
    ],
    "expected '=' and a color set in the colorset declaration": [
        "colorset C enum { a }",
        "colorset C",
    ],
    "expected the members of the enum, like 'enum { red, green }'": [
        "colorset C = enum { }",
        "colorset C = enum a, b",
        "colorset C = enum { a b }",
    ],
    "an index is not closed: expected ']'": [
        "place p[1",
        "transition t: p[i -> q",
    ],
    "expected a declaration: net, param, colorset, place, transition or for": [
        "foo",
        "places p",
        "} place p",
        "3",
    ],
    "expected 'key = value' after 'with'": [
        "place p with",
        "place p with doc",
        "place p with = 3",
    ],
}

# what may stand before a mistake: nothing, a statement, the start of a loop body ...
CONTEXTS = (
    "",
    "net _context\n",
    "for _i in 1..1 {\n",
    "for _i in 1..1 {\nplace _context\n",
    "for _i in 1..1 {\nfor _j in 1..1 {\n",
    "for _i in 1..1 {\nfor _j in 1..1 {\nplace _context\n",
)

_TRANSITION = re.compile(r'transition\s+("(?:[^"\\]|\\.)*"|[A-Za-z_]\w*(?:\[[^\]\n]*\])?)')


def _transition_before(text: str, pos: int) -> str:
    found = list(_TRANSITION.finditer(text, 0, pos if pos > 0 else len(text)))
    return repr(found[-1].group(1).strip('"')) if found else "''"


def syntax_error(err: UnexpectedInput, text: str, filename: str | None,
                 parse: Callable[[str], Any],
                 describe: Callable[[str], str | None] = lambda name: None) -> DSLSyntaxError:
    """Turn a lark error into a positioned :class:`DSLSyntaxError`."""
    line = getattr(err, "line", 0) or 0
    column = getattr(err, "column", 0) or 0
    if isinstance(err, UnexpectedCharacters):
        at = err.pos_in_stream or 0
        char = text[at] if at < len(text) else "?"
        message = f"unexpected character {char!r}"
        if char == "'":
            message += " (a multiset term is written 2'x, with a count before the quote)"
        return DSLSyntaxError(message, filename=filename, line=line, column=column, source=text)
    label = None
    if isinstance(err, UnexpectedToken | UnexpectedEOF):
        # lark compares parser states, whose stack depth depends on what came
        # before the mistake: try the examples after each kind of context
        for prefix in CONTEXTS:
            label = _match(err, functools.partial(_parse_after, parse, prefix))
            if label is not None:
                break
    pos = getattr(err, "pos_in_stream", None)
    if pos is None or getattr(getattr(err, "token", None), "type", "") == "$END":
        pos = len(text)
    found = _found(err)
    if label is not None:
        message = label.replace("{transition}", _transition_before(text, pos))
        message = f"{message} (found {found})"
    else:
        expected = sorted(getattr(err, "expected", None) or getattr(err, "accepts", None) or [])
        shown = ", ".join(sorted({_terminal(t, describe) for t in expected})[:10])
        message = f"unexpected {found}" + (f"; expected one of: {shown}" if shown else "")
    if isinstance(err, UnexpectedEOF) or (isinstance(err, UnexpectedToken)
                                           and err.token.type == "$END"):
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
    return DSLSyntaxError(message, filename=filename, line=line, column=column, source=text)


def _parse_after(parse: Callable[[str], Any], prefix: str, snippet: str) -> Any:
    return parse(prefix + snippet)


def _match(err: UnexpectedInput, parse: Callable[[str], Any]) -> str | None:
    """The label whose example fails in the same parser state (lark's
    ``match_examples``, which we do not call: its debug logging breaks on
    LALR states in lark 1.2)."""
    candidate = None
    for label, snippets in SYNTAX_EXAMPLES.items():
        for snippet in snippets:
            try:
                parse(snippet)
            except UnexpectedInput as ut:
                if ut.state != err.state:
                    continue
                if isinstance(err, UnexpectedToken) and isinstance(ut, UnexpectedToken) \
                        and ut.accepts != err.accepts:
                    continue
                if getattr(ut, "token", None) == getattr(err, "token", None):
                    return label
                candidate = candidate or label
    return candidate


def _found(err: UnexpectedInput) -> str:
    tok = getattr(err, "token", None)
    if tok is None or tok.type == "$END":
        return "end of file"
    return repr(str(tok))


_TERMINALS = {"NAME": "a name", "NUMBER": "a number", "STRING": "a quoted text",
              "$END": "end of file"}


def _terminal(name: str, describe: Callable[[str], str | None]) -> str:
    if name in _TERMINALS:
        return _TERMINALS[name]
    literal = describe(name)
    return repr(literal) if literal else name.lower().replace("_", " ")
