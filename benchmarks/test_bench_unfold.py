"""Colored nets at P/T speed: the unfolding's rate, and exploring a colored net through
its unfolding against the hand-written P/T net (pytest-benchmark; not in the test run).

    python -m pytest benchmarks/test_bench_unfold.py --benchmark-only
"""

from __future__ import annotations

import pathlib
import resource
import subprocess
import sys
import time

import pytest
from nets import colored_grid, colored_philosophers

from petrikit.analysis import reachability_graph, unfold
from petrikit.dsl import load_net, parse_net

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.benchmark(group="unfolding: transitions per second")
@pytest.mark.parametrize(("text", "transitions", "pruned"), [
    (colored_grid(300), 89_700, 1),
    (colored_philosophers(20_000), 100_000, 100_000),
], ids=["grid-300", "philosophers-20000"])
@pytest.mark.parametrize("prune", [False, True], ids=["whole", "pruned"])
def test_unfolding_rate(benchmark, text, transitions, pruned, prune):
    # the grid's places hold one color each: one of its 89,700 bindings can ever fire;
    # every binding of the philosophers can, so pruning there only costs its fixed point
    net = parse_net(text)
    u = benchmark.pedantic(unfold, args=(net,), kwargs={"prune": prune}, rounds=3,
                           iterations=1)
    assert len(u.net.transitions) == (pruned if prune else transitions)
    benchmark.extra_info["per_second"] = round(transitions / benchmark.stats.stats.mean)


@pytest.mark.benchmark(group="exploring: colored through its unfolding vs hand-written")
@pytest.mark.parametrize("kind", ["colored", "hand-written"])
def test_explore_philosophers_12(benchmark, kind):
    """The state space of 12 philosophers, unfolding included for the colored net."""
    if kind == "colored":
        net = parse_net(colored_philosophers(12))

        def run():
            return reachability_graph(unfold(net).net, edges=False, parents=False)
    else:
        net = load_net(EXAMPLES / "philosophers.pn", defines={"N": 12})

        def run():
            return reachability_graph(net, edges=False, parents=False)
    graph = benchmark.pedantic(run, rounds=3, iterations=1)
    assert graph.complete
    assert graph.n_states == 531_441              # 3 ** 12, as for the hand-written net
    benchmark.extra_info["states"] = graph.n_states
    benchmark.extra_info["per_second"] = round(graph.n_states / benchmark.stats.stats.mean)


@pytest.mark.benchmark(group="whole process: petrikit reach, colored vs hand-written")
@pytest.mark.parametrize("kind", ["colored", "hand-written"])
def test_whole_process_reach(benchmark, kind, tmp_path):
    """``petrikit reach`` start to exit, imports included."""
    if kind == "colored":
        path = tmp_path / "colored_philosophers.pn"
        path.write_text(colored_philosophers(12))
        command = [sys.executable, "-m", "petrikit", "reach", str(path), "--no-edges"]
    else:
        command = [sys.executable, "-m", "petrikit", "reach",
                   str(EXAMPLES / "philosophers.pn"), "-D", "N=12", "--no-edges"]

    def run():
        started = time.perf_counter()
        out = subprocess.run(command, capture_output=True, text=True, check=True)
        return out.stdout, time.perf_counter() - started

    stdout, _ = benchmark.pedantic(run, rounds=3, iterations=1)
    benchmark.extra_info["command"] = " ".join(command[1:])
    benchmark.extra_info["stdout"] = stdout.strip()
    benchmark.extra_info["peak_mb"] = round(
        resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024)


@pytest.mark.benchmark(group="whole process: unfolding 89,700 transitions")
@pytest.mark.parametrize("command", ["check", "convert"])
def test_whole_process_unfold(benchmark, command, tmp_path):
    """``petrikit check`` (unfolding, LP, state space, report) and ``petrikit convert
    --unfold`` (unfolding, then printing 7 MB of text) of the grid-300 net, start to
    exit."""
    path = tmp_path / "grid.pn"
    path.write_text(colored_grid(300))
    argv = [sys.executable, "-m", "petrikit", "check", str(path)] if command == "check" else \
        [sys.executable, "-m", "petrikit", "convert", str(path), "--unfold", "--to", "pn",
         "-o", str(tmp_path / "unfolded.pn")]

    def run():
        return subprocess.run(argv, capture_output=True, text=True, check=True).stdout

    benchmark.pedantic(run, rounds=3, iterations=1)
    benchmark.extra_info["command"] = " ".join(argv[1:])
    benchmark.extra_info["peak_mb"] = round(
        resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024)
