"""The thesis's segmenter (section 4.4): a moving/stopped state machine with hysteresis.

``Tgo`` and ``Tstop`` are fractions of the largest distance between two
successive samples: the component counts as moving once a step exceeds
``Tgo`` and as stopped once a step falls below ``Tstop`` (``Tstop < Tgo``).
A *move* symbol runs from the last sample before the switch to moving to the
last sample before the switch back (its goal is that sample); a *wait*
symbol runs between the two in the other direction.  No symbol is made for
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

import numpy as np
import numpy.typing as npt
from pydantic import Field, model_validator

from petrikit.errors import PluginError
from petrikit.plugins.specs import PluginOptions
from petrikit.symbols import WAIT, Symbol

__all__ = ["MOVE", "VelocityOptions", "VelocitySegmenter", "check_trajectory"]

MOVE = "move"


class VelocityOptions(PluginOptions):
    go: float = Field(0.1, gt=0, lt=1, description="Tgo as a fraction of the largest step")
    stop: float = Field(0.07, gt=0, lt=1, description="Tstop as a fraction of the largest step")
    min_wait: float = Field(0.1, ge=0, description="waits shorter than this (s) are dropped")
    min_goal_distance: float = Field(0.0, ge=0, description="moves whose goal is closer than "
                                     "this to the previous goal are dropped")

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
        steps = np.linalg.norm(np.diff(x, axis=0), axis=1)
        largest = float(steps.max())
        if largest == 0.0:
            return []
        t_go, t_stop = self.options.go * largest, self.options.stop * largest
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
        return self._filter(raw)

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
