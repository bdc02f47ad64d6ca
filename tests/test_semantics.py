from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import plain_nets

from petrikit import (
    Binding,
    ColorError,
    EvaluationError,
    MarkingError,
    Multiset,
    NetBuilder,
    NetStructureError,
    NotEnabledError,
    bindings,
    characteristic_vector,
    enabled,
    enabled_transitions,
    fire,
    fire_sequence,
    fundamental_equation,
    is_enabled,
)

# ------------------------------------------------------------ Figure 3.3


def test_fig3_3_firing_t0_gives_the_marking_of_the_text(fig3_3):
    m1 = fire(fig3_3, fig3_3.initial_marking, "T0")
    assert m1.counts.tolist() == [0, 1, 0, 2, 0]


def test_fig3_3_fundamental_equation_matches_firing(fig3_3):
    s0 = characteristic_vector(fig3_3, ["T0"])
    assert s0.tolist() == [1, 0, 0, 0]
    assert fundamental_equation(fig3_3, fig3_3.initial_marking, s0).tolist() == [0, 1, 0, 2, 0]
    seq = ["T0", "T1", "T2", "T3"]
    m = fire_sequence(fig3_3, fig3_3.initial_marking, seq)
    expected = fundamental_equation(fig3_3, fig3_3.initial_marking,
                                    characteristic_vector(fig3_3, seq))
    assert m.counts.tolist() == expected.tolist() == [1, 0, 0, 0, 0]  # back to M0


def test_firing_a_disabled_transition_names_the_place(fig3_3):
    with pytest.raises(NotEnabledError, match=r"'T1' is not enabled: place 'P1' has 0"):
        fire(fig3_3, fig3_3.initial_marking, "T1")


def test_transitions_by_index_and_unknown_names(fig3_3):
    assert fire(fig3_3, fig3_3.initial_marking, 0) == fire(fig3_3, fig3_3.initial_marking, "T0")
    with pytest.raises(NetStructureError, match="no transition 'T9'"):
        fire(fig3_3, fig3_3.initial_marking, "T9")
    with pytest.raises(NetStructureError, match="out of range"):
        fire(fig3_3, fig3_3.initial_marking, 7)


def test_marking_from_another_net_is_rejected(fig3_3, fig3_5):
    with pytest.raises(MarkingError, match="belongs to a net"):
        enabled(fig3_3, fig3_5.initial_marking)


# ------------------------------------------------------------ Figure 3.5


def test_fig3_5_bindings_are_those_the_text_lists(fig3_5):
    found = bindings(fig3_5, fig3_5.initial_marking, "T0")
    xs = {b["x"] for b in found}
    ys = {b["y"] for b in found}
    assert xs == {"b", "g", "r"}          # x can be bound to b, g or r
    assert ys == {"b", "r"}               # y only to b or r: P1 holds a single g
    assert len(found) == 6


def test_fig3_5_both_firings_of_the_text(fig3_5):
    m0 = fig3_5.initial_marking
    m1 = fire(fig3_5, m0, "T0", {"x": "g", "y": "r"})
    assert m1["P2"] == Multiset({"r": 2})            # x is green: two red tokens
    assert m1["P0"] == Multiset({"b": 1, "r": 1})
    assert m1["P1"] == Multiset({"b": 2, "g": 1})
    m2 = fire(fig3_5, m1, "T0", {"x": "b", "y": "b"})
    assert m2["P2"] == Multiset({"r": 2, "g": 1})    # x is not green: one green token
    assert m2["P1"] == Multiset({"g": 1})
    assert m2.counts.tolist() == [1, 1, 3]
    assert not enabled(fig3_5, m2)[0]                # P1 has one token, 2'y needs two


def test_colored_fire_needs_a_binding_when_there_are_several(fig3_5):
    with pytest.raises(NotEnabledError, match="has 6 bindings here"):
        fire(fig3_5, fig3_5.initial_marking, "T0")
    with pytest.raises(NotEnabledError, match=r"not enabled with Binding\(x=\"g\", y=\"g\"\)"):
        fire(fig3_5, fig3_5.initial_marking, "T0", {"x": "g", "y": "g"})
    with pytest.raises(NotEnabledError, match="no variable"):
        fire(fig3_5, fig3_5.initial_marking, "T0", {"z": "g"})
    # a partial binding is completed when only one full binding extends it
    m = fig3_5.marking(P0=["g"], P1=["r", "r", "b"])
    assert fire(fig3_5, m, "T0", {"x": "g"})["P2"] == Multiset({"r": 2})


