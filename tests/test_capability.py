"""Compensation within what a component can do: the controller never commands a symbol
faster than its component has been seen to move, or than its executor declares; what it
cannot make up is carried on; symbols the net commands too fast are reported."""

from __future__ import annotations

import math

import pytest

from petrikit.plugins.executors.sim import SimExecutor
from petrikit.profiles.tpn.controller import TPNController
from petrikit.profiles.tpn.learn import learn
from petrikit.worlds.scripted import perform

SCRIPT = {"arm": [step for goal in (1.0, 0.0, 1.0, 0.0, 1.0, 0.0)
                  for step in (("move", goal, 0.3), ("wait", 0.3))][:-1]}


class Limited(SimExecutor):
    """A component that needs at least ``least`` seconds for any move: commanded less, it
    still takes that long (as a finger that cannot stroke faster); and it settles
    ``settle`` seconds after every move."""

    def __init__(self, least: float, declared: object = None, settle: float = 0.0) -> None:
        super().__init__()
        self.least = least
        self.declared = declared
        self.settle = settle

    def _start(self, symbol):
        now = self.clock()
        end = now + max(symbol.duration, self.least) + self.settle
        self.log.append((symbol, now, end))
        self._done(symbol, at=end)

    def capability(self, component, primitive):
        if isinstance(self.declared, Exception):
            raise self.declared
        return self.declared


@pytest.fixture(scope="module")
def net():
    return learn(perform(SCRIPT, seed=4, jitter=0.0))


def lateness(report) -> float:
    """How late the last move completed, against the schedule the net commands."""
    return max(d.end for d in report.dispatched)


def test_compensation_never_shortens_a_move_below_what_the_component_can_do(net):
    """Each move settles 50 ms late, so compensation shortens the next ones; the 0.24 s
    strokes would go to 0.19 s, under the 0.2 s the executor says the component needs,
    and are held there, the rest of the delay carried on."""
    seed = 0.8
    plain = TPNController(net, Limited(0.2, declared=0.2, settle=0.05), seed=seed).run()
    paced = TPNController(net, Limited(0.2, declared=0.2, settle=0.05), seed=seed,
                          compensate=True).run()
    moves = [d for d in paced.dispatched if d.symbol.primitive == "move"]
    assert len(moves) == 6
    assert min(d.symbol.duration for d in moves) >= 0.2 - 1e-9
    assert any(abs(d.symbol.duration - 0.2) < 1e-9 for d in moves)    # held at the floor
    assert lateness(paced) <= lateness(plain) + 1e-9
    assert plain.ok
    assert paced.ok
    free = TPNController(net, Limited(0.0, declared=0.0, settle=0.05), seed=seed,
                         compensate=True).run()
    assert min(d.symbol.duration for d in free.dispatched
               if d.symbol.primitive == "move") < 0.2              # nothing held it


def test_without_a_declaration_the_fastest_move_seen_is_the_floor(net):
    """Strokes commanded 0.09 s take 0.2 s: compensation would shorten the next ones to
    make up the delay, and the finger would overshoot; the fastest stroke seen (0.22 s,
    settling included) holds them at what the net commands."""
    plain = TPNController(net, Limited(0.2, settle=0.02), seed=0.3).run()
    paced = TPNController(net, Limited(0.2, settle=0.02), seed=0.3, compensate=True).run()
    commanded = [d.symbol.duration for d in plain.dispatched if d.symbol.primitive == "move"]
    held = [d.symbol.duration for d in paced.dispatched if d.symbol.primitive == "move"]
    assert held == pytest.approx(commanded)
    # declared able to go as fast as it likes, the same component is sped up
    unbound = TPNController(net, Limited(0.2, declared=0.0, settle=0.02), seed=0.3,
                            compensate=True).run()
    shortened = [d.symbol.duration for d in unbound.dispatched if d.symbol.primitive == "move"]
    assert min(shortened) < min(commanded)


def test_symbols_commanded_below_capability_are_reported(net):
    report = TPNController(net, Limited(0.2), seed=0.3).run()
    below = report.below_capability
    assert len(below) == 5
    assert {b["component"] for b in below} == {"arm"}
    assert all(b["commanded"] < b["capability"] for b in below)
    assert "commanded faster than their component can move" in report.summary()
    relaxed = TPNController(net, Limited(0.2), seed=1.0).run()       # 0.3 s strokes
    assert relaxed.below_capability == []


def test_an_executor_declares_a_capability(net):
    controller = TPNController(net, Limited(0.25, declared=0.25, settle=0.05), seed=0.9,
                               compensate=True)
    assert controller.capability("arm", "move") == 0.25
    report = controller.run()
    moves = [d for d in report.dispatched if d.symbol.primitive == "move"]
    assert all(d.symbol.duration >= 0.25 - 1e-9 for d in moves)    # from the first one
    fast = TPNController(net, Limited(0.25, declared=0.25), seed=0.3).run()
    assert len(fast.below_capability) == 6                   # every one, from the first


@pytest.mark.parametrize("nonsense", [-1.0, math.nan, math.inf, 1e9, "fast", True,
                                      RuntimeError("no idea")])
def test_a_capability_that_is_nonsense_is_reported_and_ignored(net, nonsense):
    report = TPNController(net, Limited(0.0, declared=nonsense), seed=0.3,
                           compensate=True).run()
    assert report.ok
    assert len(report.notes) == 1
    assert "ignored" in report.notes[0]
