from __future__ import annotations

import pathlib
from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import plain_nets

from petrikit import NetBuilder, fire, fire_sequence
from petrikit.analysis import (
    OMEGA,
    AnalysisError,
    analyse,
    boundedness,
    is_bounded,
    karp_miller,
    minimal_coverability_set,
    p_invariant_basis,
    p_invariants,
    reachability_graph,
    shortest_sequence,
    state_equation_bounds,
    structural_boundedness,
    t_invariants,
)
from petrikit.dsl import load_net, parse_net

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def example(name, **defines):
    return load_net(EXAMPLES / f"{name}.pn", defines=defines)


# ------------------------------------------------------------ published counts


@pytest.mark.parametrize(("n", "states", "edges"), [(1, 160, 616), (2, 4600, 28120),
                                                    (3, 58400, 446400)])
def test_kanban_state_counts(n, states, edges):
    g = reachability_graph(example("kanban", N=n))
    assert (g.complete, g.n_states, g.n_edges) == (True, states, edges)
    assert g.max_tokens_in_place == n
    assert g.max_tokens_per_marking == 4 * n


def test_fms_2_has_3444_states():
    g = reachability_graph(example("fms", N=2))
    assert (g.complete, g.n_states) == (True, 3444)
    assert len(g.dead) == 0


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_philosophers_have_3_to_the_n_states_and_two_deadlocks(n):
    net = example("philosophers", N=n)
    g = reachability_graph(net)
    assert g.n_states == 3**n
    assert len(g.dead) == 2
    for d in g.dead:  # every reported deadlock is reached by its trace and is dead
        m = fire_sequence(net, net.initial_marking, g.trace_to(int(d)))
        assert m == g.marking(int(d))
        assert not any(t for t in __import__("petrikit").enabled(net, m))


# ------------------------------------------------------------ the fast path against a reference


def reference_bfs(net, budget):
    pre, inc = net.pre.T, net.incidence.T
    m0 = tuple(net.initial_marking.counts.tolist())
    seen = {m0: 0}
    order = [m0]
    edges = 0
    dead = []
    queue = deque([m0])
    while queue:
        m = queue.popleft()
        arr = np.array(m)
        succ = [tuple((arr + inc[t]).tolist()) for t in range(len(pre)) if (arr >= pre[t]).all()]
        if not succ:
            dead.append(m)
        for s in succ:
            edges += 1
            if s not in seen:
                if len(seen) >= budget:
                    return None
                seen[s] = len(order)
                order.append(s)
                queue.append(s)
    return order, edges, dead


@settings(max_examples=150, deadline=None)
@given(plain_nets(max_places=6, max_transitions=6))
def test_fast_path_agrees_with_a_reference_bfs(net):
    ref = reference_bfs(net, 400)
    g = reachability_graph(net, max_states=500)
    if ref is None:
        assert not g.complete or g.n_states > 400
        return
    order, edges, dead = ref
    assert g.complete
    assert g.n_states == len(order)
    assert g.n_edges == edges
    assert {tuple(r) for r in g.counts().tolist()} == set(order)
    assert g.counts().tolist()[0] == list(order[0])
    assert {tuple(g.marking(int(i)).counts.tolist()) for i in g.dead} == set(dead)
    # BFS order: states are numbered by distance from M0
    depth = [0] * g.n_states
    for i in range(1, g.n_states):
        depth[i] = depth[int(g.parents[i])] + 1
    assert depth == sorted(depth)


def test_the_python_explorer_agrees_with_the_kernel():
    from petrikit.analysis.reachability import _explore_objects

    net = example("kanban", N=2)
    fast = reachability_graph(net)
    slow = _explore_objects(net, max_states=10_000, edges=True, parents=True,
                            check_in=lambda states, edges: False)
    assert (slow.n_states, slow.n_edges) == (fast.n_states, fast.n_edges)
    assert {tuple(r) for r in slow.counts().tolist()} == {tuple(r) for r in
                                                         fast.counts().tolist()}


