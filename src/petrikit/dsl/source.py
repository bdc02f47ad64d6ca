"""Canonical source form (``petrikit fmt``): the DSL text rewritten one statement a line,
with canonical spacing and two-space indentation in ``for`` blocks, keeping what the
author wrote: loops, parameters, comments (on their own line or after a statement) and
the blank lines between paragraphs (one at most).

What the parser reads is unchanged: the statements of the result equal those of the
input (positions aside), and formatting twice gives the same text.  The comments come
from Lark's own lexer (``Lark.lex(text, dont_ignore=True)``), so a ``#`` inside a
string is never taken for one.

>>> print(format_source("net n\\nplace  a=1 # full\\n\\n\\nfor i in 1..2 {place b[i]}"), end="")
net n
place a = 1  # full
<BLANKLINE>
for i in 1..2 {
  place b[i]
}
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from petrikit.core.petri.expr import Const, Name, Node, format_value
from petrikit.dsl.transformer import (
    Annotation,
    ArcSpec,
    ColorsetDecl,
    ForBlock,
    NameRef,
    NetDecl,
    ParamDecl,
    PlaceDecl,
    QueryDecl,
    Statement,
    TransitionDecl,
)

__all__ = ["format_source"]

INDENT = "  "


def format_source(text: str, *, filename: str | None = None) -> str:
    """The canonical source form of DSL ``text`` (see the module docs); raises
    :class:`~petrikit.dsl.DSLSyntaxError` where the text does not parse."""
    from petrikit.dsl import _parser, parse_statements

    statements = parse_statements(text, filename=filename)
    events: list[tuple[int, int, str, Any]] = []     # line, column, kind, payload
    _flatten(statements, events)
    depth = 0
    enum_braces: list[bool] = []
    previous: str | None = None
    closes: list[tuple[int, int]] = []
    for token in _parser().lex(text, dont_ignore=True):
        kind = token.type
        if kind == "COMMENT":
            own = text[:token.start_pos].rsplit("\n", 1)[-1].strip() == ""
            events.append((token.line or 0, token.column or 0, "comment",
                           (str(token).rstrip(), own, depth)))
        elif kind == "LBRACE":
            enum_braces.append(previous == "enum")
            if previous != "enum":
                depth += 1
        elif kind == "RBRACE" and enum_braces and not enum_braces.pop():
            depth -= 1
            closes.append((token.line or 0, token.column or 0))
        if kind not in ("COMMENT", "WS"):
            previous = str(token)
    # each for block's closing brace, innermost first, matched to the blocks in order
    blocks = sorted((e for e in events if e[2] == "for"), key=lambda e: (e[0], e[1]))
    _match_closes(blocks, closes, events)
    events.sort(key=lambda e: (e[0], e[1]))
    return _emit(events, text.splitlines())


def _flatten(statements: Sequence[Statement], events: list[tuple[int, int, str, Any]],
             depth: int = 0) -> None:
    for s in statements:
        if isinstance(s, ForBlock):
            events.append((s.pos.line, s.pos.column, "for", (s, depth)))
            _flatten(s.body, events, depth + 1)
        else:
            events.append((s.pos.line, s.pos.column, "statement", (_statement(s), depth)))


def _match_closes(blocks: list[tuple[int, int, str, Any]], closes: list[tuple[int, int]],
                  events: list[tuple[int, int, str, Any]]) -> None:
    """Pair each ``for`` with its ``}``: the braces close in the reverse order of the
    blocks that are open, as in any bracket matching."""
    opened: list[int] = []
    order = sorted([(b[0], b[1], "open", b[3][1]) for b in blocks]
                   + [(line, column, "close", 0) for line, column in closes])
    for line, column, kind, depth in order:
        if kind == "open":
            opened.append(depth)
        elif opened:
            events.append((line, column, "close", opened.pop()))


def _emit(events: Sequence[tuple[int, int, str, Any]], lines: Sequence[str]) -> str:
    out: list[str] = []
    last_line = 0
    after_open = True

    def blank_between(a: int, b: int) -> bool:
        return any(not lines[k - 1].strip() for k in range(a + 1, b) if 0 < k <= len(lines))

    for line, _, kind, payload in events:
        if kind == "comment":
            body, own, depth = payload
            if not own and out:
                out[-1] += "  " + body
                last_line = line
                continue
        if out and not after_open and kind != "close" and blank_between(last_line, line):
            out.append("")
        after_open = False
        if kind == "comment":
            out.append(INDENT * depth + body)
        elif kind == "statement":
            parts, depth = payload
            out.extend(_wrapped(parts, INDENT * depth))
        elif kind == "for":
            block, depth = payload
            out.append(f"{INDENT * depth}for {block.var} in {block.low}..{block.high} {{")
            after_open = True
        else:
            out.append(INDENT * payload + "}")
        last_line = line
    return "\n".join(out) + "\n" if out else ""


WIDTH = 88
"""Lines longer than this are broken: after a transition's ``:``, and before ``with``."""

