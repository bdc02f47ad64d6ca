"""Limits every reader shares: room for recursion, reading no more than a cap, and
what the machine's memory is.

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

Memory is read the platform's own way on Linux (``/proc``, no import), through psutil
elsewhere (macOS, Windows, the BSDs); where neither can say, the answer is None and the
memory budget is refused rather than silently not kept:

>>> resident_bytes() is None or resident_bytes() > 0
True
"""

from __future__ import annotations

import contextlib
import functools
import os
import pathlib
import sys
from collections.abc import Iterator
from typing import Any

__all__ = ["DEEP_FRAMES", "machine_bytes", "read_capped", "recursion_room", "resident_bytes"]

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


_PROC: bool = sys.platform.startswith("linux")   # a flag, so both paths are type-checked


def resident_bytes() -> int | None:
    """This process's resident memory now, in bytes; None where the platform does not
    tell (then no memory budget can be kept)."""
    if _PROC:
        try:    # 16 us, and no import: the budget is polled while the kernels run
            with open("/proc/self/statm", "rb") as f:
                return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
        except (OSError, ValueError, IndexError):
            return None
    process = _psutil_process()
    if process is None:
        return None
    try:
        return int(process.memory_info().rss)
    except (_psutil().Error, OSError):   # access denied, a platform it half supports
        return None


def machine_bytes() -> int | None:
    """This machine's physical memory in bytes; None where the platform does not tell."""
    if _PROC:
        try:
            return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
        except (OSError, ValueError):
            return None
    psutil = _psutil()
    if psutil is None:
        return None
    try:
        return int(psutil.virtual_memory().total)
    except (psutil.Error, OSError):
        return None


@functools.cache
def _psutil() -> Any:
    try:
        import psutil
    except ImportError:
        return None
    return psutil


@functools.cache
def _psutil_process() -> Any:
    psutil = _psutil()
    return None if psutil is None else psutil.Process()