needs_kernel = pytest.mark.skipif(
    __import__("petrikit.analysis.reachability", fromlist=["_statespace"])._statespace is None,
    reason="the C state-space kernel was not built here (no compiler)")


@needs_kernel
def test_fields_are_widened_when_a_count_outgrows_them():
    net = parse_net("place p = 1\nplace q\ntransition t : p -> p + q")
    g = reachability_graph(net, max_states=300, bounds=[1, 2])   # 2 tokens fit 2 bits
    assert g.reason == "max_states"
    assert g.counts()[:, 1].tolist() == list(range(300))
    assert g._layout.width[1] >= 9


@needs_kernel
def test_markings_wider_than_one_word_are_explored():
    b = NetBuilder("wide")
    for i in range(12):
        b.place(f"p{i}", tokens=200 if i == 0 else 0)
    for i in range(11):
        b.transition(f"t{i}")
        b.arc(f"p{i}", f"t{i}")
        b.arc(f"t{i}", f"p{i + 1}")
    net = b.build()
    g = reachability_graph(net, max_states=5000, bounds=[200] * 12)   # 8 bits a place
    assert g._layout.n_words > 1
    ref = reference_bfs(net, 5000)
    if ref is not None:
        assert g.n_states == len(ref[0])
    assert g.index_of(g.marking(1234)) == 1234


def test_budget_and_interrupt_return_what_was_found():
    net = parse_net("place p = 1\nplace q\ntransition t : p -> p + q")
    g = reachability_graph(net, max_states=50)
    assert (g.complete, g.reason, g.n_states) == (False, "max_states", 50)

    calls = []

    def stop(states, edges):
        calls.append(states)
        raise KeyboardInterrupt

    big = example("kanban", N=4)
    g = reachability_graph(big, progress=stop)
    assert g.reason == "interrupted"
    assert not g.complete
    assert calls
    assert g.n_states >= calls[0]
    assert g.offsets[-1] == g.n_edges


def test_progress_errors_propagate():
    def broken(states, edges):
        raise RuntimeError("display failed")

    with pytest.raises(RuntimeError, match="display failed"):
        reachability_graph(example("kanban", N=4), progress=broken)


def test_colored_state_space(fig3_5):
    g = reachability_graph(fig3_5)
    assert g.complete
    # every state is reached by firing its trace with the recorded bindings
    for i in range(g.n_states):
        m = fig3_5.initial_marking
        for name, binding in g.trace_bindings_to(i):
            m = fire(fig3_5, m, name, binding)
        assert m == g.marking(i)
    assert g.edge_bindings is not None
    assert len(g.edge_bindings) == g.n_edges


def test_event_fields_cannot_be_enumerated():
    net = parse_net("place p = 1\nplace q : int\ntransition t on go(x) : p -> q(x)")
    with pytest.raises(AnalysisError, match="binds the event fields x"):
        reachability_graph(net)


# ------------------------------------------------------------ coverability and boundedness

UNBOUNDED = {
    # source of tokens
    "producer": ("place p = 1\nplace q\ntransition t : p -> p + q", {"q"}),
    # b grows only after a has been pumped twice
    "nested": (("place s = 1\nplace a\nplace b\ntransition t1 : s -> s + a\n"
               "transition t2 : 2 a -> b"), {"a", "b"}),
    # a loop that leaves a token behind each round
    "leaky": (("place p = 1\nplace q\nplace r = 1\ntransition t : p -> q\n"
              "transition u : q -> p + r\ntransition v : r ->"), {"r"}),
    # bounded despite a transition with no input place of its own
    "bounded": ("place a = 2\nplace b\ntransition t : 2 a -> b\ntransition u : b -> a", set()),
}


@pytest.mark.parametrize("name", list(UNBOUNDED))
def test_coverability_finds_the_unbounded_places(name):
    text, expected = UNBOUNDED[name]
    net = parse_net(text)
    assert set(minimal_coverability_set(net).omega_places) == expected
    assert set(karp_miller(net).coverability_set().omega_places) == expected


