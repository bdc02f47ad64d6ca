"""Queries: the language, the MCC XML reader, and each technique on its own."""

from __future__ import annotations

import math
import time

import pytest

from petrikit.analysis.budget import Budget
from petrikit.analysis.query import QueryError, Solver, parse_query, query
from petrikit.core.petri.formula import Deadlock, Query
from petrikit.dsl import parse_net, print_net
from petrikit.errors import DSLError, PropertyError
from petrikit.io.properties import parse_properties

# two places that share one token (p + q = 1), and a counter r that t feeds
TOKEN = parse_net("place p = 1\nplace q\nplace r\n"
                  "transition t : p -> q + r\ntransition u : q -> p")
# the state equation allows M = (a=0, b=0, c=1) from x = (t1=1, t2=1), but no firing
# sequence reaches it: t2 needs b, which only t1 makes, and t1 needs b too
SPURIOUS = parse_net("place a = 1\nplace b\nplace c\n"
                     "transition t1 : a + b -> 2 b\ntransition t2 : b -> c")


def test_the_language_parses_every_construct():
    q = parse_query('EF (p >= 1 and not fireable(t)) or (tokens(p, q) < 2 and "r" != 3)',
                    TOKEN)
    assert q.kind == "EF"
    assert parse_query("AG 2 * r - p + 1 <= q", TOKEN).kind == "AG"
    assert parse_query("AG not deadlock", TOKEN).formula == parse_query(
        "AG (not (deadlock))", TOKEN).formula
    assert parse_query("bound(q, p, q)", TOKEN).places == (0, 1)
    assert parse_query("EF true", TOKEN).formula is not None


@pytest.mark.parametrize(("text", "message"), [
    ("EF z >= 1", "query:1:4: unknown place 'z'"),
    ("EF fireable(p)", "query:1:13: unknown transition 'p'"),
    ("EF p >=", "query:1:8: unexpected end of query"),
    ("EX", "query:1:3: unexpected end of query"),
    ("EF p >= 1 )", "query:1:11: unexpected ')'; expected the end"),
    ("EF p >= 1 and $", "query:1:15: unexpected character '$'"),
    ("bound()", "query:1:7: unexpected ')'"),
    ("EF " + "(" * 5000 + "p >= 1" + ")" * 5000, "query"),
])
def test_bad_queries_get_a_positioned_one_line_error(text, message):
    with pytest.raises(QueryError) as err:
        parse_query(text, TOKEN)
    assert str(err.value).startswith(message)
    assert "\n" not in str(err.value)


def test_an_oversized_query_is_refused_before_parsing():
    with pytest.raises(QueryError, match="longer than"):
        parse_query("EF " + "p + " * 300_000 + "p >= 1", TOKEN)


# ------------------------------------------------------------ each technique on its own


def test_initial_marking():
    r = query(TOKEN, "EF p >= 1")
    assert (r.value, r.techniques, r.witness) == (True, ("INITIAL_MARKING",), [])


def test_state_equation_refutes_without_exploring():
    solver = Solver(TOKEN, Budget())
    [r] = solver.solve([parse_query("EF p + q >= 2", TOKEN)], explore=False)
    assert (r.value, r.techniques) == (False, ("STATE_EQUATION",))
    [r] = solver.solve([parse_query("AG p + q == 1", TOKEN)], explore=False)
    assert (r.value, r.techniques) == (True, ("STATE_EQUATION",))


def test_explicit_decides_what_the_state_equation_cannot():
    r = query(SPURIOUS, "EF c >= 1")
    assert (r.value, r.techniques) == (False, ("EXPLICIT",))


def test_explicit_gives_a_shortest_witness():
    r = query(TOKEN, "EF r >= 3")
    assert r.value is True
    assert r.witness == ["t", "u", "t", "u", "t"]
    r = query(TOKEN, "AG r <= 1")
    assert (r.value, r.witness) == (False, ["t", "u", "t"])


def test_random_walk_finds_a_witness_without_the_state_space():
    [r] = Solver(TOKEN, Budget(), seed=3).solve([parse_query("EF r >= 40", TOKEN)],
                                                explore=False)
    assert (r.value, r.techniques) == (True, ("RANDOM_WALK",))
    assert r.witness.count("t") == 40


def test_bounds_exact_attained_and_infinite():
    r = query(parse_net("place a = 3\nplace b\ntransition t : a -> b"), "bound(b)")
    assert (r.value, r.techniques) == (3, ("EXPLICIT",))       # the whole space: exact
    r = query(TOKEN, "bound(p, q)")
    # nothing reads the counter r: without it the space is finite, and explored whole
    assert (r.value, r.techniques) == (1, ("STRUCTURAL_REDUCTION", "EXPLICIT"))
    r = query(TOKEN, "bound(p, q)", budget=Budget(jobs=1), reduce=False)
    assert (r.value, r.techniques) == (1, ("STATE_EQUATION", "INITIAL_MARKING"))
    r = query(TOKEN, "bound(r)", budget=Budget(timeout=5, max_states=1000))
    assert r.value == math.inf
    # q, filled by t alone and emptied by u alone, is fused away: t stands for "t u",
    # and the pump is said in the net's own transitions
    assert r.techniques == ("STRUCTURAL_REDUCTION", "PUMPING_SEQUENCE")
    assert r.note == "repeat [t u] after the prefix"
    assert r.witness == ["t", "u"]
    assert r.answer_text() == "inf"
    r = query(TOKEN, "bound(r)", budget=Budget(timeout=5, max_states=1000), reduce=False)
    assert r.techniques == ("PUMPING_SEQUENCE",)


