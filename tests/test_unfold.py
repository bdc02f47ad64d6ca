"""Unfolding: a finite colored net and its P/T unfolding have the same behaviour."""

from __future__ import annotations

import pathlib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petrikit import NetBuilder, Runner
from petrikit.analysis import reachability_graph, unfold
from petrikit.analysis.reachability import _explore_objects
from petrikit.analysis.unfolding import UnfoldError
from petrikit.core.petri import tokengame
from petrikit.core.petri.colors import BOOL, EnumColors, IntColors, ProductColors
from petrikit.core.petri.conflict import PriorityPolicy, RandomPolicy
from petrikit.dsl import load_net, parse_net
from petrikit.errors import PetriError

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def _colored_space(net, max_states=20_000):
    g = _explore_objects(net, max_states=max_states, edges=True, parents=False,
                         check_in=lambda s, e: False)
    assert g.complete
    return g


def assert_same_behaviour(net, colored=None):
    u = unfold(net)
    colored = colored if colored is not None else _colored_space(net)
    flat = reachability_graph(u.net, max_states=20_000)
    assert flat.complete
    assert (flat.n_states, flat.n_edges) == (colored.n_states, colored.n_edges)
    mapped = {u.colored_marking(row) for row in flat.counts().tolist()}
    assert mapped == {colored.marking(i) for i in range(colored.n_states)}
    return u


def test_fig3_5_unfolds_to_the_same_state_space():
    net = load_net(EXAMPLES / "fig3_5.pn")
    u = assert_same_behaviour(net)
    assert "P0[r]" in u.net.place_names
    name, binding = u.colored_firing(0)
    assert name == "T0"
    assert set(binding) == {"x", "y"}


def test_guards_prune_while_binding_and_names_map_both_ways():
    net = parse_net("""
colorset C = enum { a, b, c }
place p : C = a ++ b ++ c
place q : C
transition t when x != y and y != c : p(x ++ y) -> q(x)
""")
    u = assert_same_behaviour(net)
    # 3 x 3 bindings, minus x == y (3), minus y == c (2 more): 4 transitions
    assert len(u.net.transitions) == 4
    assert u.transitions_of("t") == [0, 1, 2, 3]
    assert [u.net.place_names[i] for i in u.places_of("q")] == ["q[a]", "q[b]", "q[c]"]


def test_infinite_colors_and_event_fields_are_refused():
    with pytest.raises(UnfoldError, match="place 'p' has the infinite color set"):
        unfold(parse_net("place p : int = 1\ntransition t : p(x) -> p(x + 1)"))
    with pytest.raises(UnfoldError, match="binds the event fields"):
        unfold(parse_net("colorset C = enum { a }\nplace p : C = a\n"
                         "transition t on e(v) : p(x) -> p(x)"))


def test_a_budget_stops_an_enormous_unfolding():
    net = parse_net("colorset L = int 1..100\nplace p : L\nplace q : L\nplace r : L\n"
                    "transition t : p(x) + q(y) + r(z) -> p(x)")
    with pytest.raises(UnfoldError, match="more than 1,000 transitions"):
        unfold(net, max_transitions=1000, prune=False)
    # the places start empty: no binding can ever fire, and none is listed
    pruned = unfold(net, max_transitions=1000)
    assert len(pruned.net.transitions) == 0
    assert pruned.pruned == 100 ** 3


def test_only_bindings_whose_colors_can_be_there_are_unfolded():
    # a million candidate bindings, of which one can fire, and then one more
    net = parse_net("colorset L = int 0..999\ncolorset LL = L * L\nplace p : L = 3\n"
                    "place q : L = 7\nplace r : LL\n"
                    "transition t when x < 999 : p(x) + q(y) -> r((x, y)) + p(x + 1) + q(y)")
    u = unfold(net, max_transitions=10_000)        # the whole unfolding has 10**6
    assert u.pruned >= 990_000
    g = reachability_graph(u.net, max_states=5000)
    assert g.complete
    assert g.n_states == 997                       # p holds 3, then 4, ... then 999
    assert len(u.net.transitions) == 996


