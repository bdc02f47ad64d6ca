"""Built-in segmenters, registered through the same hook as any plugin.

``velocity`` is the thesis's moving/stopped state machine (section 4.4);
``midi-notes`` reads a MIDI performance (one component per key or key group).
"""

from __future__ import annotations

from collections.abc import Iterable

from petrikit.plugins.hookspecs import hookimpl
from petrikit.plugins.segmenters.midi_notes import MidiNotesOptions, MidiNotesSegmenter
from petrikit.plugins.segmenters.velocity import VelocityOptions, VelocitySegmenter
from petrikit.plugins.specs import SegmenterSpec

__all__ = ["MidiNotesOptions", "MidiNotesSegmenter", "VelocityOptions", "VelocitySegmenter"]


@hookimpl
def petrikit_segmenters() -> Iterable[SegmenterSpec]:
    return [SegmenterSpec("velocity", VelocitySegmenter, VelocityOptions,
                          "move/wait symbols from a speed threshold with hysteresis "
                          "(thesis 4.4)"),
            SegmenterSpec("midi-notes", MidiNotesSegmenter, MidiNotesOptions,
                          "a MIDI performance: one component per key or key group")]
