"""The ``midi`` executor: execution symbols become notes (mido).

Each symbol is a note: note-on when it starts, note-off ``duration`` seconds
later.  The note number is the symbol's goal when the goal is a MIDI note
(what the ``midi-notes`` segmenter produces), or the component's entry in
the ``notes`` option.  The notes are written to a MIDI file (``path``) when
the executor closes, and sent live to a MIDI output ``port`` when one is
named and a port backend is installed (the ``midi`` extra brings
python-rtmidi); without a backend the executor says so instead of failing
silently.  Completions are reported on the controller's clock (simulated
time) unless ``realtime`` is set.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from pydantic import Field

from petrikit.errors import PluginError
from petrikit.extras import require
from petrikit.io.midi import write_midi
from petrikit.plugins.interfaces import Executor
from petrikit.plugins.specs import PluginOptions
from petrikit.symbols import ExecSymbol

__all__ = ["MidiExecutor", "MidiOptions"]

class MidiOptions(PluginOptions):
    path: str | None = Field(None, description="MIDI file written on close")
    port: str | None = Field(None, description="MIDI output port to play on")
    notes: dict[str, int] = Field(default_factory=dict,
                                  description="component -> note, when goals are not notes")
    velocity: int = Field(64, ge=1, le=127)
    channel: int = Field(0, ge=0, le=15)


class MidiExecutor(Executor):
    def __init__(self, options: MidiOptions | None = None, *, realtime: bool = False) -> None:
        super().__init__()
        self.options = options or MidiOptions.model_validate({})
        self.realtime = realtime
        self.clock: Callable[[], float] = time.monotonic
        self.played: list[tuple[int, float, float]] = []     # note, on, off (clock seconds)
        self._port = None
        self._timers: list[threading.Timer] = []
        if self.options.port is not None:
            mido = require("mido", extra="robot", purpose="the midi executor")

            try:
                self._port = mido.open_output(self.options.port)
            except ImportError as err:
                raise PluginError(
                    "no MIDI port backend is installed, so petrikit cannot play on port "
                    f"{self.options.port!r}; install the 'midi' extra "
                    "(pip install 'petrikit[midi]', which brings python-rtmidi) or give "
                    f"path= to write a file instead ({err})") from None
            except OSError as err:
                raise PluginError(f"cannot open MIDI port {self.options.port!r}: {err}") \
                    from None

    @property
    def wall_clock(self) -> bool:  # type: ignore[override]
        """A port plays in real time; a file is written from simulated time."""
        return self._port is not None

    def set_clock(self, clock: Callable[[], float]) -> None:
        if not self.realtime:
            self.clock = clock

    def note_of(self, symbol: ExecSymbol) -> int:
        if symbol.component in self.options.notes:
            return self.options.notes[symbol.component]
        if len(symbol.goal) == 1 and float(symbol.goal[0]).is_integer() \
                and 0 <= symbol.goal[0] <= 127:
            return int(symbol.goal[0])
        raise PluginError(f"symbol {symbol.id} of {symbol.component!r}: its goal {symbol.goal} "
                          "is not a MIDI note; give notes={component: note}")

    def _start(self, symbol: ExecSymbol) -> None:
        note = self.note_of(symbol)
        now = self.clock()
        self.played.append((note, now, now + symbol.duration))
        if self._port is not None:
            import mido

            port, channel = self._port, self.options.channel
            port.send(mido.Message("note_on", note=note, velocity=self.options.velocity,
                                   channel=channel))
            timer = threading.Timer(symbol.duration, port.send,
                                    args=(mido.Message("note_off", note=note, channel=channel),))
            self._timers.append(timer)
            timer.start()
        self._done(symbol, at=now + symbol.duration)

    def _close(self) -> None:
        if self._port is not None:
            import mido

            for timer in self._timers:   # end every note still sounding, then the port
                timer.cancel()
            for note in {n for n, _, _ in self.played}:
                self._port.send(mido.Message("note_off", note=note, channel=self.options.channel))
            self._port.close()
        if self.options.path is not None:
            start = min((on for _, on, _ in self.played), default=0.0)
            write_midi(self.options.path, [(n, on - start, off - start)
                                           for n, on, off in self.played],
                       velocity=self.options.velocity, channel=self.options.channel)
