"""Distributed exploration: the partitions' protocol against the kernel (in this
process), then on a local Ray when Ray is installed."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petrikit.analysis.budget import Budget
from petrikit.analysis.distributed import ClusterError, explore_distributed
from petrikit.analysis.reachability import reachability_graph
from petrikit.cli import main
from petrikit.core.petri.formula import Deadlock, Le, Linear, evaluate
from petrikit.core.petri.matrices import steps
from petrikit.dsl import load_net

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from test_symbolic import bounded_nets

ROOT = pathlib.Path(__file__).parent.parent


def _depths(g):
    depth = np.zeros(g.n_states, dtype=np.int64)
    for i in range(1, g.n_states):
        depth[i] = depth[g.parents[i]] + 1
    return depth


def _replay(net, trace):
    s = steps(net)
    names = [t.name for t in net.transitions]
    m = net.initial_marking.counts.astype(np.int64)
    for name in trace:
        t = names.index(name)
        assert s.enabled(m)[t]
        m = s.fire(m, t)
    return m


def _same_as_kernel(net, space, g):
    assert space.complete
    assert (space.states, space.edges, space.dead) == (g.n_states, g.n_edges, len(g.dead))
    assert space.place_max == g.place_maxima.tolist()
    assert space.place_min == g.place_minima.tolist()
    assert (space.max_tokens_in_place, space.max_tokens_per_marking) == \
        (g.max_tokens_in_place, g.max_tokens_per_marking)
    assert sum(w["states"] for w in space.workers) == g.n_states


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(bounded_nets(), st.integers(1, 4))
def test_partitions_give_the_kernel_s_counts_and_shortest_deadlocks(net, workers):
    space = explore_distributed(net, cluster="inprocess", workers=workers)
    g = reachability_graph(net)
    _same_as_kernel(net, space, g)
    if len(g.dead):
        trace = space.deadlock_trace
        assert len(trace) == int(_depths(g)[g.dead].min())
        assert not steps(net).enabled(_replay(net, trace)).any()
    else:
        assert space.deadlock_trace is None


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(bounded_nets(), st.data())
def test_a_goal_is_found_at_its_shortest_depth(net, data):
    place = data.draw(st.integers(0, len(net.places) - 1))
    at_least = data.draw(st.integers(0, 4))
    goal = Le(Linear(((place, -1),), at_least))          # M(place) >= at_least
    g = reachability_graph(net)
    counts = g.counts()
    hold = evaluate(goal, net, lambda p: counts[:, p], g.n_states)
    space = explore_distributed(net, cluster="inprocess", workers=3, goal=goal)
    assert space.goal_reached == bool(hold.any())
    if hold.any():
        assert space.reason == "goal"
        assert len(space.goal_trace) == int(_depths(g)[hold].min())
        assert _replay(net, space.goal_trace)[place] >= at_least
    else:
        assert space.complete


def test_bad_arguments_are_named():
    net = load_net(ROOT / "examples/kanban.pn", defines={"N": 1})
    with pytest.raises(ClusterError, match="workers"):
        explore_distributed(net, cluster="inprocess", workers=0)
    with pytest.raises(ClusterError, match="unknown cluster"):
        explore_distributed(net, cluster="dask")
    with pytest.raises(ClusterError, match="ray://HOST:PORT"):
        explore_distributed(net, cluster="ray://nowhere")
    with pytest.raises(ClusterError, match="cluster must be"):
        explore_distributed(net, cluster=2)
    with pytest.raises(ClusterError, match="state formula"):
        explore_distributed(net, cluster="inprocess", goal="EF deadlock")
    colored = load_net(ROOT / "examples/philosophers.pn", defines={"N": 3})
    if not colored.is_plain:
        with pytest.raises(ClusterError, match="unfold"):
            explore_distributed(colored, cluster="inprocess")


def test_a_deadline_stops_the_partitions():
    net = load_net(ROOT / "examples/kanban.pn", defines={"N": 6})
    space = explore_distributed(net, cluster="inprocess", workers=2,
                                budget=Budget(timeout=0.5))
    assert (space.complete, space.reason) == (False, "timeout")
    assert 0 < space.states < 11_261_376


def test_without_ray_the_extra_is_named(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)
    assert main(["reach", "examples/kanban.pn", "--cluster", "ray"]) == 2
    assert "petrikit[cluster]" in capsys.readouterr().err


def test_reach_cluster_usage(capsys):
    assert main(["reach", "examples/kanban.pn", "--workers", "2"]) == 2
    assert main(["reach", "examples/kanban.pn", "--cluster", "inprocess", "--symbolic"]) == 2
    assert main(["reach", "examples/kanban.pn", "-D", "N=3", "--cluster", "inprocess",
                 "--workers", "2", "--json"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out[out.index("{"):])
    assert (data["states"], data["edges"], data["complete"]) == (58_400, 446_400, True)


def test_an_address_that_does_not_answer_is_reported_quickly(capsys):
    pytest.importorskip("ray")
    started = time.monotonic()
    assert main(["reach", "examples/kanban.pn", "--cluster", "ray://127.0.0.1:9"]) == 2
    assert time.monotonic() - started < 30
    assert "does not answer" in capsys.readouterr().err


# ---------------------------------------------------------------------------- on Ray


@pytest.fixture(scope="module")
def ray_session():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR",
             log_to_driver=False, object_store_memory=256 << 20)
    yield ray
    ray.shutdown()


@pytest.mark.parametrize(("workers", "n"), [(2, 4), (4, 3)])
def test_ray_workers_count_kanban_as_the_kernel_does(ray_session, workers, n):
    net = load_net(ROOT / "examples/kanban.pn", defines={"N": n})
    space = explore_distributed(net, cluster="ray", workers=workers)
    g = reachability_graph(net)
    _same_as_kernel(net, space, g)
    assert max(w["states"] for w in space.workers) <= 0.6 * g.n_states
    assert space.batches > 0
    assert space.engine == f"Ray actors ({workers} workers)"


def test_ray_finds_a_shortest_deadlock_and_a_goal(ray_session):
    net = load_net(ROOT / "examples/philosophers.pn", defines={"N": 6})
    from petrikit.analysis.unfolding import finite_unfolding

    unfolding = finite_unfolding(net)
    plain = unfolding.net if unfolding else net
    space = explore_distributed(plain, cluster="ray", workers=2, goal=Deadlock())
    g = reachability_graph(plain)
    assert space.goal_reached is True
    assert len(space.goal_trace) == int(_depths(g)[g.dead].min())
    assert not steps(plain).enabled(_replay(plain, space.goal_trace)).any()


def test_a_worker_that_dies_ends_the_run_incomplete(ray_session):
    net = load_net(ROOT / "examples/kanban.pn", defines={"N": 6})
    result = {}

    def explore():
        result["space"] = explore_distributed(net, cluster="ray", workers=2)

    def partitions():
        return sorted(a["name"] for a in ray_session.util.list_named_actors(all_namespaces=True)
                      if a["name"].startswith("petrikit-partition-"))

    thread = threading.Thread(target=explore)
    thread.start()
    time.sleep(4)      # past the pilot and a widening restart, into the levels
    names = partitions()
    assert names
    ray_session.kill(ray_session.get_actor(names[-1], namespace="petrikit"))
    thread.join(timeout=120)
    space = result["space"]
    assert (space.complete, space.reason) == (False, "worker")
    assert any("died" in note for note in space.notes)


def test_a_memory_ceiling_stops_every_worker_and_leaves_no_process():
    """A local Ray started by the command: the ceiling stops the run (exit 3) and the
    command's Ray is gone after it."""
    pytest.importorskip("ray")
    done = subprocess.run(
        [sys.executable, "-m", "petrikit", "reach", "examples/kanban.pn", "-D", "N=6",
         "--cluster", "ray", "--workers", "2", "--max-memory", "400M", "--json"],
        cwd=ROOT, capture_output=True, text=True, timeout=240, check=False)
    assert done.returncode == 3, done.stderr
    out = done.stdout
    data = json.loads(out[out.index("{"):])
    assert (data["complete"], data["reason"]) == (False, "memory")
    time.sleep(2)
    left = subprocess.run(["pgrep", "-f", "ray::_Worker"], capture_output=True, text=True,
                          check=False)
    assert left.stdout.strip() == ""


