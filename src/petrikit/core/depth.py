"""Room for recursion: the readers walk trees (XML, terms, formulas) by recursion, and
their documented depth limits (2,000 elements) lie past Python's default of 1,000 frames.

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
import sys
from collections.abc import Iterator

__all__ = ["recursion_room"]


@contextlib.contextmanager
def recursion_room(frames: int) -> Iterator[None]:
    """Within the block, at least ``frames`` Python frames may nest (restored after)."""
    before = sys.getrecursionlimit()
    sys.setrecursionlimit(max(before, frames))
    try:
        yield
    finally:
        sys.setrecursionlimit(before)
