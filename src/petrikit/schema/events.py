"""External events in a JSON-lines file, one occurrence per line::

    {"time": 5.0, "event": "press"}
    {"time": 9.0, "event": "reading", "payload": {"celsius": 82.0}}
"""

from __future__ import annotations

import math
import pathlib

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from petrikit.errors import InterchangeError, MissingFileError
from petrikit.schema.jsonin import JSONInputError, loads_json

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
    try:
        lines = p.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise MissingFileError(p, "events file") from None
    except OSError as err:
        raise InterchangeError(f"cannot read events file {p}: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise InterchangeError(f"events file {p} is not UTF-8 text") from None
    records = []
    for number, line in enumerate(lines, start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            data = loads_json(line)
        except JSONInputError as err:
            raise InterchangeError(f"{p}:{number}: {err}") from None
        try:
            records.append(EventRecord.model_validate(data))
        except ValidationError as err:
            first = err.errors()[0]
            where = ".".join(str(x) for x in first["loc"]) or "line"
            raise InterchangeError(f"{p}:{number}: {where}: {first['msg']}") from None
    return records
