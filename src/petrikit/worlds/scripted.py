"""A scripted teacher for demonstrations with a known truth: each component follows a
script of moves (at constant speed, to a goal, over a duration) and waits, with timing
jitter and sensor noise drawn from a seed.  Tests and benchmarks of learning from
several demonstrations use it, because the durations it was told are known.

>>> script = {"arm": [("move", (1.0, 0.0), 0.5, (0.0, 0.2)), ("wait", 0.4),
...                    ("move", (0.0, 0.0), 0.5)]}
>>> demo = perform(script, seed=1, jitter=0.0, noise=0.0)
>>> demo.dimensions, round(float(demo.components["arm"][:, 1].max()), 3)
({'arm': ['x0', 'x1']}, 0.2)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from petrikit.io.demo import Demonstration

__all__ = ["Step", "perform"]

Step = tuple[Any, ...]
"""``("move", goal, duration)``, ``("move", goal, duration, bulge)`` or ``("wait",
duration)``; a goal (and a bulge) may be a tuple.  A bulge bends a move: it is added
to the straight path as ``bulge * sin(pi * s)`` (``s`` from 0 to 1 along the move), so a
curved move starts and ends where the straight one does."""


def perform(script: Mapping[str, Sequence[Step]], *, seed: int, jitter: float = 0.03,
            noise: float = 0.0001, rate: float = 100.0, start: float = 0.2,
            tail: float = 0.3, origin: Mapping[str, float] | None = None,
            smooth: bool = False) -> Demonstration:
    """One demonstration of ``script``: every duration is multiplied by a factor drawn
    from N(1, ``jitter``) (at least 0.2), positions get N(0, ``noise``) sensor noise.
    Every component starts at ``start`` s from ``origin`` (default 0).  Moves go at
    constant speed, or with ``smooth`` along a minimum-jerk profile (a bell-shaped
    speed, as human and robot arms move), whose slow end a segmenter cuts short."""
    rng = np.random.default_rng(seed)
    plans: dict[str, tuple[np.ndarray, list[tuple[float, float, np.ndarray, np.ndarray,
                                                 np.ndarray]]]] = {}
    for c, steps in script.items():
        first = next((s[1] for s in steps if s[0] == "move"), 0.0)
        width = np.atleast_1d(np.asarray(first, dtype=float)).shape
        here = np.atleast_1d(np.asarray((origin or {}).get(c, np.zeros(width)), dtype=float))
        segments = []
        t = start
        for step in steps:
            kind = step[0]
            duration = float(step[2] if kind == "move" else step[1])
            duration *= max(0.2, 1.0 + jitter * float(rng.normal()))
            if kind == "move":
                goal = np.atleast_1d(np.asarray(step[1], dtype=float))
                bulge = np.atleast_1d(np.asarray(step[3] if len(step) > 3 else 0.0,
                                                 dtype=float)) * np.ones_like(goal)
                segments.append((t, t + duration, here, goal, bulge))
                here = goal
            elif kind != "wait":
                raise ValueError(f"a step is 'move' or 'wait', got {kind!r}")
            t += duration
        plans[c] = (here, segments)
    end = max([seg[-1][1] for _, seg in plans.values() if seg] + [start]) + tail
    grid = np.round(np.arange(0.0, end, 1.0 / rate), 9)
    components, dims = {}, {}
    for c, (last, segments) in plans.items():
        first_point = segments[0][2] if segments else last
        x = np.tile(first_point, (len(grid), 1))
        for t0, t1, a, b, bulge in segments:
            s = np.clip((grid - t0) / (t1 - t0), 0.0, 1.0)[:, None]
            if smooth:
                s = s ** 3 * (10.0 - 15.0 * s + 6.0 * s ** 2)
            after = grid >= t0
            x[after] = (a + s * (b - a) + bulge * np.sin(np.pi * s))[after]
        components[c] = x + rng.normal(0.0, noise, size=x.shape)
        dims[c] = ["x"] if x.shape[1] == 1 else [f"x{k}" for k in range(x.shape[1])]
    return Demonstration(grid, components, dims)
