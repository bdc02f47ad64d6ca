"""Movement primitives: a move symbol's demonstrated shape as a Dynamic Movement
Primitive (thesis 2.3.2), so that it can be reproduced over another duration and toward
another goal.

The DMPs are `movement-primitives`' (DFKI's ``movement_primitives.dmp.DMP``: the
forcing term of each dimension a weighted sum of ``WEIGHTS`` Gaussian basis functions of
the phase, ``alpha_y = 25``, ``beta_y = 6.25``, with its ``smooth_scaling``, which
interpolates between the demonstrated and the new goal's scaling).  Its forcing term is
not scaled by the distance to the goal, so a new goal keeps the demonstrated bends and
moves the end: the shape a teacher would draw to a goal a little further on.  A DMP has
not quite converged when its duration is up; :func:`rollout` blends the rest in with a
minimum-jerk weight, so that a move ends at its goal.

A :class:`Shape` lives in the place's annotations, so it goes wherever the net goes
(``fmt``, ``convert``, PNML): ``dmp_weights`` (dimension after dimension) and
``dmp_start`` (the demonstrated start).

>>> import numpy as np
>>> t = np.linspace(0.0, 1.0, 101)
>>> curve = np.stack([t, 0.3 * np.sin(np.pi * t)], axis=1)      # a bow from (0,0) to (1,0)
>>> shape = fit(t, curve)
>>> times, path = rollout(shape, start=curve[0], goal=curve[-1], duration=1.0)
>>> bool(rms(path, curve) < 0.02), bool(rms(straight(curve[0], curve[-1], len(t)), curve) > 0.2)
(True, True)
>>> Shape.from_annotations(shape.annotations()) == shape
True
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.errors import PrimitiveError
from petrikit.extras import require

__all__ = ["MIN_SAMPLES", "WEIGHTS", "Shape", "average", "fit", "rms", "rollout",
           "straight"]

WEIGHTS = 10
"""Basis functions per dimension: enough for a move with a bend or two."""

MIN_SAMPLES = 5
"""A segment with fewer samples has no shape worth learning."""

Vector = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Shape:
    """A learned DMP: ``weights`` (dims, WEIGHTS) and the demonstrated start."""

    weights: tuple[tuple[float, ...], ...]
    start: tuple[float, ...]

    @property
    def dims(self) -> int:
        return len(self.weights)

    def annotations(self) -> dict[str, tuple[float, ...]]:
        return {"dmp_weights": tuple(w for row in self.weights for w in row),
                "dmp_start": self.start}

    @classmethod
    def from_annotations(cls, info: Mapping[str, Any]) -> Shape | None:
        """The shape stored on a place, ``None`` when there is none; a malformed one is
        a :class:`~petrikit.errors.PrimitiveError` that names the problem."""
        weights, start = info.get("dmp_weights"), info.get("dmp_start")
        if weights is None and start is None:
            return None
        if not isinstance(weights, tuple | list) or not isinstance(start, tuple | list):
            raise PrimitiveError("a DMP needs both dmp_weights and dmp_start, as tuples")
        try:
            flat = [_number(w) for w in weights]
            start = [_number(s) for s in start]
        except (TypeError, ValueError, OverflowError):
            raise PrimitiveError("dmp_weights and dmp_start must hold numbers only") from None
        dims = len(start)
        if dims == 0 or len(flat) != dims * WEIGHTS:
            raise PrimitiveError(f"dmp_weights has {len(flat)} numbers; a DMP of {dims} "
                             f"dimensions has {dims * WEIGHTS}")
        if not all(math.isfinite(w) for w in flat + [float(s) for s in start]):
            raise PrimitiveError("a DMP weight or start is not a finite number")
        rows = tuple(tuple(flat[k * WEIGHTS:(k + 1) * WEIGHTS]) for k in range(dims))
        return cls(rows, tuple(float(s) for s in start))


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(value)
    return float(value)


def _dmp(dims: int, duration: float, dt: float) -> Any:
    dmp = require("movement_primitives.dmp", extra="robot",
                  purpose="a movement primitive (DMP)")
    return dmp.DMP(n_dims=dims, execution_time=duration, dt=dt, n_weights_per_dim=WEIGHTS,
               smooth_scaling=True)


def fit(times: npt.ArrayLike, samples: npt.ArrayLike) -> Shape:
    """The DMP of one demonstrated segment (``samples``: one row per time)."""
    t = np.asarray(times, dtype=float)
    y = np.asarray(samples, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if len(t) < MIN_SAMPLES or len(t) != len(y):
        raise PrimitiveError(f"a DMP needs at least {MIN_SAMPLES} samples, one per time "
                         f"(got {len(t)} times, {len(y)} samples)")
    t = t - t[0]
    dmp = _dmp(y.shape[1], float(t[-1]), float(np.median(np.diff(t))))
    dmp.imitate(t, y)
    weights = np.asarray(dmp.get_weights(), dtype=float).reshape(y.shape[1], WEIGHTS)
    return Shape(tuple(tuple(float(w) for w in row) for row in weights),
                 tuple(float(v) for v in y[0]))


def average(shapes: Sequence[Shape]) -> Shape:
    """The mean of the weights (and starts) of aligned segments' shapes (exactly rounded
    sums, so the order does not matter)."""
    if not shapes or len({s.dims for s in shapes}) != 1:
        raise PrimitiveError("average needs shapes of one number of dimensions")

    def mean(values: Sequence[float]) -> float:
        return math.fsum(values) / len(values)

    weights = tuple(tuple(mean([s.weights[k][j] for s in shapes]) for j in range(WEIGHTS))
                    for k in range(shapes[0].dims))
    return Shape(weights, tuple(mean([s.start[k] for s in shapes])
                                for k in range(shapes[0].dims)))


def rollout(shape: Shape, *, start: npt.ArrayLike, goal: npt.ArrayLike, duration: float,
            dt: float = 0.001) -> tuple[Vector, Vector]:
    """Times and positions of the shape from ``start`` to ``goal`` in ``duration``."""
    if not (math.isfinite(duration) and duration > 0):
        raise PrimitiveError(f"a DMP runs for a positive duration, got {duration!r}")
    dmp = _dmp(shape.dims, duration, min(dt, duration / 4))
    dmp.set_weights(np.asarray(shape.weights, dtype=float).ravel())
    dmp.configure(start_y=np.asarray(start, dtype=float), goal_y=np.asarray(goal, dtype=float))
    t, y = dmp.open_loop()
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    # a DMP is still converging when its duration is up (the attractor's tail): blend the
    # rest in with a minimum-jerk weight, so that the move ends at its goal, at rest
    s = (t - t[0]) / (t[-1] - t[0]) if t[-1] > t[0] else np.ones_like(t)
    blend = s ** 3 * (10.0 - 15.0 * s + 6.0 * s ** 2)
    y = y + blend[:, None] * (np.asarray(goal, dtype=float) - y[-1])
    return t, y


def straight(start: npt.ArrayLike, goal: npt.ArrayLike, samples: int) -> Vector:
    """The straight move (at constant speed) from ``start`` to ``goal``."""
    s = np.linspace(0.0, 1.0, samples)[:, None]
    a, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    out: Vector = a + s * (b - a)
    return out


def rms(path: npt.ArrayLike, reference: npt.ArrayLike) -> float:
    """Root-mean-square distance between two paths, compared at equal fractions of
    their durations (the longer is resampled to the shorter's length)."""
    p, r = np.asarray(path, dtype=float), np.asarray(reference, dtype=float)
    p, r = (p[:, None] if p.ndim == 1 else p), (r[:, None] if r.ndim == 1 else r)
    n = min(len(p), len(r))

    def resample(x: Vector) -> Vector:
        u = np.linspace(0.0, 1.0, len(x))
        return np.stack([np.interp(np.linspace(0.0, 1.0, n), u, x[:, k])
                         for k in range(x.shape[1])], axis=1)

    return float(np.sqrt(np.mean(np.sum((resample(p) - resample(r)) ** 2, axis=1))))
