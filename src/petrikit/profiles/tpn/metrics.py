"""Timing metrics of a reproduction (thesis 5.2).

``ETE_i = (t_i - t_0) - (t'_i - t'_0)`` (eq. 5.1) and
``IETE_i = ETE_i - ETE_(i-1)`` (eq. 5.2), where ``t`` are the reproduction's
event times and ``t'`` the demonstration's.

>>> [round(float(v), 6) for v in ete([0.0, 1.0, 2.0], [10.0, 11.1, 12.0])]
[0.0, 0.1, 0.0]
>>> [round(float(v), 6) for v in iete([0.0, 1.0, 2.0], [10.0, 11.1, 12.0])]
[0.1, -0.1]
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from petrikit.errors import InterchangeError
from petrikit.extras import require

__all__ = ["delays", "ete", "iete", "midi_onsets", "summary"]


def _pair(demo: Sequence[float], repro: Sequence[float]) -> tuple[npt.NDArray[np.float64],
                                                                  npt.NDArray[np.float64]]:
    d = np.asarray(demo, dtype=float)
    r = np.asarray(repro, dtype=float)
    if d.shape != r.shape or d.ndim != 1:
        raise ValueError(f"the demonstration has {d.size} events, the reproduction {r.size}: "
                         "ETE compares event by event")
    if d.size == 0:
        raise ValueError("no events to compare")
    return d, r


def ete(demo: Sequence[float], repro: Sequence[float]) -> npt.NDArray[np.float64]:
    """Event time errors (eq. 5.1), seconds; the first is 0."""
    d, r = _pair(demo, repro)
    out: npt.NDArray[np.float64] = (r - r[0]) - (d - d[0])
    return out


def iete(demo: Sequence[float], repro: Sequence[float]) -> npt.NDArray[np.float64]:
    """Inter-event time errors (eq. 5.2), seconds; one fewer than the events."""
    return np.diff(ete(demo, repro))


def summary(values: npt.ArrayLike) -> dict[str, float]:
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {"mean": 0.0, "std": 0.0}
    return {"mean": float(v.mean()), "std": float(v.std())}


def delays(dispatches: Sequence[object], groups: Mapping[str, str] | None = None
           ) -> dict[str, dict[str, float]]:
    """Per component: mean and std of actual minus commanded duration (seconds).

    ``groups`` pools components under one name, as the thesis's Table 5.1 pools the
    fingers as "hand" (``{"finger1": "hand", ...}``); components not named keep theirs.
    """
    per: dict[str, list[float]] = {}
    for d in dispatches:
        end, start = getattr(d, "end", None), getattr(d, "start", 0.0)
        if end is None or getattr(d, "status", "done") != "done":
            continue
        symbol = d.symbol  # type: ignore[attr-defined]
        name = (groups or {}).get(symbol.component, symbol.component)
        per.setdefault(name, []).append(end - start - symbol.duration)
    return {c: summary(v) for c, v in per.items()}


def midi_onsets(path: str | pathlib.Path) -> list[float]:
    """Note-on times (seconds) of a MIDI file, read with mido."""
    mido = require("mido", extra="robot", purpose="reading a MIDI file")

    try:
        mid = mido.MidiFile(str(path))
    except (OSError, EOFError, ValueError) as err:
        raise InterchangeError(f"cannot read MIDI file {path}: {err}") from None
    t = 0.0
    out = []
    for msg in mid:
        t += msg.time
        if msg.type == "note_on" and msg.velocity > 0:
            out.append(t)
    return out
