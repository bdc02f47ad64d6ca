"""The state-space kernel on several threads: the same graph as on one, numbered in
another breadth-first order, under every budget."""

from __future__ import annotations

import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petrikit.analysis.budget import Budget
from petrikit.analysis.reachability import reachability_graph
from petrikit.cli import main
from petrikit.core.petri.matrices import steps
from petrikit.dsl import load_net
from petrikit.errors import AnalysisError

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from strategies import plain_nets
from test_symbolic import bounded_nets

ROOT = pathlib.Path(__file__).parent.parent


def _graph_of(g):
    """The graph as sets of markings, labelled edges, dead markings and depths, free of
    the state numbering."""
    counts = [tuple(row) for row in g.counts().tolist()]
    depth = np.zeros(g.n_states, dtype=np.int64)
    for i in range(1, g.n_states):     # parents come first in breadth-first order
        assert g.parents[i] < i
        depth[i] = depth[g.parents[i]] + 1
    edges = sorted((counts[s], int(g.labels[e]), counts[int(g.targets[e])])
                   for s in range(g.n_states) for e in range(g.offsets[s], g.offsets[s + 1]))
    return {"states": sorted(counts), "edges": edges, "n_edges": g.n_edges,
            "dead": sorted(counts[int(i)] for i in g.dead), "fired": g.fired.tolist(),
            "depth": sorted(zip(counts, depth.tolist(), strict=True)),
            "maxima": g.place_maxima.tolist(), "minima": g.place_minima.tolist(),
            "most": (g.max_tokens_in_place, g.max_tokens_per_marking)}


def _sorted_keys(g):
    """The packed states in one order (the two runs share the pilot's layout)."""
    keys = g._keys
    return keys[np.lexsort(keys.T[::-1])]


def _parents_replay(net, g):
    """Each state's parent, fired by its transition, gives the state."""
    s = steps(net)
    counts = g.counts()
    for i in range(1, g.n_states):
        after = s.fire(counts[g.parents[i]].astype(np.int64), int(g.via[i]))
        assert after.tolist() == counts[i].tolist()


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(bounded_nets(), st.integers(2, 5))
def test_threads_give_the_graph_of_one_thread(net, jobs):
    one = reachability_graph(net, jobs=1)
    many = reachability_graph(net, jobs=jobs)
    assert one.complete
    assert many.complete
    assert _graph_of(many) == _graph_of(one)
    _parents_replay(net, many)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(bounded_nets(), st.integers(1, 40), st.integers(2, 4))
def test_a_state_limit_keeps_whole_rows(net, limit, jobs):
    """Cut short by max_states: at most that many states, every expanded state with
    all its edges, every stored state reached from an expanded one."""
    full = reachability_graph(net, jobs=1)
    g = reachability_graph(net, jobs=jobs, max_states=limit)
    assert g.n_states <= limit
    if full.n_states <= limit:
        assert g.complete
        assert g.n_states == full.n_states
        return
    assert (g.complete, g.reason) == (False, "max_states")
    s = steps(net)
    counts = g.counts()
    index = {tuple(row): i for i, row in enumerate(counts.tolist())}
    for i in range(g.expanded):
        row = [(int(g.labels[e]), int(g.targets[e]))
               for e in range(g.offsets[i], g.offsets[i + 1])]
        enabled = np.flatnonzero(s.enabled(counts[i].astype(np.int64))).tolist()
        assert [t for t, _ in row] == enabled
        for t, j in row:
            assert index[tuple(s.fire(counts[i].astype(np.int64), t).tolist())] == j
    assert all(g.offsets[i] == g.offsets[i + 1] for i in range(g.expanded, g.n_states))
    assert g.n_edges == g.offsets[-1]
    _parents_replay(net, g)


def test_kanban_and_philosophers_count_alike_on_one_and_two_threads():
    for path, n, words in (("examples/kanban.pn", 4, 1), ("examples/philosophers.pn", 13, 2)):
        net = load_net(ROOT / path, defines={"N": n})
        one = reachability_graph(net, edges=False, parents=False, jobs=1)
        two = reachability_graph(net, edges=False, parents=False, jobs=2)
        assert two._layout.n_words == words      # one-word and two-word keys
        assert (two.n_states, two.n_edges, two.max_tokens_in_place,
                two.max_tokens_per_marking, len(two.dead)) == \
            (one.n_states, one.n_edges, one.max_tokens_in_place,
             one.max_tokens_per_marking, len(one.dead))
        assert np.array_equal(_sorted_keys(two), _sorted_keys(one))


def test_the_same_threads_give_the_same_numbering():
    net = load_net(ROOT / "examples/kanban.pn", defines={"N": 3})
    a = reachability_graph(net, jobs=3)
    b = reachability_graph(net, jobs=3)
    assert np.array_equal(a.counts(), b.counts())
    assert np.array_equal(a.targets, b.targets)
    assert np.array_equal(a.parents, b.parents)


