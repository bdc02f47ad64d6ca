"""Token values and markings as JSON-ready data, one layout for every command.

A plain place is its count; a colored place is a list of ``[value, count]``
pairs (values can be tuples or floats, which JSON object keys cannot hold).
"""

from __future__ import annotations

from typing import Any

from petrikit.core.petri.marking import Marking

__all__ = ["jsonable", "marking_json"]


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
