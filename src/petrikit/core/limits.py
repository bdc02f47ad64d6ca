"""Limits every reader shares: room for recursion, and reading no more than a cap.

The readers walk trees (XML, terms, formulas) by recursion, and their documented depth
limits (2,000 elements) lie past Python's default of 1,000 frames; and a file may be a
device with no end (``/dev/zero``), so its size is learnt by reading, not by ``stat``.

>>> import sys
>>> before = sys.getrecursionlimit()
>>> with recursion_room(5_000):
...     sys.getrecursionlimit() >= 5_000
True
>>> sys.getrecursionlimit() == before
True
"""

from __future__ import annotations

import contextlib
import pathlib
import sys
from collections.abc import Iterator

__all__ = ["DEEP_FRAMES", "read_capped", "recursion_room"]

DEEP_FRAMES = 12_000
"""Frames enough for a tree nested 2,000 deep walked by a few functions per level."""


@contextlib.contextmanager
def recursion_room(frames: int = DEEP_FRAMES) -> Iterator[None]:
    """Within the block, at least ``frames`` Python frames may nest (restored after)."""
    before = sys.getrecursionlimit()
    sys.setrecursionlimit(max(before, frames))
    try:
        yield
    finally:
        sys.setrecursionlimit(before)


def read_capped(path: str | pathlib.Path, limit: int) -> bytes | None:
    """The bytes of ``path``, or None when it holds more than ``limit`` (at most
    ``limit + 1`` bytes are read).  ``OSError`` as ``open`` raises it."""
    with open(path, "rb") as f:
        data = f.read(limit + 1)
    return None if len(data) > limit else data
