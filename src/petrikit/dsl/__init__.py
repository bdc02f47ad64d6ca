"""The petrikit text DSL (``.pn`` files): parse, instantiate, print.

>>> net = parse_net('''
... net ring
... param N = 3
... for i in 1..N {
...   place p[i] = (if i == 1 then 1 else 0)
...   transition t[i] : p[i] -> p[i % N + 1]
... }
... ''', defines={"N": 4})
>>> net.place_names
('p[1]', 'p[2]', 'p[3]', 'p[4]')
>>> print(print_net(net).splitlines()[-1])
transition t[4] : p[4] -> p[1]
"""

from __future__ import annotations

import functools
import os
import pathlib
import re
from collections.abc import Mapping
from typing import Any

from lark import Lark
from lark.exceptions import UnexpectedInput

from petrikit.core.limits import read_capped
from petrikit.core.petri.expr import compile_expression, parse_expression
from petrikit.core.petri.lark_tables import cached_lalr
from petrikit.core.petri.net import Net
from petrikit.dsl.compile import compile_net
from petrikit.dsl.errors import syntax_error
from petrikit.dsl.printer import format_name, print_net
from petrikit.dsl.transformer import Statement, ToDSL
from petrikit.errors import (
    DSLError,
    DSLSyntaxError,
    ExpressionError,
    ExpressionSyntaxError,
    MissingFileError,
)

__all__ = [
    "format_name",
    "load_net",
    "parse_define",
    "parse_net",
    "parse_statements",
    "print_net",
    "read_source",
]

MAX_SOURCE = 50_000_000

try:  # lark's own Cython build of the LALR parser and lexer, when installed: same
    # results, about 1.5 times faster on large files (the "fast" extra)
    import lark_cython

    ACCELERATED = os.environ.get("PETRIKIT_PURE_PARSER", "") != "1"
except ImportError:  # pragma: no cover - depends on the installation
    lark_cython = None
    ACCELERATED = False


@functools.cache
def _grammar() -> str:
    here = pathlib.Path(__file__).parent
    dsl = (here / "grammar.lark").read_text()
    expr = (here.parent / "core" / "petri" / "expr.lark").read_text()
    # the expression rules without their start rule; the DSL keeps its own start
    rules = "\n".join(line for line in expr.splitlines() if not line.startswith("?start"))
    return dsl + "\n" + rules


def _build(**options: Any) -> Lark:
    # The basic lexer makes keywords reserved everywhere ("place" is never a name) and
    # always reads "->" as one token, which the contextual lexer would not.  The
    # transformer runs inside the parser: no parse tree is built.
    tag = "dsl-fast" if options else "dsl"
    return cached_lalr(_grammar(), tag, lexer="basic", maybe_placeholders=True,
                       transformer=ToDSL(), **options)


@functools.cache
def _parser() -> Lark:
    """The pure-Python parser: the reference, and the one that explains errors."""
    return _build()


@functools.cache
def _fast_parser() -> Lark | None:
    """The same grammar on lark-cython, used for input that parses."""
    if not ACCELERATED:
        return None
    return _build(_plugins=lark_cython.plugins)


def _literal(terminal: str) -> str | None:
    """The text of a keyword or punctuation terminal, for error messages."""
    try:
        pattern = _parser().get_terminal(terminal).pattern
    except KeyError:
        return None
    return pattern.value if pattern.type == "str" else None


MAX_NAME = 10_000
"""The longest name read (a name, a text or a number literal of more is refused before
the parser copies it around)."""

_LONG_WORD = re.compile(r"[^\s()\[\]{},:;=+\-*/<>]{" + str(MAX_NAME + 1) + ",}")
_DECLARATION = re.compile(r"^[ \t]*(?:place|transition)\b", re.MULTILINE)
_LOOP = re.compile(r"^[ \t]*for\b", re.MULTILINE)


