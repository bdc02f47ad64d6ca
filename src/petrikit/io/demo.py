"""Demonstration files: one trajectory per robot component on a common clock.

CSV layout: a header row, a ``time`` column in seconds, then one column per
component dimension named ``<component>.<dimension>``::

    time,arm.x,arm.y,arm.z,finger1.q
    0.00,0.10,0.20,0.30,0.0
    0.01,0.10,0.21,0.30,0.0

Every row is one sample of every component; time must increase.
"""

from __future__ import annotations

import csv
import math
import pathlib
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from petrikit.errors import InterchangeError, MissingFileError

__all__ = ["Demonstration", "load_csv", "save_csv"]


@dataclass
class Demonstration:
    """One trajectory per component on a common clock.  ``clock`` is ``"sampled"`` (a
    fixed rate, as sensors record) or ``"events"`` (a sample at each event, as a MIDI
    performance gives: no rate to compare when demonstrations are merged)."""

    times: npt.NDArray[np.float64]
    components: dict[str, npt.NDArray[np.float64]]      # component -> (samples, dims)
    dimensions: dict[str, list[str]]
    clock: Literal["sampled", "events"] = "sampled"


def load_csv(path: str | pathlib.Path) -> Demonstration:
    """Read a demonstration CSV (see the module docs); errors name file, line and column."""
    p = pathlib.Path(path)
    try:
        with p.open(newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            try:
                rows = list(reader)
            except csv.Error as err:    # e.g. a field over the module's 128 KiB limit
                raise InterchangeError(f"{p}:{reader.line_num}: not CSV: {err}") from None
    except FileNotFoundError:
        raise MissingFileError(p, "demonstration file") from None
    except OSError as err:
        raise InterchangeError(f"cannot read {p}: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise InterchangeError(f"{p} is not UTF-8 text") from None
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise InterchangeError(f"{p}: the file is empty (need a header row and samples)")
    header = [h.strip() for h in rows[0]]
    if not header or header[0] != "time":
        raise InterchangeError(f"{p}:1: the first column must be 'time', got "
                               f"{header[0] if header else 'nothing'!r}")
    dims: dict[str, list[str]] = {}
    for col, name in enumerate(header[1:], start=2):
        comp, dot, dim = name.partition(".")
        if not dot or not comp or not dim:
            raise InterchangeError(f"{p}:1: column {col} is {name!r}; name it "
                                   "<component>.<dimension>, e.g. arm.x")
        if dim in dims.get(comp, []):
            raise InterchangeError(f"{p}:1: column {name!r} appears twice")
        dims.setdefault(comp, []).append(dim)
    if not dims:
        raise InterchangeError(f"{p}:1: no component columns after 'time'")
    data = np.empty((len(rows) - 1, len(header)), dtype=float)
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InterchangeError(f"{p}:{i}: {len(row)} values, the header has {len(header)}")
        for j, cell in enumerate(row):
            text = cell.strip()
            try:
                value = float(text)
            except ValueError:
                raise InterchangeError(f"{p}:{i}: column {header[j]!r}: {text!r} is not a "
                                       "number" + (" (the sample is missing)" if not text
                                                   else "")) from None
            if not math.isfinite(value):
                raise InterchangeError(f"{p}:{i}: column {header[j]!r}: {text!r} is not a "
                                       "finite number")
            data[i - 2, j] = value
    if len(data) < 2:
        raise InterchangeError(f"{p}: a demonstration needs at least two samples, got "
                               f"{len(data)}")
    times = data[:, 0]
    back = np.flatnonzero(np.diff(times) <= 0)
    if len(back):
        k = int(back[0])
        raise InterchangeError(f"{p}:{k + 3}: time goes backwards or stands still "
                               f"({times[k]} then {times[k + 1]})")
    components: dict[str, npt.NDArray[np.float64]] = {}
    col = 1
    for comp, names in dims.items():
        idx = [header.index(f"{comp}.{d}") for d in names]
        components[comp] = data[:, idx]
        col += len(names)
    return Demonstration(times, components, dims)


def save_csv(demo: Demonstration, path: str | pathlib.Path) -> None:
    """Write ``demo`` in the layout :func:`load_csv` reads (values as Python prints
    them, so that they read back exactly), replacing the file atomically."""
    from petrikit.io.atomic import write_text

    columns = [(c, k) for c, names in demo.dimensions.items() for k in range(len(names))]
    header = ["time", *(f"{c}.{demo.dimensions[c][k]}" for c, k in columns)]
    lines = [",".join(header)]
    table = np.column_stack([demo.times, *(demo.components[c][:, k] for c, k in columns)])
    lines.extend(",".join(repr(float(v)) for v in row) for row in table.tolist())
    write_text(pathlib.Path(path), "\n".join(lines) + "\n")