def test_guard_tuple_patterns_and_output_colors():
    b = NetBuilder("jobs", params={"limit": 10})
    b.place("queue", color="int*str" if False else "int", tokens=[3, 12, 7])
    b.place("done", color="int")
    b.place("pairs", color="int")
    b.transition("work", guard="n <= limit")
    b.arc("queue", "work", inscription="n")
    b.arc("work", "done", inscription="n * 2")
    net = b.build()
    assert [bd["n"] for bd in bindings(net, net.initial_marking, "work")] == [3, 7]
    m = fire(net, net.initial_marking, "work", {"n": 7})
    assert m["done"] == Multiset({14: 1})


def test_output_outside_the_color_set_is_a_color_error():
    from petrikit import IntColors

    b = NetBuilder("n")
    small = IntColors("small", 0, 5)
    b.place("p", color=small, tokens=[4])
    b.transition("t")
    b.arc("p", "t", inscription="x")
    b.arc("t", "p", inscription="x + 3")
    net = b.build()
    with pytest.raises(ColorError, match=r"t -> p: token 7 is not in color set small .*x=4"):
        fire(net, net.initial_marking, "t")


def test_evaluation_error_names_transition_and_binding():
    b = NetBuilder("n")
    b.place("p", color="int", tokens=[0])
    b.place("q", color="real")
    b.transition("t")
    b.arc("p", "t", inscription="x")
    b.arc("t", "q", inscription="1 / x")
    net = b.build()
    with pytest.raises(EvaluationError, match=r"t -> q: 1 / x: division by zero; binding .*x=0"):
        fire(net, net.initial_marking, "t")


def test_tuple_patterns_bind_components_and_constants_filter():
    from petrikit import EnumColors, ProductColors
    from petrikit.core.petri.colors import INT

    b = NetBuilder("n")
    kind = EnumColors("Kind", ("small", "large"))
    b.place("p", color=ProductColors("Item", (kind, INT)),
            tokens=[("small", 1), ("large", 2), ("large", 5)])
    b.place("q", color="int")
    b.transition("t")
    b.arc("p", "t", inscription="(large, w)")
    b.arc("t", "q", inscription="w")
    net = b.build()
    assert [bd["w"] for bd in bindings(net, net.initial_marking, "t")] == [2, 5]


def test_same_variable_on_two_arcs_must_agree():
    b = NetBuilder("n")
    b.place("a", color="int", tokens=[1, 2])
    b.place("b", color="int", tokens=[2, 3])
    b.place("c", color="int")
    b.transition("join")
    b.arc("a", "join", inscription="x")
    b.arc("b", "join", inscription="x")
    b.arc("join", "c", inscription="x")
    net = b.build()
    assert bindings(net, net.initial_marking, "join") == [Binding({"x": 2})]


def test_expression_input_arcs_take_computed_values():
    b = NetBuilder("n")
    b.place("a", color="int", tokens=[1, 2])
    b.place("b", color="int", tokens=[2, 3])
    b.transition("next")
    b.arc("a", "next", inscription="x")
    b.arc("b", "next", inscription="x + 1")
    net = b.build()
    assert bindings(net, net.initial_marking, "next") == [Binding({"x": 1}), Binding({"x": 2})]


# ------------------------------------------------------------ Figure 3.2: five behaviours


def _chain(*specs):
    b = NetBuilder("fig3_2")
    places, transitions, arcs = specs
    for name, tokens in places:
        b.place(name, tokens=tokens)
    for name in transitions:
        b.transition(name)
    for src, dst in arcs:
        b.arc(src, dst)
    return b.build()


def test_fig3_2a_sequential_execution():
    net = _chain([("P0", 1), ("P1", 0), ("P2", 0)], ["T0", "T1"],
                 [("P0", "T0"), ("T0", "P1"), ("P1", "T1"), ("T1", "P2")])
    assert enabled_transitions(net, net.initial_marking) == ("T0",)
    m = fire(net, net.initial_marking, "T0")
    assert enabled_transitions(net, m) == ("T1",)


def test_fig3_2b_conflict():
    net = _chain([("P0", 1), ("P1", 0), ("P2", 0)], ["T0", "T1"],
                 [("P0", "T0"), ("P0", "T1"), ("T0", "P1"), ("T1", "P2")])
    assert enabled_transitions(net, net.initial_marking) == ("T0", "T1")
    assert net.conflict[0, 1]
    for first in ("T0", "T1"):
        assert enabled_transitions(net, fire(net, net.initial_marking, first)) == ()


def test_fig3_2c_concurrency():
    net = _chain([("P0", 1), ("P1", 0), ("P2", 0), ("P3", 0), ("P4", 0)], ["T0", "T1", "T2"],
                 [("P0", "T0"), ("T0", "P1"), ("T0", "P2"), ("P1", "T1"), ("T1", "P3"),
                  ("P2", "T2"), ("T2", "P4")])
    m = fire(net, net.initial_marking, "T0")
    assert enabled_transitions(net, m) == ("T1", "T2")
    assert fire_sequence(net, m, ["T1", "T2"]) == fire_sequence(net, m, ["T2", "T1"])


