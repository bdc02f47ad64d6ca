"""Inhibitor arcs: the standard semantics in every engine, and no analysis that they make
unsound answers anything."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from strategies import plain_nets
from test_unfold import assert_same_behaviour

from petrikit import NetBuilder, Runner
from petrikit.analysis import minimal_coverability_set, reachability_graph, unfold
from petrikit.analysis.coverability import CoverabilityError
from petrikit.analysis.query import Solver, query
from petrikit.analysis.reachability import _explore_objects
from petrikit.analysis.report import check
from petrikit.core.petri.formula import Deadlock, Fireable, Query
from petrikit.core.petri.semantics import enabled_transitions, fire
from petrikit.dsl import parse_net, print_net
from petrikit.errors import DSLError, NetStructureError, NotEnabledError

WAIT = """
place jobs = 3
place busy
place done
transition start unless busy : jobs -> busy
transition finish : busy -> done
"""


def test_an_inhibitor_arc_holds_its_transition_back_while_the_place_has_enough():
    net = parse_net(WAIT)
    m = fire(net, net.initial_marking, "start")
    assert enabled_transitions(net, m) == ("finish",)
    with pytest.raises(NotEnabledError, match="inhibitor arc allows fewer than 1"):
        fire(net, m, "start")
    g = reachability_graph(net)
    assert g.engine == "packed C kernel" or g.engine == "python"
    assert g.n_states == 7                 # one job at a time: 3+0, 2+1, 2+0, ..., 0+0
    assert g.max_tokens_in_place == 3


def test_the_dsl_and_the_builder_say_the_same_and_round_trip():
    net = parse_net("place p = 2\nplace q\nplace r\n"
                    "transition t unless 2 q unless r : p -> q\ntransition u : q -> r")
    b = NetBuilder("n")
    for name, tokens in (("p", 2), ("q", 0), ("r", 0)):
        b.place(name, tokens=tokens)
    b.transition("t")
    b.arc("p", "t")
    b.arc("t", "q")
    b.inhibitor("q", "t", weight=2)
    b.inhibitor("r", "t")
    b.transition("u")
    b.arc("q", "u")
    b.arc("u", "r")
    assert print_net(net).splitlines()[-2] == "transition t unless 2 q + r : p -> q"
    assert parse_net(print_net(net)) == net
    assert {(a.place, a.kind, a.weight) for a in net.arcs} == \
        {(a.place, a.kind, a.weight) for a in b.build().arcs}


def test_bad_inhibitor_arcs_are_named():
    with pytest.raises(DSLError, match="takes no inscription"):
        parse_net("colorset C = enum { a }\nplace p : C = a\ntransition t unless p(x) : ->")
    b = NetBuilder("n")
    b.place("p")
    b.transition("t")
    b.inhibitor("p", "t")
    with pytest.raises(NetStructureError, match="duplicate inhibitor arc p -o t"):
        b.inhibitor("p", "t", weight=2)
    b.transition("u")
    with pytest.raises(NetStructureError, match="weight must be a whole number >= 1"):
        b.inhibitor("p", "u", weight=0)


def test_the_runner_respects_inhibitor_arcs():
    from petrikit.core.petri.conflict import RandomPolicy

    net = parse_net(WAIT)
    for policy in (None, RandomPolicy(3)):
        runner = Runner(net, policy=policy)
        result = runner.run(max_firings=100, trace=True)
        assert runner.marking.counts.tolist() == [0, 0, 3]
        # one job at a time: start and finish alternate
        assert [net.transition_names[t] for t in result.trace] == ["start", "finish"] * 3


def test_methods_that_need_monotonicity_are_skipped_and_say_so():
    net = parse_net("place p = 1\nplace q\ntransition t unless 3 q : p -> p + q")
    with pytest.raises(CoverabilityError, match="inhibitor arcs"):
        minimal_coverability_set(net)
    data = check(net).to_json()
    assert data["bounded"] is True             # from the state space: q stops at 3
    assert data["place_bounds"] == {"p": 1, "q": 3}
    assert data["deadlock_free"] is False
    pumps = parse_net("place p = 1\nplace q\nplace stop\n"
                      "transition t unless stop : p -> p + q\ntransition s : p -> stop")
    # t looks like a pump (p -> p + q), but it stops as soon as s fires: no witness,
    # and since the state space is infinite the bound of q stays unknown, not "bounded"
    data = check(pumps, max_states=2_000).to_json()
    assert data["bounded"] is None
    assert "pumping sequence and coverability skipped" in " ".join(data["methods"])
    assert data["witnesses"] == {}


def test_the_state_equation_reads_inhibitor_arcs_in_fireability_and_deadlocks():
    # t is held back by q, which never empties: M0 is a deadlock although p >= 1 always
    net = parse_net("place p = 1\nplace q = 1\ntransition t unless q : p -> p")
    dead, fireable = Solver(net).solve([Query("EF", Deadlock()), Query("EF", Fireable((0,)))],
                                       explore=False)
    assert dead.value is None or dead.value is True
    assert fireable.value is False
    assert query(net, "EF deadlock").value is True


@settings(max_examples=80, deadline=None)
@given(plain_nets(max_places=4, max_transitions=4, inhibitors=True))
def test_query_answers_on_random_inhibitor_nets_agree_with_the_state_space(net):
    g = _explore_objects(net, max_states=3_000, edges=True, parents=False,
                         check_in=lambda s, e: False)
    if not g.complete:
        return
    fired = g.fired.tolist()
    questions = [Query("EF", Deadlock())] + [Query("EF", Fireable((t,)))
                                             for t in range(len(net.transitions))]
    truth = [len(g.dead) > 0, *fired]
    for explore in (False, True):
        answers = Solver(net, walk_steps=2_000).solve(questions, explore=explore)
        for answer, expected in zip(answers, truth, strict=True):
            assert answer.value in (None, expected), (answer.query, answer.techniques)


def test_a_colored_net_with_inhibitor_arcs_unfolds_to_the_same_behaviour():
    net = parse_net("colorset C = enum { a, b }\nplace p : C = a ++ b\nplace q : C\n"
                    "place r = 1\ntransition t unless q : p(x) -> q(x)\n"
                    "transition u unless r : q(x) -> p(x)\ntransition v : r ->")
    assert_same_behaviour(net)
    with pytest.raises(Exception, match="sum over its colors"):
        unfold(parse_net("colorset C = enum { a, b }\nplace p : C = a\nplace q = 1\n"
                         "transition t unless 2 p : q -> q"))


def test_a_timed_transition_loses_its_clock_when_its_inhibitor_place_fills():
    net = parse_net("place p = 1\nplace q\nplace r\ntransition t after 1 unless q : p -> r\n"
                    "transition block on stop : -> q")
    free = Runner(net)
    assert [(f.time, f.transition) for f in free.advance_to(3)] == [(1.0, "t")]
    blocked = Runner(net)
    blocked.signal("stop", at=0.5)
    assert [(f.time, f.transition) for f in blocked.advance_to(3)] == [(0.5, "block")]
    assert blocked.marking.counts.tolist() == [1, 1, 0]