C = EnumColors("C", ("a", "b", "c"))
LEVEL = IntColors("Level", 0, 3)
PAIR = ProductColors("Pair", (C, BOOL))
VALUES = {"C": ["a", "b", "c"], "Level": [0, 1, 2, 3], "bool": [True, False],
          "Pair": [("a", True), ("c", False), ("b", True)]}
LITERAL = {"C": lambda v: v, "Level": str, "bool": lambda v: "true" if v else "false",
           "Pair": lambda v: f"({v[0]}, {'true' if v[1] else 'false'})"}


@st.composite
def finite_colored_nets(draw):
    b = NetBuilder("random")
    for cs in (C, LEVEL, PAIR):
        b.colorset(cs.name, cs)
    places = []
    for i in range(draw(st.integers(1, 4))):
        color = draw(st.sampled_from(["C", "Level", "bool", "Pair", None]))
        name = f"p{i}"
        if color is None:
            b.place(name, tokens=draw(st.integers(0, 2)))
        else:
            b.place(name, color=color,
                    tokens=draw(st.lists(st.sampled_from(VALUES[color]), max_size=2)))
        places.append((name, color))
    for k in range(draw(st.integers(1, 3))):
        t = f"t{k}"
        ins = draw(st.lists(st.sampled_from(places), min_size=1, max_size=2,
                            unique_by=lambda p: p[0]))
        bound: list[tuple[str, str]] = []
        arcs = []
        for j, (place, color) in enumerate(ins):
            if color is None:
                arcs.append(("in", place, None))
            elif draw(st.booleans()):
                var = f"v{j}"
                bound.append((var, color))
                arcs.append(("in", place, var))
            else:
                arcs.append(("in", place, LITERAL[color](draw(st.sampled_from(VALUES[color])))))
        guard = None
        enums = [v for v, c in bound if c == "C"]
        if enums and draw(st.booleans()):
            guard = f"{enums[0]} != {draw(st.sampled_from(VALUES['C']))}"
        b.transition(t, guard=guard)
        for _kind, place, inscription in arcs:
            b.arc(place, t, inscription=inscription)
        outs = draw(st.lists(st.sampled_from(places), max_size=2, unique_by=lambda p: p[0]))
        for place, color in outs:
            if color is None:
                b.arc(t, place)
                continue
            same = [v for v, c in bound if c == color]
            if same and draw(st.booleans()):
                b.arc(t, place, inscription=draw(st.sampled_from(same)))
            else:
                b.arc(t, place, inscription=LITERAL[color](draw(st.sampled_from(VALUES[color]))))
    return b.build()


@settings(max_examples=120, deadline=None)
@given(finite_colored_nets())
def test_random_finite_colored_nets_unfold_to_the_same_behaviour(net):
    try:        # the colored engine (Python) explores once, up to 3,000 states
        colored = _colored_space(net, max_states=3_000)
    except AssertionError:
        return                      # larger: not this test's business
    assert_same_behaviour(net, colored)


def test_succ_and_pred_step_through_an_enumeration_cyclically():
    from petrikit import EvaluationError, fire

    net = parse_net("colorset C = enum { a, b, c }\nplace p : C = a ++ c\nplace q : C\n"
                    "transition t : p(x) -> q(succ(x) ++ pred(x))")
    m = fire(net, net.initial_marking, "t", {"x": "c"})
    assert m["q"].as_dict() == {"a": 1, "b": 1}
    m = fire(net, net.initial_marking, "t", {"x": "a"})
    assert m["q"].as_dict() == {"b": 1, "c": 1}
    assert_same_behaviour(net)
    wrong = parse_net("place p : int = 1\nplace q : int\ntransition t : p(x) -> q(succ(x))")
    with pytest.raises(EvaluationError, match="succ\\(\\) needs a member of an enumeration"):
        fire(wrong, wrong.initial_marking, "t")