def _prescan(text: str, filename: str | None) -> None:
    """Refuse, in one linear pass before parsing, what parsing would spend minutes or
    gigabytes on: a word of more than MAX_NAME characters, and a net without loops that
    declares more than MAX_INSTANCES places and transitions."""
    from petrikit.dsl.compile import MAX_INSTANCES

    long = _LONG_WORD.search(text)
    if long is not None:
        line = text.count("\n", 0, long.start()) + 1
        raise DSLSyntaxError(f"a word of more than {MAX_NAME:,} characters; names, texts "
                             "and numbers are shorter", filename=filename, line=line,
                             column=long.start() - text.rfind("\n", 0, long.start()))
    if len(text) > 8 * MAX_INSTANCES and _LOOP.search(text) is None:
        for k, m in enumerate(_DECLARATION.finditer(text)):
            if k >= MAX_INSTANCES:
                line = text.count("\n", 0, m.start()) + 1
                raise DSLSyntaxError(f"more than {MAX_INSTANCES:,} places and transitions "
                                     "(the most one net may have)", filename=filename,
                                     line=line, column=1)


def parse_statements(text: str, *, filename: str | None = None) -> tuple[Statement, ...]:
    """Parse DSL text into its statements (loops not yet expanded).

    Raises
    ------
    DSLSyntaxError
        With file, line and column, and a message in the DSL's terms.
    """
    if not isinstance(text, str):
        raise DSLSyntaxError(f"DSL source must be text, got {type(text).__name__}",
                             filename=filename)
    if len(text) > MAX_SOURCE:
        raise DSLSyntaxError(f"the source is {len(text):,} characters; at most {MAX_SOURCE:,} "
                             "are read", filename=filename)
    _prescan(text, filename)
    fast = _fast_parser()
    if fast is not None:
        try:
            result: tuple[Statement, ...] = fast.parse(text)  # type: ignore[assignment]
            return result
        except Exception:  # noqa: BLE001, S110 - the reference parser below explains it
            pass
    parser = _parser()
    try:
        statements: tuple[Statement, ...] = parser.parse(text)  # type: ignore[assignment]
    except ExpressionSyntaxError as err:
        raise DSLSyntaxError(str(err), filename=filename, line=err.line, column=err.column,
                             source=text) from None
    except UnexpectedInput as err:
        raise syntax_error(err, text, filename, parser.parse, _literal) from None
    except RecursionError:
        raise DSLSyntaxError("the text is nested too deeply to read", filename=filename) \
            from None
    return statements


def parse_net(text: str, *, filename: str | None = None, name: str | None = None,
              defines: Mapping[str, Any] | None = None) -> Net:
    """Parse and instantiate a DSL text into a :class:`Net`.

    ``defines`` override parameter values (``-D N=7`` on the command line);
    ``name`` is used when the text has no ``net`` line.
    """
    statements = parse_statements(text, filename=filename)
    default = name or (pathlib.Path(filename).stem if filename else "net")
    try:
        return compile_net(statements, name=default, defines=defines, source=text,
                           filename=filename)
    except RecursionError:
        raise DSLError("an expression is nested too deeply to evaluate",
                       filename=filename) from None


def read_source(path: str | pathlib.Path) -> str:
    """The text of a ``.pn`` file (at most :data:`MAX_SOURCE` bytes, UTF-8)."""
    p = pathlib.Path(path)
    try:
        data = read_capped(p, MAX_SOURCE)
        if data is None:
            raise DSLError(f"{p} is larger than {MAX_SOURCE:,} bytes; not read")
        return data.decode("utf-8")
    except FileNotFoundError:
        raise MissingFileError(p, "net file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise DSLError(f"cannot read {p}: {err}") from None


def load_net(path: str | pathlib.Path, *, defines: Mapping[str, Any] | None = None) -> Net:
    """Read a ``.pn`` file."""
    return parse_net(read_source(path), filename=str(path), defines=defines)


def parse_define(text: str) -> tuple[str, Any]:
    """``"N=7"`` -> ``("N", 7)``; the value is a literal of the expression language
    (``3``, ``0.5``, ``true``, ``"text"``), or bare text."""
    name, sep, raw = text.partition("=")
    name = name.strip()
    if not sep or not name.isidentifier():
        raise DSLError(f"-D {text!r}: write NAME=VALUE, e.g. -D N=7")
    raw = raw.strip()
    try:
        value = compile_expression(parse_expression(raw))({})
    except (ExpressionSyntaxError, ExpressionError):
        value = raw
    if not isinstance(value, bool | int | float | str):
        raise DSLError(f"-D {name}: the value must be a number, bool or text, got {raw!r}")
    return name, value
