"""Commands from a running net to an executor: ``petrikit run --executor``."""

from __future__ import annotations

import threading

from petrikit import Runner
from petrikit.dsl import parse_net
from petrikit.plugins.bridge import CommandBridge
from petrikit.plugins.interfaces import Executor
from petrikit.symbols import Completion

NET = """
net cell
place idle = 2
place busy
place done
transition go : idle -> busy with command = "move", component = "arm", goal = (0.5, 1.0), duration = 0.25, done = "finished"
transition back on finished(status) when status == "done" : busy -> done
"""


class Recorder(Executor):
    def __init__(self, fail=()):
        super().__init__()
        self.fail = set(fail)

    def _start(self, symbol):
        if symbol.id in self.fail:
            self._failed(symbol, "stalled")
        else:
            self._done(symbol)


def test_an_annotated_transition_sends_a_symbol_and_its_completion_fires_the_next():
    runner = Runner(parse_net(NET))
    bridge = CommandBridge(runner, Recorder())
    runner.advance_to(1.0)
    assert [(s.id, s.component, s.primitive, s.goal, s.duration) for s in bridge.sent] == [
        (1, "arm", "move", (0.5, 1.0), 0.25), (2, "arm", "move", (0.5, 1.0), 0.25)]
    assert [c.status for c in bridge.completions] == ["done", "done"]
    assert runner.marking["done"] == 2
    assert runner.marking["busy"] == 0


def test_a_failed_command_is_reported_and_its_guarded_event_is_not_taken():
    runner = Runner(parse_net(NET))
    bridge = CommandBridge(runner, Recorder(fail={2}))
    runner.advance_to(1.0)
    assert [(c.id, c.status, c.detail) for c in bridge.completions] == [
        (1, "done", ""), (2, "failed", "stalled")]
    assert runner.marking["done"] == 1
    assert runner.marking["busy"] == 1


class Raising(Executor):
    def _start(self, symbol):
        raise RuntimeError("no power")


def test_an_executor_that_raises_fails_its_command_and_the_run_goes_on():
    runner = Runner(parse_net(NET))
    bridge = CommandBridge(runner, Raising())
    runner.advance_to(1.0)
    assert [(c.status, c.detail) for c in bridge.completions] == [
        ("failed", "the executor raised RuntimeError: no power")] * 2
    assert runner.marking["busy"] == 2


class Later(Executor):
    """Completes from another thread, after start returned."""

    def __init__(self):
        super().__init__()
        self.threads = []

    def _start(self, symbol):
        report = self._report
        th = threading.Thread(target=lambda: report(Completion(symbol.id, "done", 0.0)))
        self.threads.append(th)
        th.start()


def test_completions_from_other_threads_are_taken_in_by_drain():
    runner = Runner(parse_net(NET))
    executor = Later()
    bridge = CommandBridge(runner, executor)
    runner.advance_to(0.0)
    for th in executor.threads:
        th.join()
    before = len(bridge.completions)       # some may have come in at the second firing
    assert bridge.drain() == 2 - before
    assert len(bridge.completions) == 2
    runner.advance_to(1.0)
    assert len(bridge.completions) == 2
    assert runner.marking["done"] == 2


def test_transitions_without_a_command_send_nothing():
    runner = Runner(parse_net("place p = 1\nplace q\ntransition t : p -> q\n"))
    bridge = CommandBridge(runner, Recorder())
    runner.advance_to(1.0)
    assert bridge.sent == []
    assert bridge.drain() == 0