def test_fig3_2d_synchronization():
    net = _chain([("P0", 1), ("P1", 0), ("P2", 0)], ["T0"],
                 [("P0", "T0"), ("P1", "T0"), ("T0", "P2")])
    assert not is_enabled(net, net.initial_marking, "T0")
    m = net.marking(P0=1, P1=1)
    assert is_enabled(net, m, "T0")


def test_fig3_2e_limited_resource():
    net = _chain([("P0", 0), ("P1", 3), ("P2", 0)], ["T0", "T1"],
                 [("T0", "P0"), ("P0", "T1"), ("P1", "T1"), ("T1", "P2")])
    m = net.initial_marking
    fired_t1 = 0
    for _ in range(6):              # P0 periodically gets a token
        m = fire(net, m, "T0")
        if is_enabled(net, m, "T1"):
            m = fire(net, m, "T1")
            fired_t1 += 1
    assert fired_t1 == 3
    assert m.counts.tolist() == [3, 0, 3]


# ------------------------------------------------------------ markings


def test_markings_are_canonical_values(fig3_5):
    a = fig3_5.marking(P0=["g", "b"], P1={"r": 2})
    b = fig3_5.marking({"P1": ["r", "r"], "P0": ["b", "g"]})
    assert a == b
    assert hash(a) == hash(b)
    assert len({a, b}) == 1
    with pytest.raises(MarkingError, match="no place named"):
        a["nowhere"]
    with pytest.raises(ColorError, match="token 'y' is not in color set C"):
        fig3_5.marking(P0=["y"])


def test_fundamental_equation_refuses_multiset_inscriptions(fig3_5):
    with pytest.raises(NetStructureError, match="do not follow M \\+ W s"):
        fundamental_equation(fig3_5, fig3_5.initial_marking, [1])


# ------------------------------------------------------------ properties on random nets


def _reference_enabled(net, marking):
    return [all(marking.counts[p] >= net.pre[p, t] for p in range(len(net.places)))
            for t in range(len(net.transitions))]


@settings(max_examples=150, deadline=None)
@given(plain_nets(), st.lists(st.integers(0, 100), max_size=12))
def test_random_nets_obey_the_fundamental_equation(net, choices):
    m0 = net.initial_marking
    before = m0.counts.copy()
    m, fired = m0, []
    for c in choices:
        en = np.flatnonzero(enabled(net, m))
        if not len(en):
            break
        t = int(en[c % len(en)])
        prev = m.counts.copy()
        m = fire(net, m, t)
        fired.append(t)
        assert m.counts.tolist() == (prev + net.incidence[:, t]).tolist()
        assert (m.counts >= 0).all()
    s = characteristic_vector(net, fired)
    assert m.counts.tolist() == fundamental_equation(net, m0, s).tolist()
    assert m0.counts.tolist() == before.tolist()      # inputs are never mutated


@settings(max_examples=150, deadline=None)
@given(plain_nets(), st.lists(st.integers(0, 4), min_size=1, max_size=6))
def test_vectorized_enabled_agrees_with_a_per_transition_reference(net, counts):
    counts = (counts * 6)[: len(net.places)]
    m = net.marking(dict(zip(net.place_names, counts, strict=False)))
    assert enabled(net, m).tolist() == _reference_enabled(net, m)
    for t in range(len(net.transitions)):
        assert is_enabled(net, m, t) == _reference_enabled(net, m)[t]


def test_input_arc_evaluation_error_names_the_arc():
    b = NetBuilder("n")
    b.place("a", color="int", tokens=[0])
    b.place("b", color="int", tokens=[1])
    b.transition("t")
    b.arc("a", "t", inscription="x")
    b.arc("b", "t", inscription="10 // x")
    net = b.build()
    with pytest.raises(EvaluationError, match=r"transition 't', b -> t: 10 // x: .*x=0"):
        bindings(net, net.initial_marking, "t")


def test_equal_markings_hash_equal_however_they_were_made():
    # a plain marking reached through the colored firing path equals (and hashes like)
    # the same marking reached through the counts path
    from petrikit.core.petri.semantics import _fire_colored

    net = NetBuilder("n")
    net.place("a", tokens=1)
    net.place("b")
    net.transition("t")
    net.arc("a", "t")
    net.arc("t", "b")
    built = net.build()
    m0 = built.initial_marking
    via_counts = fire(built, m0, "t")
    via_colored = _fire_colored(built, m0, built._compiled[0], Binding())
    assert via_counts == via_colored
    assert hash(via_counts) == hash(via_colored)
    assert len({via_counts, via_colored}) == 1
