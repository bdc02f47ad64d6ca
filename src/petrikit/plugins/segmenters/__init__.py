"""Built-in segmenters (the velocity and MIDI-note segmenters arrive with the TPN profile)."""

from __future__ import annotations

from collections.abc import Iterable

from petrikit.plugins.hookspecs import hookimpl
from petrikit.plugins.specs import SegmenterSpec


@hookimpl
def petrikit_segmenters() -> Iterable[SegmenterSpec]:
    return []
