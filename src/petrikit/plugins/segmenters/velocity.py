"""The thesis's segmenter (section 4.4): a moving/stopped state machine with hysteresis.

``Tgo`` and ``Tstop`` are fractions of the largest distance between two
successive samples: the component counts as moving once a step exceeds
``Tgo`` and as stopped once a step falls below ``Tstop`` (``Tstop < Tgo``).
A *move* symbol runs from the last sample before the switch to moving to the
last sample before the switch back (its goal is that sample); a *wait*
symbol runs between the two in the other direction.  Then, with ``profile`` (by
default ``"auto"``), each move's start, end and goal are those of a speed profile
fitted to its samples (:mod:`petrikit.plugins.segmenters.profiles`), where one
explains them to within their noise: the thresholds find a slowly starting move late.
``profile="thresholds"`` keeps the thesis's switching samples.  No symbol is made for
the initial -> moving and stopped -> end switches, so a stream starts and
ends with a move; a component that never moves gives an empty stream.

Two filtration stages follow: waits shorter than ``min_wait`` are dropped and
their neighbours merged when they have the same primitive; then a move whose
goal is closer than ``min_goal_distance`` to the previous move's goal is
dropped, and its neighbours merged likewise.  A merged symbol keeps the
start of the earlier symbol and the end and goal of the later one.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field, model_validator

from petrikit.errors import PluginError
from petrikit.plugins.segmenters.profiles import MoveFit, fit_moves, noise_level
from petrikit.plugins.specs import PluginOptions
from petrikit.symbols import WAIT, Symbol

__all__ = ["MOVE", "VelocityOptions", "VelocitySegmenter", "check_trajectory"]

MOVE = "move"
NOISE_STEP = 5.0
"""``Tgo`` is at least this many times the deviation of a step made of sensor noise
alone (``sqrt(2 D)`` times the noise's, in ``D`` dimensions): in one dimension, noise
passes it about once in two million samples."""


class VelocityOptions(PluginOptions):
    go: float = Field(0.1, gt=0, lt=1, description="Tgo as a fraction of the largest step")
    stop: float = Field(0.07, gt=0, lt=1, description="Tstop as a fraction of the largest step")
    min_wait: float = Field(0.1, ge=0, description="waits shorter than this (s) are dropped")
    min_goal_distance: float = Field(0.0, ge=0, description="moves whose goal is closer than "
                                     "this to the previous goal are dropped")
    profile: Literal["auto", "thresholds", "constant-speed", "trapezoid-0.1", "trapezoid-0.25",
                     "trapezoid-0.4", "minimum-jerk"] = Field(
        "auto", description="where a move starts and ends: 'thresholds' (the switching "
        "samples, as the thesis), one speed profile fitted to each move, or 'auto': the "
        "best-fitting profile where one explains the move to within the noise, else the "
        "thresholds")

    @model_validator(mode="after")
    def _hysteresis(self) -> VelocityOptions:
        if self.stop > self.go:
            raise ValueError("stop must not exceed go (Tstop <= Tgo gives the hysteresis)")
        return self


def check_trajectory(times: npt.ArrayLike, samples: npt.ArrayLike,
                     component: str) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Validate one component's trajectory; return float arrays (times, samples 2-D)."""
    t = np.asarray(times, dtype=float)
    x = np.asarray(samples, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    if t.ndim != 1 or x.ndim != 2 or len(t) != len(x):
        raise PluginError(f"component {component!r}: need one sample per time stamp, got "
                          f"{len(t)} times and {len(x)} samples")
    if len(t) == 0:
        raise PluginError(f"component {component!r}: the trajectory is empty")
    if not np.isfinite(t).all():
        raise PluginError(f"component {component!r}: a time stamp is not a finite number")
    bad = np.flatnonzero(~np.isfinite(x).all(axis=1))
    if len(bad):
        raise PluginError(f"component {component!r}: sample {int(bad[0])} (t={t[bad[0]]}) is "
                          "not a number (NaN or infinite)")
    back = np.flatnonzero(np.diff(t) <= 0)
    if len(back):
        i = int(back[0])
        raise PluginError(f"component {component!r}: time goes backwards or stands still at "
                          f"sample {i + 1} ({t[i]} then {t[i + 1]})")
    return t, x


class VelocitySegmenter:
    """See the module docs; ``segment(times, samples, component) -> list[Symbol]``."""

    def __init__(self, options: VelocityOptions | None = None) -> None:
        self.options = options or VelocityOptions.model_validate({})

    def segment(self, times: npt.ArrayLike, samples: npt.ArrayLike,
                component: str) -> list[Symbol]:
        t, x = check_trajectory(times, samples, component)
        if len(t) < 2:
            return []
        # speeds, noise and fits on samples scaled to at most 1: the thresholds are
        # fractions, so nothing changes but that samples near 1e308 no longer overflow
        scale = float(np.abs(x).max())
        scale = scale if 0.0 < scale < np.inf else 1.0
        unit = x / scale
        steps = np.linalg.norm(np.diff(unit, axis=0), axis=1)
        largest = float(steps.max())
        if largest == 0.0:
            return []
        t_go, t_stop = self.options.go * largest, self.options.stop * largest
        # a step that sensor noise alone could make is no movement: with a component
        # whose every move is slow, a tenth of its largest step lies in the noise, and
        # noise at rest made moves of its own (the floor keeps the hysteresis's ratio)
        still_noise = noise_level(unit, np.ones(len(t), dtype=bool))
        floor = NOISE_STEP * np.sqrt(2.0 * x.shape[1]) * still_noise
        if np.isfinite(floor) and floor > t_go:
            t_go, t_stop = floor, floor * self.options.stop / self.options.go
        if not (steps > t_go).any():
            return []
        raw: list[Symbol] = []
        state = "initial"
        switch = 0          # index of the last sample before the last switch
        for i, d in enumerate(steps):       # step i goes from sample i to sample i + 1
            if state in ("initial", "stopped") and d > t_go:
                if state == "stopped":
                    raw.append(Symbol(component, WAIT, tuple(x[i]), t[switch], t[i]))
                state, switch = "moving", i
            elif state == "moving" and d < t_stop:
                raw.append(Symbol(component, MOVE, tuple(x[i]), t[switch], t[i]))
                state, switch = "stopped", i
        if state == "moving":
            last = len(t) - 1
            raw.append(Symbol(component, MOVE, tuple(x[last]), t[switch], t[last]))
        symbols = self._filter(raw)
        if self.options.profile == "thresholds":
            return symbols
        small = steps < t_stop
        still = np.zeros(len(t), dtype=bool)
        still[1:-1] = small[:-1] & small[1:]
        return _refine(symbols, t, unit, noise_level(unit, still), self.options.profile,
                       scale)

    def _filter(self, symbols: list[Symbol]) -> list[Symbol]:
        opts = self.options
        # stage 1: short waits go, their neighbours merge
        out: list[Symbol] = []
        for s in symbols:
            if s.is_wait and s.duration < opts.min_wait:
                continue
            out.append(s)
        out = _merge_neighbours(out)
        # stage 2: moves that do not get anywhere go
        if opts.min_goal_distance > 0:
            kept: list[Symbol] = []
            previous_goal: tuple[float, ...] | None = None
            for s in out:
                if not s.is_wait:
                    if previous_goal is not None and np.linalg.norm(
                            np.subtract(s.goal, previous_goal)) < opts.min_goal_distance:
                        continue
                    previous_goal = s.goal
                kept.append(s)
            out = _merge_neighbours(kept)
        while out and out[0].is_wait:
            out.pop(0)
        while out and out[-1].is_wait:
            out.pop()
        return out


def _refine(symbols: list[Symbol], t: npt.NDArray[np.float64], x: npt.NDArray[np.float64],
            noise: float, profile: str, scale: float = 1.0) -> list[Symbol]:
    """Each move's start, end and goal from a fitted profile (see the module docs), the
    waits between stretched or shrunk to meet them.  A move's window runs from the
    middle of the wait before it to the middle of the wait after, so neighbours stay
    apart; a fit counts where its residual is within twice the noise (plus a
    thousandth of the move, for noise-free samples of a near profile), it starts no
    later than a sample after the thresholds' start and ends no earlier than a sample
    before their end.  ``x`` is the samples divided by ``scale``; goals are given back
    in the samples' own units."""
    step = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    names = None if profile == "auto" else [profile]
    out = list(symbols)
    for i, s in enumerate(symbols):
        if s.is_wait:
            continue
        lo = 0.5 * (symbols[i - 1].start + symbols[i - 1].end) if i > 0 else t[0]
        hi = 0.5 * (symbols[i + 1].start + symbols[i + 1].end) if i + 1 < len(symbols) \
            else t[-1]
        # index ranges by bisection: a mask over the whole recording per move made a
        # long recording quadratic
        first, last = np.searchsorted(t, lo, "left"), np.searchsorted(t, hi, "right")
        began = np.searchsorted(t, s.start, "right")        # samples up to the start
        ended = np.searchsorted(t, s.end, "left")           # samples from the end on
        if began <= first or ended >= last:
            continue
        x0 = np.median(x[first:began], axis=0)
        x1 = np.median(x[ended:last], axis=0)
        amplitude = float(np.linalg.norm(x1 - x0))
        best: MoveFit | None = None
        for fit in fit_moves(t[first:last], x[first:last], x0, x1, names):
            inside = lo <= fit.start <= s.start + step and s.end - step <= fit.end <= hi
            within = fit.rms <= 2.0 * noise + 1e-3 * amplitude
            if inside and within and (best is None or fit.rms < best.rms):
                best = fit
        if best is not None:
            goal = tuple(g * scale for g in best.goal)
            out[i] = Symbol(s.component, MOVE, goal, best.start, best.end)
    for i, s in enumerate(out):
        if s.is_wait:
            out[i] = Symbol(s.component, WAIT, s.goal, out[i - 1].end, out[i + 1].start)
    return out


def _merge_neighbours(symbols: Sequence[Symbol]) -> list[Symbol]:
    """Merge successive symbols with the same primitive (start of the first, end and goal
    of the second)."""
    out: list[Symbol] = []
    for s in symbols:
        if out and out[-1].primitive == s.primitive:
            first = out[-1]
            out[-1] = Symbol(s.component, s.primitive, s.goal, first.start, s.end)
        else:
            out.append(s)
    return out
