"""petrikit colored nets written as symmetric nets: another tool reading the standard part
alone (no petrikit <toolspecific>) finds the same behaviour."""

from __future__ import annotations

import pathlib
import re
import xml.etree.ElementTree as ET

import pytest
from hypothesis import given, settings
from test_unfold import finite_colored_nets

from petrikit.analysis.reachability import _explore_objects
from petrikit.core.petri.net import Net
from petrikit.dsl import load_net, parse_net
from petrikit.errors import InterchangeError
from petrikit.io.pnml import PNML_NS, dumps_pnml, loads_pnml, symmetric_reason

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"
DATA = pathlib.Path(__file__).resolve().parent / "data"


def standard_part_only(text: str) -> str:
    out = re.sub(r"<toolspecific .*?</toolspecific>", "", text, flags=re.DOTALL)
    assert "toolspecific" not in out
    return out


def behaviour(net):
    """The reachability graph as markings by position (names may be sanitised) and the
    number of edges; None past 5,000 states."""
    g = _explore_objects(net, max_states=5_000, edges=True, parents=False,
                         check_in=lambda s, e: False)
    if not g.complete:
        return None
    states = set()
    for i in range(g.n_states):
        m = g.marking(i)
        states.add(tuple(m.colored[k] if m.colored[k] is not None else int(m.counts[k])
                         for k in range(len(m.places))))
    return states, g.n_edges


def assert_same_behaviour_from_the_standard_part(net):
    text = dumps_pnml(net)
    plain = net.is_plain and all(p.is_plain for p in net.places)
    kind = "ptnet" if plain else "symmetricnet"     # the strategy draws plain nets too
    assert f'grammar/{kind}"' in text, symmetric_reason(net)
    assert loads_pnml(text) == net                      # petrikit's own part: lossless
    other = loads_pnml(standard_part_only(text))        # what any other tool reads
    expected = behaviour(net)
    if expected is not None:
        assert behaviour(other) == expected


def test_fig3_5_if_becomes_one_transition_per_choice():
    net = load_net(EXAMPLES / "fig3_5.pn")
    assert symmetric_reason(net) is None
    other = loads_pnml(standard_part_only(dumps_pnml(net)))
    assert other.transition_names == ("T0_1", "T0_2")
    assert str(other.transition("T0_1").guard) == "x == g"
    assert behaviour(other) == behaviour(net)
    assert len(behaviour(net)[0]) == 10         # PM4Py read 3 from the old P/T skeleton


@settings(max_examples=100, deadline=None)
@given(finite_colored_nets())
def test_random_colored_nets_keep_their_behaviour_in_the_symmetric_part(net):
    assert_same_behaviour_from_the_standard_part(net)


def test_ranges_products_succ_and_order_on_ranges_are_written():
    net = parse_net("""
colorset P = enum { p1, p2, p3 }
colorset L = int 0..2
colorset PL = P * L
place a : PL = (p1, 0) ++ (p2, 1) ++ 2'(p3, 2)
place b : P
place done = 1
transition t when l < 2 and not (x == p2) : a((x, l)) + done -> b(succ(x)) + a((pred(x), 2))
""")
    assert_same_behaviour_from_the_standard_part(net)


@pytest.mark.parametrize(("text", "reason"), [
    ("place p : int = 1\ntransition t : p(x) -> p(x + 1)", "not a finite range"),
    ("colorset L = int 0..3\nplace p : L = 1\ntransition t : p(x) -> p(x + 1)",
     "x \\+ 1 has no symmetric-net term"),
    ("colorset C = enum { a, b }\nplace p : C = a\ntransition t when x < b : p(x) -> p(x)",
     "orders C by name"),
    ("colorset C = enum { a, b }\nplace p : C = a\ntransition t on e(v) : p(x) -> p(x)",
     "binds event fields"),
])
def test_what_the_standard_cannot_say_gets_no_standard_part(text, reason):
    net = parse_net(text)
    assert re.search(reason, symmetric_reason(net) or "")
    written = dumps_pnml(net)
    assert "<place" not in written
    assert "symmetricnet" not in written
    assert loads_pnml(written) == net


def test_an_edited_symmetric_part_is_refused():
    net = load_net(EXAMPLES / "fig3_5.pn")
    root = ET.fromstring(dumps_pnml(net))
    ns = {"p": PNML_NS}
    # (P0 holds one token of each color, written as <all>; P1 is a sum of three)
    add = root.find(".//p:place[@id='P1']/p:hlinitialMarking/p:structure/p:add", ns)
    add.remove(add.find("p:subterm", ns))       # another tool takes tokens out of P1
    edited = ET.tostring(root, encoding="unicode")
    with pytest.raises(InterchangeError, match=r"place 'P1' holds .* symmetric-net part"):
        loads_pnml(edited)
    assert loads_pnml(edited, prefer="toolspecific") == net


