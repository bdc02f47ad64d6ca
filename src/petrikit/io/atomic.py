"""Writing files so that a failure never leaves a half-written one in place.

Text goes to a temporary file beside the target, is flushed to disk, and then
replaces the target in one rename (``os.replace``, atomic on POSIX and Windows).
A full disk, a file-size limit or an interrupt leaves the old file whole and no
temporary behind.  A replaced file keeps its permission bits.  A symbolic link keeps
pointing where it did, at the file now written; a FIFO, a device node, a socket, a
directory or a file with more than one hard link is refused by name.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import stat
import tempfile
from collections.abc import Callable, Iterator

from petrikit.errors import InterchangeError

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
    target = _regular_target(pathlib.Path(path))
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


def _regular_target(target: pathlib.Path) -> pathlib.Path:
    """The file a write replaces: ``target``, or the file a symbolic link names (so that
    the link stays and its file is written, atomically).  Anything but a regular file
    with one name is refused: a rename would turn a FIFO or a device node into a plain
    file, and would cut a hard link loose from its other names."""
    if target.is_symlink():
        target = pathlib.Path(os.path.realpath(target))
    try:
        st = target.stat()
    except FileNotFoundError:
        return target
    except OSError as err:
        raise OSError(err.errno, err.strerror, str(target)) from None
    if stat.S_ISDIR(st.st_mode):
        raise InterchangeError(f"{target}: is a directory; give a file name to write")
    if not stat.S_ISREG(st.st_mode):
        kind = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else
                "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else
                "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise InterchangeError(f"{target}: is {kind}, not a regular file; petrikit writes "
                               "regular files only (it would replace it)")
    if st.st_nlink > 1:
        raise InterchangeError(f"{target}: has {st.st_nlink} hard links; replacing it would "
                               "cut them loose, so it is not written (write elsewhere, or "
                               "remove the other links)")
    return target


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
