from __future__ import annotations

import queue
import threading

import pytest

from petrikit.errors import PluginError
from petrikit.plugins import executor
from petrikit.plugins.executors.can_bus import (
    COMPLETION_OFFSET,
    CanExecutor,
    CanOptions,
    decode_command,
    encode_completion,
)
from petrikit.plugins.executors.midi import MidiExecutor, MidiOptions
from petrikit.profiles.tpn.construct import build_tpn
from petrikit.profiles.tpn.controller import TPNController
from petrikit.profiles.tpn.metrics import midi_onsets
from petrikit.profiles.tpn.symbols import ExecSymbol, Symbol


def _notes_of(path):
    import mido

    t, out, down = 0.0, [], {}
    for msg in mido.MidiFile(str(path)):
        t += msg.time
        if msg.type == "note_on" and msg.velocity > 0:
            down[msg.note] = t
        elif msg.type in ("note_off", "note_on"):
            out.append((msg.note, round(down.pop(msg.note), 6), round(t, 6)))
    return sorted(out, key=lambda x: x[1])


def test_midi_executor_writes_the_notes_it_was_told(tmp_path):
    path = tmp_path / "played.mid"
    streams = {"thumb": [Symbol("thumb", "press", 60, 0.0, 0.5),
                         Symbol("thumb", "wait", 60, 0.5, 1.0),
                         Symbol("thumb", "press", 62, 1.0, 1.25)],
               "index": [Symbol("index", "press", 64, 0.25, 0.75)]}
    ex = MidiExecutor(MidiOptions(path=str(path)))
    report = TPNController(build_tpn(streams), ex).run()
    ex.close()
    assert report.ok
    assert _notes_of(path) == [(60, 0.0, 0.5), (64, 0.25, 0.75), (62, 1.0, 1.25)]
    assert midi_onsets(path) == pytest.approx([0.0, 0.25, 1.0])


def test_midi_executor_needs_notes_and_a_port_backend(tmp_path):
    ex = MidiExecutor(MidiOptions(path=str(tmp_path / "x.mid")))
    got = []
    ex.bind(got.append)
    with pytest.raises(PluginError, match=r"goal \(0.5,\) is not a MIDI note; give notes="):
        ex.start(ExecSymbol(1, "arm", "move", (0.5,), 1.0))
    named = MidiExecutor(MidiOptions(notes={"arm": 48}))
    named.bind(got.append)
    named.start(ExecSymbol(2, "arm", "move", (0.5,), 1.0))
    assert named.played[0][0] == 48
    try:
        import rtmidi  # noqa: F401
    except ImportError:
        with pytest.raises(PluginError, match=r"no MIDI port backend is installed.*'midi' extra"):
            executor("midi", port="Synth")


class Device(threading.Thread):
    """A CAN device on the virtual bus: answers every command with a completion frame."""

    def __init__(self, channel, base_id, fail=()):
        super().__init__(daemon=True)
        import can

        self.bus = can.Bus(interface="virtual", channel=channel)
        self.base_id = base_id
        self.fail = set(fail)
        self.commands = queue.SimpleQueue()
        self.stop = threading.Event()

    def run(self):
        import can

        while not self.stop.is_set():
            msg = self.bus.recv(timeout=0.05)
            if msg is None or msg.arbitration_id >= self.base_id + COMPLETION_OFFSET:
                continue
            sid, duration, goal = decode_command(msg.data)
            k = msg.arbitration_id - self.base_id
            self.commands.put((k, sid, duration, goal))
            self.bus.send(can.Message(arbitration_id=self.base_id + COMPLETION_OFFSET + k,
                                      data=encode_completion(sid, 1 if sid in self.fail else 0),
                                      is_extended_id=False))

    def close(self):
        self.stop.set()
        self.join()
        self.bus.shutdown()


def test_can_executor_round_trip_on_the_virtual_bus():
    device = Device("petrikit-test-1", 0x200)
    device.start()
    ex = CanExecutor(CanOptions(channel="petrikit-test-1", components=["arm", "hand"],
                                base_id=0x200))
    try:
        inbox = queue.SimpleQueue()
        ex.bind(inbox.put)
        ex.start(ExecSymbol(7, "hand", "move", (0.25,), 1.5))
        ex.start(ExecSymbol(8, "arm", "move", (2.0, 1.0), 0.2))
        done = sorted([inbox.get(timeout=2), inbox.get(timeout=2)], key=lambda c: c.id)
        assert [(c.id, c.status) for c in done] == [(7, "done"), (8, "done")]
        sent = sorted([device.commands.get(timeout=1), device.commands.get(timeout=1)])
        assert sent == [(0, 8, 0.2, 2.0), (1, 7, 1.5, 0.25)]
        ex.start(ExecSymbol(9, "wrist", "move", (0.0,), 1.0))
        (bad,) = [inbox.get(timeout=2)]
        assert bad.status == "failed"
        assert "has no CAN id" in bad.detail
    finally:
        ex.close()
        device.close()


def test_a_device_failure_reaches_the_controller():
    device = Device("petrikit-test-2", 0x100, fail={2})
    device.start()
    ex = CanExecutor(CanOptions(channel="petrikit-test-2", components=["x"]))
    try:
        streams = {"x": [Symbol("x", "move", 1, 0, 1), Symbol("x", "move", 2, 1, 2),
                         Symbol("x", "move", 3, 2, 3)]}
        report = TPNController(build_tpn(streams), ex, grace=2.0).run()
        assert [d.status for d in report.dispatched] == ["done", "failed"]
        assert report.failed_components == ["x"]
        assert "device reported status 1" in report.dispatched[1].detail
    finally:
        ex.close()
        device.close()


def test_can_options_are_checked():
    with pytest.raises(PluginError, match="components: Field required"):
        executor("can")


def test_replay_executor_lags_more_at_low_stiffness():
    from petrikit.plugins.executors.replay import ReplayExecutor, ReplayOptions, settling_time

    assert settling_time(1.0, 0.001, 0.02) == pytest.approx(1.0)      # stiff: with the ramp
    slow = settling_time(0.2, 0.1, 0.02)
    assert slow > 0.2 + 0.1                                         # soft: well after it
    streams = {"x": [Symbol("x", "move", 1, 0, 0.5), Symbol("x", "move", 2, 0.5, 1.0),
                     Symbol("x", "move", 3, 1.0, 1.5)]}
    ends = []
    for tau in (0.005, 0.2):
        ex = ReplayExecutor(ReplayOptions(tau=tau))
        report = TPNController(build_tpn(streams), ex).run()
        assert report.ok
        ends.append(report.time)
    assert ends[0] == pytest.approx(1.5, abs=0.01)
    assert ends[1] > ends[0] + 0.3