def test_order_by_position_and_differences_are_written():
    net = parse_net("""
colorset C = enum { c, b, a }
place p : C = a ++ b ++ c
place q : C
transition t when ord(x) < ord(y) : p(x ++ y) -> q(diff(x ++ y, y)) + p(y)
""")
    assert_same_behaviour_from_the_standard_part(net)
    assert "orders C by name" in symmetric_reason(parse_net(
        "colorset C = enum { c, b }\nplace p : C = c\ntransition t when x < b : p(x) -> p(x)"))


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.pn")), ids=lambda p: p.stem)
def test_every_example_gets_a_standard_part_that_says_what_it_does_or_none(path):
    net = load_net(path)
    if net.is_plain and all(p.is_plain for p in net.places):
        return                                      # P/T examples: see test_io
    reason = symmetric_reason(net)
    if reason is None:
        assert_same_behaviour_from_the_standard_part(net)
    else:
        text = dumps_pnml(net)
        assert "<place" not in text
        assert loads_pnml(text) == net


MCC = pathlib.Path(__file__).parent / "data" / "mcc"


@pytest.mark.parametrize("family", ["Philosophers-COL-000005", "SharedMemory-COL-000005",
                                    "TokenRing-COL-005"])
def test_the_mcc_colored_models_survive_petrikit_s_symmetric_writer(family):
    from petrikit.analysis import reachability_graph, unfold
    from petrikit.io.pnml import load_pnml

    net = load_pnml(MCC / family / "model.pnml", ids=True)
    again = loads_pnml(standard_part_only(dumps_pnml(net)), ids=True)
    assert again.place_names == net.place_names
    a = reachability_graph(unfold(net).net)
    b = reachability_graph(unfold(again).net)
    assert (a.n_states, a.n_edges) == (b.n_states, b.n_edges)


def test_false_and_zero_markings_on_two_places_stay_apart():
    # found by the random nets above: Const(False) == Const(0) in Python, and the
    # reader's cache of computed markings gave the bool place the int place's 0
    net = parse_net("colorset Level = int 0..3\nplace p0 : Level = 2'0\n"
                    "place p1 : bool = 2'false\n")
    back = loads_pnml(dumps_pnml(net))
    assert back == net
    other = loads_pnml(standard_part_only(dumps_pnml(net)))
    assert other.place("p1").initial == net.place("p1").initial


def test_a_chosen_variable_is_written_as_a_free_variable_and_read_back():
    from petrikit.analysis import reachability_graph
    from petrikit.dsl import parse_net

    net = parse_net("colorset C = enum { a, b, c }\nplace go = 1\nplace out : C\n"
                    "transition t choose f in C when f != a : go -> out(f)\n")
    text = dumps_pnml(net)
    start, end = text.index("<toolspecific"), text.index("</toolspecific>") + 15
    standard = loads_pnml(text[:start] + text[end:])      # the symmetric part alone
    assert standard.transition("t").chooses == (("f", "C"),)
    assert reachability_graph(standard).n_states == reachability_graph(net).n_states == 3


def _canonical(elem):
    """An element as comparable data: tag, attributes, text and children as a sorted
    tuple (order and indentation aside), petrikit's own <toolspecific> part left out."""
    tag = elem.tag.split("}")[-1]
    kids = tuple(sorted(_canonical(k) for k in elem if not k.tag.endswith("toolspecific")))
    return (tag, tuple(sorted(elem.attrib.items())), (elem.text or "").strip(), kids)


@pytest.mark.parametrize("model", ["Philosophers-COL-000005", "TokenRing-COL-005",
                                   "SharedMemory-COL-000005"])
def test_a_contest_symmetric_net_is_written_back_as_it_was(model, tmp_path):
    """Writing it renamed things: the net id lost its hyphens, sort 'philo' became
    'sort_Philo', constant 'Id1' named '1' became 'Philo_Id1' named 'Id1', Philo.all was
    spelled out, and arc ids, names and labels were dropped.  Now the written file is
    the contest's, element for element; and read back and written again, still."""
    from petrikit.io import load, save

    source = DATA / "mcc" / model / "model.pnml"
    original = _canonical(ET.parse(source).getroot())
    once = tmp_path / "once.pnml"
    save(load(source), once)
    assert _canonical(ET.parse(once).getroot()) == original
    twice = tmp_path / "twice.pnml"
    save(load(once), twice)
    assert _canonical(ET.parse(twice).getroot()) == original


def test_an_edited_net_loses_the_names_it_was_read_with():
    """The origin is what the file called things; a net built anew has none."""
    from petrikit.io import load

    net = load(DATA / "mcc" / "Philosophers-COL-000005" / "model.pnml")
    assert net.origin["sorts"]["Philo"] == ("philo", "Philo")
    rebuilt = Net(net.name, net.places, net.transitions, net.arcs, net.params, net.colorsets)
    assert rebuilt == net
    assert rebuilt.origin is None
    import pickle

    assert pickle.loads(pickle.dumps(net)).origin == net.origin
