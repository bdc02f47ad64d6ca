"""The symbolic engine (decision diagrams built by saturation) gives the explicit kernel's
counts and answers on every net the kernel finishes, and stops honestly where a budget
ends it."""

from __future__ import annotations

import json
import pathlib
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petrikit import NetBuilder
from petrikit.analysis.budget import Budget
from petrikit.analysis.reachability import reachability_graph
from petrikit.analysis.symbolic import SymbolicError, force_order, symbolic_space
from petrikit.cli import main
from petrikit.core.petri.formula import And, Fireable, Le, Linear, Not, Or
from petrikit.dsl import load_net, parse_net

sys.path.insert(0, str(pathlib.Path(__file__).parent.parent / "benchmarks"))
sys.path.insert(0, str(pathlib.Path(__file__).parent))
from nets import kanban

DEV = pathlib.Path(__file__).parent.parent.parent / "shared" / "mcc" / "dev"


@st.composite
def bounded_nets(draw: st.DrawFn):
    """Random nets whose transitions never add tokens in all (so every place is
    bounded), with weights, read arcs, inhibitor arcs and transitions that only take."""
    n_p = draw(st.integers(1, 6))
    b = NetBuilder("random")
    for i in range(n_p):
        b.place(f"p{i}", tokens=draw(st.integers(0, 3)))
    for j in range(draw(st.integers(1, 7))):
        b.transition(f"t{j}")
        ins = draw(st.dictionaries(st.integers(0, n_p - 1), st.integers(1, 2), max_size=3))
        budget = sum(ins.values())
        outs: dict[int, int] = {}
        for _ in range(draw(st.integers(0, budget))):
            p = draw(st.integers(0, n_p - 1))
            outs[p] = outs.get(p, 0) + 1
        for p, w in sorted(ins.items()):
            b.arc(f"p{p}", f"t{j}", weight=w)
        for p, w in sorted(outs.items()):
            b.arc(f"t{j}", f"p{p}", weight=w)
        for p in sorted(draw(st.sets(st.integers(0, n_p - 1), max_size=1))):
            if p not in ins and p not in outs:
                b.inhibitor(f"p{p}", f"t{j}", weight=draw(st.integers(1, 3)))
    return b.build()


def _explicit(net):
    graph = reachability_graph(net, parents=True)
    assert graph.complete
    return graph, graph.counts()


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(bounded_nets(), st.sampled_from(["force", "definition"]))
def test_same_counts_as_the_explicit_kernel(net, order):
    graph, counts = _explicit(net)
    space = symbolic_space(net, order=order)
    assert space.complete
    assert space.states == graph.n_states
    assert space.edges == graph.n_edges
    assert space.max_tokens_in_place == graph.max_tokens_in_place
    assert space.max_tokens_per_marking == graph.max_tokens_per_marking
    assert space.place_bounds() == counts.max(axis=0).tolist()
    assert space.count(space.dead()) == len(graph.dead)
    for row in counts[:50]:
        assert space.contains(row.tolist())
    for t in range(len(net.transitions)):
        enabled = sum(1 for i in range(graph.n_states)
                      if t in graph.labels[graph.offsets[i]:graph.offsets[i + 1]])
        assert space.count(space.enabling(t)) == enabled


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(bounded_nets(), st.data())
def test_state_formulas_hold_in_the_same_markings(net, data):
    _graph, counts = _explicit(net)
    space = symbolic_space(net)
    n_p = len(net.places)

    def atom():
        terms = data.draw(st.dictionaries(st.integers(0, n_p - 1), st.integers(-2, 2),
                                          min_size=1, max_size=3))
        return Le(Linear.of(terms, data.draw(st.integers(-4, 4))))

    first, second = atom(), atom()
    fire = Fireable((data.draw(st.integers(0, len(net.transitions) - 1)),))
    formula = data.draw(st.sampled_from([first, Not(first), And((first, second)),
                                         Or((first, Not(second))), And((fire, first))]))

    def holds(f, m):
        if isinstance(f, Le):
            return sum(c * int(m[p]) for p, c in f.expr.terms) + f.expr.constant <= 0
        if isinstance(f, Not):
            return not holds(f.item, m)
        if isinstance(f, And):
            return all(holds(x, m) for x in f.items)
        if isinstance(f, Or):
            return any(holds(x, m) for x in f.items)
        t = f.transitions[0]
        return bool(np.asarray(_enabled(net, m))[t])

    expected = sum(holds(formula, m) for m in counts)
    assert space.count(space.satisfying(formula)) == expected
    assert space.satisfies(formula) == (expected > 0)


def _enabled(net, m):
    from petrikit.core.petri.matrices import steps

    return steps(net).enabled(np.asarray(m, dtype=np.int64))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(bounded_nets())
