"""The ``midi-notes`` segmenter: a MIDI performance as a demonstration.

Each key (or each group of keys, option ``groups``: component -> notes) is a
component.  A note is a ``press`` symbol from its note-on to its note-off,
with the note number as goal; the silence between two notes of a component
is a wait.  So a user can "demonstrate" by playing.

``segment(times, samples, component)`` also works on a sampled key signal
(a sample > 0 means pressed), like the other segmenters.
"""

from __future__ import annotations

import itertools
import pathlib

import numpy as np
import numpy.typing as npt
from pydantic import Field

from petrikit.io.midi import read_notes
from petrikit.plugins.segmenters.velocity import check_trajectory
from petrikit.plugins.specs import PluginOptions
from petrikit.symbols import WAIT, Symbol

__all__ = ["PRESS", "MidiNotesOptions", "MidiNotesSegmenter"]

PRESS = "press"


class MidiNotesOptions(PluginOptions):
    groups: dict[str, list[int]] = Field(default_factory=dict, description=(
        "component -> MIDI note numbers; by default each note is its own component "
        "(note60, note62, ...)"))


class MidiNotesSegmenter:
    def __init__(self, options: MidiNotesOptions | None = None) -> None:
        self.options = options or MidiNotesOptions.model_validate({})
        self._component: dict[int, str] = {}
        for comp, notes in self.options.groups.items():
            for n in notes:
                self._component[n] = comp

    def component_of(self, note: int) -> str:
        return self._component.get(note, f"note{note}")

    def notes(self, path: str | pathlib.Path) -> list[tuple[int, float, float]]:
        """(note, on, off) of every note of a MIDI file, in order of onset."""
        return read_notes(path)

    def streams(self, path: str | pathlib.Path) -> dict[str, list[Symbol]]:
        """One stream per component from a MIDI file."""
        per: dict[str, list[Symbol]] = {}
        for note, on, off in self.notes(path):
            comp = self.component_of(note)
            stream = per.setdefault(comp, [])
            if stream and on > stream[-1].end:
                stream.append(Symbol(comp, WAIT, stream[-1].goal, stream[-1].end, on))
            start = max(on, stream[-1].end) if stream else on
            stream.append(Symbol(comp, PRESS, (float(note),), start, max(off, start)))
        return per

    def segment(self, times: npt.ArrayLike, samples: npt.ArrayLike,
                component: str) -> list[Symbol]:
        t, x = check_trajectory(times, samples, component)
        pressed = (x[:, 0] > 0).astype(int)
        edges = np.flatnonzero(np.diff(pressed)) + 1
        bounds = [0, *edges.tolist(), len(t)]
        out: list[Symbol] = []
        for a, b in itertools.pairwise(bounds):
            end = t[b] if b < len(t) else t[-1]
            kind = PRESS if pressed[a] else WAIT
            out.append(Symbol(component, kind, (float(x[a, 0]),), t[a], end))
        while out and out[0].is_wait:
            out.pop(0)
        while out and out[-1].is_wait:
            out.pop()
        return out
