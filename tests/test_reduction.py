"""Structural reductions: the reduced net shows each question what the original shows."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petrikit import NetBuilder
from petrikit.analysis.reduction import CLASSES, reduce
from petrikit.cli import main
from petrikit.core.petri.matrices import steps
from petrikit.dsl import parse_net


@st.composite
def reducible_nets(draw: st.DrawFn, inhibitors: bool = False):
    """Small nets with what the rules look for: copies of transitions, places with the
    same arcs, read-only places, places nobody reads, places nobody can mark."""
    n_p = draw(st.integers(1, 4))
    n_t = draw(st.integers(1, 4))
    rows = []
    for _ in range(n_t):
        ins = {p: draw(st.integers(1, 2)) for p in draw(st.sets(st.integers(0, n_p - 1),
                                                                max_size=2))}
        outs = {p: draw(st.integers(1, 2)) for p in draw(st.sets(st.integers(0, n_p - 1),
                                                                 max_size=2))}
        inh = {p: draw(st.integers(1, 3)) for p in draw(st.sets(
            st.integers(0, n_p - 1), max_size=1))} if inhibitors else {}
        rows.append((ins, outs, inh))
    tokens = [draw(st.integers(0, 2)) for _ in range(n_p)]
    extra = draw(st.lists(st.sampled_from(["copy_t", "parallel", "sink", "read", "never",
                                           "implicit"]), max_size=4))
    for what in extra:
        if what == "copy_t":
            rows.append(rows[draw(st.integers(0, len(rows) - 1))])
        elif what == "parallel":
            src = draw(st.integers(0, n_p - 1))
            new = len(tokens)
            tokens.append(tokens[src] + draw(st.integers(0, 2)))
            for ins, outs, _ in rows:
                if src in ins:
                    ins[new] = ins[src]
                if src in outs:
                    outs[new] = outs[src]
        elif what == "implicit":
            # a place that changes as src does, holds more and asks for less: implied
            src = draw(st.integers(0, n_p - 1))
            new = len(tokens)
            tokens.append(tokens[src] + draw(st.integers(0, 2)))
            for ins, outs, _ in rows:
                take, give = ins.get(src, 0), outs.get(src, 0)
                lower = max(0, take - give)
                mine = draw(st.integers(lower, max(lower, take)))
                if mine:
                    ins[new] = mine
                if give - take + mine:
                    outs[new] = give - take + mine
        elif what == "sink":
            new = len(tokens)
            tokens.append(draw(st.integers(0, 1)))
            rows[draw(st.integers(0, len(rows) - 1))][1][new] = 1
        elif what == "read":
            new = len(tokens)
            tokens.append(draw(st.integers(0, 2)))
            w = draw(st.integers(1, 2))
            ins, outs, _ = rows[draw(st.integers(0, len(rows) - 1))]
            ins[new] = outs[new] = w
        else:
            new = len(tokens)
            tokens.append(0)
            rows[draw(st.integers(0, len(rows) - 1))][0][new] = 1
    b = NetBuilder("reducible")
    for p, k in enumerate(tokens):
        b.place(f"p{p}", tokens=k)
    for t, (ins, outs, inh) in enumerate(rows):
        b.transition(f"t{t}")
        for p, w in ins.items():
            b.arc(f"p{p}", f"t{t}", weight=w)
        for p, w in outs.items():
            b.arc(f"t{t}", f"p{p}", weight=w)
        for p, w in inh.items():
            b.inhibitor(f"p{p}", f"t{t}", weight=w)
    return b.build()


def _space(net, limit=3000):
    """Markings -> (enabled transition names, successor markings), or None if large."""
    st_ = steps(net)
    names = net.transition_names
    start = tuple(net.initial_marking.counts.tolist())
    seen = {start: None}
    todo = deque([start])
    out = {}
    while todo:
        m = todo.popleft()
        arr = np.array(m, dtype=np.int64)
        enabled = np.flatnonzero(st_.enabled(arr)).tolist()
        succ = set()
        for t in enabled:
            nxt = tuple(st_.fire(arr, t).tolist())
            succ.add(nxt)
            if nxt not in seen:
                if len(seen) >= limit:
                    return None
                seen[nxt] = None
                todo.append(nxt)
        out[m] = ({names[t] for t in enabled}, succ)
    return out


@settings(max_examples=100, deadline=None)
@given(reducible_nets(inhibitors=False), st.sampled_from(CLASSES), st.data())
def test_the_reduced_net_shows_what_the_original_shows(net, question, data):
    self_check(net, question, data)


@settings(max_examples=80, deadline=None)
@given(reducible_nets(inhibitors=True), st.sampled_from(CLASSES), st.data())
def test_reductions_with_inhibitor_arcs(net, question, data):
    self_check(net, question, data)


def self_check(net, question, data):
    keep_p = data.draw(st.sets(st.sampled_from(net.place_names), max_size=2))
    keep_t = data.draw(st.sets(st.sampled_from(net.transition_names), max_size=1))
    r = reduce(net, question, keep_places=keep_p, keep_transitions=keep_t)
    assert set(keep_p) <= set(r.net.place_names)
    original, reduced = _space(net), _space(r.net)
    if original is None or reduced is None:
        return
    project = r.places

    def proj(m):
        return tuple(m[p] for p in project)

    # the same markings, seen through the kept places
    assert {proj(m) for m in original} == set(reduced)
    kept_t = set(r.net.transition_names)
    for m, (enabled, succ) in original.items():
        r_enabled, r_succ = reduced[proj(m)]
        # the question's transitions are enabled alike (a dead one was never enabled)
        for t in keep_t:
            assert (t in enabled) == (t in r_enabled), (t, m)
        assert r_enabled <= enabled
        if question != "reachability":
            # a bisimulation: the same deadlocks, the same successors
            assert (not enabled) == (not r_enabled), m
            assert {proj(s) for s in succ} == r_succ, m
        else:
            assert {proj(s) for s in succ} - {proj(m)} <= r_succ | {proj(m)}
    assert kept_t <= set(net.transition_names)


def test_the_rules_name_what_they_removed():
    net = parse_net("""
