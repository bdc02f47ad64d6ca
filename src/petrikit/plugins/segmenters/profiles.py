"""Where a move really starts and ends: a speed profile fitted to its samples.

The thesis's state machine (``velocity``) starts a move at the last sample before a step
exceeds ``Tgo``, a fraction of the largest step in the recording.  A move whose speed
rises slowly, as a human arm's or a minimum-jerk planner's does, crosses it late: with
``Tgo`` at a tenth of the largest step, a 0.78 s minimum-jerk move among faster ones is
found 170 ms late and ends 150 ms early.  The lag depends on the move's speed against
the fastest in the recording, so it differs from move to move, and averaging several
demonstrations cannot take it out.

A profile fit recovers the start.  A move from ``x0`` to ``x1`` over ``[t0, t0 + T]``
follows ``x0 + S(u) (x1 - x0)`` with ``u = (t - t0) / T`` and ``S`` one of the
:data:`PROFILES`.  Between 10 % and 90 % of the way, ``S^-1`` of a sample's progress is
linear in time, so ``t0`` and ``T`` come from one weighted linear regression, and the
levels ``x0`` and ``x1`` from a linear least-squares fit over the whole window; three
rounds of both converge.  A fit counts only where it explains the samples to within
their noise (:func:`fit_moves`); otherwise the segmenter keeps its thresholds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ["PROFILES", "MoveFit", "fit_moves", "noise_level"]

Floats = npt.NDArray[np.float64]


def _trapezoid(ramp: float) -> Callable[[Floats], Floats]:
    """Accelerate for ``ramp`` of the time, cruise, decelerate for as long."""
    def shape(u: Floats) -> Floats:
        v = 1.0 / (1.0 - ramp)                   # cruise speed, in ranges per duration
        a = v / ramp
        rise = 0.5 * a * u * u
        cruise = 0.5 * a * ramp * ramp + v * (u - ramp)
        fall = 1.0 - 0.5 * a * (1.0 - u) ** 2
        return np.where(u < ramp, rise, np.where(u <= 1.0 - ramp, cruise, fall))
    return shape


PROFILES: dict[str, Callable[[Floats], Floats]] = {
    "constant-speed": lambda u: u,
    "trapezoid-0.1": _trapezoid(0.1),
    "trapezoid-0.25": _trapezoid(0.25),
    "trapezoid-0.4": _trapezoid(0.4),
    "minimum-jerk": lambda u: u ** 3 * (10.0 - 15.0 * u + 6.0 * u * u),
}
"""Progress ``S(u)`` from 0 to 1 over a move, for ``u`` from 0 to 1: constant speed,
trapezoidal speeds (accelerating for a tenth, a quarter and two fifths of the move) and
the minimum-jerk profile (Flash and Hogan), whose bell-shaped speed arms follow."""

_GRID = np.linspace(0.0, 1.0, 4001)
_NAMES = list(PROFILES)
# every profile's table on one axis, profile k's progress shifted by 2k, so that one
# np.interp call reads all of them (each table rises from 2k to 2k + 1)
_VALUES = np.concatenate([PROFILES[name](_GRID) + 2 * k for k, name in enumerate(_NAMES)])
_SLOPES = np.concatenate([np.gradient(PROFILES[name](_GRID), _GRID) for name in _NAMES])
_U = np.concatenate([_GRID + 2 * k for k in range(len(_NAMES))])


@dataclass(frozen=True, slots=True)
class MoveFit:
    """A fitted move: its profile, start, end, goal (the level it settles at) and the
    root-mean-square residual over its window."""

    profile: str
    start: float
    end: float
    goal: tuple[float, ...]
    rms: float


def noise_level(samples: Floats, still: npt.NDArray[np.bool_]) -> float:
    """The sensor noise's standard deviation, from the second differences of the samples
    where the component stands still (white noise of deviation s gives second
    differences of deviation s * sqrt(6); the median keeps a slow move's tail out)."""
    if len(samples) < 3:
        return 0.0
    second = np.abs(samples[2:] - 2.0 * samples[1:-1] + samples[:-2])
    inside = still[1:-1] & still[2:] & still[:-2]
    values = second[inside] if inside.sum() >= 8 else second
    return float(np.median(values) / (0.6745 * np.sqrt(6.0)))


def fit_moves(times: Floats, x: Floats, x0: Floats, x1: Floats,
              profiles: list[str] | None = None, rounds: int = 3) -> list[MoveFit]:
    """Fit each of ``profiles`` (default all) to one move's window (``times``, samples
    ``x`` as rows, one column per dimension), starting from the levels ``x0`` before it
    and ``x1`` after it.  A profile is left out where the samples do not determine a
    move: fewer than three between 10 % and 90 % of the way, or no progress.  All
    profiles are fitted at once, in arrays of one row each."""
    rows = np.array([_NAMES.index(name) for name in (profiles or _NAMES)])
    shift = 2.0 * rows[:, None]
    n = len(times)
    first = np.tile(np.asarray(x0, dtype=float), (len(rows), 1))       # (profiles, dims)
    last = np.tile(np.asarray(x1, dtype=float), (len(rows), 1))
    ok = np.ones(len(rows), dtype=bool)
    start = np.zeros(len(rows))
    rate = np.ones(len(rows))
    residual = np.zeros((len(rows), n, x.shape[1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(rounds):
            span = last - first
            size = np.einsum("pd,pd->p", span, span)
            progress = (np.einsum("nd,pd->pn", x, span)
                        - np.einsum("pd,pd->p", first, span)[:, None]) / size[:, None]
            middle = (progress >= 0.1) & (progress <= 0.9)
            ok &= (size > 0) & (middle.sum(axis=1) >= 3)
            u = np.interp(np.clip(progress, 0.0, 1.0) + shift, _VALUES, _U) - shift
            weight = np.where(middle, np.interp(u + shift, _U, _SLOPES) ** 2, 0.0)
            total = weight.sum(axis=1)
            mean_t = weight @ times / total
            mean_u = (weight * u).sum(axis=1) / total
            dt = times[None, :] - mean_t[:, None]
            spread = (weight * dt * dt).sum(axis=1)
            rate = (weight * dt * (u - mean_u[:, None])).sum(axis=1) / spread     # 1 / T
            ok &= (spread > 0) & (rate > 0)
            start = mean_t - mean_u / rate
            position = np.clip((times[None, :] - start[:, None]) * rate[:, None], 0.0, 1.0)
            shape = np.interp(position + shift, _U, _VALUES) - shift
            # least-squares levels for x ~ x0 (1 - S) + x1 S, one 2 x 2 system a profile
            rest = 1.0 - shape
            a, b, c = (rest * rest).sum(1), (rest * shape).sum(1), (shape * shape).sum(1)
            det = a * c - b * b
            ok &= det > 1e-9 * (a + c) ** 2
            pr, ps = rest @ x, shape @ x                                 # (profiles, dims)
            first = (c[:, None] * pr - b[:, None] * ps) / det[:, None]
            last = (a[:, None] * ps - b[:, None] * pr) / det[:, None]
            residual = x[None] - rest[:, :, None] * first[:, None] - shape[:, :, None] * last[:, None]
            ok &= np.isfinite(start) & np.isfinite(rate)
            first, last = np.where(ok[:, None], first, 0.0), np.where(ok[:, None], last, 1.0)
    rms = np.sqrt((residual * residual).mean(axis=(1, 2)))
    return [MoveFit(_NAMES[r], float(start[k]), float(start[k] + 1.0 / rate[k]),
                    tuple(float(v) for v in last[k]), float(rms[k]))
            for k, r in enumerate(rows) if ok[k]]
