from __future__ import annotations

import numpy as np
import pytest

from petrikit import (
    EnumColors,
    IntColors,
    Multiset,
    NetBuilder,
    NetStructureError,
    PetriError,
    ProductColors,
)
from petrikit.core.petri.colors import INT

W_MINUS = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1], [0, 0, 1, 1], [0, 0, 0, 1]]
W_PLUS = [[0, 0, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0], [2, 0, 0, 0], [0, 0, 1, 0]]


def test_fig3_3_matrices_as_printed_in_the_thesis(fig3_3):
    assert fig3_3.pre.tolist() == W_MINUS
    assert fig3_3.post.tolist() == W_PLUS
    assert fig3_3.incidence.tolist() == (np.array(W_PLUS) - np.array(W_MINUS)).tolist()
    assert fig3_3.initial_marking.counts.tolist() == [1, 0, 0, 0, 0]
    assert fig3_3.pre.dtype == np.int64
    assert fig3_3.pre_sparse.toarray().tolist() == W_MINUS


def test_index_order_is_definition_order(fig3_3):
    assert fig3_3.place_names == ("P0", "P1", "P2", "P3", "P4")
    assert fig3_3.transition_names == ("T0", "T1", "T2", "T3")
    assert fig3_3.place_index("P3") == 3
    assert fig3_3.transition_index("T2") == 2


def test_conflict_matrix_marks_shared_input_places(fig3_3):
    # T2 and T3 both take from P3; nothing else shares an input place
    expected = np.zeros((4, 4), dtype=bool)
    expected[2, 3] = expected[3, 2] = True
    assert (fig3_3.conflict == expected).all()


def test_net_and_its_arrays_are_immutable(fig3_3):
    with pytest.raises(AttributeError):
        fig3_3.name = "other"  # type: ignore[misc]
    for arr in (fig3_3.pre, fig3_3.post, fig3_3.incidence, fig3_3.conflict,
                fig3_3.initial_marking.counts):
        with pytest.raises(ValueError, match="read-only"):
            arr[(0,) * arr.ndim] = 5


def test_equal_nets_compare_equal_and_hash_equal():
    from conftest import build_fig3_3

    a, b = build_fig3_3(), build_fig3_3()
    assert a == b
    assert hash(a) == hash(b)


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda b: (b.place("p"), b.place("p")), "duplicate name 'p'"),
        (lambda b: (b.place("p"), b.transition("p")), "duplicate name 'p': already a place"),
        (lambda b: (b.place("p"), b.place("q"), b.arc("p", "q")), "joins two places"),
        (lambda b: (b.transition("s"), b.transition("t"), b.arc("s", "t")),
         "joins two transitions"),
        (lambda b: (b.place("p"), b.arc("p", "ghost")), "'ghost' is neither a place nor"),
        (lambda b: (b.place("p"), b.transition("t"), b.arc("p", "t", weight=0)),
         "weight must be a whole number >= 1"),
        (lambda b: (b.place("p"), b.transition("t"), b.arc("p", "t", weight=1.5)),
         "weight must be a whole number >= 1"),
        (lambda b: (b.place("p"), b.transition("t"), b.arc("p", "t"), b.arc("p", "t")),
         "duplicate arc p -> t"),
        (lambda b: b.place("p", tokens=-1), "token count must be >= 0"),
        (lambda b: b.place("p", color="int", tokens=["x"]), "token 'x' is not in color set int"),
        (lambda b: b.place("p", color="nope"), "unknown color set 'nope'"),
        (lambda b: b.place("p", color=IntColors("small", 0, 3), tokens=[4]),
         "token 4 is not in color set small"),
        (lambda b: (b.place("p"), b.transition("t"), b.arc("p", "t", inscription="x")),
         "is plain, so its arcs carry a weight"),
        (lambda b: (b.place("p", color="int"), b.transition("t"), b.arc("p", "t")),
         "needs an inscription"),
        (lambda b: b.transition("t", after=1, on="go"), "either after= or on="),
        (lambda b: b.transition("t", guard="x >"), "ends too early"),
        (lambda b: b.place(""), "place name must be non-empty"),
        (lambda b: b.transition("t", priority="high"), "priority must be an integer"),
    ],
)
def test_builder_rejects_bad_structure_naming_the_element(build, message):
    b = NetBuilder("bad")

    def attempt():
        build(b)
        b.build()

    with pytest.raises(NetStructureError, match=message) as info:
        attempt()
    assert isinstance(info.value, PetriError)
    assert isinstance(info.value, ValueError)


def test_output_variable_bound_by_nothing_is_a_build_error():
    b = NetBuilder("n")
    b.place("p", color="int", tokens=[1])
    b.place("q", color="int")
    b.transition("t")
    b.arc("p", "t", inscription="x")
    b.arc("t", "q", inscription="x + z")
    with pytest.raises(NetStructureError, match=r"transition 't', t -> q: variable 'z' is bound"):
        b.build()


def test_event_fields_bind_variables():
    b = NetBuilder("n")
    b.place("p")
    b.place("q", color="int")
    b.transition("t", on="go", fields=("level",))
    b.arc("p", "t")
    b.arc("t", "q", inscription="level * 2")
    net = b.build()
    assert net.transition("t").trigger.fields == ("level",)


def test_guard_and_delay_variables_must_be_bound():
    b = NetBuilder("n")
    b.place("p", color="int", tokens=[1])
    b.transition("t", after="d * 2")
    b.arc("p", "t", inscription="x")
    with pytest.raises(NetStructureError, match="variable 'd' is bound by no input arc"):
        b.build()