def test_reach_explores_a_finite_colored_net_through_its_unfolding(capsys):
    import json

    from petrikit.cli import main

    assert main(["reach", str(EXAMPLES / "fig3_5.pn"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    colored = _colored_space(load_net(EXAMPLES / "fig3_5.pn"))
    assert (data["states"], data["edges"]) == (colored.n_states, colored.n_edges)
    # one color of P2 can never be there: the unfolding leaves its place out
    assert data["engine"].startswith("unfolding (8 places, 9 transitions) + ")
    assert data["unfolding_left_out"]["colors"] == 1
    assert data["max_tokens_in_place"] == colored.max_tokens_in_place   # colored places
    assert main(["reach", str(EXAMPLES / "producer_consumer.pn"), "--max-states", "50",
                 "--json"]) == 3                      # an infinite color set: Python engine
    assert json.loads(capsys.readouterr().out)["engine"] == "python"


@settings(max_examples=40, deadline=None)
@given(finite_colored_nets(), st.integers(1, 3))
def test_queries_answer_the_same_on_the_colored_net_and_its_unfolding(net, k):
    from petrikit.analysis.budget import Budget
    from petrikit.analysis.query import parse_query, query
    from petrikit.analysis.query.solve import Solver

    try:
        _colored_space(net)
    except AssertionError:
        return
    first = net.place_names[0]
    last = net.transition_names[-1]
    texts = [f'EF "{first}" >= {k}', f'bound("{first}")', "EF deadlock",
             f'AG not fireable("{last}")']
    direct = Solver(net, Budget()).solve([parse_query(t, net) for t in texts])
    for text, d in zip(texts, direct, strict=True):
        assert query(net, text).value == d.value, text


@settings(max_examples=60, deadline=None)
@given(finite_colored_nets())
def test_check_on_the_unfolding_says_what_the_colored_engine_says(net):
    from petrikit.analysis.properties import analyse
    from petrikit.analysis.report import check

    try:
        colored = _colored_space(net)
    except AssertionError:
        return
    report = check(net)
    if net.is_plain:
        return                          # the strategy draws plain nets too
    assert report.unfolding is not None
    expected = analyse(net, graph=colored)
    got = report.properties()
    maxima = colored.place_maxima.tolist()
    assert [report.bounds.bound(p) for p in net.place_names] == maxima
    assert got["safe"] == (max(maxima, default=0) <= 1)
    assert got["deadlock_free"] == expected.deadlock_free
    assert got["quasi_live"] == expected.quasi_live
    assert got["live"] == expected.live
    assert got["reversible"] == expected.reversible
    assert report.behaviour.dead_transitions == expected.dead_transitions
    assert report.behaviour.not_live == expected.not_live
    data = report.to_json()
    assert data["state_space"]["engine"].startswith("unfolding (")
    assert data["state_space"]["states"] == colored.n_states
    if expected.deadlocks:
        from petrikit.core.petri.jsonout import marking_json

        assert data["deadlock"]["count"] == len(expected.deadlocks)
        assert data["deadlock"]["marking"] in [marking_json(colored.marking(i))
                                               for i in expected.deadlocks]


class _GeneralRandom(RandomPolicy):
    """The random policy under another type: the runner's general path plays it."""


class _GeneralPriority(PriorityPolicy):
    """The priority policy under another type."""


def _played(net, policy, *, watch=False):
    runner = Runner(net, policy=policy)
    seen = []
    if watch:
        runner.observe(lambda f: seen.append((f.transition, tuple(sorted(f.binding.items())))))
    try:
        result = runner.run(max_firings=40, trace=True)
    except PetriError as err:
        return type(err).__name__
    return result.reason, result.trace.tolist(), runner.marking, seen


@settings(max_examples=80, deadline=None)
@given(finite_colored_nets(), st.integers(0, 2**31))
def test_the_runner_plays_a_finite_colored_net_on_its_unfolding_with_the_same_choices(
        net, seed):
    assert _played(net, RandomPolicy(seed), watch=True) == \
        _played(net, _GeneralRandom(seed), watch=True)
    assert _played(net, PriorityPolicy()) == _played(net, _GeneralPriority())


def test_the_colored_fast_path_is_taken_and_reports_bindings_to_observers():
    from petrikit.core.petri.unfolded_game import unfolded_game

    net = load_net(EXAMPLES / "fig3_5.pn")
    assert tokengame.supports(net, RandomPolicy(1), colored=True)
    game = unfolded_game(net)
    assert game is not None
    assert len(game.net.transitions) == 9
    seen = []
    runner = Runner(net, policy=RandomPolicy(1))
    runner.observe(lambda firing: seen.append((firing.transition, dict(firing.binding))))
    result = runner.run(max_firings=10, trace=True)
    assert result.reason == "dead"
    assert [name for name, _ in seen] == ["T0"] * result.fired
    assert all(set(b) == {"x", "y"} for _, b in seen)
    assert runner.marking == _played(net, _GeneralRandom(1))[2]


def test_bindings_are_played_in_the_order_the_general_runner_finds_them():
    # q's pattern compares pred(i) with its token, so the runner binds i (from p) first,
    # while the unfolding enumerates y first: the game is put in the runner's order
    from petrikit.core.petri.unfolded_game import unfolded_game

    net = parse_net("colorset C = enum { a, b, c }\ncolorset CC = C * C\n"
                    "place p : C = a ++ b ++ c\n"
                    "place q : CC = (c, b) ++ (a, a)\nplace r : C\n"
                    "transition t : q((pred(i), y)) + p(i) -> r(y)")
    game = unfolded_game(net)
    assert game is not None
    assert game.net is not game.unfolding.net
    for seed in range(20):
        assert _played(net, RandomPolicy(seed), watch=True) == \
            _played(net, _GeneralRandom(seed), watch=True)
    first = _played(net, PriorityPolicy(), watch=True)
    assert first == _played(net, _GeneralPriority(), watch=True)
    assert first[3][0] == ("t", (("i", "a"), ("y", "b")))


def test_past_the_unfolding_limit_check_runs_the_colored_engine(monkeypatch):
    from petrikit.analysis.report import check
    from petrikit.core.petri import unfolding

    net = load_net(EXAMPLES / "fig3_5.pn")
    unfolded = check(net).to_json()
    monkeypatch.setattr(unfolding, "transition_cap", lambda budget: 3)     # fig3_5 has 9
    colored = check(net).to_json()
    assert unfolded["state_space"]["engine"].startswith("unfolding (")
    assert colored["state_space"]["engine"] == "python"
    for key in ("bounded", "safe", "deadlock_free", "quasi_live", "live", "reversible",
                "place_bounds"):
        assert colored[key] == unfolded[key], key
    assert colored["deadlock"]["count"] == unfolded["deadlock"]["count"]


def test_a_short_run_of_a_net_with_large_colors_is_not_unfolded_first():
    from petrikit.core.petri.unfolded_game import bindings_bound, unfolded_game

    net = parse_net("colorset L = int 0..199999\nplace p : L = 0\n"
                    "transition t when x < 199999 : p(x) -> p(x + 1)")
    assert bindings_bound(net) == 200_000
    assert unfolded_game(net, 10) is None           # 200,000 bindings for 10 firings
    runner = Runner(net, policy=RandomPolicy(1))
    runner.run(max_firings=10)
    assert runner.marking["p"].as_dict() == {10: 1}


@settings(max_examples=150, deadline=None)
@given(finite_colored_nets())
def test_the_vectorized_binding_search_finds_what_the_general_one_finds(net):
    from petrikit.core.petri import unfolding

    def made(u):
        return (u.net.transition_names, u.transitions,
                sorted((a.place, a.transition, a.kind, a.weight) for a in u.net.arcs))

    try:
        fast = made(unfold(net))
    except UnfoldError as err:
        fast = str(err)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(unfolding, "vector_bindings", lambda *args: None)
        try:
            general = made(unfold(net))
        except UnfoldError as err:
            general = str(err)
    assert fast == general


def test_the_vectorized_search_takes_the_common_transitions():
    from petrikit.core.petri import unfold_vector, unfolding

    net = parse_net("colorset C = enum { a, b, c }\ncolorset CC = C * C\n"
                    "place p : C = a ++ b\nplace q : C = c\nplace r : CC\n"
                    "transition t when x != y and x != c : p(x) + q(y) -> r((x, y)) + p(succ(x))")
    calls = []
    real = unfold_vector.vector_bindings

    def spy(*args):
        calls.append(real(*args))
        return calls[-1]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(unfolding, "vector_bindings", spy)
        u = unfold(net, prune=False)
    assert calls
    assert calls[0] is not None
    assert len(u.net.transitions) == 4       # x in {a, b}, y in {a, b, c} \ {x}


@pytest.mark.parametrize("text", [
    # multiset outputs and inputs, one enumeration of one member (x and succ(x) meet)
    ("colorset P = enum { p1 }\nplace f : P = p1\nplace e : P = p1\n"
    "transition t : e(x) -> f(x ++ succ(x))\ntransition u : f(x ++ y) -> e(x)"),
    ("colorset P = enum { p1, p2, p3 }\nplace f : P = p1 ++ p2 ++ p3\nplace e : P\n"
    "transition t : f(x ++ succ(x)) -> e(x)\ntransition u : e(x) -> f(x ++ succ(x))"),
    ("colorset L = int 0..4\nplace a : L = 0 ++ 3\nplace b : L\n"
    "transition t when x < y and y <= 3 : a(x ++ y) -> b(x ++ 2'y)"),
])
def test_vectorized_and_general_searches_agree_on_multisets(text):
    from petrikit.core.petri import unfolding

    net = parse_net(text)
    fast = unfold(net)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(unfolding, "vector_bindings", lambda *args: None)
        general = unfold(net)
    assert fast.net.transition_names == general.net.transition_names
    assert fast.transitions == general.transitions
    assert sorted(map(str, fast.net.arcs)) == sorted(map(str, general.net.arcs))
    assert sorted((a.place, a.transition, a.kind, a.weight) for a in fast.net.arcs) == \
        sorted((a.place, a.transition, a.kind, a.weight) for a in general.net.arcs)
    assert_same_behaviour(net)


def _rebuilt(net):
    """The same P/T net made the ordinary way, through the builder's checks."""
    from petrikit import Net

    return Net(net.name, net.places, net.transitions, net.arcs)


def _same_tables(a, b):
    ta, tb = a.tables, b.tables
    for name in ("in_place", "in_weight", "in_owner", "inh_place", "inh_weight", "inh_ptr",
                 "in_ptr", "plain_place", "plain_weight", "d_ptr", "d_place", "d_val",
                 "trans_at", "pos_of", "group_of", "group_start", "never"):
        assert getattr(ta, name).tolist() == getattr(tb, name).tolist(), name
    assert ta.gain_limits == tb.gain_limits
    assert ta.affected == tb.affected
    assert ta.consumers == tb.consumers
    assert ta.a_t.tolist() == tb.a_t.tolist()


@settings(max_examples=80, deadline=None)
@given(finite_colored_nets())
def test_a_net_made_from_rows_is_the_net_the_builder_makes(net):
    """An unfolding is held as compressed rows; its objects, matrices and tables are
    those of the same net built and checked by NetBuilder."""
    try:
        u = unfold(net)
    except UnfoldError:
        return
    fresh = unfold(net).net                  # tables first, objects never asked for
    built = _rebuilt(u.net)
    _same_tables(fresh, built)
    assert fresh.incidence.tolist() == built.incidence.tolist()
    assert (fresh.is_plain, fresh.has_inhibitors, fresh.is_autonomous) == \
        (built.is_plain, built.has_inhibitors, built.is_autonomous)
    assert u.net.transitions == built.transitions
    assert u.net.arcs == built.arcs
    assert u.net.compiled == tuple(c._replace() for c in built.compiled)
    assert u.net == built
    g1, g2 = reachability_graph(fresh, max_states=2000), reachability_graph(built, max_states=2000)
    assert (g1.n_states, g1.n_edges) == (g2.n_states, g2.n_edges)


def test_rows_reordered_move_with_their_transitions():
    from petrikit.core.petri.net import Net
    from petrikit.core.petri.plain_parts import PlainParts

    net = unfold(parse_net("colorset C = enum { a, b, c, d }\nplace p : C = a ++ c\nplace q : C\n"
                           "transition t when x != b : p(x) -> q(x ++ succ(x))"), prune=False).net
    order = [2, 0, 1]
    moved = Net.from_rows("moved", net.places, net._parts.reordered(order))
    assert moved.transition_names == tuple(net.transition_names[i] for i in order)
    assert [moved.arcs_of(k) for k in range(3)] == [
        tuple(a for a in net.arcs_of(i)) for i in order]
    assert isinstance(net._parts, PlainParts)
    _same_tables(moved, _rebuilt(moved))


def test_an_unfolding_makes_bindings_only_when_asked():
    u = unfold(parse_net(
        "colorset C = int 1..40\ncolorset CC = C * C\nplace p : C = 1\nplace q : C = 2\n"
        "place r : CC\n"
        "transition t when x != y : p(x) + q(y) -> r((x, y))"), prune=False)
    assert "transitions" not in u.__dict__
    assert u.binding(0) == {"x": 1, "y": 2}
    assert u.colored_firing(len(u.origin) - 1) == ("t", {"x": 40, "y": 39})
    with pytest.raises(IndexError):
        u.binding(len(u.origin))
    assert [b for _, b in u.transitions] == [u.binding(i) for i in range(len(u.origin))]


def test_the_unfolding_cap_is_a_memory_budget():
    from petrikit.analysis.budget import Budget
    from petrikit.core.petri.unfolding import (
        BYTES_PER_TRANSITION,
        DEFAULT_MAX_TRANSITIONS,
        transition_cap,
    )

    assert transition_cap(Budget(max_memory="40G")) == 40 * 2**30 // BYTES_PER_TRANSITION
    assert transition_cap(Budget(max_memory="10M")) == DEFAULT_MAX_TRANSITIONS   # the floor
    assert transition_cap(None) >= DEFAULT_MAX_TRANSITIONS      # a quarter of this machine


def test_where_most_bindings_can_fire_the_unfolding_is_made_whole(monkeypatch):
    from petrikit.core.petri import unfolding

    monkeypatch.setattr(unfolding, "QUICK_FLOW_STEPS", 10)
    ring = parse_net("colorset C = int 0..1499\nplace p : C = "
                     + " ++ ".join(map(str, range(1500)))
                     + "\nplace q : C\ntransition t : p(x) -> q(x)\n"
                     "transition u : q(x) -> p(x)")
    whole = unfold(ring)     # 3,000 bindings, all possible (the steps are counted by 1,024)
    assert whole.pruned_places is None
    assert len(whole.net.transitions) == 3000
    # a net too large to unfold whole still gets the fixed point, with its full allowance
    sparse = parse_net("colorset L = int 0..999999999\nplace p : L = 3\nplace done\n"
                       "transition t when x < 100 : p(x) -> p(x + 1)\n"
                       "transition stop when x == 100 : p(x) -> done")
    assert unfold(sparse).pruned_places == 10**9 - 98
