"""Every token count is exact or refused: no path wraps past 2**63 - 1.

One family of inputs, every path: building a net (API, DSL, PNML), firing plain and
colored transitions, the timed runner, the batched token game, and both state-space
engines, with the per-marking sums they report.
"""

from __future__ import annotations

import pytest

from petrikit import (
    MarkingError,
    NetBuilder,
    NetStructureError,
    Runner,
    TokenOverflowError,
    fire,
)
from petrikit.analysis import reachability_graph
from petrikit.analysis.reachability import AnalysisError
from petrikit.core.petri.marking import MAX_TOKENS
from petrikit.dsl import parse_net
from petrikit.errors import DSLError, InterchangeError
from petrikit.io.pnml import loads_pnml

BIG = MAX_TOKENS


def test_initial_counts_and_weights_past_int64_are_refused_by_name():
    b = NetBuilder("n")
    with pytest.raises(NetStructureError, match=r"place 'a' would hold 9223372036854775808"):
        b.place("a", tokens=BIG + 1)
    with pytest.raises(NetStructureError, match=r"place 'c' would hold"):
        b.place("c", color="int", tokens={1: BIG, 2: 1})
    b.place("p", tokens=1)
    b.transition("t")
    with pytest.raises(NetStructureError, match=r"arc t -> p: weight .* more than 2\*\*63 - 1"):
        b.arc("t", "p", weight=BIG + 1)
    b.arc("t", "p", weight=BIG)        # the largest weight a place can take is accepted
    net = b.build()
    with pytest.raises(TokenOverflowError, match="place 'p'"):
        net.marking(p=BIG + 1)


def test_huge_literals_get_positioned_errors_in_the_dsl():
    with pytest.raises(DSLError, match=r"2:1: initial marking: place 'a' would hold"):
        parse_net("net n\nplace a = 9223372036854775808\n")
    with pytest.raises(DSLError, match=r"weight 9223372036854775808 is more than"):
        parse_net("net n\nplace a\ntransition t : a -> 9223372036854775808 a\n")
    with pytest.raises(DSLError, match=r"2:11: .*5000 digits"):
        parse_net("net n\nplace a = " + "9" * 5000 + "\n")


def test_huge_pnml_markings_and_weights_are_refused():
    def pnml(marking: str, weight: str) -> str:
        return ('<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"><net id="n" '
                'type="http://www.pnml.org/version-2009/grammar/ptnet"><page id="g">'
                f'<place id="p"><initialMarking><text>{marking}</text></initialMarking></place>'
                '<transition id="t"/><arc id="a" source="p" target="t">'
                f'<inscription><text>{weight}</text></inscription></arc></page></net></pnml>')

    with pytest.raises(InterchangeError, match="place 'p' would hold"):
        loads_pnml(pnml("9223372036854775808", "1"))
    with pytest.raises(InterchangeError, match=r"weight .* more than 2\*\*63 - 1"):
        loads_pnml(pnml("1", "9" * 30))
    with pytest.raises(InterchangeError, match="5000-digit number is more than"):
        loads_pnml(pnml("9" * 5000, "1"))


def _plain_pump(count: int = BIG) -> NetBuilder:
    b = NetBuilder("pump")
    b.place("s", tokens=2)
    b.place("q")
    b.transition("t")
    b.arc("s", "t")
    b.arc("t", "q", weight=count)
    return b


def test_plain_firing_raises_where_it_used_to_wrap():
    net = _plain_pump().build()
    once = fire(net, net.initial_marking, "t")
    assert once["q"] == BIG
    with pytest.raises(TokenOverflowError, match="firing 't': place 'q' would hold"):
        fire(net, once, "t")


