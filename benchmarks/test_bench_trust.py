"""The costs that issue 22 bounded (pytest-benchmark; not part of the tests).

    python -m pytest benchmarks/test_bench_trust.py --benchmark-only

- ``test_latched_events``: 30,000 latched events through the runner (the oldest
  occurrence of a name is found in O(1); this grew quadratically);
- ``test_fmt_refuses_a_loop_free_net_past_the_limit``: the pre-scan that refuses a file
  of 1,000,001 plain places before parsing it (it parsed for 52 s first);
- ``test_guard_rejecting_every_binding``: the unfolding's binding search stopped by a
  0.5 s budget (it ignored the budget and ran for hours);
- ``test_reach_stops_at_the_memory_ceiling``: Kanban(9) under a 300 MB ceiling.
"""

from __future__ import annotations

import pytest

from petrikit import NetBuilder, Runner
from petrikit.analysis.budget import Budget
from petrikit.analysis.reachability import reachability_graph
from petrikit.core.petri.unfolding import UnfoldError, unfold
from petrikit.dsl import parse_net
from petrikit.errors import DSLSyntaxError


def _latch_net():
    b = NetBuilder("latch")
    b.place("p", tokens=1)
    b.place("out", color="int")
    b.transition("t", on="go", fields=("x",))
    b.arc("p", "t")
    b.arc("t", "p")
    b.arc("t", "out", inscription="x")
    return b.build()


@pytest.mark.benchmark(group="trust")
def test_latched_events(benchmark):
    net = _latch_net()

    def play():
        runner = Runner(net, events="latch")
        for k in range(30_000):
            runner.signal("go", at=k * 1e-3, x=k % 7)
        runner.advance_to(31.0)
        return runner

    benchmark.pedantic(play, rounds=3, iterations=1)
    benchmark.extra_info["events"] = 30_000


@pytest.mark.benchmark(group="trust")
def test_fmt_refuses_a_loop_free_net_past_the_limit(benchmark):
    text = "".join(f"place p{i}\n" for i in range(1_000_001))

    def refuse():
        with pytest.raises(DSLSyntaxError, match="more than 1,000,000"):
            parse_net(text)

    benchmark.pedantic(refuse, rounds=3, iterations=1)


@pytest.mark.benchmark(group="trust")
def test_guard_rejecting_every_binding(benchmark):
    net = parse_net("colorset Big = int 0..99999\nplace a : Big = 1\nplace b : Big = 2\n"
                    "place c : Big\ntransition t when x + y < 0 : a(x) + b(y) -> c(x)\n")

    def stop():
        with pytest.raises(UnfoldError, match="timeout"):
            unfold(net, budget=Budget(timeout=0.5))

    benchmark.pedantic(stop, rounds=3, iterations=1)


@pytest.mark.benchmark(group="trust")
def test_reach_stops_at_the_memory_ceiling(benchmark):
    import pathlib

    from petrikit.core.limits import resident_bytes
    from petrikit.dsl import load_net

    net = load_net(pathlib.Path(__file__).resolve().parents[1] / "examples" / "kanban.pn",
                   defines={"N": 9})
    cap = (resident_bytes() or 0) + (200 << 20)

    def explore():
        return reachability_graph(net, budget=Budget(max_memory=cap))

    graph = benchmark.pedantic(explore, rounds=3, iterations=1)
    assert graph.reason == "memory"
    benchmark.extra_info["states"] = graph.n_states
