"""External events in a JSON-lines file, one occurrence per line::

    {"time": 5.0, "event": "press"}
    {"time": 9.0, "event": "reading", "payload": {"celsius": 82.0}}
"""

from __future__ import annotations

import math
import pathlib

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from petrikit.errors import InterchangeError
from petrikit.schema.jsonin import json_lines

__all__ = ["EventRecord", "read_events"]

Scalar = bool | int | float | str


class EventRecord(BaseModel):
    """One event occurrence: when, which event, and its payload fields."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)

    time: float = Field(ge=0)
    event: str = Field(min_length=1)
    payload: dict[str, Scalar] = Field(default_factory=dict)

    @field_validator("time")
    @classmethod
    def _finite(cls, value: float) -> float:
        if not math.isfinite(value):
            raise ValueError("time must be a finite number of seconds")
        return value


def read_events(path: str | pathlib.Path) -> list[EventRecord]:
    """Read and check an events file; errors name the file, line and field."""
    p = pathlib.Path(path)
    records = []
    for number, data in json_lines(p, what="events file", error=InterchangeError,
                                   comments=True):
        try:
            records.append(EventRecord.model_validate(data))
        except ValidationError as err:
            first = err.errors()[0]
            where = ".".join(str(x) for x in first["loc"]) or "line"
            raise InterchangeError(f"{p}:{number}: {where}: {first['msg']}") from None
    return records