def test_deadlock_queries():
    dead = parse_net("place a = 1\nplace b\ntransition t : a -> b")
    assert query(dead, "EF deadlock").witness == ["t"]
    assert query(TOKEN, "AG not deadlock").value is True


def test_finite_colored_nets_answer_on_their_unfolding_with_bindings_in_witnesses():
    net = parse_net("colorset C = enum { r, g }\nplace p : C = r ++ g\nplace q : C\n"
                    "transition t when x == g : p(x) -> q(x)")
    assert query(net, "EF q >= 1").value is True
    assert query(net, "AG q <= 1").value is True
    r = query(net, "EF (p == 1 and not fireable(t))")       # only r is left, which t refuses
    assert (r.value, r.witness) == (True, ["t[x=g]"])       # the transition and its binding


def test_unknown_within_the_budget_is_said_so():
    budget = Budget(timeout=0.001)
    time.sleep(0.01)
    [r] = Solver(SPURIOUS, budget).solve([Query("EF", Deadlock(), name="d")])
    assert r.value is None
    assert "not decided" in r.note


# ------------------------------------------------------------ MCC XML


def _props(body: str) -> str:
    return f'<?xml version="1.0"?><property-set xmlns="http://mcc.lip6.fr/">{body}</property-set>'


def _prop(ident: str, formula: str) -> str:
    return f"<property><id>{ident}</id><formula>{formula}</formula></property>"


def test_mcc_xml_reads_every_supported_element():
    ef = ("<exists-path><finally><conjunction><integer-le><integer-constant>1"
          "</integer-constant><tokens-count><place>r</place><place>q</place></tokens-count>"
          "</integer-le><negation><is-fireable><transition>u</transition></is-fireable>"
          "</negation><disjunction><true/><false/></disjunction></conjunction></finally>"
          "</exists-path>")
    ag = "<all-paths><globally><negation><deadlock/></negation></globally></all-paths>"
    ub = "<place-bound><place>p</place><place>q</place></place-bound>"
    qs = parse_properties(_props(_prop("a", ef) + _prop("b", ag) + _prop("c", ub)), TOKEN)
    assert [(q.name, q.kind) for q in qs] == [("a", "EF"), ("b", "AG"), ("c", "bound")]
    results = Solver(TOKEN, Budget()).solve(qs)
    assert [r.answer_text() for r in results] == ["TRUE", "TRUE", "1"]


BOMB = ('<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol">'
        '<!ENTITY lol2 "&lol;&lol;&lol;&lol;">]><property-set>&lol2;</property-set>')
EXTERNAL = ('<?xml version="1.0"?><!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd">]>'
            '<property-set>&e;</property-set>')


@pytest.mark.parametrize(("data", "message"), [
    ("<property-set><property>", ":1:25: not well-formed XML"),
    (BOMB, "refused: the XML declares a DTD"),
    (EXTERNAL, "refused: the XML declares a DTD"),
    ("<other/>", ":1:1: <other>: expected <property-set>"),
    (_props(_prop("x", "<place-bound><place>zz</place></place-bound>")),
     "<place>: unknown place 'zz'"),
    (_props(_prop("x", "<exists-path><finally><is-fireable><transition>p</transition>"
                       "</is-fireable></finally></exists-path>")),
     "<transition>: unknown transition 'p'"),
    (_props(_prop("x", "<exists-path><conjunction><finally><true/></finally><next><true/>"
                       "</next></conjunction></exists-path>")),
     "<exists-path>: E over a path formula with more than one temporal operator is CTL*"),
    (_props(_prop("x", "<exists-path><finally><integer-le><integer-constant>x"
                       "</integer-constant><integer-constant>1</integer-constant>"
                       "</integer-le></finally></exists-path>")),
     "<integer-constant>: not an integer: 'x'"),
    (_props(_prop("x", "<place-bound><place>p</place></place-bound>") +
            _prop("x", "<place-bound><place>p</place></place-bound>")),
     "duplicate property id 'x'"),
    (_props("<property><formula/></property>"), "needs exactly one <id> and one <formula>"),
    ("<a>" * 3000 + "</a>" * 3000, "elements nested more than 2000 deep"),
])
def test_bad_property_files_get_a_positioned_one_line_error(data, message):
    with pytest.raises(PropertyError) as err:
        parse_properties(data, TOKEN, source="p.xml")
    text = str(err.value)
    assert text.startswith("p.xml:"), text
    assert message in text, text
    assert "\n" not in text


