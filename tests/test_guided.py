"""Stubborn sets guided by a reachability question reach its goal exactly when the net
does (partial-order reduction for EF and AG)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_stubborn import concurrent_nets

from petrikit import NetBuilder, fire_sequence
from petrikit.analysis import _statespace
from petrikit.analysis.budget import Budget
from petrikit.analysis.query import parse_query
from petrikit.analysis.query.guided import goal_tables
from petrikit.analysis.query.solve import Solver, _target
from petrikit.analysis.reachability import reachability_graph
from petrikit.core.petri.formula import (
    And,
    Deadlock,
    Fireable,
    Le,
    Linear,
    Not,
    Or,
    evaluate,
)

pytestmark = pytest.mark.skipif(_statespace is None, reason="no C kernel")


def formulas(net, depth=2):
    n_p, n_t = len(net.places), len(net.transitions)
    atom = st.one_of(
        st.builds(lambda terms, c: Le(Linear.of(dict(terms), c)),
                  st.lists(st.tuples(st.integers(0, n_p - 1),
                                     st.sampled_from([-2, -1, 1, 2, 2**30])),
                           min_size=1, max_size=3),
                  st.integers(-4, 4)),
        st.builds(lambda ts: Fireable(tuple(sorted(set(ts)))),
                  st.lists(st.integers(0, n_t - 1), min_size=1, max_size=2)),
        st.just(Deadlock()))
    if depth == 0:
        return atom
    inner = formulas(net, depth - 1)
    return st.one_of(atom, st.builds(Not, inner),
                     st.builds(lambda xs: And(tuple(xs)), st.lists(inner, min_size=2,
                                                                   max_size=3)),
                     st.builds(lambda xs: Or(tuple(xs)), st.lists(inner, min_size=2,
                                                                  max_size=3)))


def _may_pass_int64(f, counts) -> bool:
    """Does a term of one of the formula's sums pass what an int64 holds at ``counts``?"""
    if isinstance(f, Le):
        return any(abs(coef) * counts[p] >= 2**63 for p, coef in f.expr.terms)
    items = f.items if isinstance(f, And | Or) else (f.item,) if isinstance(f, Not) else ()
    return any(_may_pass_int64(x, counts) for x in items)


def _holds(graph, net, f):
    return evaluate(f, net, graph.column, graph.n_states)


@settings(max_examples=120, deadline=None)
@given(st.data())
def test_the_goal_is_reached_exactly_when_the_net_reaches_it(data):
    net = data.draw(concurrent_nets(wide=True))
    target = data.draw(formulas(net))
    full = reachability_graph(net, max_states=20_000, edges=False)
    if not full.complete:
        return
    goal = goal_tables(net, target)
    assert goal is not None
    guided = reachability_graph(net, max_states=20_000, edges=False, stubborn=True, goal=goal)
    assert guided.guided
    reachable = bool(_holds(full, net, target).any())
    hits = np.flatnonzero(_holds(guided, net, target))
    assert bool(len(hits)) == reachable
    if reachable and guided.reason == "goal":   # it stopped at the first, with a trace
        end = fire_sequence(net, net.initial_marking, guided.trace_to(int(hits[0])))
        assert evaluate(target, net, lambda p: np.array([end.counts[p]]), 1)[0]
    elif reachable:
        # the kernel could not tell the goal where a sum passes 2**63: it expanded that
        # state in full and went on, and the goal is read off the stored states
        assert guided.complete
        at = int(hits[0])
        counts = [int(guided.column(p)[at]) for p in range(len(net.places))]
        assert _may_pass_int64(target, counts)
    else:
        assert guided.complete
        assert guided.n_states <= full.n_states


def _independent_parts(n):
    """n parts a_i -> t_i -> b_i, independent of each other (2**n markings)."""
    b = NetBuilder("independent")
    for i in range(n):
        b.place(f"a{i}", tokens=1)
        b.place(f"b{i}")
        b.transition(f"t{i}")
        b.arc(f"a{i}", f"t{i}")
        b.arc(f"t{i}", f"b{i}")
    return b


def _independent(n):
    return _independent_parts(n).build()


