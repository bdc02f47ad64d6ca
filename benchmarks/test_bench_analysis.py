"""State-space and boundedness speed (pytest-benchmark; not part of the test run).

    python -m pytest benchmarks/test_bench_analysis.py --benchmark-only
"""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import pytest
from nets import kanban

from petrikit.analysis import boundedness, is_bounded, minimal_coverability_set, reachability_graph
from petrikit.dsl import load_net

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.benchmark(group="reachability: full graph with edges")
@pytest.mark.parametrize(("n", "states", "edges"), [(4, 454_475, 3_979_850),
                                                    (5, 2_546_432, 24_460_016)])
def test_kanban_full_graph(benchmark, n, states, edges):
    net = kanban(n)
    graph = benchmark.pedantic(reachability_graph, args=(net,), rounds=3, iterations=1)
    assert (graph.n_states, graph.n_edges, graph.complete) == (states, edges, True)
    benchmark.extra_info["states_per_second"] = round(states / benchmark.stats.stats.mean)


@pytest.mark.benchmark(group="reachability: states only")
def test_kanban5_states_only(benchmark):
    net = kanban(5)
    graph = benchmark.pedantic(reachability_graph, args=(net,),
                               kwargs={"edges": False, "parents": False}, rounds=5,
                               iterations=1)
    assert graph.n_states == 2_546_432
    benchmark.extra_info["states_per_second"] = round(graph.n_states /
                                                      benchmark.stats.stats.mean)


_MEMORY = """
import json, sys
sys.path.insert(0, {here!r})
from nets import kanban
from petrikit.analysis import reachability_graph
net = kanban({n})
graph = reachability_graph(net, edges={edges}, parents={edges}, max_states=20_000_000)
# VmHWM: this process's own high-water mark (ru_maxrss would start from the parent's at fork)
with open("/proc/self/status") as f:
    peak = next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmHWM:"))
print(json.dumps({{"states": graph.n_states, "edges": graph.n_edges, "peak": peak}}))
"""


@pytest.mark.benchmark(group="reachability: peak memory (whole process)")
@pytest.mark.parametrize(("n", "edges"), [(6, False), (5, True)])
def test_peak_memory(benchmark, n, edges):
    code = _MEMORY.format(here=str(pathlib.Path(__file__).parent), n=n, edges=edges)

    def run():
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True).stdout
        return json.loads(out)

    result = benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info.update(result)
    benchmark.extra_info["bytes_per_state"] = round(result["peak"] / result["states"], 1)
    benchmark.extra_info["peak_mib"] = round(result["peak"] / 2**20)


@pytest.mark.benchmark(group="coverability (minimal coverability set)")
@pytest.mark.parametrize(("name", "defines"), [("kanban", {"N": 1}),
                                               ("philosophers", {"N": 8}),
                                               ("fms", {"N": 3})])
def test_minimal_coverability_set(benchmark, name, defines):
    net = load_net(EXAMPLES / f"{name}.pn", defines=defines)
    cs = benchmark(minimal_coverability_set, net)
    assert cs.bounded
    benchmark.extra_info["places"] = len(net.places)
    benchmark.extra_info["markings"] = len(cs.markings)


@pytest.mark.benchmark(group="coverability (minimal coverability set)")
def test_minimal_coverability_set_unbounded(benchmark):
    net = load_net(EXAMPLES / "kanban.pn", defines={"N": 2})
    # open the system: a source transition feeds cell 1 with cards
    from petrikit.dsl import parse_net, print_net

    text = print_net(net) + "transition more_cards : -> Pkan[1]\n"
    opened = parse_net(text)
    cs = benchmark(minimal_coverability_set, opened)
    assert not cs.bounded
    benchmark.extra_info["markings"] = len(cs.markings)


@pytest.mark.benchmark(group="boundedness by LP (Kanban(20), astronomically many states)")
def test_is_bounded_kanban20(benchmark):
    net = kanban(20)
    assert benchmark(is_bounded, net) is True


@pytest.mark.benchmark(group="boundedness by LP (Kanban(20), astronomically many states)")
def test_full_bounds_report_kanban20(benchmark):
    net = kanban(20)
    report = benchmark(boundedness, net)
    assert all(p.bound == 20 and p.exact for p in report.places)