def test_query_on_the_cluster_agrees_with_the_solver(capsys):
    """EF and AG questions by distributed exploration: the solver's answers, a
    witness that replays, and other kinds of question refused by name."""
    asked = ['EF deadlock', 'AG not deadlock', 'EF ("Pm[1]" >= 2 and fireable("tok[1]"))',
             'AG "Pm[1]" <= 1']
    for file, n in (("examples/philosophers.pn", 4), ("examples/kanban.pn", 2)):
        argv = ["query", file, "-D", f"N={n}", *asked, "--json"]
        main(argv)
        solver = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
        main([*argv, "--cluster", "inprocess", "--workers", "3"])
        ours = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
        assert [r["value"] for r in ours] == [r["value"] for r in solver]
        net = load_net(ROOT / file, defines={"N": n})
        from petrikit.analysis.unfolding import finite_unfolding

        unfolding = finite_unfolding(net)
        plain = unfolding.net if unfolding else net
        for r in ours:
            if r["witness"] is not None:
                _replay(plain, r["witness"])
    assert main(["query", "examples/kanban.pn", 'bound("Pm[1]")', "--cluster",
                 "inprocess"]) == 2
    assert "bound question" in capsys.readouterr().err


def test_progress_after_each_level():
    net = load_net(ROOT / "examples/kanban.pn", defines={"N": 2})
    seen = []
    space = explore_distributed(net, cluster="inprocess", workers=2,
                                progress=lambda states, edges: seen.append((states, edges)))
    assert len(seen) == space.levels
    assert seen == sorted(seen)
    assert seen[-1] == (space.states, space.edges)