def test_only_the_transitions_the_goal_needs_are_fired():
    net = _independent(10)
    query = parse_query("EF b3 >= 1 and b7 >= 1", net)
    goal = goal_tables(net, query.formula)
    graph = reachability_graph(net, stubborn=True, goal=goal)
    assert graph.reason == "goal"
    assert graph.n_states == 3                  # t3 then t7 (or t7 then t3), nothing else
    never = goal_tables(net, parse_query("EF b3 >= 1 and a3 >= 1", net).formula)
    graph = reachability_graph(net, stubborn=True, goal=never)
    assert graph.complete
    assert graph.n_states <= 2


def test_queries_on_a_large_space_use_them_and_the_switch_turns_them_off():
    b = _independent_parts(20)             # 2**20 states, past the first sample ...
    for p in ("q", "s", "r"):              # ... and a loop that the state equation
        b.place(p)                         # believes can put a token on r
    b.transition("u1")
    b.arc("q", "u1")
    b.arc("u1", "s")
    b.transition("u2")
    b.arc("s", "u2")
    b.arc("u2", "q")
    b.arc("u2", "r")
    net = b.build()
    asked = [parse_query("EF " + " and ".join(f"b{i} >= 1" for i in range(20)), net),
             parse_query("AG r <= 0", net)]
    on = Solver(net, Budget(timeout=20, jobs=1), reduce=False).solve(asked)
    assert [r.value for r in on] == [True, True]
    assert [r.techniques for r in on] == [("EXPLICIT", "STUBBORN_SETS")] * 2
    assert sorted(on[0].witness) == sorted(f"t{i}" for i in range(20))
    off = Solver(net, Budget(timeout=20, jobs=1), reduce=False, por=False).solve(asked)
    assert [r.value for r in off] == [True, True]
    assert [r.techniques for r in off] == [("EXPLICIT",)] * 2


def test_a_temporal_formula_is_not_compiled():
    net = _independent(2)
    ctl = parse_query("AG EF b0 >= 1", net)
    assert goal_tables(net, ctl.formula) is None


def test_the_kernel_checks_the_goal_tables():
    from petrikit.analysis.reachability import _Layout, _stubborn_tables, _tables

    net = _independent(1)
    layout = _Layout.pack([4, 4])
    base = dict(n_words=1, field_word=layout.word, field_shift=layout.shift,
                field_max=layout.maximum, initial=layout.encode([1, 0]).view(np.int64),
                max_states=10, keep_edges=False, keep_parents=False,
                progress=lambda s, e: False, progress_every=1, **_tables(net, layout),
                **_stubborn_tables(net))
    good = list(goal_tables(net, parse_query("EF b0 >= 1", net).formula))
    out = _statespace.explore(**base, goal=tuple(good))
    assert out["status"] == _statespace.GOAL
    assert out["goal_at"] == 1
    cyclic = goal_tables(net, parse_query("EF b0 >= 1 or a0 >= 3", net).formula)
    bad = list(cyclic)
    bad[3] = np.zeros_like(bad[3])               # a child that points back at the root
    with pytest.raises(ValueError, match="child must come after"):
        _statespace.explore(**base, goal=tuple(bad))
    bad = list(good)
    bad[0] = np.array([42])
    with pytest.raises(ValueError, match="no known kind"):
        _statespace.explore(**base, goal=tuple(bad))
    with pytest.raises(TypeError, match="9 arrays"):
        _statespace.explore(**base, goal=(good[0],))


def test_a_guided_run_that_saves_nothing_stops_early():
    b = NetBuilder("bits")                   # 2**13 states; the goal needs every firing
    for i in range(13):
        b.place(f"a{i}", tokens=1)
        b.place(f"b{i}")
        b.transition(f"set{i}")
        b.arc(f"a{i}", f"set{i}")
        b.arc(f"set{i}", f"b{i}")
        b.transition(f"clear{i}")
        b.arc(f"b{i}", f"clear{i}")
        b.arc(f"clear{i}", f"a{i}")
    net = b.build()
    every = " + ".join(f"b{i}" for i in range(13))
    none = " + ".join(f"a{i}" for i in range(13))
    query = parse_query(f"AG not ({every} >= 14 or {none} >= 14)", net)
    goal = goal_tables(net, _target(query))      # the marking AG rules out
    graph = reachability_graph(net, stubborn=True, goal=goal)
    assert graph.reason == "unreduced"
    assert graph.n_states < 2**13
    [r] = Solver(net, Budget(timeout=20, jobs=1), reduce=False).solve([query])
    assert r.value is True
    assert r.techniques != ("EXPLICIT", "STUBBORN_SETS")
