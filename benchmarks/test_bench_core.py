"""Core engine throughput (pytest-benchmark; not part of the test run).

    python -m pytest benchmarks --benchmark-only

Each token-game case fires 100,000 transitions through ``Runner.run`` with a
seeded random enabled transition each step; firings/s = 100,000 / mean time.
"""

from __future__ import annotations

import numpy as np
import pytest
from nets import kanban, ring

from petrikit import NetBuilder, RandomPolicy, Runner, enabled_transitions, fire
from petrikit.core.petri import tokengame

FIRINGS = 100_000
NETS = {"kanban5": lambda: kanban(5), "ring1000": lambda: ring(1000)}


def _report(benchmark, count):
    benchmark.extra_info["per_second"] = round(count / benchmark.stats.stats.mean)


@pytest.mark.benchmark(group="token game through the runner")
@pytest.mark.parametrize("name", list(NETS))
def test_runner_token_game(benchmark, name):
    net = NETS[name]()

    def play():
        result = Runner(net, policy=RandomPolicy(seed=1)).run(max_firings=FIRINGS)
        assert result.fired == FIRINGS
        return result

    benchmark(play)
    _report(benchmark, FIRINGS)


@pytest.mark.benchmark(group="token game, pure-Python fallback (no C kernel)")
@pytest.mark.parametrize("name", list(NETS))
def test_python_fallback_token_game(benchmark, name):
    net = NETS[name]()
    steps = 20_000

    def play():
        counts = np.array(net.initial_marking.counts)
        out = tokengame.play(net, counts, RandomPolicy(seed=1), steps, None, use_kernel=False)
        assert out.fired == steps

    benchmark.pedantic(play, rounds=3, iterations=1)
    _report(benchmark, steps)


@pytest.mark.benchmark(group="single fire() calls")
@pytest.mark.parametrize("name", list(NETS))
def test_single_fire(benchmark, name):
    net = NETS[name]()
    m = net.initial_marking
    t = enabled_transitions(net, m)[0]
    calls = 10_000

    def many():
        for _ in range(calls):
            fire(net, m, t)

    benchmark(many)
    _report(benchmark, calls)


def _guarded_colored_net():
    """Jobs with sizes circulate between two stations; guards route them by size."""
    b = NetBuilder("colored_guards", params={"limit": 50})
    b.place("queue", color="int", tokens=list(range(0, 100, 7)))
    b.place("small", color="int")
    b.place("large", color="int")
    b.transition("route_small", guard="n < limit")
    b.transition("route_large", guard="n >= limit")
    b.transition("back_small", after=1)
    b.transition("back_large", after=2)
    b.arc("queue", "route_small", inscription="n")
    b.arc("route_small", "small", inscription="n + 1")
    b.arc("queue", "route_large", inscription="n")
    b.arc("route_large", "large", inscription="n - 1")
    b.arc("small", "back_small", inscription="n")
    b.arc("back_small", "queue", inscription="n")
    b.arc("large", "back_large", inscription="n")
    b.arc("back_large", "queue", inscription="n")
    return b.build()


@pytest.mark.benchmark(group="colored firings with guards through the runner")
def test_colored_runner(benchmark):
    net = _guarded_colored_net()
    count = 5_000

    def play():
        result = Runner(net, policy=RandomPolicy(seed=1)).run(max_firings=count)
        assert result.fired == count

    benchmark.pedantic(play, rounds=5, iterations=1)
    _report(benchmark, count)


@pytest.mark.benchmark(group="single colored fire() calls with a binding")
def test_colored_fire(benchmark):
    net = _guarded_colored_net()
    m = net.initial_marking
    calls = 5_000

    def many():
        for _ in range(calls):
            fire(net, m, "route_small", {"n": 7})

    benchmark(many)
    _report(benchmark, calls)