def test_a_trace_to_a_dead_marking_is_a_shortest_one(net):
    graph, _counts = _explicit(net)
    space = symbolic_space(net)
    dead = space.dead()
    trace = space.trace_to(dead)
    if not len(graph.dead):
        assert trace is None
        return
    assert trace is not None
    # fire it: it must end in a dead marking, after as many steps as the shortest
    from petrikit.core.petri.matrices import steps

    s = steps(net)
    m = net.initial_marking.counts.astype(np.int64)
    names = [t.name for t in net.transitions]
    for name in trace:
        t = names.index(name)
        assert s.enabled(m)[t]
        m = s.fire(m, t)
    assert not s.enabled(m).any()
    shortest = min(len(graph.trace_to(int(i))) for i in graph.dead)
    assert len(trace) == shortest


def test_kanban_20_is_counted_exactly():
    """Ciardo and Tilgner's published count for N = 20; its explicit space would take
    about 30 TB."""
    space = symbolic_space(kanban(20))
    assert space.states == 805_422_366_595
    assert space.max_tokens_in_place == 20
    assert space.count(space.dead()) == 0


def test_philosophers_100_has_3_to_the_100_markings():
    space = symbolic_space(load_net("examples/philosophers.pn", defines={"N": 100}))
    assert space.states == 3**100
    assert space.count(space.dead()) == 2        # all left forks, all right forks


@pytest.mark.skipif(not DEV.is_dir(), reason="the development models are not here")
def test_the_development_models_give_the_contest_s_counts():
    from petrikit.analysis.unfolding import unfold
    from petrikit.io.pnml import load_pnml

    checked = 0
    for model in sorted(DEV.iterdir()):
        lines = (model / "expected.txt").read_text().splitlines()
        want = {w[1]: w[2] for w in (line.split() for line in lines)
                if w[0] == "STATE_SPACE"}
        net = load_pnml(model / "model.pnml", ids=True)
        if not net.is_plain:
            net = unfold(net).net
        if want["STATES"] == "+inf":
            with pytest.raises(SymbolicError, match="no bound"):
                symbolic_space(net)
            continue
        space = symbolic_space(net)
        got = {"STATES": space.states, "TRANSITIONS": space.edges,
               "MAX_TOKEN_IN_PLACE": space.max_tokens_in_place,
               "MAX_TOKEN_PER_MARKING": space.max_tokens_per_marking}
        assert {k: str(v) for k, v in got.items()} == want, model.name
        checked += 1
    assert checked >= 10


def pairs(n: int):
    """n independent choices, each marking a_i and b_i together; with the a's all
    below the b's the diagram needs 2^n nodes (every a-part must remember itself)."""
    b = NetBuilder("pairs")
    for i in range(n):
        b.place(f"a{i}")
    for i in range(n):
        b.place(f"b{i}")
    for i in range(n):
        b.place(f"c{i}", tokens=1)
        b.transition(f"t{i}")
        b.arc(f"c{i}", f"t{i}")
        b.arc(f"t{i}", f"a{i}")
        b.arc(f"t{i}", f"b{i}")
    return b.build()


def test_an_order_that_blows_up_is_stopped_by_the_budget():
    net = pairs(26)
    stopped = symbolic_space(net, order="definition", budget=Budget(timeout=0.5))
    assert not stopped.complete
    assert stopped.reason == "timeout"
    assert stopped.states is None
    assert stopped.edges is None
    assert stopped.nodes > 0
    small = symbolic_space(net, order="definition", budget=Budget(max_memory="20M"))
    assert not small.complete
    assert small.reason == "memory"
    cancelled = Budget()
    cancelled.cancel("interrupted")
    assert symbolic_space(net, budget=cancelled).reason == "interrupted"
    # FORCE puts each a beside its b: a few nodes a level
    good = symbolic_space(net)
    assert good.states == 2**26
    assert good.nodes < 300


def test_a_place_past_the_engine_s_counts_stops_it():
    net = parse_net("place p = 2000000\nplace q\ntransition t : p -> q")
    with pytest.raises(SymbolicError, match=r"may hold .* tokens, more than this engine"):
        symbolic_space(net)


def test_unbounded_nets_are_refused_with_the_place():
    net = parse_net("place p = 1\nplace q\ntransition t : p -> p + q")
    with pytest.raises(SymbolicError, match="place 'q' has no bound"):
        symbolic_space(net)


def test_force_puts_a_ring_s_neighbours_side_by_side():
    """A ring of 12 places shuffled: FORCE brings each transition's two places close."""
    order = [7, 2, 11, 0, 5, 9, 3, 10, 1, 6, 4, 8]
    b = NetBuilder("ring")
    for i in order:
        b.place(f"p{i}", tokens=1 if i == 0 else 0)
    for i in range(12):
        b.transition(f"t{i}")
        b.arc(f"p{i}", f"t{i}")
        b.arc(f"t{i}", f"p{(i + 1) % 12}")
    net = b.build()
    levels = force_order(net)
    position = {net.places[p].name: k for k, p in enumerate(levels)}

    def span(places):
        return sum(abs(position[f"p{i}"] - position[f"p{(i + 1) % 12}"]) for i in places)

    shuffled = {net.places[p].name: k for k, p in enumerate(range(12))}
    before = sum(abs(shuffled[f"p{i}"] - shuffled[f"p{(i + 1) % 12}"]) for i in range(12))
    assert span(range(12)) < before
    assert force_order(net) == levels           # deterministic
    assert symbolic_space(net).states == 12


