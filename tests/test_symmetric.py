"""Symmetric-net PNML (the MCC's -COL- models) read as petrikit colored nets."""

from __future__ import annotations

import pathlib

import pytest

from petrikit.analysis import reachability_graph, unfold
from petrikit.errors import InterchangeError
from petrikit.io.pnml import load_pnml, loads_pnml

DATA = pathlib.Path(__file__).parent / "data" / "mcc"
HEAD = ('<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"><net id="n" '
        'type="http://www.pnml.org/version-2009/grammar/symmetricnet"><page id="g">')
SORT = ('<declaration><structure><declarations><namedsort id="c" name="C">'
        '<cyclicenumeration><feconstant id="c1" name="1"/><feconstant id="c2" name="2"/>'
        '</cyclicenumeration></namedsort><variabledecl id="vx" name="x"><usersort '
        'declaration="c"/></variabledecl>{extra}</declarations></structure></declaration>')


def _net(page: str, extra: str = "") -> str:
    return HEAD + page + "</page>" + SORT.format(extra=extra) + "</net></pnml>"


PLACE = ('<place id="p"><type><structure><usersort declaration="c"/></structure></type>'
         '<hlinitialMarking><structure><all><usersort declaration="c"/></all></structure>'
         '</hlinitialMarking></place>')
ARC = ('<arc id="a{k}" source="{s}" target="{t}"><hlinscription><structure><numberof>'
       '<subterm><numberconstant value="1"><positive/></numberconstant></subterm>'
       '<subterm>{term}</subterm></numberof></structure></hlinscription></arc>')
X = '<variable refvariable="vx"/>'


def test_a_small_symmetric_net_with_successor_reads_and_unfolds():
    text = _net(PLACE + '<transition id="t"/>' + ARC.format(k=1, s="p", t="t", term=X)
                + ARC.format(k=2, s="t", t="p", term=f"<successor><subterm>{X}</subterm>"
                                                     "</successor>"))
    net = loads_pnml(text, ids=True)
    assert net.initial_marking["p"].as_dict() == {"c1": 1, "c2": 1}
    u = unfold(net)
    assert u.net.transition_names == ("t[x=c1]", "t[x=c2]")
    assert reachability_graph(u.net).n_states == 3


@pytest.mark.parametrize(("page", "extra", "message"), [
    (('<place id="p"><type><structure><usersort declaration="nope"/></structure></type>'
     "</place>"), "", "undeclared sort 'nope'"),
    (PLACE + '<transition id="t"/>' + ARC.format(k=1, s="p", t="t",
                                                 term='<variable refvariable="vz"/>'),
     "", "undeclared variable 'vz'"),
    (PLACE + '<transition id="t"/>' + ARC.format(k=1, s="p", t="t", term=(
        f"<listappend><subterm>{X}</subterm><subterm>{X}</subterm></listappend>")),
     "", "<listappend>: this term is not supported"),
    (PLACE + '<transition id="t"/>' + ARC.format(k=1, s="p", t="t", term=(
        f"<subtract><subterm>{X}</subterm></subtract>")), "", "subtract needs two terms"),
    ("", '<namedsort id="e" name="E"><productsort/></namedsort>', "an empty product"),
    ("", ('<namedsort id="r" name="R"><finiteintrange start="1" end="10000000"/></namedsort>'
         '<namedsort id="big" name="Big"><productsort><usersort declaration="r"/>'
         '<usersort declaration="r"/></productsort></namedsort>'),
     "more than 1,000,000,000,000"),
    ("", ('<namedsort id="r" name="R"><finiteintrange start="1" end="99999999999999"/>'
         "</namedsort>"), "more than 1,000,000,000,000 values"),
    ("", '<namedsort id="s" name="S"><partition/></namedsort>',
     "a partition needs one sort to divide"),
    ("", '<namedsort id="s" name="S"><string/></namedsort>', "<string>: this sort is not"),
    ("", ('<namedsort id="a" name="A"><usersort declaration="b"/></namedsort>'
          '<namedsort id="b" name="B"><usersort declaration="a"/></namedsort>'),
     r"sort 'a' refers to itself \(a -> b -> a\)"),
])
def test_bad_symmetric_nets_are_named(page, extra, message):
    with pytest.raises(InterchangeError, match=message):
        loads_pnml(_net(page, extra), ids=True)


