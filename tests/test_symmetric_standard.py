"""ISO/IEC 15909-2 symmetric nets: one small fixture per construct of the standard's
grammar, read, unfolded and explored."""

from __future__ import annotations

import pytest

from petrikit.analysis import reachability_graph, unfold
from petrikit.errors import InterchangeError
from petrikit.io.pnml import loads_pnml

HEAD = ('<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"><net id="n" '
        'type="http://www.pnml.org/version-2009/grammar/symmetricnet"><page id="g">')


def _doc(page: str, declarations: str) -> str:
    return (HEAD + page + "</page><declaration><structure><declarations>" + declarations
            + "</declarations></structure></declaration></net></pnml>")


def _enum(ident: str, name: str, members: list[str]) -> str:
    consts = "".join(f'<feconstant id="{m}" name="{m}"/>' for m in members)
    return (f'<namedsort id="{ident}" name="{name}"><cyclicenumeration>{consts}'
            "</cyclicenumeration></namedsort>")


def _var(ident: str, sort: str) -> str:
    return f'<variabledecl id="{ident}" name="{ident}"><usersort declaration="{sort}"/></variabledecl>'


def _place(ident: str, sort: str, marking: str = "") -> str:
    init = f"<hlinitialMarking><structure>{marking}</structure></hlinitialMarking>" \
        if marking else ""
    return (f'<place id="{ident}"><type><structure><usersort declaration="{sort}"/>'
            f"</structure></type>{init}</place>")


def _arc(ident: str, src: str, dst: str, term: str) -> str:
    return (f'<arc id="{ident}" source="{src}" target="{dst}"><hlinscription><structure>'
            f"{term}</structure></hlinscription></arc>")


def _one(term: str, count: int = 1) -> str:
    return (f'<numberof><subterm><numberconstant value="{count}"><positive/>'
            f"</numberconstant></subterm><subterm>{term}</subterm></numberof>")


def _all(sort: str) -> str:
    return f'<all><usersort declaration="{sort}"/></all>'


def _const(ident: str) -> str:
    return f'<useroperator declaration="{ident}"/>'


def _v(ident: str) -> str:
    return f'<variable refvariable="{ident}"/>'


def _sub(*terms: str) -> str:
    return "".join(f"<subterm>{t}</subterm>" for t in terms)


def _marking(net, place):
    return net.initial_marking[place].as_dict()


def test_a_sort_may_be_used_before_it_is_declared():
    decls = ('<namedsort id="pair" name="Pair"><productsort><usersort declaration="c"/>'
             '<usersort declaration="c"/></productsort></namedsort>'
             + _var("x", "c") + _enum("c", "C", ["a", "b"]))
    net = loads_pnml(_doc(_place("p", "pair", _one(f"<tuple>{_sub(_const('a'), _const('b'))}"
                                                   "</tuple>")), decls), ids=True)
    assert _marking(net, "p") == {("a", "b"): 1}


def test_a_user_sort_may_have_a_built_in_name():
    decls = _enum("b", "bool", ["yes", "no"]) + _var("x", "b")
    page = (_place("p", "b", _all("b")) + '<transition id="t"/>'
            + _arc("a1", "p", "t", _one(_v("x"))))
    net = loads_pnml(_doc(page, decls), ids=True)
    assert _marking(net, "p") == {"yes": 1, "no": 1}
    assert net.place("p").color.name != "bool"            # renamed, not the built-in
    assert set(unfold(net).net.transition_names) == {"t[x=yes]", "t[x=no]"}


PARTITION = (_enum("c", "C", ["c1", "c2", "c3", "c4"]) + _var("x", "c")
             + '<partition id="half" name="Half"><usersort declaration="c"/>'
             '<partitionelement id="low" name="Low">' + _const("c1") + _const("c2")
             + '</partitionelement><partitionelement id="high" name="High">'
             + _const("c3") + _const("c4") + "</partitionelement></partition>")


def _guarded(guard: str) -> str:
    return (_place("p", "c", _all("c")) + '<transition id="t"><condition><structure>'
            f"{guard}</structure></condition></transition>"
            + _arc("a1", "p", "t", _one(_v("x"))))


def test_partition_elements_and_partitionelementof():
    guard = (f'<equality><subterm><partitionelementof refpartition="half">{_sub(_v("x"))}'
             f"</partitionelementof></subterm><subterm>{_const('high')}</subterm></equality>")
    net = loads_pnml(_doc(_guarded(guard), PARTITION), ids=True)
    assert unfold(net).net.transition_names == ("t[x=c3]", "t[x=c4]")