def test_reach_symbolic_from_the_command_line(capsys):
    assert main(["reach", "examples/kanban.pn", "--symbolic", "-D", "N=20"]) == 0
    out = capsys.readouterr().out
    assert "805,422,366,595 states" in out
    assert "decision diagrams" in out
    assert main(["reach", "examples/kanban.pn", "--symbolic", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["states"], data["edges"], data["complete"]) == (4600, 28120, True)


def test_reach_symbolic_refusals_and_stops(tmp_path, capsys):
    unbounded = tmp_path / "grow.pn"
    unbounded.write_text("place p = 1\nplace q\ntransition t : p -> p + q\n")
    assert main(["reach", str(unbounded), "--symbolic"]) == 2
    assert "place 'q' has no bound" in capsys.readouterr().err
    assert main(["reach", "examples/kanban.pn", "--symbolic", "-D", "N=60",
                 "--timeout", "0.001"]) == 3
    assert "unfinished (timeout)" in capsys.readouterr().err
    assert main(["reach", "examples/kanban.pn", "--symbolic", "--dot", "x.dot"]) == 2
    assert "--dot does not go with --symbolic" in capsys.readouterr().err


def test_the_contest_s_state_space_comes_from_the_diagrams(tmp_path):
    from petrikit.io.pnml import save_pnml
    from petrikit.mcc import run

    save_pnml(kanban(20), tmp_path / "model.pnml")
    lines = run(tmp_path, "StateSpace", timeout=60).lines
    assert lines[0] == "STATE_SPACE STATES 805422366595 TECHNIQUES DECISION_DIAGRAMS"
    assert lines[1] == "STATE_SPACE TRANSITIONS 11011894620034 TECHNIQUES DECISION_DIAGRAMS"


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.data())
def test_ctl_holds_in_the_same_markings_as_on_the_explored_space(data):
    from test_temporal import _ctl, small_nets

    from petrikit.analysis.query.ctl import label
    from petrikit.analysis.query.space import Space

    net = data.draw(st.one_of(small_nets(), bounded_nets()))
    graph = reachability_graph(net, edges=True, max_states=200)
    if not graph.complete:
        return
    try:
        space = symbolic_space(net)
    except SymbolicError:
        return       # a net the state equation does not bound (explored to the end here)
    f = data.draw(_ctl(net))
    sure, _ = label(f, Space.of(net, graph))
    node = space.ctl(f)
    counts = graph.counts()
    assert space.count(node) == int(sure.sum()), f
    for i in range(graph.n_states):
        assert bool(space.forest.contains(node, _levels(space, counts[i]))) == bool(sure[i]), f
    assert space.holds_initially(f) == bool(sure[0])


def _levels(space, row):
    out = np.zeros(len(space.order) + 1, dtype=np.int32)
    for k, p in enumerate(space.order):
        out[k + 1] = int(row[p])
    return out


def test_ctrl_c_stops_the_kernel_and_the_build_reports_it():
    """SIGINT during a build (no budget, an order that explodes): the kernel stops at
    its next poll and the result says interrupted; the process does not die."""
    import signal
    import subprocess
    import time

    script = (
        "import sys; sys.path.insert(0, 'tests')\n"
        "from test_symbolic import pairs\n"
        "from petrikit.analysis.symbolic import symbolic_space\n"
        "print('ready', flush=True)\n"
        "s = symbolic_space(pairs(30), order='definition')\n"
        "print(s.complete, s.reason, s.nodes > 0, flush=True)\n")
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                            cwd=pathlib.Path(__file__).parent.parent)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert out.split() == ["False", "interrupted", "True"]
    assert proc.returncode == 0


def test_check_reads_the_behaviour_off_a_diagram_past_its_first_look():
    """Philosophers(12) (531,441 markings, past the 65,536 listed first): deadlocks, a
    shortest trace to one that replays, liveness and reversibility from the diagram,
    as the explicit graph gives them."""
    from petrikit.analysis.report import check
    from petrikit.core.petri.matrices import steps

    net = load_net("examples/philosophers.pn", defines={"N": 12})
    report = check(net)
    data = report.to_json()
    assert data["decision_diagram"]["states"] == 3**12
    assert (data["deadlock_free"], data["quasi_live"], data["live"], data["reversible"]) == \
        (False, True, False, False)
    assert data["deadlock"]["count"] == 2
    s = steps(net)
    m = net.initial_marking.counts.astype(np.int64)
    names = [t.name for t in net.transitions]
    for name in data["deadlock"]["trace"]:
        m = s.fire(m, names.index(name))
    assert not s.enabled(m).any()
    assert len(data["deadlock"]["trace"]) == 12
    assert {net.places[p].name: int(v) for p, v in enumerate(m) if v} == \
        data["deadlock"]["marking"]
    explicit = analyse_explicitly(net)
    assert (explicit.deadlock_free, explicit.quasi_live, explicit.live,
            explicit.reversible) == (False, True, False, False)


def analyse_explicitly(net):
    from petrikit.analysis.properties import analyse

    return analyse(net, graph=reachability_graph(net))
