"""From a demonstration to a task Petri net: segment every component, then build.

>>> import numpy as np
>>> from petrikit.io.demo import Demonstration
>>> t = np.linspace(0.0, 3.0, 301)
>>> x = np.interp(t, [0, 0.5, 1.0, 2.0, 2.5, 3.0], [0, 0, 1, 1, 0, 0])[:, None]
>>> net = learn(Demonstration(t, {"arm": x}, {"arm": ["x"]}))
>>> [dict(p.annotations)["primitive"] for p in net.places[1:]]
['move', 'wait', 'move']
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from petrikit.core.petri.net import Net
from petrikit.io.demo import Demonstration
from petrikit.profiles.tpn.construct import build_tpn
from petrikit.symbols import Symbol

if TYPE_CHECKING:
    from petrikit.primitives import Shape
    from petrikit.profiles.tpn.observe import BranchChoice, LoopExit, Observation

__all__ = ["learn", "learn_midi", "segment", "segment_shape", "with_observations"]


def segment(demo: Demonstration, *, segmenter: str = "velocity",
            options: Mapping[str, Any] | None = None) -> dict[str, list[Symbol]]:
    """One symbol stream per component, by the named segmenter plugin."""
    from petrikit.plugins import registry

    seg = registry().create("segmenter", segmenter, options or {})
    return {c: list(seg.segment(demo.times, x, c)) for c, x in demo.components.items()}


def learn(demo: Demonstration, *, segmenter: str = "velocity",
          options: Mapping[str, Any] | None = None, name: str = "task",
          tolerance: float = 0.05, dmp: bool = False,
          observe: Sequence[Observation | str] = (),
          loop_exits: Sequence[LoopExit | str] = (),
          branch_events: Sequence[BranchChoice | str] = ()) -> Net:
    """The task Petri net of a demonstration (components that never move are left out).

    With ``dmp`` every move place also stores the DMP of its demonstrated segment
    (:mod:`petrikit.primitives`), which executors can run instead of a straight move.
    ``observe`` makes goals follow observation events (``"keyboard_offset(dx): arm.x =
    x + dx"``), ``loop_exits`` ends loops on an event (``"done"``, ``"arm=done"``),
    ``branch_events`` chooses a branch by an event (a net of one demonstration has none,
    so any is refused by name): see :mod:`petrikit.profiles.tpn.observe`."""
    from petrikit.profiles.tpn.construct import construct

    streams = {c: s for c, s in segment(demo, segmenter=segmenter, options=options).items()
               if s}
    if not dmp:
        net = build_tpn(streams, name=name, tolerance=tolerance)
    else:
        b = construct(streams, tolerance=tolerance, name=name)
        for p in b.places:
            if not p.deleted and p.kind == "ordinary" and p.symbol and not p.symbol.is_wait:
                shape = segment_shape(demo, p.symbol)
                if shape is not None:
                    p.extra.update(shape.annotations())
        net = b.to_net(name)
    return with_observations(net, observe, loop_exits, demo.dimensions, branch_events)


def with_observations(net: Net, observe: Sequence[Observation | str],
                      loop_exits: Sequence[LoopExit | str],
                      dimensions: Mapping[str, Sequence[str]] | None = None,
                      branch_events: Sequence[BranchChoice | str] = ()) -> Net:
    """``net`` with observation, loop-exit and branch-choice rules applied (rules may be
    given as text; see :mod:`petrikit.profiles.tpn.observe`)."""
    if not observe and not loop_exits and not branch_events:
        return net
    from petrikit.profiles.tpn.observe import observe as apply
    from petrikit.profiles.tpn.observe import (
        parse_branch_choice,
        parse_loop_exit,
        parse_observation,
    )

    rules = [parse_observation(r) if isinstance(r, str) else r for r in observe]
    exits = [parse_loop_exit(r) if isinstance(r, str) else r for r in loop_exits]
    choices = [parse_branch_choice(r) if isinstance(r, str) else r for r in branch_events]
    return apply(net, rules, dimensions=dimensions, loop_exits=exits, branch_events=choices)


def segment_shape(demo: Demonstration, symbol: Symbol) -> Shape | None:
    """The DMP of a move's stretch of the demonstration; ``None`` when it is too short
    (under :data:`~petrikit.primitives.MIN_SAMPLES` samples)."""
    from petrikit.primitives import MIN_SAMPLES, fit

    t = demo.times
    inside = (t >= symbol.start - 1e-9) & (t <= symbol.end + 1e-9)
    if int(inside.sum()) < MIN_SAMPLES:
        return None
    return fit(t[inside], demo.components[symbol.component][inside])


def learn_midi(path: str | pathlib.Path, *, groups: Mapping[str, Sequence[int]] | None = None,
               name: str = "task", tolerance: float = 0.05) -> Net:
    """The task Petri net of a MIDI performance: :func:`~petrikit.io.midi.load_midi`,
    then :func:`learn` with the ``midi-notes`` segmenter."""
    from petrikit.io.midi import load_midi

    return learn(load_midi(path, groups=groups), segmenter="midi-notes", name=name,
                 tolerance=tolerance)