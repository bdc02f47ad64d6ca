"""Built-in segmenters, registered through the same hook as any plugin.

``velocity`` is the thesis's moving/stopped state machine (section 4.4).
"""

from __future__ import annotations

from collections.abc import Iterable

from petrikit.plugins.hookspecs import hookimpl
from petrikit.plugins.segmenters.velocity import VelocityOptions, VelocitySegmenter
from petrikit.plugins.specs import SegmenterSpec

__all__ = ["VelocityOptions", "VelocitySegmenter"]


@hookimpl
def petrikit_segmenters() -> Iterable[SegmenterSpec]:
    return [SegmenterSpec("velocity", VelocitySegmenter, VelocityOptions,
                          "move/wait symbols from a speed threshold with hysteresis "
                          "(thesis 4.4)")]
