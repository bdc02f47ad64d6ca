"""CTL and LTL (issue 23): the language, each operator on nets with known answers, the
corners of dead markings, and the engines cross-checked on random nets and formulas.

- global CTL labeling against a textbook fixpoint oracle (sets of states, one loop per
  iteration), and the three-valued labeling of every partial space against both;
- the LTL automaton product against direct evaluation on runs: every lasso it finds
  must falsify the formula, and when it finds none, no run of a bounded search may.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petrikit import NetBuilder
from petrikit.analysis.query import QueryError, parse_query, query
from petrikit.analysis.query.ctl import label
from petrikit.analysis.query.lasso import find_lasso
from petrikit.analysis.query.ltl import translate
from petrikit.analysis.query.space import Space
from petrikit.analysis.reachability import reachability_graph
from petrikit.core.petri.formula import (
    And,
    Const,
    Deadlock,
    Fireable,
    Formula,
    Le,
    Linear,
    Not,
    Or,
    Path,
    Temporal,
    is_state,
)
from petrikit.dsl import parse_net

# s0 = {p} <-> s1 = {q} -> s2 = {d}, dead
LOOP_OR_STOP = parse_net("""
place p = 1
place q
place d
transition t : p -> q
transition u : q -> p
transition v : q -> d
""")


def _ask(text: str, net=LOOP_OR_STOP):
    return query(net, text)


@pytest.mark.parametrize(("text", "value"), [
    ("EX q >= 1", True),
    ("EX d >= 1", False),
    ("AX q >= 1", True),
    ("EF d >= 1", True),
    ("AF d >= 1", False),                      # p q p q ... never stops
    ("EG p + q >= 1", True),
    ("AG p + q + d == 1", True),
    ("AG EF d >= 1", True),
    ("AG EF p >= 1", False),                   # from d there is no way back
    ("E[p + q >= 1 U d >= 1]", True),
    ("A[p + q >= 1 U d >= 1]", False),
    ("A[p >= 1 U q >= 1]", True),
    ("EX EX d >= 1", True),                    # t v
    ("EX EX EX d >= 1", False),                # d is reached in 2, 4, ... steps, never 3
    ("EF (d >= 1 and EX true)", False),        # a dead marking has no successor
    ("EF (d >= 1 and AX false)", True),        # ... so every successor satisfies anything
    ("EF (d >= 1 and EG d >= 1)", True),       # the run that ends there stays in d
    ("EF (d >= 1 and AF false)", False),
    ("AG (d >= 1 -> deadlock)", True),
    ("A G (q >= 1 -> F (p >= 1 or d >= 1))", True),    # LTL
    ("A G F p >= 1", False),                   # the run t v ends in d
    ("A F (d >= 1 or G p + q >= 1)", True),
    ("A X X p >= 1", False),                   # t v
    ("A (p >= 1 U q >= 1)", True),
    ("A (G p + q >= 1 or F d >= 1)", True),
    ("F G p + q >= 1", False),                 # a bare path formula is LTL under A
    ("A (p >= 1 W d >= 1)", False),
    ("E (q >= 1 R p >= 1)", False),            # p must hold until p and q: q comes alone
    ("E (p >= 1 R p + q >= 1)", True),         # p and (p + q) at M0 releases at once
])
def test_each_operator_on_a_net_with_known_answers(text, value):
    r = _ask(text)
    assert r.value is value, (text, r.text())


def test_witnesses_and_counterexamples_are_runs_of_the_net():
    r = _ask("AF d >= 1")
    assert r.value is False
    assert r.cycle is not None
    assert "counterexample" in r.text()
    assert "forever" in r.text()
    r = _ask("AG EF p >= 1")
    assert r.value is False
    assert r.witness == ["t", "v"]
    r = _ask("E[p + q >= 1 U d >= 1]")
    assert r.value is True
    assert r.witness == ["t", "v"]
    r = _ask("A G F p >= 1")
    assert r.value is False
    assert r.witness == ["t", "v"]
    assert r.ends_dead
    assert "the run ends" in r.text()


def test_an_ltl_answer_that_depends_on_reading_a_finite_run_is_left_unknown():
    # at the dead marking "X true" is false if the run ends there, true if it repeats
    r = _ask("A ((F d >= 1) -> F (d >= 1 and X true))")
    assert r.value is None
    assert "reading" in r.note


def test_the_kinds_are_the_simplest_meaning():
    net = LOOP_OR_STOP
    assert parse_query("A G p >= 1", net).kind == "AG"
    assert parse_query("E F p >= 1", net).kind == "EF"
    assert parse_query("AG EF p >= 1", net).kind == "CTL"
    assert parse_query("A G (p >= 1 -> F q >= 1)", net).kind == "LTL"
    assert parse_query("G (p >= 1 -> F q >= 1)", net).kind == "LTL"
    assert parse_query("p >= 1", net).kind == "CTL"
    # AG written as one word is A G: around a path formula, LTL
    assert parse_query("AG (p >= 1 -> F q >= 1)", net).kind == "LTL"


@pytest.mark.parametrize(("text", "message"), [
    ("AG EF", "1:6: unexpected end of query"),
    ("E (F p >= 1 and G q >= 1)", "CTL*"),
    ("EF r >= 1", "1:4: unknown place 'r'"),
    ("A[p >= 1]", "A[φ U ψ]"),
    ("EF pé >= 1", "unexpected character"),
    ("AG EF (p >= 1", "unexpected end of query"),
])
def test_bad_formulas_get_positioned_one_line_errors(text, message):
    with pytest.raises(QueryError, match=message.replace("[", r"\[").replace("*", r"\*")
                       .replace("(", r"\(")):
        parse_query(text, LOOP_OR_STOP)


def test_a_place_named_like_an_operator_is_quoted_and_the_error_says_so():
    net = parse_net("place X = 1\nplace G\ntransition t : X -> G")
    with pytest.raises(QueryError, match="double quotes"):
        parse_query("AG X >= 1", net)
    assert query(net, 'AF "G" >= 1').value is True
    assert query(net, 'A G ("X" >= 1 or F "G" >= 1)').value is True


def test_deep_nesting_and_huge_constants():
    with pytest.raises(QueryError, match="nested too deeply"):
        parse_query("AG " * 10_000 + "p >= 1", LOOP_OR_STOP)
    assert _ask("AG EF p <= 99999999999999999999999").value is True
    assert _ask("A F p >= 99999999999999999999999").value is False


def test_a_query_declaration_in_a_net_file_holds_a_temporal_formula():
    from petrikit.analysis.query import net_queries, run_queries

    net = parse_net("""