def test_colored_firing_raises_on_the_multiset_size():
    b = NetBuilder("copies")
    b.place("a", color="int", tokens=[1])
    b.place("b", color="int")
    b.transition("t")
    b.arc("a", "t", inscription="x")
    b.arc("t", "b", inscription=f"{BIG}'x")
    b.transition("u")
    b.arc("b", "u", inscription="y")
    b.arc("u", "a", inscription="y")
    net = b.build()
    m = fire(net, net.initial_marking, "t")
    assert m["b"].size == BIG
    m = fire(net, m, "u")
    with pytest.raises(TokenOverflowError, match="firing 't': place 'b'"):
        fire(net, m, "t")          # 2**64 - 2 tokens would be in b


def test_timed_runner_and_batched_token_game_raise_the_same_error():
    timed = NetBuilder("timed")
    timed.place("s", tokens=2)
    timed.place("q")
    timed.transition("t", after=1.0)
    timed.arc("s", "t")
    timed.arc("t", "q", weight=BIG)
    with pytest.raises(TokenOverflowError):
        Runner(timed.build()).run(until=10.0)
    with pytest.raises(TokenOverflowError, match="after 1 firings"):
        Runner(_plain_pump().build()).run(max_firings=10)


@pytest.mark.parametrize("engine_places", [1, 70])
def test_state_space_refuses_an_overflow_and_sums_exactly(engine_places):
    # 70 places do not fit the one-word packed keys: the multi-word path runs
    b = _plain_pump()
    for i in range(engine_places - 1):
        b.place(f"pad{i}", tokens=5)
    net = b.build()
    with pytest.raises(TokenOverflowError, match="place 'q' would hold"):
        reachability_graph(net)

    one = NetBuilder("sum")
    one.place("s", tokens=1)
    one.place("q")
    one.place("k", tokens=5)
    one.transition("t")
    one.arc("s", "t")
    one.arc("t", "q", weight=BIG)
    g = reachability_graph(one.build())
    assert g.max_tokens_in_place == BIG
    assert g.max_tokens_per_marking == BIG + 5      # more than int64: exact, not wrapped


def test_bounds_outside_what_a_place_holds_are_refused():
    net = _plain_pump(3).build()
    for bad in ([2, 2**64 - 2], [2, -1], [2, 1.5], [2]):
        with pytest.raises(AnalysisError, match="bounds="):
            reachability_graph(net, bounds=bad)
    g = reachability_graph(net, bounds=[2, MAX_TOKENS])
    assert g.counts().min() >= 0
    assert g.n_states == 3


def test_marking_error_is_the_common_ancestor():
    assert issubclass(TokenOverflowError, MarkingError)


@pytest.mark.parametrize("text", ["1_000", "\u0663", "+3", "-1", "0x10", "1.0", "١٢"])
def test_pnml_counts_are_ascii_digits_only(text):
    with pytest.raises(InterchangeError, match="expected a whole number"):
        loads_pnml('<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"><net id="n" '
                   'type="http://www.pnml.org/version-2009/grammar/ptnet"><page id="g">'
                   f'<place id="p"><initialMarking><text>{text}</text></initialMarking>'
                   '</place></page></net></pnml>')


@pytest.mark.parametrize("text", ["place a = \u0663\n", "place a = 1_000\n"])
def test_dsl_numbers_are_ascii_digits_only(text):
    with pytest.raises(DSLError):
        parse_net("net n\n" + text)


def test_analysis_of_huge_weights_is_exact_and_silent():
    import warnings

    from petrikit.analysis.report import check

    net = parse_net("place s = 1\nplace q\ntransition t : s -> s + 9223372036854775807 q\n"
                    "transition u : q -> s\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")            # no overflow in a cast, no wrapped sum
        report = check(net, max_states=1000)
    data = report.to_json()
    assert data["bounded"] is False
    assert data["complete"] is False
    assert data["stopped"] == "token overflow"     # a state space of wrapped counts: none
    pumps = {p.place: p.witness.pump for p in report.bounds.places if p.witness}
    assert pumps["q"] == ["t"]                      # proved once: the second pass overflows