place p = 1
place copy = 3
place q
place lock = 1
place log
place never
transition go : p + copy + lock -> q + copy + lock + log
transition go2 : p + copy + lock -> q + copy + lock + log
transition back : q + copy -> p + copy
transition idle : p -> p
transition stuck : never -> p
""")
    r = reduce(net, "reachability", keep_places={"p"})
    assert r.net.place_names == ("p", "q")
    assert r.net.transition_names == ("go", "back")
    assert r.removed["dead"] == [1, 1]
    assert r.removed["no-op"] == [0, 1]
    assert r.removed["duplicate transitions"] == [0, 1]
    assert r.removed["sink"] == [1, 0]
    assert r.removed["constant"][0] + r.removed["parallel places"][0] == 2
    # no-op transitions keep their part in deadlocks and runs
    assert "idle" in reduce(net, "deadlock", keep_places={"p"}).net.transition_names


_MUTEX = """
place idle1 = 1
place busy1
place idle2 = 1
place busy2
place free = 1
place guard = 3
transition enter1 : idle1 + free + 2 guard -> busy1
transition leave1 : busy1 -> idle1 + free + 2 guard
transition enter2 : idle2 + free + 2 guard -> busy2
transition leave2 : busy2 -> idle2 + free + 2 guard
"""


def test_an_implied_place_is_removed_for_every_question():
    # guard = 2 free + 1 always, and it is asked for two tokens where free is for one
    net = parse_net(_MUTEX)
    for question in CLASSES:
        r = reduce(net, question, keep_places={"busy1", "busy2", "free"})
        assert "guard" not in r.net.place_names, question
        assert r.removed["implicit"] == [1, 0]
    # a place in the question stays
    assert "guard" in reduce(net, "ctl", keep_places={"guard", "free"}).net.place_names


def test_an_lp_answer_that_does_not_check_out_exactly_removes_nothing(monkeypatch):
    import types

    from petrikit.analysis.reduction import implicit

    def wrong(c, **kw):            # y = 0 and mu = 5: "guard" bounded by nothing
        return types.SimpleNamespace(status=0, x=np.array([0.0] * (len(c) - 1) + [5.0]))

    monkeypatch.setattr(implicit, "linprog", wrong)
    r = reduce(parse_net(_MUTEX), "ctl", keep_places={"busy1", "busy2", "free"})
    assert r.removed["implicit"] == [0, 0]
    assert "guard" in r.net.place_names


@pytest.mark.parametrize(("text", "why"), [
    ("colorset C = enum { a, b }\nplace p : C = a\ntransition t : p(x) -> p(x)", "colored"),
    ("place p = 1\ntransition t after 1.0 : p -> p", "timed"),
    ("place p = 1\ntransition t priority 2 : p -> p\ntransition u : p -> p",
     "priorities"),
])
def test_nets_the_rules_are_not_proved_for_are_left_alone(text, why):
    net = parse_net(text)
    r = reduce(net, "reachability")
    assert r.net is net
    assert why in r.note


def test_an_unknown_question_is_refused():
    with pytest.raises(ValueError, match="unknown question 'liveness'"):
        reduce(parse_net("place p"), "liveness")


def test_petrikit_reduce_writes_the_net_and_says_what_went(tmp_path, capsys):
    src = tmp_path / "n.pn"
    src.write_text("place p = 1\nplace q\nplace log\nplace never\n"
                   "transition go : p -> q + log\ntransition back : q -> p\n"
                   "transition stuck : never -> q\n")
    out = tmp_path / "small.pnml"
    assert main(["reduce", str(src), "--for", "ltl", "-o", str(out)]) == 0
    said = capsys.readouterr().out
    assert "4 places -> 2, 3 transitions -> 2" in said
    assert "dead: 1 place, 1 transition" in said
    assert "sink: 1 place" in said
    from petrikit.io import load

    small = load(out)
    assert small.place_names == ("p", "q")
    # for deadlocks alone the loop p -> q -> p fuses, and what is left can never stop
    assert main(["reduce", str(src), "--for", "deadlock", "--json"]) == 0
    import json

    data = json.loads(capsys.readouterr().out)
    assert data["places"] == [4, 0]
    assert data["removed"]["agglomeration"] == {"places": 1, "transitions": 1}
    assert main(["reduce", str(src), "--for", "liveness", "-o", str(out)]) == 2
    assert "liveness" in capsys.readouterr().err


@st.composite
def chained_nets(draw):
    """Random nets without inhibitor arcs, with chains t -> p -> u (u takes only p,
    sometimes filled by more than one t) spliced in: what agglomeration looks for."""
    net = draw(reducible_nets(inhibitors=False))
    b = NetBuilder("chained")
    for p in net.places:
        b.place(p.name, tokens=p.initial)
    for t in net.transition_names:
        b.transition(t)
    for a in net.arcs:
        if a.kind == "input":
            b.arc(a.place, a.transition, weight=a.weight)
        else:
            b.arc(a.transition, a.place, weight=a.weight)
    names = list(net.place_names)
    for k in range(draw(st.integers(1, 3))):
        b.place(f"mid{k}")
        for t in sorted(draw(st.sets(st.sampled_from(net.transition_names), min_size=1,
                                     max_size=2))):
            b.arc(t, f"mid{k}")
        b.transition(f"then{k}")
        b.arc(f"mid{k}", f"then{k}")
        for q in sorted(draw(st.sets(st.sampled_from(names), max_size=2))):
            b.arc(f"then{k}", q)
        names.append(f"mid{k}")
    return b.build()


def _reachable(net, limit=3000):
    space = _space(net, limit)
    return None if space is None else space


@settings(max_examples=100, deadline=None)
@given(chained_nets(), st.data())
def test_agglomeration_keeps_reachability_of_what_the_atoms_see(net, data):
    from petrikit.analysis.query import parse_query
    from petrikit.analysis.reduction import for_queries, moved_query
    from petrikit.core.petri.formula import evaluate

    atoms = data.draw(st.lists(st.tuples(st.sampled_from(net.place_names),
                                         st.integers(0, 3)), min_size=1, max_size=2))
    text = " and ".join(f'"{p}" >= {k}' for p, k in atoms)
    q = parse_query(f"EF {text}", net)
    r = for_queries(net, [q])
    original, reduced = _space(net), _space(r.net)
    if original is None or reduced is None:
        return

    def somewhere(n, space, f):
        rows = np.array(list(space), dtype=np.int64).reshape(len(space), len(n.places))
        return bool(evaluate(f, n, lambda p: rows[:, p], len(rows)).any())

    moved = moved_query(r, q)
    assert somewhere(r.net, reduced, moved.formula) == somewhere(net, original, q.formula), \
        (text, r.summary())
    # a reduced firing sequence, expanded, fires on the net itself
    from petrikit import fire_sequence

    for m in list(reduced)[:5]:
        path = _path_to(r.net, m)
        end = fire_sequence(net, net.initial_marking, r.expand(path))
        assert tuple(end.counts[r.places].tolist()) == m


@settings(max_examples=80, deadline=None)
@given(chained_nets())
def test_agglomeration_keeps_deadlocks(net):
    from petrikit.analysis.query import parse_query
    from petrikit.analysis.reduction import for_queries

    r = for_queries(net, [parse_query("EF deadlock", net)])
    original, reduced = _space(net), _space(r.net)
    if original is None or reduced is None:
        return
    dead = any(not enabled for enabled, _ in original.values())
    assert dead == any(not enabled for enabled, _ in reduced.values()), r.summary()


def _path_to(net, target):
    """A firing sequence from M0 to the marking ``target`` (breadth first)."""
    st_ = steps(net)
    start = tuple(net.initial_marking.counts.tolist())
    back = {start: None}
    todo = deque([start])
    while todo:
        m = todo.popleft()
        if m == target:
            path = []
            while back[m] is not None:
                m, t = back[m]
                path.append(net.transition_names[t])
            return path[::-1]
        arr = np.array(m, dtype=np.int64)
        for t in np.flatnonzero(st_.enabled(arr)).tolist():
            nxt = tuple(st_.fire(arr, t).tolist())
            if nxt not in back:
                back[nxt] = (m, t)
                todo.append(nxt)
    raise AssertionError("unreachable")


def test_a_chain_is_fused_and_its_witness_expanded():
    from petrikit.analysis.query import parse_query, query

    net = parse_net("place a = 1\nplace mid\nplace b\nplace c\n"
                    "transition t : a -> mid\ntransition u : mid -> b\n"
                    "transition v : b -> c + b\n")        # c grows: the space is infinite
    r = reduce(net, "reachability", keep_places={"a"})
    assert r.removed["agglomeration"] == [1, 1]
    assert r.expand(["t"]) == ["t", "u"]
    q = query(net, "EF a == 0")
    assert q.value is True
    assert q.witness in (["t"], ["t", "u"])
    # atoms that see what u puts out keep the chain
    assert reduce(net, "reachability", keep_places={"b"}).removed["agglomeration"] == [0, 0]
    assert parse_query("EF deadlock", net).kind == "EF"


def test_a_place_filled_by_two_transitions_is_fused_into_both():
    net = parse_net("place a = 1\nplace z = 1\nplace mid\nplace b\n"
                    "transition t : a -> mid\ntransition s : z -> mid\n"
                    "transition u : mid -> b\n")
    r = reduce(net, "deadlock")
    assert r.removed["agglomeration"] == [1, 1]
    assert r.net.transition_names == ("t", "s")
    assert r.expand(["s", "t"]) == ["s", "u", "t", "u"]