@pytest.mark.parametrize("name", list(UNBOUNDED))
def test_every_unbounded_place_has_a_replayable_witness(name):
    text, expected = UNBOUNDED[name]
    net = parse_net(text)
    report = boundedness(net)
    assert report.bounded is (not expected)
    assert set(report.unbounded_places) == expected
    for place in expected:
        w = report.place(place).witness
        assert w is not None
        start = fire_sequence(net, net.initial_marking, w.prefix)
        end = fire_sequence(net, start, w.pump)
        assert (end.counts >= start.counts).all()
        assert end[place] > start[place]
        assert fire_sequence(net, end, w.pump)[place] > end[place]   # and it repeats


def test_minimal_coverability_set_is_minimal_and_covers():
    net = parse_net(UNBOUNDED["leaky"][0])
    cs = minimal_coverability_set(net)
    rows = cs.markings
    for i, a in enumerate(rows):
        for j, b in enumerate(rows):
            if i != j:
                assert not (a <= b).all()
    g = reachability_graph(net, max_states=200)
    for m in g.counts():
        assert ((rows >= m) | (rows >= OMEGA)).all(axis=1).any()


def test_lp_proves_boundedness_of_an_astronomical_state_space():
    net = example("kanban", N=20)
    assert structural_boundedness(net).bounded
    report = boundedness(net)
    assert report.bounded is True
    assert all(p.bound == 20 and p.exact for p in report.places)
    assert report.safe is False
    assert "structural boundedness (LP)" in report.methods


def test_state_equation_bounds_are_sound():
    net = example("fms", N=2)
    g = reachability_graph(net)
    lp = state_equation_bounds(net)
    assert all(b is not None and b >= m for b, m in zip(lp, g.place_maxima.tolist(),
                                                         strict=True))


def test_bounds_from_a_complete_graph_are_exact():
    net = example("philosophers", N=3)
    report = boundedness(net, graph=reachability_graph(net))
    assert report.safe is True
    assert {p.method for p in report.places} == {"state space"}


def test_is_bounded_on_unbounded_and_colored_nets(fig3_5):
    assert is_bounded(parse_net(UNBOUNDED["producer"][0])) is False
    assert is_bounded(fig3_5) is True


# ------------------------------------------------------------ invariants


def _is_minimal_semi_positive(vectors, matrix):
    for y in vectors:
        assert min(y) >= 0
        assert any(y)
        assert not (np.array(y) @ matrix).any()
    supports = [frozenset(i for i, v in enumerate(y) if v) for y in vectors]
    for a in supports:
        for b in supports:
            assert not a < b


def test_p_invariants_of_the_philosophers():
    net = example("philosophers", N=4)
    inv = p_invariants(net)
    assert len(inv) == 8                    # one per philosopher and one per fork
    _is_minimal_semi_positive(inv, net.incidence)
    assert all(any(y[p] for y in inv) for p in range(len(net.places)))


def test_t_invariants_and_bases():
    net = example("kanban", N=1)
    inv = t_invariants(net)
    _is_minimal_semi_positive(inv, net.incidence.T)
    basis = p_invariant_basis(net)
    assert len(basis) == len(net.places) - np.linalg.matrix_rank(net.incidence)
    for y in basis:
        assert not (np.array(y) @ net.incidence).any()


# ------------------------------------------------------------ behaviour


def test_cycle_is_live_reversible_and_home():
    net = parse_net("place a = 1\nplace b\ntransition t : a -> b\ntransition u : b -> a")
    r = analyse(net)
    assert (r.deadlock_free, r.quasi_live, r.live, r.reversible) == (True, True, True, True)
    assert r.home_states == 2
    assert r.initial_is_home