ZA = ('<namedsort id="e" name="E"><finiteenumeration><feconstant id="zz" name="zz"/>'
      '<feconstant id="aa" name="aa"/></finiteenumeration></namedsort>'
      '<variabledecl id="ve" name="e"><usersort declaration="e"/></variabledecl>')
EPLACE = ('<place id="q"><type><structure><usersort declaration="e"/></structure></type>'
          '<hlinitialMarking><structure><all><usersort declaration="e"/></all></structure>'
          '</hlinitialMarking></place>')
E = '<variable refvariable="ve"/>'


def test_order_on_an_enumeration_is_its_declared_order_not_its_names():
    # zz is declared before aa: zz < aa in the standard, though "zz" > "aa" as text
    guard = (f'<transition id="t"><condition><structure><lessthan><subterm>{E}</subterm>'
             '<subterm><useroperator declaration="aa"/></subterm></lessthan></structure>'
             "</condition></transition>")
    net = loads_pnml(_net(EPLACE + guard + ARC.format(k=1, s="q", t="t", term=E), ZA),
                     ids=True)
    assert str(net.transition("t").guard) == "ord(e) < ord(aa)"
    assert unfold(net).net.transition_names == ("t[e=zz]",)


def test_subtract_takes_tokens_away():
    # all - 1'c1: the place starts with c2 only, and an arc may subtract too
    marking = ('<place id="p"><type><structure><usersort declaration="c"/></structure></type>'
               '<hlinitialMarking><structure><subtract><subterm><all><usersort '
               'declaration="c"/></all></subterm><subterm><numberof><subterm><numberconstant '
               'value="1"/></subterm><subterm><useroperator declaration="c1"/></subterm>'
               '</numberof></subterm></subtract></structure></hlinitialMarking></place>')
    out = (f"<subtract><subterm><all><usersort declaration=\"c\"/></all></subterm>"
           f"<subterm>{X}</subterm></subtract>")
    arcs = (ARC.format(k=1, s="p", t="t", term=X) +
            f'<arc id="a2" source="t" target="p"><hlinscription><structure>{out}'
            "</structure></hlinscription></arc>")
    net = loads_pnml(_net(marking + '<transition id="t"/>' + arcs), ids=True)
    assert net.initial_marking["p"].as_dict() == {"c2": 1}
    g = reachability_graph(unfold(net).net)
    # t takes x = c2 and puts back everything but c2: the place then holds c1
    assert sorted(map(tuple, g.counts().tolist())) == [(0, 1), (1, 0)]


@pytest.mark.parametrize("family", ["Philosophers-COL-000005", "SharedMemory-COL-000005",
                                    "TokenRing-COL-005"])
def test_the_mcc_colored_models_unfold_to_the_published_state_spaces(family):
    expected = dict(line.split()[1:3] for line in
                    (DATA / family / "expected.txt").read_text().splitlines()
                    if line.startswith("STATE_SPACE"))
    u = unfold(load_pnml(DATA / family / "model.pnml", ids=True))
    g = reachability_graph(u.net)
    assert (g.n_states, g.n_edges) == (int(expected["STATES"]), int(expected["TRANSITIONS"]))
    assert g.max_tokens_per_marking == int(expected["MAX_TOKEN_PER_MARKING"])


@pytest.mark.parametrize("family", ["Philosophers-COL-000005", "SharedMemory-COL-000005",
                                    "TokenRing-COL-005"])
def test_a_colored_model_prints_as_dsl_that_reads_back_as_the_same_net(family):
    from petrikit.dsl import parse_net, print_net

    net = load_pnml(DATA / family / "model.pnml")
    text = print_net(net)
    assert '"' not in text.split("transition", 1)[1]       # members are written bare
    assert parse_net(text) == net


def test_a_scalar_product_scales_a_multiset():
    # 2 * (all): each member twice
    marking = ('<place id="p"><type><structure><usersort declaration="c"/></structure></type>'
               '<hlinitialMarking><structure><scalarproduct><subterm><numberconstant '
               'value="2"/></subterm><subterm><all><usersort declaration="c"/></all>'
               '</subterm></scalarproduct></structure></hlinitialMarking></place>')
    net = loads_pnml(_net(marking), ids=True)
    assert net.initial_marking["p"].as_dict() == {"c1": 2, "c2": 2}