def test_a_count_past_the_pilot_s_widths_is_widened_on_threads_too():
    """The pilot sizes fields from its first 32,768 states; a count first seen later
    overflows its field, and the threaded run starts again wider."""
    from petrikit import NetBuilder

    b = NetBuilder("deep")
    b.place("n", tokens=40_000)
    b.place("m")
    b.transition("t")
    b.arc("n", "t")
    b.arc("t", "m")
    net = b.build()
    g = reachability_graph(net, jobs=2, edges=False)
    assert (g.complete, g.n_states, g.max_tokens_in_place) == (True, 40_001, 40_000)


@pytest.mark.parametrize(("text", "kind"), [("philosophers", "rotate"), ("clients", "permute")])
def test_symmetry_classes_on_threads(text, kind):
    """The quotient by a symmetry (each thread with its own scratch for the least
    marking of a class): the same classes and edges on one thread and on three."""
    from test_symmetry import clients, philosophers

    from petrikit.analysis.symmetry import find_symmetry
    from petrikit.analysis.unfolding import unfold
    from petrikit.dsl import parse_net

    u = unfold(parse_net(philosophers(10) if text == "philosophers" else clients(8)))
    sym = find_symmetry(u)
    assert sym is not None
    assert sym.kind == kind
    one = reachability_graph(u.net, symmetry=sym, jobs=1)
    three = reachability_graph(u.net, symmetry=sym, jobs=3)
    assert _graph_of(three) == _graph_of(one)


def test_a_deadline_and_a_memory_ceiling_stop_the_threads():
    net = load_net(ROOT / "examples/kanban.pn", defines={"N": 7})
    started = time.monotonic()
    g = reachability_graph(net, edges=False, jobs=2, budget=Budget(timeout=0.5))
    assert (g.complete, g.reason) == (False, "timeout")
    assert time.monotonic() - started < 10
    assert g.expanded <= g.n_states
    g = reachability_graph(net, edges=False, jobs=2, budget=Budget(max_memory=300 << 20))
    assert (g.complete, g.reason) == (False, "memory")


def test_jobs_must_be_a_whole_number_in_range():
    net = load_net(ROOT / "examples/kanban.pn", defines={"N": 1})
    for bad in (0, -1, 2.0, True, 5000):
        with pytest.raises(AnalysisError, match="jobs"):
            reachability_graph(net, jobs=bad)


def test_reach_jobs_on_the_command_line(capsys):
    assert main(["reach", "examples/kanban.pn", "-D", "N=3", "--jobs", "2", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert (out["states"], out["edges"]) == (58_400, 446_400)
    assert main(["reach", "examples/kanban.pn", "--jobs", "0"]) == 2
    assert "--jobs" in capsys.readouterr().err
    assert main(["reach", "examples/kanban.pn", "--jobs", "2", "--symbolic"]) == 2


def test_ctrl_c_stops_every_thread():
    """SIGINT while two threads explore: the run ends interrupted with what it has, and
    the command exits 3."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "petrikit", "reach", "examples/kanban.pn", "-D", "N=9",
         "--no-edges", "--jobs", "2", "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    time.sleep(3)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 3, err
    assert '"interrupted"' in out


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(plain_nets())
def test_reach_skips_the_pump_search_only_on_bounded_nets(net):
    """The shortcut before reach's pump search (a positive P-invariant, made integer
    and checked exactly) never calls an unbounded net bounded: where it holds, the
    state space is finite."""
    from petrikit.analysis.invariants import positive_invariant

    y = positive_invariant(net)
    if y is not None:
        assert min(y) > 0
        assert not (np.array(y, dtype=object) @ net.incidence.astype(object)).any()
        g = reachability_graph(net, edges=False, parents=False, max_states=200_000)
        assert g.complete


def test_the_shortcut_knows_philosophers_bounded_and_producer_consumer_not():
    from petrikit.analysis.invariants import positive_invariant
    from petrikit.analysis.unfolding import finite_unfolding

    phil = load_net(ROOT / "examples/philosophers.pn", defines={"N": 13})
    unfolded = finite_unfolding(phil)
    assert positive_invariant(unfolded.net if unfolded else phil) is not None
    assert positive_invariant(load_net(ROOT / "examples/producer_consumer.pn")) is None


def test_memory_stops_on_more_threads_than_cores_never_hang():
    """A thread that passes its share of the memory ceiling in the insert phase must
    not be seen by a thread still leaving the barrier before it (that one would stop
    while the others wait at the next barrier): run by run, with more threads than
    cores to shuffle them, every run ends, with reason memory."""
    script = (
        "from petrikit.dsl import load_net\n"
        "from petrikit.analysis.budget import Budget\n"
        "from petrikit.analysis.reachability import reachability_graph\n"
        "net = load_net('examples/kanban.pn', defines={'N': 6})\n"
        "for jobs in (3, 4, 3, 4, 5):\n"
        "    g = reachability_graph(net, edges=False, jobs=jobs,\n"
        "                           budget=Budget(max_memory=200 << 20))\n"
        "    print(g.reason)\n")
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["memory"] * 5