CONTINUED = "    "


def _wrapped(parts: tuple[str, str, str], indent: str) -> list[str]:
    """A statement's head (up to and with a transition's ``:``), its arcs and its
    annotations, on one line when that fits, else broken where the authors break."""
    head, body, tail = parts
    whole = " ".join(p for p in parts if p)
    if len(indent) + len(whole) <= WIDTH:
        return [indent + whole]
    first = f"{head} {body}" if body else head
    lines = ([indent + first] if len(indent) + len(first) <= WIDTH or not body
             else [indent + head, indent + CONTINUED + body])
    if tail:
        lines.append(indent + CONTINUED + tail)
    return lines


def _name(ref: NameRef) -> str:
    if ref.quoted:          # as the author wrote it: a quoted name stays quoted
        return format_value(ref.base)
    if ref.indices:
        return f"{ref.base}[{', '.join(str(i) for i in ref.indices)}]"
    return ref.base


def _annotations(items: Sequence[Annotation]) -> str:
    if not items:
        return ""
    return "with " + ", ".join(f"{a.key} = {a.value}" for a in items)


def _weight(node: Node) -> str:
    if isinstance(node, Name) or (isinstance(node, Const) and isinstance(node.value, int)
                                  and not isinstance(node.value, bool)):
        return str(node)
    return f"({node})"


def _arc(arc: ArcSpec) -> str:
    text = _name(arc.place)
    if arc.weight is not None:
        text = f"{_weight(arc.weight)} {text}"
    if arc.inscription is not None:
        text += f"({arc.inscription})"
    return text


def _arcs(arcs: Sequence[ArcSpec]) -> str:
    return " + ".join(_arc(a) for a in arcs)


def _statement(s: Statement) -> tuple[str, str, str]:
    """A statement as its head, its arcs (a transition's) and its annotations."""
    if isinstance(s, NetDecl):
        return f"net {_name(s.name)}", "", ""
    if isinstance(s, ParamDecl):
        return f"param {s.name} = {s.value}", "", ""
    if isinstance(s, QueryDecl):
        return f"query {s.name} = {format_value(s.text)}", "", ""
    if isinstance(s, ColorsetDecl):
        return f"colorset {s.name} = {_colorset(s)}", "", ""
    if isinstance(s, PlaceDecl):
        line = f"place {_name(s.name)}"
        if s.color is not None:
            line += f" : {s.color}"
        if s.initial is not None:
            line += f" = {s.initial}"
        return line, "", _annotations(s.annotations)
    assert isinstance(s, TransitionDecl)
    line = f"transition {_name(s.name)}"
    for clause in s.clauses:
        if clause.kind == "guard":
            line += f" when {clause.value}"
        elif clause.kind == "delay":
            line += f" after {clause.value}"
        elif clause.kind == "priority":
            line += f" priority {clause.value}"
        elif clause.kind == "inhibit":
            line += f" unless {_arcs(clause.value)}"
        elif clause.kind == "choose":
            line += f" choose {clause.value[0]} in {clause.value[1]}"
        else:
            event, fields = clause.value
            line += f" on {event}" + (f"({', '.join(fields)})" if fields else "")
    inputs = f"{_arcs(s.inputs)} " if s.inputs else ""
    outputs = f" {_arcs(s.outputs)}" if s.outputs else ""
    return f"{line} :", f"{inputs}->{outputs}", _annotations(s.annotations)


def _colorset(s: ColorsetDecl) -> str:
    if s.kind == "enum":
        return "enum { " + ", ".join(s.data) + " }"
    if s.kind == "named":
        return str(s.data[0])
    if s.kind == "ranged":
        base, low, high = s.data
        return f"{base} {'' if low is None else low}..{'' if high is None else high}"
    return " * ".join(s.data)
