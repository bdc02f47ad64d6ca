"""Demonstrations recorded as ROS 1 or ROS 2 bags (and MCAP), read with rosbags.

Each component is one topic and the message fields that make up its
trajectory, e.g. ``{"arm": ("/arm/position", ["x", "y", "z"]),
"finger": ("/hand/joint_states", ["position[0]"])}``.  Topics are sampled at
their own instants; the demonstration puts them on one clock by linear
interpolation over the time all topics cover, at ``rate`` samples per second
(default: the fastest topic's mean rate).  The ``ros`` extra brings rosbags.
"""

from __future__ import annotations

import math
import pathlib
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from petrikit.errors import InterchangeError
from petrikit.io.demo import Demonstration

__all__ = ["load_bag", "parse_component_spec"]

_STEP = re.compile(r"([A-Za-z_]\w*)((?:\[\d+\])*)")


def parse_component_spec(text: str) -> tuple[str, str, list[str]]:
    """``"arm=/arm/position:x,y,z"`` -> ``("arm", "/arm/position", ["x", "y", "z"])``."""
    name, eq, rest = text.partition("=")
    topic, colon, fields = rest.partition(":")
    if not eq or not colon or not name.strip() or not topic.strip() or not fields.strip():
        raise InterchangeError(f"{text!r}: write COMPONENT=TOPIC:FIELD[,FIELD...], e.g. "
                               "arm=/arm/position:x,y,z")
    return name.strip(), topic.strip(), [f.strip() for f in fields.split(",") if f.strip()]


def _declared_fields(msg: Any) -> frozenset[str]:
    """The field names a message's type declares (rosbags' types are dataclasses)."""
    import dataclasses

    if dataclasses.is_dataclass(msg) and not isinstance(msg, type):
        return frozenset(f.name for f in dataclasses.fields(msg))
    slots = getattr(type(msg), "__slots__", ())
    return frozenset(n for n in slots if not n.startswith("_"))


def _field(msg: Any, path: str, where: str) -> float:
    value = msg
    for part in path.split("."):
        m = _STEP.fullmatch(part)
        if m is None:
            raise InterchangeError(f"{where}: {path!r} is not a field path (like pose.x or "
                                   "position[0])")
        name = m.group(1)
        if name not in _declared_fields(value):
            # only the message type's own fields: a path like __init__.__globals__ must
            # not walk into Python's objects (and an error must not print them)
            raise InterchangeError(f"{where}: the message has no field {path!r}")
        try:
            value = getattr(value, name)
            for index in re.findall(r"\[(\d+)\]", m.group(2)):
                value = value[int(index)]
        except (AttributeError, IndexError, TypeError):
            raise InterchangeError(f"{where}: the message has no field {path!r}") from None
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InterchangeError(f"{where}: field {path!r} is not a number (a "
                               f"{type(value).__name__})")
    number = float(value)
    if not np.isfinite(number):
        raise InterchangeError(f"{where}: field {path!r} is {number}")
    return number


MAX_SAMPLES = 20_000_000
"""The most samples the common clock may have: at 1 kHz, five and a half hours."""


def load_bag(path: str | pathlib.Path,
             components: Mapping[str, tuple[str, Sequence[str]]], *,
             rate: float | None = None) -> Demonstration:
    """Read the components' trajectories from a bag (see the module docs)."""
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        raise InterchangeError("reading ROS bags needs rosbags: pip install 'petrikit[ros]'") \
            from None
    if not components:
        raise InterchangeError("name at least one component: COMPONENT=TOPIC:FIELDS")
    p = pathlib.Path(path)
    if not p.exists():
        raise InterchangeError(f"no such bag: {p}")
    series: dict[str, tuple[list[float], list[list[float]]]] = {c: ([], []) for c in components}
    try:
        with AnyReader([p]) as reader:
            topics = {c.topic: c for c in reader.connections}
            wanted: dict[str, list[str]] = {}
            for comp, (topic, _fields) in components.items():
                if topic not in topics:
                    raise InterchangeError(f"{p}: no topic {topic!r} (topics: "
                                           f"{', '.join(sorted(topics))})")
                wanted.setdefault(topic, []).append(comp)
            conns = [topics[t] for t in wanted]
            for conn, stamp, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                for comp in wanted[conn.topic]:
                    fields = components[comp][1]
                    where = f"{p}: {conn.topic} at {stamp} ns"
                    times, rows = series[comp]
                    times.append(stamp * 1e-9)
                    rows.append([_field(msg, f, where) for f in fields])
    except InterchangeError:
        raise
    except Exception as err:  # noqa: BLE001 - rosbags raises many kinds for broken bags
        raise InterchangeError(f"cannot read bag {p}: {type(err).__name__}: {err}") from None
    for comp, (times, _rows) in series.items():
        if len(times) < 2:
            raise InterchangeError(f"{p}: component {comp!r} has {len(times)} message(s); a "
                                   "trajectory needs at least two")
    start = max(s[0][0] for s in series.values())
    end = min(s[0][-1] for s in series.values())
    if end <= start:
        raise InterchangeError(f"{p}: the topics do not overlap in time, so there is no common "
                               "clock")
    if rate is None:
        rate = max((len(t) - 1) / (t[-1] - t[0]) for t, _ in series.values())
    elif not (isinstance(rate, int | float) and math.isfinite(rate) and rate > 0):
        raise InterchangeError(f"rate={rate!r}: give a sampling rate above 0 (samples per "
                               "second)")
    samples = (end - start) * rate + 1
    widest = max(len(f) for _t, f in components.values())
    if samples > MAX_SAMPLES:
        raise InterchangeError(
            f"{p}: {rate:g} samples per second over {end - start:g} s makes "
            f"{samples:,.0f} samples per dimension ({samples * widest * 8 / 2**30:,.1f} GiB "
            f"for a component of {widest}); the most is {MAX_SAMPLES:,}: give a lower --rate")
    grid = np.arange(start, end + 0.5 / rate, 1.0 / rate)
    grid = grid[grid <= end]
    out = {}
    for comp, (times, rows) in series.items():
        t = np.asarray(times)
        x = np.asarray(rows)
        order = np.argsort(t, kind="stable")
        out[comp] = np.stack([np.interp(grid, t[order], x[order, k])
                              for k in range(x.shape[1])], axis=1)
    return Demonstration(grid - start, out, {c: list(f) for c, (_t, f) in components.items()})
