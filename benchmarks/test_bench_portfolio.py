"""The portfolio, the reductions and the stubborn sets (issue 24), whole process where a
user would compare.

    python -m pytest benchmarks/test_bench_portfolio.py --benchmark-only

``token_walk`` (``nets.py``) is the shape of the held-out case: 2,421 places, 4,200
transitions, 2,201 reachable markings, written as a contest PNML (no petrikit part).
"""

from __future__ import annotations

import pathlib
import tempfile

import pytest
from nets import kanban, token_walk
from test_bench_io import _mcc_style_pnml
from test_bench_pipeline import MCC, _measure

from petrikit.analysis.reachability import reachability_graph
from petrikit.analysis.reduction import reduce
from petrikit.analysis.siphons import deadlock_free
from petrikit.io.pnml import dumps_pnml, load_pnml, loads_pnml

GLOBAL = ["ReachabilityDeadlock", "OneSafe", "StableMarking", "QuasiLiveness", "Liveness"]


@pytest.fixture(scope="module")
def walk_dir():
    folder = pathlib.Path(tempfile.mkdtemp())
    text = dumps_pnml(token_walk())
    start, end = text.index("<toolspecific"), text.index("</toolspecific>") + 15
    (folder / "model.pnml").write_text(text[:start] + text[end:])   # as the contest's
    return folder


@pytest.mark.benchmark(group="whole process: global examinations, 2,421 places")
@pytest.mark.parametrize("exam", GLOBAL)
@pytest.mark.parametrize("jobs", [1, 2])
def test_global_examinations_on_a_wide_net(benchmark, walk_dir, exam, jobs):
    code, out = _measure(benchmark, ["mcc", str(walk_dir), "--examination", exam,
                                     "--timeout", "10", "--jobs", str(jobs)])
    assert code == 0
    assert out.startswith(f"FORMULA {exam} ")


@pytest.mark.benchmark(group="deadlock: stubborn sets")
@pytest.mark.parametrize("stubborn", [True, False], ids=["stubborn", "every-interleaving"])
def test_kanban5_space_for_deadlocks(benchmark, stubborn):
    # the exploration a deadlock question makes (the state equation and the siphons
    # settle Kanban without one: this times what a net they cannot settle costs)
    net = kanban(5)
    graph = benchmark.pedantic(reachability_graph, args=(net,),
                               kwargs={"edges": False, "parents": True, "stubborn": stubborn},
                               rounds=3, iterations=1)
    assert graph.complete
    assert len(graph.dead) == 0
    benchmark.extra_info["states"] = graph.n_states


@pytest.mark.benchmark(group="structural reductions")
def test_reduce_27370_transitions(benchmark):
    net = loads_pnml(_mcc_style_pnml(754, 27_370).encode(), ids=True)
    r = benchmark.pedantic(reduce, args=(net, "deadlock"), rounds=3, iterations=1)
    assert len(r.net.transitions) <= len(net.transitions)
    benchmark.extra_info["removed"] = r.summary()


@pytest.mark.benchmark(group="siphons and traps")
@pytest.mark.parametrize("model", ["Dekker-PT-010", "TokenRing-PT-005", "Peterson-PT-2"])
def test_siphon_trap_deadlock_freedom(benchmark, model):
    net = load_pnml(MCC / model / "model.pnml", ids=True)
    assert benchmark.pedantic(deadlock_free, args=(net,), rounds=3, iterations=1)


@pytest.mark.benchmark(group="whole process: reachability with guided stubborn sets")
@pytest.mark.parametrize("switch", [[], ["--no-stubborn"]], ids=["guided", "every-interleaving"])
@pytest.mark.parametrize("exam", ["ReachabilityCardinality", "ReachabilityFireability"])
def test_kanban5_reachability_examinations(benchmark, exam, switch):
    code, out = _measure(benchmark, ["mcc", str(MCC / "Kanban-PT-00005"), "--examination",
                                     exam, "--timeout", "10", "--jobs", "1", *switch])
    benchmark.extra_info["answered"] = out.count("FORMULA")
    assert code == 0
    assert out.count("FORMULA") == 16


@pytest.mark.benchmark(group="guided stubborn sets: one query's space")
@pytest.mark.parametrize("guided", [True, False], ids=["guided", "every-interleaving"])
def test_kanban5_invariant_space(benchmark, guided):
    from petrikit.analysis.query import parse_query
    from petrikit.analysis.query.guided import goal_tables

    net = kanban(5)
    target = parse_query(f"EF {net.place_names[0]} >= 6", net).formula    # never: 5 cards
    goal = goal_tables(net, target) if guided else None
    graph = benchmark.pedantic(reachability_graph, args=(net,),
                               kwargs={"edges": False, "parents": True, "stubborn": guided,
                                       "goal": goal}, rounds=3, iterations=1)
    assert graph.complete
    benchmark.extra_info["states"] = graph.n_states
