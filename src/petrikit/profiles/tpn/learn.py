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

from collections.abc import Mapping
from typing import Any

from petrikit.core.petri.net import Net
from petrikit.io.demo import Demonstration
from petrikit.profiles.tpn.construct import build_tpn
from petrikit.symbols import Symbol

__all__ = ["learn", "learn_midi", "segment"]


def segment(demo: Demonstration, *, segmenter: str = "velocity",
            options: Mapping[str, Any] | None = None) -> dict[str, list[Symbol]]:
    """One symbol stream per component, by the named segmenter plugin."""
    from petrikit.plugins import registry

    seg = registry().create("segmenter", segmenter, options or {})
    return {c: list(seg.segment(demo.times, x, c)) for c, x in demo.components.items()}


def learn(demo: Demonstration, *, segmenter: str = "velocity",
          options: Mapping[str, Any] | None = None, name: str = "task",
          tolerance: float = 0.05) -> Net:
    """The task Petri net of a demonstration (components that never move are left out)."""
    streams = {c: s for c, s in segment(demo, segmenter=segmenter, options=options).items()
               if s}
    return build_tpn(streams, name=name, tolerance=tolerance)


def learn_midi(path: str, *, options: Mapping[str, Any] | None = None, name: str = "task",
               tolerance: float = 0.05) -> Net:
    """The task Petri net of a MIDI performance (``midi-notes`` segmenter)."""
    from petrikit.plugins import registry

    seg = registry().create("segmenter", "midi-notes", options or {})
    return build_tpn(seg.streams(path), name=name, tolerance=tolerance)
