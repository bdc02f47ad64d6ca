"""Reading JSON from users: every failure is one :class:`JSONInputError` (an
:class:`~petrikit.errors.InterchangeError`, so a ``ValueError`` too) with a readable
reason, never a traceback.

The standard library's decoder raises ``RecursionError`` on deeply nested arrays,
``ValueError`` on integers past Python's 4,300-digit conversion limit, and accepts
``NaN`` and ``Infinity``, which are not JSON.  :func:`loads_json` turns each into
a :class:`JSONInputError` naming the problem.
"""

from __future__ import annotations

import json
import pathlib
from typing import Any

from petrikit.errors import JSONInputError, MissingFileError, PetriError

__all__ = ["MAX_DEPTH", "JSONInputError", "json_lines", "loads_json", "read_text"]

MAX_DEPTH = 100
"""The deepest nesting of arrays and objects read; deeper input is refused up front."""


def _refuse_constant(name: str) -> Any:
    raise JSONInputError(f"{name} is not a JSON value")


def loads_json(text: str) -> Any:
    """Parse ``text`` as JSON, or raise :class:`JSONInputError`.

    >>> loads_json('{"a": [1, 2.5, "x"]}')
    {'a': [1, 2.5, 'x']}
    >>> loads_json("[" * 200 + "]" * 200)
    Traceback (most recent call last):
    ...
    petrikit.errors.JSONInputError: nested more than 100 levels deep
    """
    if text.count("[") + text.count("{") > MAX_DEPTH and _depth(text) > MAX_DEPTH:
        raise JSONInputError(f"nested more than {MAX_DEPTH} levels deep")
    try:
        return json.loads(text, parse_constant=_refuse_constant)
    except JSONInputError:
        raise
    except json.JSONDecodeError as err:
        raise JSONInputError(f"not JSON: {err.msg} (column {err.colno})") from None
    except RecursionError:  # pragma: no cover - _depth refuses this first
        raise JSONInputError(f"nested more than {MAX_DEPTH} levels deep") from None
    except ValueError as err:   # an integer too long to convert
        raise JSONInputError(f"a number is too long to read ({str(err).split(';')[0]})") \
            from None


def _depth(text: str) -> int:
    """The deepest bracket nesting outside strings (an upper bound on the JSON depth)."""
    deepest = depth = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def read_text(path: str | pathlib.Path, *, what: str, error: type[PetriError]) -> str:
    """The UTF-8 text of a file users hand in, or one line naming the file: a
    :class:`MissingFileError` when it is not there, else ``error``."""
    p = pathlib.Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MissingFileError(p, what) from None
    except OSError as err:
        raise error(f"cannot read the {what} {p}: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        raise error(f"{p} is not UTF-8 text (byte {err.start}); a {what} holds JSON") \
            from None


def json_lines(path: str | pathlib.Path, *, what: str, error: type[PetriError],
               comments: bool = False) -> list[tuple[int, Any]]:
    """``(line number, value)`` of each JSON line of a file, blank lines (and with
    ``comments``, lines starting with ``#``) left out; a line that is not JSON is
    ``error`` naming the file and the line."""
    out = []
    for number, line in enumerate(read_text(path, what=what, error=error).splitlines(), 1):
        if not line.strip() or (comments and line.lstrip().startswith("#")):
            continue
        try:
            out.append((number, loads_json(line)))
        except JSONInputError as err:
            raise error(f"{path}:{number}: not a JSON line petrikit reads: {err}") from None
    return out