place p = 1
place q
place d
transition t : p -> q
transition u : q -> p
transition v : q -> d
query home = "AG EF p >= 1"
query stops = "A F deadlock"
""")
    results = run_queries(net, net_queries(net))
    assert [(r.name, r.value) for r in results] == [("home", False), ("stops", False)]


# ---------------------------------------------------------------- oracles


def _succ(space: Space) -> list[list[int]]:
    out: list[list[int]] = [[] for _ in range(space.n)]
    for a, b in zip(space.src.tolist(), space.dst.tolist(), strict=True):
        out[a].append(b)
    return out


def _oracle(f: Formula, space: Space, succ: list[list[int]]) -> set[int]:
    """Textbook CTL on a complete space: sets of states and fixpoint loops."""
    states = set(range(space.n))
    dead = {s for s in states if not succ[s]}
    if is_state(f):
        return set(np.flatnonzero(space.evaluate(f)).tolist())
    if isinstance(f, Not):
        return states - _oracle(f.item, space, succ)
    if isinstance(f, And):
        out = states
        for x in f.items:
            out = out & _oracle(x, space, succ)
        return out
    if isinstance(f, Or):
        out = set()
        for x in f.items:
            out = out | _oracle(x, space, succ)
        return out
    assert isinstance(f, Temporal)
    args = [_oracle(x, space, succ) for x in f.args]

    def ex(z: set[int]) -> set[int]:
        return {s for s in states if any(t in z for t in succ[s])}

    def eu(a: set[int], b: set[int]) -> set[int]:
        z = set(b)
        while True:
            more = z | (a & ex(z))
            if more == z:
                return z
            z = more

    def eg(a: set[int]) -> set[int]:
        z = set(a)
        while True:
            less = a & (ex(z) | dead)
            if less == z:
                return z
            z = less

    if f.path == "E":
        if f.op == "X":
            return ex(args[0])
        if f.op == "F":
            return eu(states, args[0])
        if f.op == "G":
            return eg(args[0])
        return eu(args[0], args[1])
    neg = [states - a for a in args]
    if f.op == "X":
        return states - ex(neg[0])
    if f.op == "F":
        return states - eg(neg[0])
    if f.op == "G":
        return states - eu(states, neg[0])
    return states - (eu(neg[1], neg[0] & neg[1]) | eg(neg[1]))


def _holds_on(f: Formula, word: list[int], loop: int | None, i: int, atom) -> bool:
    """LTL on one run: states ``word``, then back to ``word[loop]`` forever (None: ends)."""
    n = len(word)

    def nxt(j: int) -> int | None:
        if j + 1 < n:
            return j + 1
        return loop

    def positions(j: int) -> list[int]:
        out, seen = [], set()
        k: int | None = j
        while k is not None and k not in seen:
            seen.add(k)
            out.append(k)
            k = nxt(k)
        return out

    if is_state(f):
        return bool(atom(f, word[i]))
    if isinstance(f, Not):
        return not _holds_on(f.item, word, loop, i, atom)
    if isinstance(f, And):
        return all(_holds_on(x, word, loop, i, atom) for x in f.items)
    if isinstance(f, Or):
        return any(_holds_on(x, word, loop, i, atom) for x in f.items)
    assert isinstance(f, Path)
    a = f.args[0]
    if f.op == "X":
        j = nxt(i)
        return j is not None and _holds_on(a, word, loop, j, atom)
    if f.op == "F":
        return any(_holds_on(a, word, loop, j, atom) for j in positions(i))
    if f.op == "G":
        return all(_holds_on(a, word, loop, j, atom) for j in positions(i))
    b = f.args[1]
    if f.op == "U":
        for j in positions(i):
            if _holds_on(b, word, loop, j, atom):
                return True
            if not _holds_on(a, word, loop, j, atom):
                return False
        return False
    if f.op == "R":                      # b until (a and b), or b forever
        for j in positions(i):
            if not _holds_on(b, word, loop, j, atom):
                return False
            if _holds_on(a, word, loop, j, atom):
                return True
        return True
    # W: a until b, or a forever
    for j in positions(i):
        if _holds_on(b, word, loop, j, atom):
            return True
        if not _holds_on(a, word, loop, j, atom):
            return False
    return True


# ---------------------------------------------------------------- random cases


@st.composite
def small_nets(draw: st.DrawFn):
    n_p = draw(st.integers(1, 3))
    n_t = draw(st.integers(1, 4))
    b = NetBuilder("random")
    for i in range(n_p):
        b.place(f"p{i}", tokens=draw(st.integers(0, 2)))
    for j in range(n_t):
        b.transition(f"t{j}")
        for i in sorted(draw(st.sets(st.integers(0, n_p - 1), max_size=2))):
            b.arc(f"p{i}", f"t{j}", weight=draw(st.integers(1, 2)))
        for i in sorted(draw(st.sets(st.integers(0, n_p - 1), max_size=2))):
            b.arc(f"t{j}", f"p{i}", weight=1)
    return b.build()        # unbounded ones are skipped: no complete space


def _atoms(net) -> st.SearchStrategy[Formula]:
    n_p, n_t = len(net.places), len(net.transitions)
    return st.one_of(
        st.builds(lambda p, k: Le(Linear(((p, -1),), k)), st.integers(0, n_p - 1),
                  st.integers(1, 2)),                              # p >= k
        st.builds(lambda t: Fireable((t,)), st.integers(0, n_t - 1)),
        st.just(Deadlock()),
        st.just(Const(True)),
    )


def _ctl(net) -> st.SearchStrategy[Formula]:
    def extend(inner: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
        one = st.builds(lambda q, o, a: Temporal(q, o, (a,)), st.sampled_from("AE"),
                        st.sampled_from("XFG"), inner)
        two = st.builds(lambda q, a, b: Temporal(q, "U", (a, b)), st.sampled_from("AE"),
                        inner, inner)
        return st.one_of(one, two, st.builds(Not, inner),
                         st.builds(lambda a, b: And((a, b)), inner, inner),
                         st.builds(lambda a, b: Or((a, b)), inner, inner))
    return st.recursive(_atoms(net), extend, max_leaves=5)


def _ltl(net) -> st.SearchStrategy[Formula]:
    def extend(inner: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
        one = st.builds(lambda o, a: Path(o, (a,)), st.sampled_from("XFG"), inner)
        two = st.builds(lambda o, a, b: Path(o, (a, b)), st.sampled_from("URW"), inner, inner)
        return st.one_of(one, two, st.builds(Not, inner),
                         st.builds(lambda a, b: And((a, b)), inner, inner),
                         st.builds(lambda a, b: Or((a, b)), inner, inner))
    return st.recursive(_atoms(net), extend, max_leaves=4)


def _complete(net, limit: int = 60):
    g = reachability_graph(net, edges=True, max_states=limit)
    return g if g.complete else None


@settings(max_examples=80, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.data())
def test_ctl_labeling_matches_the_textbook_fixpoints_and_partial_spaces_never_lie(data):
    net = data.draw(small_nets())
    graph = _complete(net)
    if graph is None:
        return
    space = Space.of(net, graph)
    f = data.draw(_ctl(net))
    sure, maybe = label(f, space)
    assert np.array_equal(sure, maybe)
    truth = _oracle(f, space, _succ(space))
    assert set(np.flatnonzero(sure).tolist()) == truth, f
    from petrikit.analysis.query import ctl

    with pytest.MonkeyPatch.context() as mp:       # the numpy loops, without the C ones
        mp.setattr(ctl, "_kernel", lambda: None)
        assert np.array_equal(label(f, Space.of(net, graph))[0], sure), f
    for k in sorted({1, 2, 3, max(1, graph.n_states // 2), graph.n_states - 1}):
        if k < 1 or k >= graph.n_states:
            continue
        part = Space.of(net, reachability_graph(net, edges=True, max_states=k))
        s, m = label(f, part)
        exact = sure[: part.n]
        assert not (s & ~exact).any(), (f, k)           # sure => true
        assert not (exact & ~m).any(), (f, k)           # true => maybe


def _runs(space: Space, succ: list[list[int]], depth: int):
    """Every run from M0 of at most ``depth`` states: lassos and runs to a dead state."""
    stack = [[0]]
    while stack:
        path = stack.pop()
        s = path[-1]
        if not succ[s]:
            yield path, None
        for t in succ[s]:
            if t in path:
                yield path, path.index(t)
            elif len(path) < depth:
                stack.append([*path, t])


@settings(max_examples=80, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.data())
def test_ltl_lassos_falsify_the_formula_and_none_is_missed(data):
    net = data.draw(small_nets())
    graph = _complete(net, 30)
    if graph is None:
        return
    space = Space.of(net, graph)
    succ = _succ(space)
    f = data.draw(_ltl(net))

    def atom(g: Formula, s: int) -> bool:
        return bool(space.evaluate(g)[s])

    aut = translate(Not(f))
    found = find_lasso(aut, space)
    from petrikit.analysis.query import lasso

    with pytest.MonkeyPatch.context() as mp:       # the numpy search, without the C one
        mp.setattr(lasso, "_kernel", lambda: None)
        assert (find_lasso(aut, Space.of(net, graph)) is None) == (found is None), f
    if found is not None:
        if found.cycle is None:
            assert not _holds_on(f, found.prefix, None, 0, atom), f
        else:
            word = [*found.prefix, *found.cycle[:-1]]
            loop = len(found.prefix) - 1
            assert not _holds_on(f, word, loop, 0, atom), f
        return
    for path, loop in _runs(space, succ, 7):
        assert _holds_on(f, path, loop, 0, atom), (f, path, loop)


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.data())
def test_the_solver_agrees_with_the_engines_on_random_formulas(data):
    net = data.draw(small_nets())
    graph = _complete(net)
    if graph is None:
        return
    space = Space.of(net, graph)
    f = data.draw(_ctl(net))
    from petrikit.analysis.query import run_queries
    from petrikit.core.petri.formula import Query

    r = run_queries(net, [Query("CTL", f, name="x")])[0]
    assert r.value is not None
    assert r.value == bool(label(f, space)[0][0])
    assert not math.isnan(r.seconds)


# ---------------------------------------------------------------- the contest's XML

_XML = """<?xml version="1.0"?>
<property-set xmlns="http://mcc.lip6.fr/">
  <property><id>ctl</id><formula>
    <all-paths><globally><exists-path><finally>
      <integer-le><integer-constant>1</integer-constant>
        <tokens-count><place>p</place></tokens-count></integer-le>
    </finally></exists-path></globally></all-paths></formula></property>
  <property><id>ltl</id><formula>
    <all-paths><globally><disjunction>
      <negation><is-fireable><transition>t</transition></is-fireable></negation>
      <finally><integer-le><integer-constant>1</integer-constant>
        <tokens-count><place>d</place></tokens-count></integer-le></finally>
    </disjunction></globally></all-paths></formula></property>
  <property><id>until</id><formula>
    <exists-path><until>
      <before><integer-le><integer-constant>1</integer-constant>
        <tokens-count><place>p</place><place>q</place></tokens-count></integer-le></before>
      <reach><integer-le><integer-constant>1</integer-constant>
        <tokens-count><place>d</place></tokens-count></integer-le></reach>
    </until></exists-path></formula></property>
  <property><id>next</id><formula>
    <all-paths><next><next><integer-le><integer-constant>1</integer-constant>
      <tokens-count><place>p</place></tokens-count></integer-le></next></next></all-paths>
  </formula></property>
