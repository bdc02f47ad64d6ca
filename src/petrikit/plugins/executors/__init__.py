"""Built-in executors: ``record`` (a dry run), ``sim`` (simulated components),
``midi`` (notes, via mido), ``can`` (CAN frames, via python-can) and ``replay``
(the thesis's first-order-lag baseline)."""

from __future__ import annotations

from collections.abc import Iterable

from petrikit.plugins.executors.can_bus import CanOptions
from petrikit.plugins.executors.midi import MidiOptions
from petrikit.plugins.executors.replay import ReplayExecutor, ReplayOptions
from petrikit.plugins.executors.sim import SimExecutor, SimOptions
from petrikit.plugins.hookspecs import hookimpl
from petrikit.plugins.interfaces import Executor
from petrikit.plugins.specs import ExecutorSpec, NoOptions
from petrikit.symbols import ExecSymbol

__all__ = ["RecordingExecutor", "ReplayExecutor", "ReplayOptions", "SimExecutor", "SimOptions"]


class RecordingExecutor(Executor):
    """Completes every symbol at once and keeps the list (``symbols``): for tests and dry runs."""

    def __init__(self) -> None:
        super().__init__()
        self.symbols: list[ExecSymbol] = []

    def _start(self, symbol: ExecSymbol) -> None:
        self.symbols.append(symbol)
        self._done(symbol)


@hookimpl
def petrikit_executors() -> Iterable[ExecutorSpec]:
    return [ExecutorSpec("record", lambda options: RecordingExecutor(), NoOptions,
                         "completes every command at once and records it (a dry run)"),
            ExecutorSpec("sim", SimExecutor, SimOptions,
                         "simulated components with a latency model, faster than real time"),
            ExecutorSpec("midi", _midi, MidiOptions,
                         "symbols as notes: a MIDI file, or a MIDI port (the 'midi' extra)"),
            ExecutorSpec("can", _can, CanOptions,
                         "symbols as CAN frames with python-can; completions read back"),
            ExecutorSpec("replay", ReplayExecutor, ReplayOptions,
                         "the thesis's baseline: each move through a first-order lag")]


def _midi(options: MidiOptions) -> Executor:
    from petrikit.plugins.executors.midi import MidiExecutor  # mido is imported late

    return MidiExecutor(options)


def _can(options: CanOptions) -> Executor:
    from petrikit.plugins.executors.can_bus import CanExecutor  # python-can is imported late

    return CanExecutor(options)
