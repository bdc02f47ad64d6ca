"""MIDI files (read with mido): a performance as notes, and as a demonstration.

:func:`load_midi` makes a performance a :class:`~petrikit.io.demo.Demonstration` like
any other, so that the ``midi-notes`` segmenter segments it through the same protocol
as trajectories are segmented.  Each key is a component (``note60``, ...), or each
group of keys (``groups``: component -> notes).  A component's signal has three
dimensions, sampled at every note-on and note-off of the file: ``note`` (the key last
pressed), ``down`` (1 while it is held) and ``press`` (how many presses so far, so that
a key released and pressed again at one instant is two presses).  A note that starts
while another of its component is held starts when that one ends.

>>> import mido, tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "one.mid"
>>> mid = mido.MidiFile(); track = mido.MidiTrack(); mid.tracks.append(track)
>>> track.append(mido.Message("note_on", note=60, velocity=64, time=0))
>>> track.append(mido.Message("note_off", note=60, velocity=0, time=480))
>>> mid.save(path)
>>> read_notes(path)
[(60, 0.0, 0.5)]
>>> demo = load_midi(path)
>>> demo.times.tolist(), demo.dimensions, demo.components["note60"].tolist()
([0.0, 0.5], {'note60': ['note', 'down', 'press']}, [[60.0, 1.0, 1.0], [60.0, 0.0, 1.0]])
"""

from __future__ import annotations

import pathlib
import warnings
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from petrikit.errors import InterchangeError, MissingFileError
from petrikit.extras import require
from petrikit.io.atomic import replacing
from petrikit.io.demo import Demonstration

__all__ = ["DIMENSIONS", "load_midi", "read_notes", "write_midi", "write_midi_events"]

TICKS_PER_BEAT = 480
TEMPO = 500_000          # microseconds per beat (120 bpm): 960 ticks per second

DIMENSIONS = ["note", "down", "press"]
"""The dimensions of a MIDI demonstration's components."""


def load_midi(path: str | pathlib.Path, *,
              groups: Mapping[str, Sequence[int]] | None = None) -> Demonstration:
    """A MIDI performance as a demonstration (see the module docs); ``groups`` puts keys
    together in one component (``{"thumb": [60, 62]}``), the others are ``note<N>``."""
    component_of: dict[int, str] = {}
    for component, notes in (groups or {}).items():
        for n in notes:
            if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 127:
                raise InterchangeError(f"groups: {component!r} holds {n!r}, which is not "
                                       "a MIDI note number (0 to 127)")
            if n in component_of and component_of[n] != component:
                raise InterchangeError(f"groups: note {n} is in both {component_of[n]!r} "
                                       f"and {component!r}")
            component_of[n] = component
    per: dict[str, list[tuple[int, float, float]]] = {}
    for note, on, off in read_notes(path):
        stream = per.setdefault(component_of.get(note, f"note{note}"), [])
        start = max(on, stream[-1][2]) if stream else on
        stream.append((note, start, max(off, start)))
    if not per:
        raise InterchangeError(f"{path}: the MIDI file holds no notes")
    times = np.unique(np.array([x for s in per.values() for _, a, b in s for x in (a, b)]))
    components: dict[str, np.ndarray] = {}
    swallowed = 0
    for component, stream in per.items():
        x = np.zeros((len(times), 3))
        x[:, 0] = stream[0][0]
        for k, (note, a, b) in enumerate(stream):
            i, j = np.searchsorted(times, [a, b])
            if i == j:
                swallowed += 1      # held entirely within another note of its component
                continue
            x[i:, 0] = note
            x[i:j, 1] = 1.0
            x[i:, 2] = k + 1
        components[component] = x
    if swallowed:
        warnings.warn(f"{path}: {swallowed} note(s) lie wholly within another note of "
                      "their component and are left out; put their keys in components "
                      "of their own", stacklevel=2)
    return Demonstration(times, components, {c: list(DIMENSIONS) for c in components},
                         clock="events")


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


def write_midi(path: str, notes: list[tuple[int, float, float]], *, velocity: int = 64,
               channel: int = 0) -> None:
    """Write (note, on, off) in seconds as a one-track MIDI file."""
    events = sorted([(on, 1, n) for n, on, _ in notes] + [(off, 0, n) for n, _, off in notes])
    write_midi_events(path, [(t, bool(on), n, velocity if on else 0) for t, on, n in events],
                      channel=channel)


def write_midi_events(path: str, events: Iterable[tuple[float, bool, int, int]], *,
                      channel: int = 0) -> None:
    """Write ``(seconds, note on?, note, velocity)`` events, in the order given, as a
    one-track MIDI file."""
    mido = require("mido", extra="robot", purpose="writing a MIDI file")

    mid = mido.MidiFile(ticks_per_beat=TICKS_PER_BEAT)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    track.append(mido.MetaMessage("set_tempo", tempo=TEMPO, time=0))
    now = 0
    for t, on, n, v in events:
        tick = round(mido.second2tick(max(t, 0.0), TICKS_PER_BEAT, TEMPO))
        track.append(mido.Message("note_on" if on else "note_off", note=n, velocity=v,
                                  channel=channel, time=max(0, tick - now)))
        now = max(now, tick)
    with replacing(path) as tmp:
        mid.save(tmp)