def test_an_oversized_property_file_is_not_read(tmp_path):
    from petrikit.io.properties import MAX_BYTES, load_properties

    big = tmp_path / "big.xml"
    with big.open("wb") as f:
        f.truncate(MAX_BYTES + 1)
    with pytest.raises(PropertyError, match="larger than"):
        load_properties(big, TOKEN)


def test_unsupported_properties_can_be_skipped_one_by_one():
    star = ("<exists-path><conjunction><finally><true/></finally><next><true/></next>"
            "</conjunction></exists-path>")            # CTL*: neither CTL nor LTL
    ub = "<place-bound><place>p</place></place-bound>"
    qs = parse_properties(_props(_prop("star", star) + _prop("ub", ub)), TOKEN,
                          skip_unsupported=True)
    assert [q.name for q in qs] == ["ub"]


# ------------------------------------------------------------ queries in .pn files


def test_query_declarations_round_trip_and_are_checked():
    text = ('place p = 1\nplace q\ntransition t : p -> q\n'
            'query reach_q = "EF q >= 1"\nquery safe = "AG tokens(p, q) <= 1"\n')
    net = parse_net(text)
    assert net.queries == (("reach_q", "EF q >= 1"), ("safe", "AG tokens(p, q) <= 1"))
    assert parse_net(print_net(net)).queries == net.queries
    with pytest.raises(DSLError, match="declared twice"):
        parse_net(text + 'query safe = "EF true"\n')
    with pytest.raises(DSLError, match="'query' belongs at the top"):
        parse_net('for i in 1..2 {\n  query q = "EF true"\n}\n')


# ------------------------------------------------------------ the command line


def test_query_command_exit_codes(tmp_path, capsys):
    import json

    from petrikit.cli import main

    path = tmp_path / "token.pn"
    path.write_text(print_net(TOKEN) + 'query back = "AG fireable(t, u)"\n')
    assert main(["query", str(path), "EF r >= 2", "bound(p, q)"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == ["EF r >= 2: TRUE (EXPLICIT); witness: t u t",
                   "bound(p, q): 1 (STATE_EQUATION, INITIAL_MARKING)"]
    assert main(["query", str(path)]) == 0                     # the file's own queries
    assert capsys.readouterr().out.startswith("back: TRUE")
    assert main(["query", str(path), "AG r <= 1", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert (data["value"], data["witness"]) == (False, ["t", "u", "t"])
    assert main(["query", str(path), "EF z > 1"]) == 2
    assert "query 1:1:4: unknown place 'z'" in capsys.readouterr().err
    # c is unreachable, the state equation cannot see it, and the space is infinite
    grow = tmp_path / "grow.pn"
    # (t1 and t2 need two b and there is one: a weight the state equation and the
    # reductions' dead-transition rule do not see)
    grow.write_text("place a = 1\nplace b = 1\nplace c\ntransition t1 : a + 2 b -> 3 b\n"
                    "transition t2 : 2 b -> c\nplace g = 1\nplace h\n"
                    "transition more : g -> g + h\ntransition eat : 2 h -> h\n")
    assert main(["query", str(grow), "EF c >= 1", "--timeout", "1", "--no-stubborn"]) == 3
    assert "unknown" in capsys.readouterr().out
    # guided stubborn sets see it: t2 needs a b, and only t1, which needs two, adds one
    assert main(["query", str(grow), "EF c >= 1", "--timeout", "5"]) == 1
    assert "FALSE (STRUCTURAL_REDUCTION, EXPLICIT, STUBBORN_SETS)" in capsys.readouterr().out
    # when nothing reads h, the reduced net is finite, and the answer is proved
    grow.write_text(print_net(SPURIOUS) + "place g = 1\nplace h\ntransition more : g -> g + h\n")
    assert main(["query", str(grow), "EF c >= 1", "--timeout", "20"]) == 1
    assert "FALSE (STRUCTURAL_REDUCTION, EXPLICIT)" in capsys.readouterr().out


def test_check_answers_the_files_queries(tmp_path, capsys):
    import json

    from petrikit.cli import main

    path = tmp_path / "token.pn"
    path.write_text(print_net(TOKEN) + 'query one = "AG tokens(p, q) == 1"\n'
                    'query two = "EF r >= 2"\n')
    assert main(["check", str(path), "--json", "--max-states", "100"]) == 3
    data = json.loads(capsys.readouterr().out)
    assert [(q["name"], q["value"]) for q in data["queries"]] == [("one", True), ("two", True)]


def test_marked_traps_are_found_among_the_empty_places():
    from petrikit.analysis.query.solve import _marked_trap_emptied

    ring = parse_net("place p0 = 1\nplace p1\nplace p2\nplace z\ntransition a : p0 -> p1\n"
                     "transition b : p1 -> p2\ntransition c : p2 -> p0\ntransition d : z -> z")
    import numpy as np

    assert _marked_trap_emptied(ring, np.array([0, 0, 0, 1])) == [0, 1, 2]
    assert _marked_trap_emptied(ring, np.array([0, 1, 0, 0])) is None     # {p0, p2, z}: no
    leak = parse_net("place p = 1\nplace q\ntransition t : p -> q\ntransition u : q ->")
    assert _marked_trap_emptied(leak, np.array([0, 0])) is None           # u empties q