@pytest.mark.parametrize(("op", "fired"), [("ltp", ("t[x=c1]", "t[x=c2]")), ("gtp", ())])
def test_partition_order(op, fired):
    guard = (f'<{op}><subterm><partitionelementof refpartition="half">{_sub(_v("x"))}'
             f"</partitionelementof></subterm><subterm>{_const('high')}</subterm></{op}>")
    net = loads_pnml(_doc(_guarded(guard), PARTITION), ids=True)
    assert unfold(net).net.transition_names == fired


@pytest.mark.parametrize(("extra", "message"), [
    ('<partition id="bad" name="Bad"><usersort declaration="c"/><partitionelement id="e" '
     'name="E">' + _const("c1") + "</partitionelement></partition>", "'c2' is in no partition"),
    ('<partition id="bad" name="Bad"><usersort declaration="c"/><partitionelement id="e" '
     'name="E">' + _const("c1") + '</partitionelement><partitionelement id="f" name="F">'
     + _const("c1") + _const("c2") + _const("c3") + _const("c4") + "</partitionelement>"
     "</partition>", "c1 is in partition elements"),
])
def test_a_partition_that_does_not_divide_its_sort_is_refused(extra, message):
    with pytest.raises(InterchangeError, match=message):
        loads_pnml(_doc("", PARTITION + extra), ids=True)


def test_all_inside_a_tuple_is_every_combination():
    decls = (_enum("c", "C", ["a", "b"]) + '<namedsort id="pair" name="Pair"><productsort>'
             '<usersort declaration="c"/><usersort declaration="c"/></productsort></namedsort>')
    both = _one(f"<tuple>{_sub(_all('c'), _const('b'))}</tuple>", 2)
    net = loads_pnml(_doc(_place("p", "pair", both), decls), ids=True)
    assert _marking(net, "p") == {("a", "b"): 2, ("b", "b"): 2}
    square = f"<tuple>{_sub(_all('c'), _all('c'))}</tuple>"
    net = loads_pnml(_doc(_place("p", "pair", square), decls), ids=True)
    assert _marking(net, "p") == {(x, y): 1 for x in "ab" for y in "ab"}


def test_a_sum_inside_a_tuple_on_an_arc():
    decls = (_enum("c", "C", ["a", "b"]) + _var("x", "c") + '<namedsort id="pair" name="Pair">'
             '<productsort><usersort declaration="c"/><usersort declaration="c"/>'
             "</productsort></namedsort>")
    sum_ = f"<add>{_sub(_one(_const('a')), _one(_const('b')))}</add>"
    page = (_place("p", "c", _all("c")) + _place("q", "pair") + '<transition id="t"/>'
            + _arc("a1", "p", "t", _one(_v("x")))
            + _arc("a2", "t", "q", f"<tuple>{_sub(_v('x'), sum_)}</tuple>"))
    net = loads_pnml(_doc(page, decls), ids=True)
    g = reachability_graph(unfold(net).net)
    assert g.complete                        # each x fires once, putting (x,a) + (x,b)
    assert g.n_states == 4


def test_finite_int_range_comparisons_and_nested_sums():
    decls = ('<namedsort id="r" name="R"><finiteintrange start="1" end="3"/></namedsort>'
             + _var("x", "r"))
    terms = [f'<finiteintrangeconstant value="{k}"><finiteintrange start="1" end="3"/>'
             "</finiteintrangeconstant>" for k in (1, 2, 3)]
    nested = f"<add>{_sub(f'<add>{_sub(_one(terms[0]), _one(terms[1]))}</add>', _one(terms[0]))}</add>"
    guard = f"<lessthan>{_sub(_v('x'), terms[2])}</lessthan>"
    page = (_place("p", "r", nested) + '<transition id="t"><condition><structure>'
            f"{guard}</structure></condition></transition>" + _arc("a1", "p", "t", _one(_v("x"))))
    net = loads_pnml(_doc(page, decls), ids=True)
    assert _marking(net, "p") == {1: 2, 2: 1}
    assert unfold(net).net.transition_names == ("t[x=1]", "t[x=2]")