def test_philosophers_are_neither_live_nor_reversible():
    r = analyse(example("philosophers", N=3))
    assert r.deadlock_free is False
    assert r.quasi_live is True
    assert r.live is False
    assert r.reversible is False
    assert r.home_states == 0
    assert len(r.deadlock_trace) == 3


def test_a_dead_transition_breaks_quasi_liveness():
    net = parse_net("place a = 1\nplace z\ntransition t : a -> a\ntransition never : z -> a")
    r = analyse(net)
    assert r.quasi_live is False
    assert r.dead_transitions == ["never"]
    assert r.live is False
    assert r.not_live == ["never"]


def test_incomplete_graphs_decide_only_what_they_witnessed():
    net = parse_net("place p = 1\nplace q\ntransition t : p -> p + q")
    r = analyse(net, max_states=10)
    assert (r.live, r.reversible, r.deadlock_free) == (None, None, None)
    assert r.quasi_live is True           # t was seen firing: that much is proved
    net = parse_net("place p = 1\nplace q\nplace z\ntransition t : p -> p + q\n"
                    "transition u : z -> z")
    assert analyse(net, max_states=10).quasi_live is None   # u never seen: unknown


def test_shortest_sequences():
    net = example("philosophers", N=3)
    seq = shortest_sequence(net, {"eat[1]": 1})
    assert seq == ["left_first[1]", "then_right[1]"]
    assert fire_sequence(net, net.initial_marking, seq)["eat[1]"] == 1
    assert shortest_sequence(net, {"eat[1]": 1, "eat[2]": 1}) is None   # they share a fork
    assert shortest_sequence(net, {"fork[1]": 1}, covering=True) == []
    unbounded = parse_net(UNBOUNDED["producer"][0])
    with pytest.raises(AnalysisError, match="stopped early"):
        shortest_sequence(unbounded, {"q": 10**6}, max_states=100)


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 5).flatmap(lambda n: st.lists(
    st.lists(st.sampled_from([0, 0, 1, -1, 2, -2]), min_size=3, max_size=3),
    min_size=n, max_size=n)))
def test_farkas_gives_exactly_the_minimal_semi_positive_invariants(matrix):
    import itertools

    from petrikit.analysis.invariants import farkas

    found = farkas(matrix)
    n, m = len(matrix), len(matrix[0])

    def solves(y):
        return all(sum(y[i] * matrix[i][j] for i in range(n)) == 0 for j in range(m))

    supports = [frozenset(i for i, v in enumerate(y) if v) for y in found]
    for y, s in zip(found, supports, strict=True):
        assert all(v >= 0 for v in y)
        assert any(y)
        assert solves(y)
        assert not any(t < s for t in supports)            # minimal support
    for y in itertools.product(range(4), repeat=n):        # complete: every solution is
        if any(y) and solves(y):                           # generated by minimal ones
            s = frozenset(i for i, v in enumerate(y) if v)
            assert any(t <= s for t in supports), (y, found)


def test_the_boundedness_shortcuts():
    from petrikit.analysis import is_bounded, is_k_bounded, is_safe, place_bounds

    ring = parse_net("place a = 1\nplace b\ntransition t : a -> b\ntransition u : b -> a")
    assert is_bounded(ring) is True
    assert is_safe(ring) is True
    assert is_k_bounded(ring, 1) is True
    assert place_bounds(ring) == {"a": 1, "b": 1}
    two = parse_net("place a = 2\nplace b\ntransition t : a -> b\ntransition u : b -> a")
    assert is_safe(two) is False
    assert is_k_bounded(two, 1) is False
    assert is_k_bounded(two, 2) is True
    pump = parse_net("place s = 1\nplace q\ntransition t : s -> s + q")
    assert is_bounded(pump) is False
    assert is_safe(pump) is False
    assert is_k_bounded(pump, 10**6) is False
    assert place_bounds(pump) == {"s": 1, "q": None}