</property-set>"""


def test_the_contests_ctl_and_ltl_xml_reads_into_the_same_formulas():
    from petrikit.analysis.query import run_queries
    from petrikit.io.properties import parse_properties

    qs = parse_properties(_XML, LOOP_OR_STOP)
    assert [(q.name, q.kind) for q in qs] == [("ctl", "CTL"), ("ltl", "LTL"),
                                              ("until", "CTL"), ("next", "LTL")]
    answers = {r.name: r.value for r in run_queries(LOOP_OR_STOP, qs)}
    assert answers == {"ctl": False, "ltl": False, "until": True, "next": False}
    # the same formulas in petrikit's syntax
    for q, text in zip(qs, ["AG EF p >= 1", "A G (not fireable(t) or F d >= 1)",
                            "E[p + q >= 1 U d >= 1]", "A X X p >= 1"], strict=True):
        assert parse_query(text, LOOP_OR_STOP).formula == q.formula


def test_bad_temporal_xml_is_named_and_ctl_star_is_skipped():
    from petrikit.io.properties import PropertyError, parse_properties

    bad = _XML.replace("<reach>", "<after>").replace("</reach>", "</after>")
    with pytest.raises(PropertyError, match=r"<until>: expected <before> and <reach>"):
        parse_properties(bad, LOOP_OR_STOP)
    star = _XML.replace("<all-paths><next><next>", "<exists-path><conjunction><finally>"
                        "<true/></finally><next>").replace(
        "</next></next></all-paths>", "</next></conjunction></exists-path>")
    with pytest.raises(PropertyError, match="CTL\\*"):
        parse_properties(star, LOOP_OR_STOP)
    kept = parse_properties(star, LOOP_OR_STOP, skip_unsupported=True)
    assert [q.name for q in kept] == ["ctl", "ltl", "until"]


def test_view_steps_through_a_lasso(tmp_path):
    import json

    from petrikit.view.page import read_trace

    r = query(LOOP_OR_STOP, "AF d >= 1")
    path = tmp_path / "lasso.json"
    path.write_text(json.dumps(r.to_json()))
    steps, label = read_trace(path)
    assert steps == [*r.witness, *r.cycle]
    assert "forever" in label
    assert "counterexample" in label


def test_the_command_line_answers_ctl_and_ltl(capsys):
    import json

    from petrikit.cli import main

    key = "examples/press_release.pn"
    assert main(["query", key, "A G (down -> F (up or off))"]) == 0
    assert "TRUE (LTL_SCC)" in capsys.readouterr().out
    assert main(["query", key, "AF off", "--json"]) == 1
    data = json.loads(capsys.readouterr().out.splitlines()[0])
    assert data["kind"] == "CTL"
    assert data["value"] is False
    assert data["cycle"] == ["press", "release"]
    assert main(["query", key, "A ((F off) -> F (off and X true))"]) == 3
    assert "reading" in capsys.readouterr().out
    assert main(["query", key, "E (F up and G down)"]) == 2
    assert "CTL*" in capsys.readouterr().err
    assert main(["query", key, "AG EF nowhere"]) == 2
    assert "1:7: unknown place 'nowhere'" in capsys.readouterr().err
    assert main(["check", key]) == 1       # the declarations: a false one is a finding
    out = capsys.readouterr().out
    assert "back_home: FALSE" in out
    assert "released: TRUE" in out


def test_next_in_an_ltl_file_is_ltls_and_a_dead_start_leaves_it_unknown():
    from petrikit.analysis.query import run_queries
    from petrikit.io.properties import parse_properties

    dead = parse_net("place p = 1")              # no transition: M0 is dead
    xml = ("<property-set><property><id>x</id><formula><all-paths><next>"
           "<integer-le><integer-constant>1</integer-constant><tokens-count><place>p"
           "</place></tokens-count></integer-le></next></all-paths></formula></property>"
           "</property-set>")
    as_ctl = parse_properties(xml, dead)
    as_ltl = parse_properties(xml, dead, ltl=True)
    assert as_ctl[0].kind == "CTL"
    assert as_ltl[0].kind == "LTL"
    ctl_answer, ltl_answer = run_queries(dead, [as_ctl[0], as_ltl[0]])
    assert ctl_answer.value is True             # AX at a dead marking: no successor
    assert ltl_answer.value is None             # X: the run ends, or M0 repeats
    assert "reading" in ltl_answer.note


def test_a_partial_colored_space_gives_no_state_the_edges_of_the_next():
    # the Python engine (a colored net with an infinite color set) cut by max_states in
    # the middle of a state: the rows of the expanded states are those of the whole run
    net = parse_net("""
