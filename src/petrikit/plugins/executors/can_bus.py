"""The ``can`` executor: execution symbols as CAN frames (python-can).

Frame layout (all little-endian), one arbitration id per component, in the
order given by the ``components`` option:

- command, id ``base_id + k`` for the k-th component, 8 data bytes:
  ``symbol id (uint16) | duration in ms (uint16, saturating) | goal[0] (float32)``;
- completion, sent back by the device, id ``base_id + 0x80 + k``, 3 or more
  bytes: ``symbol id (uint16) | status (uint8: 0 done, 1 failed)``.

A background notifier reads completion frames and reports them (from its
thread, which the controller allows).  Tests use python-can's ``virtual``
interface; on a robot use ``socketcan``, ``pcan``, ``kvaser`` ... with the
matching ``interface`` and ``channel``.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Callable
from typing import Any

from pydantic import Field

from petrikit.errors import PluginError
from petrikit.extras import require
from petrikit.plugins.interfaces import Completion, Executor
from petrikit.plugins.specs import PluginOptions
from petrikit.symbols import ExecSymbol

__all__ = ["COMPLETION_OFFSET", "CanExecutor", "CanOptions", "decode_command",
           "encode_command", "encode_completion"]

COMPLETION_OFFSET = 0x80


class CanOptions(PluginOptions):
    interface: str = Field("virtual", description="python-can interface (virtual, socketcan...)")
    channel: str = Field("petrikit", description="bus channel (can0, a virtual channel name)")
    components: list[str] = Field(description="component names, in arbitration-id order")
    base_id: int = Field(0x100, ge=0, le=0x7FF - COMPLETION_OFFSET - 64)
    bitrate: int | None = None


def encode_command(symbol: ExecSymbol) -> bytes:
    ms = min(65535, max(0, round(symbol.duration * 1000)))
    goal = float(symbol.goal[0]) if symbol.goal else 0.0
    return struct.pack("<HHf", symbol.id & 0xFFFF, ms, goal)


def decode_command(data: bytes) -> tuple[int, float, float]:
    """(symbol id, duration s, goal) of a command frame's data."""
    sid, ms, goal = struct.unpack("<HHf", bytes(data[:8]))
    return sid, ms / 1000.0, goal


def encode_completion(symbol_id: int, status: int = 0) -> bytes:
    return struct.pack("<HB", symbol_id & 0xFFFF, status)


class CanExecutor(Executor):
    wall_clock = True           # the completions come over the bus, from another process

    def __init__(self, options: CanOptions) -> None:
        super().__init__()
        can = require("can", extra="robot", purpose="the can executor")

        self.options = options
        self.clock: Callable[[], float] = time.monotonic
        self._index = {c: k for k, c in enumerate(options.components)}
        self._ids: dict[int, ExecSymbol] = {}
        kwargs: dict[str, Any] = {"interface": options.interface, "channel": options.channel}
        if options.bitrate is not None:
            kwargs["bitrate"] = options.bitrate
        try:
            self.bus = can.Bus(**kwargs)
        except (can.CanError, OSError, ValueError, ImportError) as err:
            raise PluginError(f"cannot open CAN bus {options.interface}:{options.channel}: "
                              f"{err}") from None
        self._notifier = can.Notifier(self.bus, [self._on_frame], timeout=0.05)

    def set_clock(self, clock: Callable[[], float]) -> None:
        self.clock = clock

    def _start(self, symbol: ExecSymbol) -> None:
        import can

        k = self._index.get(symbol.component)
        if k is None:
            self._failed(symbol, f"component {symbol.component!r} has no CAN id (components: "
                         f"{', '.join(self.options.components)})")
            return
        self._ids[symbol.id & 0xFFFF] = symbol
        try:
            self.bus.send(can.Message(arbitration_id=self.options.base_id + k,
                                      data=encode_command(symbol), is_extended_id=False))
        except can.CanError as err:
            self._failed(symbol, f"CAN send failed: {err}")

    def _on_frame(self, msg: Any) -> None:
        k = msg.arbitration_id - self.options.base_id - COMPLETION_OFFSET
        if not 0 <= k < len(self.options.components) or len(msg.data) < 3:
            return
        sid, status = struct.unpack("<HB", bytes(msg.data[:3]))
        with self._lock:
            symbol = self._ids.pop(sid, None)
        if symbol is None:
            report = self._report
            if report is not None:            # unknown or repeated: the controller records it
                report(Completion(sid, "done", self.clock(), "unknown symbol id"))
            return
        if status == 0:
            self._done(symbol, at=self.clock())
        else:
            self._failed(symbol, f"device reported status {status}", at=self.clock())

    def _close(self) -> None:
        self._notifier.stop()
        self.bus.shutdown()
