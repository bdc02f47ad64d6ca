"""A scripted teacher for demonstrations with a known truth: each component follows a
script of moves (at constant speed, to a goal, over a duration) and waits, with timing
jitter and sensor noise drawn from a seed.  Tests and benchmarks of learning from
several demonstrations use it, because the durations it was told are known.

>>> script = {"arm": [("move", 1.0, 0.5), ("wait", 0.4), ("move", 0.0, 0.5)]}
>>> demo = perform(script, seed=1, jitter=0.0)
>>> demo.times[-1] > 1.4, sorted(demo.components)
(True, ['arm'])
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from petrikit.io.demo import Demonstration

__all__ = ["Step", "perform"]

Step = tuple[str, float, float] | tuple[str, float]
"""``("move", goal, duration)`` or ``("wait", duration)``; a goal may be a tuple."""


def perform(script: Mapping[str, Sequence[Step]], *, seed: int, jitter: float = 0.03,
            noise: float = 0.0001, rate: float = 100.0, start: float = 0.2,
            tail: float = 0.3, origin: Mapping[str, float] | None = None) -> Demonstration:
    """One demonstration of ``script``: every duration is multiplied by a factor drawn
    from N(1, ``jitter``) (at least 0.2), positions get N(0, ``noise``) sensor noise.
    Every component starts at ``start`` s from ``origin`` (default 0)."""
    rng = np.random.default_rng(seed)
    knots: dict[str, tuple[list[float], list[np.ndarray]]] = {}
    for c, steps in script.items():
        first = next((s[1] for s in steps if s[0] == "move"), 0.0)
        here = np.atleast_1d(np.asarray((origin or {}).get(c, np.zeros_like(
            np.atleast_1d(np.asarray(first, dtype=float)))), dtype=float))
        times, points = [0.0, start], [here, here]
        t = start
        for step in steps:
            kind = step[0]
            duration = float(step[-1]) * max(0.2, 1.0 + jitter * float(rng.normal()))
            t += duration
            if kind == "move":
                here = np.atleast_1d(np.asarray(step[1], dtype=float))
            elif kind != "wait":
                raise ValueError(f"a step is 'move' or 'wait', got {kind!r}")
            times.append(t)
            points.append(here)
        knots[c] = (times, points)
    end = max(ts[-1] for ts, _ in knots.values()) + tail
    grid = np.round(np.arange(0.0, end, 1.0 / rate), 9)
    components, dims = {}, {}
    for c, (ts, ps) in knots.items():
        arr = np.asarray(ps)
        cols = [np.interp(grid, ts, arr[:, k]) for k in range(arr.shape[1])]
        x = np.stack(cols, axis=1)
        components[c] = x + rng.normal(0.0, noise, size=x.shape)
        dims[c] = ["x"] if arr.shape[1] == 1 else [f"x{k}" for k in range(arr.shape[1])]
    return Demonstration(grid, components, dims)