colorset N = int 0..
place p : N = 0 + 0
place q : N
transition up : p(x) -> p(x + 1)
transition move : p(x) -> q(x)
transition back : q(x) -> p(x)
""")
    whole = reachability_graph(net, edges=True, max_states=2000)
    for cut in (3, 7, 20, 50):
        part = reachability_graph(net, edges=True, max_states=cut)
        assert part.engine == "python"
        assert part.offsets[part.expanded] == len(part.targets) == part.n_edges
        for i in range(part.expanded):
            assert part.successors(i) == whole.successors(i), (cut, i)


def test_a_witness_goes_on_with_the_run_that_shows_its_end():
    key = load_press_release()
    r = query(key, "EX EX off")
    assert r.witness == ["press", "stop"]
    r = query(key, "AG AF off")             # a marking where AF off fails, then the loop
    assert r.value is False
    assert r.witness == []
    assert r.cycle == ["press", "release"]
    r = query(key, "EF (EG down + up >= 1)")
    assert r.cycle == ["press", "release"]


def load_press_release():
    from petrikit.dsl import load_net

    return load_net("examples/press_release.pn")


@pytest.mark.parametrize("data", [
    "<property-set>" + "<exists-path><next>" * 1100 + "</next></exists-path>" * 1100
    + "</property-set>",
    '<?xml version="1.0"?><!DOCTYPE x [<!ENTITY a "b">]><property-set/>',
])
def test_a_refusal_made_while_parsing_is_reported_as_itself(data):
    from petrikit.io.properties import PropertyError, parse_properties

    with pytest.raises(PropertyError) as err:
        parse_properties(data, LOOP_OR_STOP, source="p.xml")
    assert "encoding" not in str(err.value)       # it used to be wrapped as one
    assert "nested more than 2000 deep" in str(err.value) or "DTD" in str(err.value)


def test_eg_counts_a_successor_reached_by_two_transitions_once():
    """Two transitions from one marking to the same marking are two edges but one
    successor: EG counted the edges and the backward lists the successor, so a state
    whose only successor left EG stayed in it, and AF deadlock was FALSE where every run
    ends dead (found by the random CTL test)."""
    from petrikit.analysis.query import query

    net = parse_net("place p0 = 2\ntransition t0 : p0 ->\ntransition t1 : p0 ->")
    assert query(net, "AF deadlock").value is True
    assert query(net, "EG not deadlock").value is False
    assert query(net, "AG AF deadlock").value is True