def test_parameters_and_enum_members_are_constants():
    b = NetBuilder("n", params={"N": 3})
    b.colorset("Dir", EnumColors("Dir", ("left", "right")))
    b.place("p", color="Dir", tokens=["left"])
    b.place("q", color="int")
    b.transition("t", guard="d == left")
    b.arc("p", "t", inscription="d")
    b.arc("t", "q", inscription="N'1")
    net = b.build()
    assert net.params == {"N": 3}
    assert net.constants["left"] == "left"


def test_enum_member_clashing_with_parameter_is_rejected():
    b = NetBuilder("n", params={"red": 1})
    b.colorset("C", EnumColors("C", ("red", "blue")))
    with pytest.raises(NetStructureError, match="enum member 'red'"):
        b.build()


def test_colored_initial_tokens_are_a_canonical_multiset():
    b = NetBuilder("n")
    pair = ProductColors("Pair", (INT, EnumColors("AB", ("a", "b"))))
    b.place("p", color=pair, tokens={(2, "a"): 2, (1, "b"): 1})
    net = b.build()
    assert net.initial_marking["p"] == Multiset([((1, "b"), 1), ((2, "a"), 2)])
    assert net.initial_marking.counts.tolist() == [3]


def test_counts_exact_is_false_with_multiset_inscriptions(fig3_5, fig3_3):
    assert fig3_3.counts_exact
    assert not fig3_5.counts_exact


def test_large_net_builds_without_dense_matrices():
    b = NetBuilder("big")
    n = 20_000
    for i in range(n):
        b.place(f"p{i}", tokens=1 if i == 0 else 0)
    for i in range(n):
        b.transition(f"t{i}")
        b.arc(f"p{i}", f"t{i}")
        b.arc(f"t{i}", f"p{(i + 1) % n}")
    net = b.build()
    assert net.pre_sparse.nnz == n
    assert "pre" not in net._cache  # the dense form is made only when asked for


def test_nets_markings_and_bindings_pickle_and_copy(fig3_5):
    import copy
    import pickle

    from petrikit import bindings, fire

    net = pickle.loads(pickle.dumps(fig3_5))
    assert net == fig3_5
    assert copy.deepcopy(fig3_5) == fig3_5
    m = pickle.loads(pickle.dumps(fig3_5.initial_marking))
    assert m == fig3_5.initial_marking
    assert hash(m) == hash(fig3_5.initial_marking)
    (b, *_rest) = bindings(net, m, "T0")
    assert pickle.loads(pickle.dumps(b)) == b
    assert fire(net, m, "T0", b) == fire(fig3_5, fig3_5.initial_marking, "T0", b)


def test_a_net_made_again_from_its_objects_keeps_everything():
    """Net(...) from a net's own objects is the one way from a net to a changed net (the
    TPN observations use it): a transition's chosen variables used to be dropped."""
    from petrikit import Net
    from petrikit.dsl import parse_net

    net = parse_net("""
        colorset C = enum { a, b }
        place p = 1
        place q : C
        transition t choose f in C priority 2 : p -> q(f)
        query reach = "EF q >= 1"
    """)
    again = Net(net.name, net.places, net.transitions, net.arcs, params=net.params,
                colorsets=net.colorsets, queries=net.queries)
    assert again.transitions == net.transitions
    assert again.transition("t").chooses == (("f", "C"),)
    assert again.places == net.places
    assert again.arcs == net.arcs
    assert again.queries == net.queries


def test_every_matrix_of_a_net_is_read_off_its_rows(fig3_3):
    """One table, ``net.rows``, whether a builder made the net or rows did: the dense and
    sparse matrices, the analyses' steps and incidence, and the engine's tables agree."""
    from petrikit.core.petri.matrices import incidence, steps
    from petrikit.core.petri.net import Net
    from petrikit.core.petri.plain_parts import PlainParts

    rows = fig3_3.rows
    again = Net.from_rows("again", fig3_3.places,
                            PlainParts(rows.names, rows.kind_of, rows.kinds, *rows.arrays("input"),
                                       *rows.arrays("output"), *rows.arrays("inhibitor")))
    for net in (fig3_3, again):
        assert (net.pre_sparse.toarray() == fig3_3.pre).all()
        assert (net.post_sparse.toarray() == fig3_3.post).all()
        assert (incidence(net).toarray() == fig3_3.incidence).all()
        s = steps(net)
        assert [s.change(t, 5).tolist() for t in range(4)] == fig3_3.incidence.T.tolist()
    for name in ("in_ptr", "plain_place", "plain_weight", "d_ptr", "d_place", "d_val",
                 "inh_ptr", "inh_place", "trans_at", "never"):
        assert getattr(fig3_3.tables, name).tolist() == getattr(again.tables, name).tolist()
    assert sorted(map(str, again.arcs)) == sorted(map(str, fig3_3.arcs))   # the object view


def test_a_net_made_from_rows_is_pickled_as_rows(fig3_3):
    """A portfolio worker gets an unfolding as its rows: no object is made on either side;
    a builder's net keeps its declared queries through pickling."""
    import pickle

    from petrikit.core.petri.net import Net

    rows_net = Net.from_rows("r", fig3_3.places, fig3_3.rows)
    back = pickle.loads(pickle.dumps(rows_net))
    assert back._parts is not None
    with pytest.raises(AttributeError):      # the slot is empty: no objects were made
        Net.__dict__["_transitions"].__get__(back, Net)
    assert back.pre.tolist() == fig3_3.pre.tolist()
    assert back.transition_names == fig3_3.transition_names
