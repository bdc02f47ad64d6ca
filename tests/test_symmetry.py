"""Symmetric colored nets explored one marking per class: the classes' sizes add up to
the unfolding's markings, and what does not tell the colors apart is the same."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petrikit.analysis import _statespace, reachability_graph, unfold
from petrikit.analysis.symmetry import class_sizes, find_symmetry, out_degrees
from petrikit.dsl import parse_net

pytestmark = pytest.mark.skipif(_statespace is None, reason="no C kernel")
MCC = pathlib.Path(__file__).parent / "data" / "mcc"


def philosophers(n: int) -> str:
    ids = ", ".join(f"p{i}" for i in range(n))
    every = " ++ ".join(f"p{i}" for i in range(n))
    return (f"colorset Philo = enum {{ {ids} }}\nplace Think : Philo = {every}\n"
            f"place Fork : Philo = {every}\nplace Catch1 : Philo\nplace Catch2 : Philo\n"
            "place Eat : Philo\n"
            "transition FF1a : Think(x) + Fork(pred(x)) -> Catch1(x)\n"
            "transition FF1b : Think(x) + Fork(x) -> Catch2(x)\n"
            "transition FF2a : Fork(x) + Catch1(x) -> Eat(x)\n"
            "transition FF2b : Fork(pred(x)) + Catch2(x) -> Eat(x)\n"
            "transition End : Eat(x) -> Think(x) + Fork(x ++ pred(x))\n")


def clients(n: int, extra: str = "", marking: str | None = None) -> str:
    ids = ", ".join(f"c{i}" for i in range(n))
    every = marking or " ++ ".join(f"c{i}" for i in range(n))
    return (f"colorset C = enum {{ {ids} }}\nplace idle : C = {every}\nplace busy : C\n"
            f"place lock = 2\ntransition go {extra}: idle(x) + lock -> busy(x)\n"
            "transition back : busy(x) -> idle(x) + lock\n")


def _both(text: str):
    u = unfold(parse_net(text))
    sym = find_symmetry(u)
    full = reachability_graph(u.net)
    quotient = reachability_graph(u.net, symmetry=sym) if sym is not None else None
    return u, sym, full, quotient


@pytest.mark.parametrize(("text", "kind"), [(philosophers(10), "rotate"),
                                            (philosophers(4), "rotate"),
                                            (clients(6), "permute")])
def test_the_classes_add_up_to_the_whole_space(text, kind):
    u, sym, full, q = _both(text)
    assert sym is not None
    assert sym.kind == kind
    assert q.complete
    assert q.symmetry is sym
    sizes = class_sizes(sym, q.counts())
    assert sum(sizes) == full.n_states
    degree = np.diff(q.offsets[: q.n_states + 1])
    assert sum(int(d) * s for d, s in zip(degree, sizes, strict=True)) == full.n_edges
    assert (out_degrees(u.net, q.counts()) == degree).all()   # without the edges
    # dead markings, bounds and firings do not tell the colors apart
    assert sum(sizes[i] for i in q.dead.tolist()) == len(full.dead)
    assert q.max_tokens_in_place == full.max_tokens_in_place
    assert q.max_tokens_per_marking == full.max_tokens_per_marking
    for group in u.transition_groups:                # a colored transition fires or not
        assert bool(q.fired[group].any()) == bool(full.fired[group].any())
    # every class's least marking is a reachable marking
    every = {tuple(r) for r in full.counts().tolist()}
    assert {tuple(r) for r in q.counts().tolist()} <= every


def test_ten_philosophers_store_ten_times_fewer_markings():
    _, _, full, q = _both(philosophers(10))
    assert (full.n_states, q.n_states) == (59_049, 5_934)


@pytest.mark.parametrize("text", [
    clients(4, extra="when x != c1 "),               # a constant of the sort
    clients(4, extra="when ord(x) < 2 "),            # its order
    clients(4, marking="c0 ++ c1"),                  # an initial marking that differs
    ("colorset C = enum { a, b }\ncolorset CC = C * C\nplace p : CC = (a, b) ++ (b, a)\n"
     "transition t : p((x, y)) -> p((y, x))\n"),     # the sort twice in one color
])
def test_a_net_that_tells_the_colors_apart_has_no_symmetry(text):
    assert find_symmetry(unfold(parse_net(text))) is None


def test_the_kernel_checks_the_blocks():
    u, sym, _, _ = _both(clients(3))
    bad = type(sym)(sym.sort, sym.kind, sym.blocks.copy())
    bad.blocks[0, 0] = bad.blocks[1, 0]              # a place in two spots
    with pytest.raises(ValueError, match="two spots"):
        reachability_graph(u.net, symmetry=bad)
    bad.blocks[0, 0] = 10**6
    with pytest.raises(ValueError, match="out of range"):
        reachability_graph(u.net, symmetry=bad)


def test_mcc_counts_a_symmetric_model_on_its_quotient(monkeypatch):
    """The decision diagrams answer first; without them (a net they refuse, or one they
    do not finish), the quotient by the symmetry does."""
    from petrikit import mcc

    expected = [line for line in (MCC / "Philosophers-COL-000005" / "expected.txt")
                .read_text().splitlines() if line.startswith("STATE_SPACE")]
    out = mcc.run(MCC / "Philosophers-COL-000005", "StateSpace", timeout=20)
    assert [" ".join(line.split()[:3]) for line in out.lines] == expected
    assert all(line.endswith("DECISION_DIAGRAMS") for line in out.lines)
    monkeypatch.setattr(mcc, "_symbolic_state_space", lambda net, budget: None)
    out = mcc.run(MCC / "Philosophers-COL-000005", "StateSpace", timeout=20)
    assert [" ".join(line.split()[:3]) for line in out.lines] == expected
    assert all(line.endswith("EXPLICIT SYMMETRIES") for line in out.lines)
    assert "51 classes" in out.note


def test_reach_symmetry_from_the_command_line(tmp_path, capsys):
    import json

    from petrikit.cli import main

    path = tmp_path / "philo.pn"
    path.write_text(philosophers(10))
    assert main(["reach", str(path), "--symmetry", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["states"], data["edges"], data["classes"]) == (59_049, 459_270, 5_934)
    assert data["symmetry"] == {"sort": "Philo", "kind": "rotate", "colors": 10}
    assert main(["reach", str(path), "--symmetry"]) == 0
    assert "59,049 states, 459,270 edges in 5,934 classes" in capsys.readouterr().out
    plain = tmp_path / "fig.pn"
    plain.write_text(clients(3, extra="when x != c1 "))
    assert main(["reach", str(plain), "--symmetry"]) == 0
    assert "uses no sort symmetrically" in capsys.readouterr().err
    assert main(["reach", str(path), "--symmetry", "--dot", str(tmp_path / "g.dot")]) == 2


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["philo", "clients"]), st.data())
def test_symmetric_queries_answer_the_same_on_the_quotient(which, data):
    from petrikit.analysis.budget import Budget
    from petrikit.analysis.query import parse_query
    from petrikit.core.petri.formula import evaluate
    from petrikit.mcc import _on_quotient_queries

    text = philosophers(5) if which == "philo" else clients(4)
    colored = parse_net(text)
    u = unfold(colored)
    places = list(colored.place_names)
    transitions = list(colored.transition_names)
    atoms = st.one_of(
        st.builds(lambda p, k: f"{p} >= {k}", st.sampled_from(places), st.integers(0, 4)),
        st.builds(lambda p, q: f"{p} + 2 * {q} <= 3", st.sampled_from(places),
                  st.sampled_from(places)),
        st.builds(lambda t: f"fireable({t})", st.sampled_from(transitions)),
        st.just("deadlock"))
    formula = data.draw(st.builds(lambda a, b, op: f"({a}) {op} ({b})", atoms, atoms,
                                  st.sampled_from(["and", "or"])))
    kind = data.draw(st.sampled_from(["EF", "AG"]))
    query = parse_query(f"{kind} {formula}", u.net, unfolding=u)
    known = _on_quotient_queries(u.net, Budget(timeout=20), u, [query])
    assert 0 in known                       # colored atoms are symmetric
    full = reachability_graph(u.net)
    holds = evaluate(query.formula, u.net, full.column, full.n_states)
    assert known[0].value == (bool(holds.any()) if kind == "EF" else bool(holds.all()))


def test_a_query_that_tells_the_colors_apart_is_not_answered_on_the_quotient():
    from petrikit.core.petri.formula import Fireable, Le, Linear, Query
    from petrikit.mcc import _symmetric_query

    u = unfold(parse_net(philosophers(4)))
    sym = find_symmetry(u)
    one_place = Query("EF", Le(Linear.of({int(sym.blocks[0, 0]): 1}, -1)))
    whole = Query("EF", Le(Linear.of({int(p): 1 for p in sym.blocks[:, 0]}, -1)))
    one_binding = Query("EF", Fireable((0,)))
    assert not _symmetric_query(u, one_place, sym)
    assert _symmetric_query(u, whole, sym)
    assert not _symmetric_query(u, one_binding, sym)
    assert _symmetric_query(u, Query("EF", Fireable(tuple(u.transition_groups[0]))), sym)


@pytest.mark.parametrize("text", [
    clients(4),                                                   # live
    philosophers(4),                                              # deadlocks
    ("colorset C = enum { a, b, c }\nplace idle : C = a ++ b ++ c\nplace done : C\n"
     "transition go : idle(x) -> done(x)\ntransition spin : done(x) -> done(x)\n"),
])
def test_liveness_on_the_quotient_is_liveness_on_the_whole_space(text):
    from petrikit.analysis.properties import analyse

    u, sym, _, _ = _both(text)
    assert sym is not None
    quotient = reachability_graph(u.net, edges=True, symmetry=sym)
    on_quotient = analyse(u.net, graph=quotient, groups=u.transition_groups)
    whole = analyse(u.net, groups=u.transition_groups)
    assert on_quotient.live == whole.live
    assert on_quotient.quasi_live == whole.quasi_live