def test_a_variable_only_on_output_arcs_ranges_over_its_sort():
    decls = (_enum("c", "C", ["a", "b", "c3"]) + _var("x", "c") + _var("f", "c"))
    guard = f"<inequality>{_sub(_v('f'), _v('x'))}</inequality>"
    page = (_place("p", "c", _one(_const("a"))) + _place("q", "c")
            + '<transition id="t"><condition><structure>' + guard
            + "</structure></condition></transition>"
            + _arc("a1", "p", "t", _one(_v("x"))) + _arc("a2", "t", "q", _one(_v("f"))))
    net = loads_pnml(_doc(page, decls), ids=True)
    assert net.transition("t").chooses == (("f", net.place("q").color.name),)
    g = reachability_graph(net)                       # the colored engine
    assert g.n_states == 3                            # f = b or f = c3, never a (= x)
    u = unfold(net)
    # x can only be a (p never holds another color): the unfolding lists f's two choices
    assert sorted(u.net.transition_names) == ["t[f=b, x=a]", "t[f=c3, x=a]"]
    assert reachability_graph(u.net).n_states == 3


def test_a_free_variable_of_an_inline_sort():
    decls = (_enum("c", "C", ["a"]) + _var("x", "c")
             + '<variabledecl id="k" name="k"><finiteintrange start="1" end="2"/>'
             "</variabledecl>" + '<namedsort id="r" name="R"><finiteintrange start="1" '
             'end="2"/></namedsort>')
    page = (_place("p", "c", _one(_const("a"))) + _place("q", "r") + '<transition id="t"/>'
            + _arc("a1", "p", "t", _one(_v("x"))) + _arc("a2", "t", "q", _one(_v("k"))))
    net = loads_pnml(_doc(page, decls), ids=True)
    assert reachability_graph(unfold(net).net).n_states == 3


def test_a_sort_of_a_billion_values_unfolds_to_the_few_that_are_used():
    decls = ('<namedsort id="r" name="R"><finiteintrange start="0" end="999999999"/>'
             "</namedsort>" + _var("x", "r"))
    values = [f'<finiteintrangeconstant value="{k}"><finiteintrange start="0" '
              'end="999999999"/></finiteintrangeconstant>' for k in (3, 5, 10)]
    marking = f"<add>{_sub(*(_one(v) for v in values))}</add>"
    guard = f"<lessthan>{_sub(_v('x'), values[2])}</lessthan>"
    page = (_place("p", "r", marking) + _place("q", "r")
            + '<transition id="t"><condition><structure>'
            f"{guard}</structure></condition></transition>"
            + _arc("a1", "p", "t", _one(_v("x"))) + _arc("a2", "t", "q", _one(_v("x"))))
    net = loads_pnml(_doc(page, decls), ids=True)
    u = unfold(net)
    assert len(u.net.places) == 5                 # p: 3, 5, 10; q: 3, 5
    assert u.pruned_places == 2 * 10**9 - 5
    assert reachability_graph(u.net).n_states == 4


def test_a_product_of_twenty_sorts_is_read_and_unfolded_where_it_is_used():
    sorts = "".join(_enum(f"s{k}", f"S{k}", [f"a{k}", f"b{k}"]) for k in range(20))
    product = ('<namedsort id="big" name="Big"><productsort>'
               + "".join(f'<usersort declaration="s{k}"/>' for k in range(20))
               + "</productsort></namedsort>")
    token = f"<tuple>{_sub(*(_const(f'a{k}') for k in range(20)))}</tuple>"
    decls = sorts + product + _var("v", "big")
    page = (_place("p", "big", _one(token)) + _place("q", "big") + '<transition id="t"/>'
            + _arc("a1", "p", "t", _one(_v("v"))) + _arc("a2", "t", "q", _one(_v("v"))))
    net = loads_pnml(_doc(page, decls), ids=True)
    assert net.place("p").color.cardinality() == 2**20
    u = unfold(net)
    assert (len(u.net.places), len(u.net.transitions)) == (2, 1)
    assert reachability_graph(u.net).n_states == 2
    with pytest.raises(InterchangeError, match="more than 100,000 values to list"):
        loads_pnml(_doc(_place("p", "big", _all("big")), decls), ids=True)


def test_an_error_says_the_line_and_column_of_its_element():
    decls = ('<namedsort id="a" name="A"><usersort declaration="b"/></namedsort>\n'
             '<namedsort id="b" name="B">\n  <usersort declaration="a"/></namedsort>')
    text = _doc("", decls).replace("<declaration>", "\n<declaration>")
    with pytest.raises(InterchangeError, match=r"<pnml>:2:\d+: <namedsort>: .*a -> b -> a"):
        loads_pnml(text, ids=True)
    bad_term = _doc(_place("p", "c", "\n\n<listappend/>"), _enum("c", "C", ["x"]))
    with pytest.raises(InterchangeError, match=r"<pnml>:3:1: <listappend>: this term is not"):
        loads_pnml(bad_term, ids=True)
