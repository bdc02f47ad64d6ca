"""The ``midi-notes`` segmenter: key signals, such as a MIDI performance, as symbols.

A MIDI file is read as a demonstration by :func:`petrikit.io.midi.load_midi` (one
component per key, or per group of keys), and segmented here like any other: a press
is a ``press`` symbol from its note-on to its note-off, with the note number as goal;
the silence between two presses of a component is a wait.  So a user can
"demonstrate" by playing.

A component's samples are either MIDI's three dimensions (``note``, ``down``,
``press``: the key, whether it is held, the presses so far) or one sampled key signal
(a sample > 0 means pressed, its value is the goal).
"""

from __future__ import annotations

import itertools

import numpy as np
import numpy.typing as npt

from petrikit.plugins.segmenters.velocity import check_trajectory
from petrikit.plugins.specs import PluginOptions
from petrikit.symbols import WAIT, Symbol

__all__ = ["PRESS", "MidiNotesOptions", "MidiNotesSegmenter"]

PRESS = "press"


class MidiNotesOptions(PluginOptions):
    """No options: which keys make a component is the MIDI reader's ``groups``."""


class MidiNotesSegmenter:
    def __init__(self, options: MidiNotesOptions | None = None) -> None:
        self.options = options or MidiNotesOptions.model_validate({})

    def segment(self, times: npt.ArrayLike, samples: npt.ArrayLike,
                component: str) -> list[Symbol]:
        t, x = check_trajectory(times, samples, component)
        if x.shape[1] >= 3:         # note, down, press
            goal, pressed = x[:, 0], (x[:, 1] > 0).astype(int)
            again = (np.diff(x[:, 2]) != 0) & (pressed[1:] > 0)   # released and pressed
        else:
            goal, pressed = x[:, 0], (x[:, 0] > 0).astype(int)
            again = np.zeros(len(t) - 1, dtype=bool)
        edges = np.flatnonzero((np.diff(pressed) != 0) | again) + 1
        bounds = [0, *edges.tolist(), len(t)]
        out: list[Symbol] = []
        for a, b in itertools.pairwise(bounds):
            end = t[b] if b < len(t) else t[-1]
            kind = PRESS if pressed[a] else WAIT
            out.append(Symbol(component, kind, (float(goal[a]),), t[a], end))
        while out and out[0].is_wait:
            out.pop(0)
        while out and out[-1].is_wait:
            out.pop()
        return out
