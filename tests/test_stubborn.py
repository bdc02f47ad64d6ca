"""Partial-order reduction: stubborn sets keep every reachable deadlock."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petrikit import NetBuilder
from petrikit.analysis import _statespace
from petrikit.analysis.budget import Budget
from petrikit.analysis.query import parse_query
from petrikit.analysis.query.solve import Solver
from petrikit.analysis.reachability import reachability_graph, stubborn_applies

pytestmark = pytest.mark.skipif(_statespace is None, reason="no C kernel")


@st.composite
def concurrent_nets(draw, wide: bool = False):
    """Random P/T nets without inhibitor arcs or priorities, often with independent
    parts (where stubborn sets cut interleavings); with ``wide``, sometimes a place of
    2**40 tokens (which makes the kernel's keys more than one word wide)."""
    parts = draw(st.integers(1, 3))
    b = NetBuilder("parts")
    k = 0
    for part in range(parts):
        n_p, n_t = draw(st.integers(1, 3)), draw(st.integers(1, 3))
        names = [f"p{part}_{i}" for i in range(n_p)]
        for name in names:
            b.place(name, tokens=draw(st.integers(0, 2)))
        for _ in range(n_t):
            b.transition(f"t{k}")
            for i in sorted(draw(st.sets(st.integers(0, n_p - 1), max_size=2))):
                b.arc(names[i], f"t{k}", weight=draw(st.integers(1, 2)))
            for i in sorted(draw(st.sets(st.integers(0, n_p - 1), max_size=2))):
                b.arc(f"t{k}", names[i], weight=draw(st.integers(1, 2)))
            k += 1
    if parts > 1 and draw(st.booleans()):       # sometimes one shared place
        b.place("shared", tokens=draw(st.integers(0, 1)))
        b.arc("shared", "t0")
        b.arc(f"t{k - 1}", "shared")
    if wide and draw(st.booleans()):
        b.place("big", tokens=2**40)
        b.arc("big", "t0")
        b.arc("t0", "big")
    return b.build()


def _dead_markings(graph):
    rows = graph.counts()
    return {tuple(rows[i].tolist()) for i in graph.dead.tolist()}


@settings(max_examples=150, deadline=None)
@given(concurrent_nets())
def test_every_reachable_deadlock_is_in_the_stubborn_space(net):
    full = reachability_graph(net, max_states=20_000)
    reduced = reachability_graph(net, max_states=20_000, stubborn=True)
    assert reduced.stubborn
    if not (full.complete and reduced.complete):
        return
    assert reduced.n_states <= full.n_states
    states = {tuple(r) for r in full.counts().tolist()}
    assert {tuple(r) for r in reduced.counts().tolist()} <= states
    assert _dead_markings(reduced) == _dead_markings(full)
    for i in reduced.dead.tolist():                  # a real firing sequence to each
        from petrikit import fire_sequence

        end = fire_sequence(net, net.initial_marking, reduced.trace_to(i))
        assert tuple(end.counts.tolist()) == tuple(reduced.counts()[i].tolist())


@settings(max_examples=60, deadline=None)
@given(concurrent_nets())
def test_the_switch_does_not_change_the_answers(net):
    asked = [parse_query("EF deadlock", net), parse_query("AG not deadlock", net)]
    on = Solver(net, Budget(timeout=5, max_states=20_000, jobs=1)).solve(asked)
    off = Solver(net, Budget(timeout=5, max_states=20_000, jobs=1), por=False).solve(asked)
    for a, b in zip(on, off, strict=True):
        if a.value is not None and b.value is not None:
            assert a.value == b.value
        assert "STUBBORN_SETS" not in b.techniques


def test_independent_parts_are_not_interleaved():
    b = NetBuilder("ten")
    for i in range(10):
        b.place(f"a{i}", tokens=1)
        b.place(f"b{i}")
        b.transition(f"t{i}")
        b.arc(f"a{i}", f"t{i}")
        b.arc(f"t{i}", f"b{i}")
    net = b.build()
    assert reachability_graph(net).n_states == 2 ** 10
    reduced = reachability_graph(net, stubborn=True)
    assert reduced.n_states == 11                      # one order of the ten firings
    assert len(reduced.dead) == 1
    [r] = Solver(net, Budget(jobs=1)).solve([parse_query("EF deadlock", net)])
    assert r.value is True
    assert r.techniques == ("EXPLICIT", "STUBBORN_SETS")
    assert len(r.witness) == 10


def test_where_stubborn_sets_do_not_apply_the_whole_space_is_explored():
    b = NetBuilder("inh")
    b.place("p", tokens=1)
    b.place("q")
    b.transition("t")
    b.arc("p", "t")
    b.arc("t", "q")
    b.inhibitor("q", "t")
    net = b.build()
    assert stubborn_applies(net) == "inhibitor arcs"
    assert not reachability_graph(net, stubborn=True).stubborn


def test_the_kernel_checks_the_stubborn_tables():
    from petrikit.analysis.reachability import _Layout, _tables

    b = NetBuilder("n")
    b.place("p", tokens=1)
    b.transition("t")
    b.arc("p", "t")
    net = b.build()
    layout = _Layout.pack([4])
    base = dict(n_words=1, field_word=layout.word, field_shift=layout.shift,
                field_max=layout.maximum,
                initial=layout.encode([1]).view(np.int64), max_states=10, keep_edges=False,
                keep_parents=False, progress=lambda s, e: False, progress_every=1,
                **_tables(net, layout))
    bad = {"stub_c_ptr": np.array([0, 5]), "stub_c_tr": np.array([0]),
           "stub_i_ptr": np.array([0, 0]), "stub_i_tr": np.array([], dtype=np.int64)}
    with pytest.raises(ValueError, match="stub_"):
        _statespace.explore(**base, **bad)
    bad["stub_c_ptr"] = np.array([0, 1])
    bad["stub_c_tr"] = np.array([7])
    with pytest.raises(ValueError, match="names no transition"):
        _statespace.explore(**base, **bad)