def test_boundedness_of_a_colored_net_takes_checks_road():
    # issue 24: the Python function explored 2 million states with the Python engine
    # before it said "unknown"; check proved the same net unbounded by a pump at once
    from petrikit.analysis import boundedness
    from petrikit.io import load

    report = boundedness(load(EXAMPLES / "producer_consumer.pn"))
    assert report.bounded is False
    consumed = report.place("consumed")
    assert consumed.bound is None
    assert consumed.witness is not None
    assert consumed.witness.pump
    assert not any("state space" in m for m in report.methods)
    assert report.bound("buffer") == 3


def test_check_hands_on_the_boundedness_verdict_before_it_explores():
    from petrikit.analysis.report import check

    heard = []
    net = parse_net("place p = 1\nplace q\ntransition t : p -> q\ntransition u : q -> p")

    def verdict(bounds):
        assert not heard, "the verdict is handed on once"
        heard.append(bounds.bounded)

    report = check(net, on_bounds=verdict)
    assert heard == [True]
    assert report.graph is not None          # and the exploration still ran for the rest
    assert report.graph.complete


def test_the_cli_says_the_verdict_only_when_the_rest_takes_long(capsys):
    from petrikit.cli._render import _Progress

    progress = _Progress(False)
    progress.say_later("petrikit: bounded: yes")
    progress(10, 10)                          # within the first second: not yet
    assert capsys.readouterr().err == ""
    progress.started -= 2.0
    progress(20, 20)
    progress(30, 30)
    assert capsys.readouterr().err == "petrikit: bounded: yes\n"


@settings(max_examples=60, deadline=None)
@given(plain_nets(max_places=5, max_transitions=6), st.lists(st.integers(0, 50), max_size=40))
def test_the_pump_searchs_enabling_follows_every_step_and_undo(net, picks):
    # the depth-first pump search keeps enabling up to date incrementally; it must agree
    # with a full test after any mix of firings and undos
    from petrikit.analysis.pumping import _Enabling
    from petrikit.core.petri.matrices import steps

    s = steps(net)
    path = [net.initial_marking.counts.astype(np.int64)]
    fired = []
    live = _Enabling(s, path[0])
    live.full = False                 # the incremental way, even on a small net
    for k in picks:
        enabled = np.flatnonzero(s.enabled(path[-1]))
        assert (live.enabled(path[-1]) == s.enabled(path[-1])).all()
        if k % 3 == 0 and fired:                      # undo the last firing
            path.pop()
            live.step(path[-1], fired.pop())
        elif len(enabled):
            t = int(enabled[k % len(enabled)])
            path.append(s.fire(path[-1], t))
            fired.append(t)
            live.step(path[-1], t)
    assert (live.enabled(path[-1]) == s.enabled(path[-1])).all()


def test_check_on_an_infinite_colored_space_stops_at_a_first_look_when_it_shows_all(
        monkeypatch):
    from petrikit.analysis import report as report_module
    from petrikit.analysis.report import COLORED_FIRST_LOOK, check
    from petrikit.io import load

    data = check(load(EXAMPLES / "producer_consumer.pn")).to_json()
    assert (data["bounded"], data["deadlock_free"], data["quasi_live"]) == (False, True, True)
    assert data["state_space"]["states"] == COLORED_FIRST_LOOK
    # a transition that fires only deep in the space (after a chain of 60 steps, which
    # interleave with the counter's): the first look is not enough, the cap is taken
    chain = "".join(f"place c{i}{' = 1' if i == 0 else ''}\n"
                    f"transition s{i} : c{i} -> c{i + 1}\n" for i in range(60))
    late = parse_net("place n : int = 0\nplace log\n"
                     "transition count : n(k) -> n(k + 1) + log\n" + chain + "place c60\n"
                     "transition finish : c60 -> c60\n")
    monkeypatch.setattr(report_module, "COLORED_UNBOUNDED_BUDGET", 3_000)   # (quicker)
    data = check(late).to_json()
    assert data["bounded"] is False
    assert data["quasi_live"] is True
    assert data["state_space"]["states"] == 3_000
