"""Writing files so that a failure never leaves a half-written one in place.

Text goes to a temporary file beside the target, is flushed to disk, and then
replaces the target in one rename (``os.replace``, atomic on POSIX and Windows).
A full disk, a file-size limit or an interrupt leaves the old file whole and no
temporary behind.  A replaced file keeps its permission bits.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import tempfile
from collections.abc import Callable, Iterator

__all__ = ["replacing", "write_bytes", "write_text"]


@contextlib.contextmanager
def replacing(path: str | pathlib.Path) -> Iterator[pathlib.Path]:
    """Yield a temporary path beside ``path``; if the block succeeds it becomes ``path``.

    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "net.pn"
    >>> with replacing(target) as tmp:
    ...     _ = tmp.write_text("place p = 1\\n")
    >>> target.read_text()
    'place p = 1\\n'
    """
    target = pathlib.Path(path)
    try:
        fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as err:      # no such directory, no permission: name the target
        raise OSError(err.errno, err.strerror, str(target)) from None
    os.close(fd)
    tmp = pathlib.Path(name)
    try:
        yield tmp
        with open(tmp, "rb") as f:        # what was written reaches the disk first
            os.fsync(f.fileno())
        with contextlib.suppress(FileNotFoundError):
            os.chmod(tmp, target.stat().st_mode & 0o7777)
        if not target.exists():
            os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException as err:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(err, OSError) and err.errno is not None and \
                err.filename in (None, str(tmp)):   # name the file the user asked for
            raise OSError(err.errno, err.strerror, str(target)) from None
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | pathlib.Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    _write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_bytes(path: str | pathlib.Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    _write(path, lambda tmp: tmp.write_bytes(data))


def _write(path: str | pathlib.Path, fill: Callable[[pathlib.Path], object]) -> None:
    with replacing(path) as tmp:
        fill(tmp)
