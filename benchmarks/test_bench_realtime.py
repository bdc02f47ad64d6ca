"""Real-time dispatch jitter of the TPN controller (pytest-benchmark; not part of the tests).

    python -m pytest benchmarks/test_bench_realtime.py --benchmark-only

Plays the keyboard demo's learned net at three times the demonstration speed on the
wall clock, with the sim executor reporting completions from timer threads, and
records how late every execution symbol was dispatched (target: p99 under 1 ms).
"""

from __future__ import annotations

import pytest

from petrikit.demos.keyboard import demonstration
from petrikit.plugins.executors.sim import SimExecutor, SimOptions
from petrikit.profiles.tpn.controller import TPNController
from petrikit.profiles.tpn.learn import learn


@pytest.mark.benchmark(group="real-time dispatch jitter")
def test_realtime_jitter(benchmark):
    demo, _ = demonstration()
    net = learn(demo, options={"min_wait": 0.05})
    stats = {}

    def play():
        controller = TPNController(net, SimExecutor(SimOptions(realtime=True)), seed=1 / 3,
                                   realtime=True)
        report = controller.run()
        assert report.ok
        stats.update(controller.jitter_stats() or {})

    benchmark.pedantic(play, rounds=3, iterations=1)
    benchmark.extra_info.update({k: round(v, 4) for k, v in stats.items()})
