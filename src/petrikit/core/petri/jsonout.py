"""Token values and markings as text and as JSON-ready data, one way for everything
that shows them: the command line, reports, pictures, the page and the exports.

As JSON a plain place is its count, a colored place a list of ``[value, count]`` pairs
(values can be tuples or floats, which JSON object keys cannot hold).  As text a value
is written as the DSL writes it (floats shortest-round-trip: ``0.1``, never
``0.1000000000000000055``), a colored place's tokens as a multiset in canonical order
(``"g" ++ 2'"r"``), and a marking as its marked places:

>>> from petrikit.core.petri.colors import Multiset
>>> print(tokens_text(Multiset([("r", 2), ("g", 1)])), tokens_text(3), repr(tokens_text(0)))
"g" ++ 2'"r" 3 ''
>>> tokens_text(Multiset([(0.1, 1), (2.5, 1), (7.0, 3)]), most=2)
'0.1 ++ 2.5 ...'
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from petrikit.core.petri.colors import ColorSet, EnumColors, Multiset, ProductColors
from petrikit.core.petri.expr import format_value
from petrikit.core.petri.marking import Marking

if TYPE_CHECKING:
    from petrikit.core.petri.net import Net

__all__ = ["jsonable", "marking_json", "marking_text", "tokens_text", "value_text"]


def value_text(value: Any, color: ColorSet | None = None) -> str:
    """One token value as the DSL writes it: an enumeration's member bare (``r``), a
    text quoted (``"r"``), a tuple's items by their own color sets."""
    if isinstance(color, EnumColors) and isinstance(value, str):
        return value
    if isinstance(color, ProductColors) and isinstance(value, tuple) and \
            len(value) == len(color.components):
        inner = ", ".join(value_text(v, c) for v, c in zip(value, color.components,
                                                           strict=True))
        return f"({inner},)" if len(value) == 1 else f"({inner})"
    return format_value(value)


def tokens_text(value: Any, *, most: int | None = None, color: ColorSet | None = None) -> str:
    """A place's tokens as text: a count, or the multiset (its first ``most`` values,
    then ``...``; ``color``, the place's color set, writes enumeration members bare);
    empty for no tokens."""
    if isinstance(value, Multiset):
        items = list(value.items())
        shown = " ++ ".join((f"{n}'{value_text(v, color)}" if n > 1 else value_text(v, color))
                            for v, n in items[:most])
        return shown + (" ..." if most is not None and len(items) > most else "")
    return "" if not value else str(value)


def marking_text(marking: Marking, *, most: int | None = None,
                 net: Net | None = None) -> str:
    """The marked places of ``marking`` with their tokens (``p: 2, q: 2'r``), or
    ``(empty)``; with the ``net``, enumeration members are written bare, as the DSL
    writes them."""
    colors = [p.color for p in net.places] if net is not None and \
        len(net.places) == len(marking.places) else [None] * len(marking.places)
    shown = []
    for i, name in enumerate(marking.places):
        colored = marking.colored[i]
        value: Any = colored if colored is not None else int(marking.counts[i])
        text = tokens_text(value, most=most, color=colors[i])
        if text:
            shown.append(f"{name}: {text}")
    return ", ".join(shown) or "(empty)"


def jsonable(value: Any) -> Any:
    """Tuples become lists and mapping keys text, recursively."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    return value


def marking_json(marking: Marking) -> dict[str, Any]:
    """The non-empty places of ``marking``."""
    out: dict[str, Any] = {}
    for name, value in marking.to_dict(skip_empty=True).items():
        if isinstance(value, dict):
            out[name] = [[jsonable(v), n] for v, n in value.items()]
        else:
            out[name] = value
    return out
