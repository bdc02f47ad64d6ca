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

__all__ = ["read_notes"]


def read_notes(path: str | pathlib.Path) -> list[tuple[int, float, float]]:
    """``(note, on, off)`` in seconds for every note of a MIDI file, in order of onset.

    A note still held at the end of the file ends there.

    Raises
    ------
    InterchangeError
        The file cannot be read or is not MIDI; the message names the file and why.
    """
    import mido

    try:
        mid = mido.MidiFile(str(path))
        messages = list(mid)
    except FileNotFoundError:
        raise MissingFileError(path, "MIDI file") from None
    except OSError as err:
        raise InterchangeError(f"cannot read MIDI file {path}: "
                               f"{err.strerror or type(err).__name__}") from None
    except (EOFError, ValueError, KeyError, IndexError, TypeError) as err:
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
