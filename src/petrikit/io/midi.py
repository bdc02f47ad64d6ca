"""MIDI files (read with mido): a performance as notes.

>>> import mido, tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "one.mid"
>>> mid = mido.MidiFile(); track = mido.MidiTrack(); mid.tracks.append(track)
>>> track.append(mido.Message("note_on", note=60, velocity=64, time=0))
>>> track.append(mido.Message("note_off", note=60, velocity=0, time=480))
>>> mid.save(path)
>>> read_notes(path)
[(60, 0.0, 0.5)]
"""

from __future__ import annotations

import pathlib

from petrikit.errors import InterchangeError, MissingFileError
from petrikit.extras import require

__all__ = ["read_notes"]


def read_notes(path: str | pathlib.Path) -> list[tuple[int, float, float]]:
    """``(note, on, off)`` in seconds for every note of a MIDI file, in order of onset.

    A note still held at the end of the file ends there.

    Raises
    ------
    InterchangeError
        The file cannot be read or is not MIDI; the message names the file and why.
    """
    mido = require("mido", extra="robot", purpose="reading a MIDI file")

    _check_chunks(path)
    try:
        mid = mido.MidiFile(str(path))
        if mid.type != 2 and mid.ticks_per_beat <= 0:
            raise ValueError(f"its division is {mid.ticks_per_beat} ticks per beat; it "
                             "must be positive")
        messages = list(mid)
    except FileNotFoundError:
        raise MissingFileError(path, "MIDI file") from None
    except OSError as err:
        raise InterchangeError(f"cannot read MIDI file {path}: "
                               f"{err.strerror or type(err).__name__}") from None
    except (EOFError, ValueError, KeyError, IndexError, TypeError, ZeroDivisionError) as err:
        reason = str(err) or {"EOFError": "the file ends in the middle of a message"}.get(
            type(err).__name__, type(err).__name__)
        raise InterchangeError(f"{path} is not a MIDI file petrikit can read: {reason}") \
            from None
    t = 0.0
    down: dict[int, float] = {}
    out: list[tuple[int, float, float]] = []
    for msg in messages:
        t += msg.time
        if msg.type == "note_on" and msg.velocity > 0:
            down.setdefault(msg.note, t)
        elif msg.type in ("note_off", "note_on") and msg.note in down:
            out.append((msg.note, down.pop(msg.note), t))
    out.extend((n, on, t) for n, on in down.items())   # held to the end
    return sorted(out, key=lambda x: (x[1], x[0]))


MAX_BYTES = 64 << 20
"""MIDI files larger than this are not read (a long performance is a few hundred KB)."""


def _check_chunks(path: str | pathlib.Path) -> None:
    """Refuse a file whose chunk headers claim more bytes than it has, before mido
    reads (and allocates) what they claim, and a file too large to be a performance."""
    import struct

    try:
        with open(path, "rb") as f:
            size = f.seek(0, 2)
            if size > MAX_BYTES:
                raise InterchangeError(f"{path}: {size:,} bytes is larger than the "
                                       f"{MAX_BYTES >> 20} MB petrikit reads as MIDI")
            f.seek(0)
            at = 0
            while at + 8 <= size:
                head = f.read(8)
                length = struct.unpack(">I", head[4:8])[0]
                if at + 8 + length > size:
                    raise InterchangeError(
                        f"{path} is not a MIDI file petrikit can read: its chunk "
                        f"{head[:4]!r} at byte {at} claims {length:,} bytes, and the file "
                        f"has {size - at - 8:,} after it")
                at += 8 + length
                f.seek(at)
    except FileNotFoundError:
        raise MissingFileError(path, "MIDI file") from None
    except OSError as err:
        raise InterchangeError(f"cannot read MIDI file {path}: "
                               f"{err.strerror or type(err).__name__}") from None
