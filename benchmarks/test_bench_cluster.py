"""Distributed exploration on a local Ray against the one-process kernel
(pytest-benchmark; not part of the test run).

    python -m pytest benchmarks/test_bench_cluster.py --benchmark-only -p no:xdist -s
    PETRIKIT_BENCH_KANBAN8=1 python -m pytest benchmarks/test_bench_cluster.py \\
        --benchmark-only -p no:xdist -s -k kanban8      # 133,865,325 states, minutes

Kanban(6) (11,261,376 states) on 1, 2 and 4 workers, in one Ray session started once
(its start-up is not in the figures; the workers' is), each checked against the
kernel's counts; the printed lines give the time, the states, peak memory and CPU
seconds of each worker.  On a 2-core machine, 4 workers show the protocol's cost,
not a speed-up.
"""

from __future__ import annotations

import os
import pathlib

import pytest

from petrikit.analysis.reachability import reachability_graph
from petrikit.dsl import load_net

ROOT = pathlib.Path(__file__).resolve().parents[1]
ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def session():
    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR",
             log_to_driver=False, object_store_memory=2 << 30)
    yield
    ray.shutdown()


def _show(label, space):
    shares = ", ".join(f"{w['states']:,} states / {w['peak_bytes'] / 2**20:,.0f} MB / "
                       f"{w['cpu_seconds']:.1f} s CPU" for w in space.workers)
    print(f"\n{label}: {space.states:,} states, {space.edges:,} edges in {space.seconds:.2f} s "
          f"({space.levels} levels, {space.batches} batches); per worker: {shares}")


@pytest.mark.benchmark(group="cluster: Kanban(6) on a local Ray")
@pytest.mark.parametrize("workers", [1, 2, 4])
def test_kanban6_on_ray_workers(benchmark, session, workers):
    from petrikit.analysis.distributed import explore_distributed

    net = load_net(ROOT / "examples/kanban.pn", defines={"N": 6})
    out = {}

    def run():
        out["space"] = explore_distributed(net, cluster="ray", workers=workers)

    benchmark.pedantic(run, rounds=2, iterations=1)
    space = out["space"]
    assert (space.complete, space.states, space.edges) == (True, 11_261_376, 115_708_992)
    assert max(w["states"] for w in space.workers) <= 0.6 * space.states or workers == 1
    benchmark.extra_info["workers"] = space.workers
    _show(f"{workers} Ray workers", space)


@pytest.mark.benchmark(group="cluster: Kanban(6) on a local Ray")
def test_kanban6_in_one_process(benchmark):
    net = load_net(ROOT / "examples/kanban.pn", defines={"N": 6})
    graph = benchmark.pedantic(lambda: reachability_graph(net, edges=False, parents=True),
                               rounds=2, iterations=1)
    assert graph.n_states == 11_261_376


@pytest.mark.skipif(not os.environ.get("PETRIKIT_BENCH_KANBAN8"),
                    reason="minutes: set PETRIKIT_BENCH_KANBAN8=1")
def test_kanban8_through_the_cluster(session):
    from petrikit.analysis.distributed import explore_distributed

    net = load_net(ROOT / "examples/kanban.pn", defines={"N": 8})
    space = explore_distributed(net, cluster="ray", workers=2)
    assert (space.complete, space.states) == (True, 133_865_325)
    _show("Kanban(8), 2 Ray workers", space)
