"""The portfolio: techniques racing in worker processes, the first proof winning."""

from __future__ import annotations

import os
import signal
import time

import pytest
from hypothesis import HealthCheck, given, settings
from strategies import plain_nets

from petrikit import NetBuilder
from petrikit.analysis.budget import Budget
from petrikit.analysis.portfolio import Technique, race
from petrikit.analysis.query import parse_query
from petrikit.analysis.query import solve as solve_module
from petrikit.analysis.query.solve import Solver


def test_the_first_proof_wins_and_the_slow_worker_is_stopped(tmp_path):
    marker = tmp_path / "slow-went-on"

    def slow(budget, emit):
        time.sleep(2.0)
        marker.write_text("still running")
        emit("k", "slow")

    def quick(budget, emit):
        emit("k", "quick")

    out = race([Technique("slow", slow), Technique("quick", quick)], ["k"],
               Budget(timeout=60, jobs=2))
    assert out.answers == {"k": "quick"}
    assert out.by == {"k": "quick"}
    time.sleep(2.5)
    assert not marker.exists()           # killed once every key was decided


@pytest.mark.parametrize("how", ["raise", "exit", "kill"])
def test_a_crashing_worker_is_reported_and_the_others_go_on(how):
    def broken(budget, emit):
        emit("a", 1)
        if how == "raise":
            raise ValueError("bad table")
        if how == "exit":
            os._exit(3)
        os.kill(os.getpid(), signal.SIGKILL)

    def steady(budget, emit):
        time.sleep(0.3)
        emit("b", 2)

    out = race([Technique("broken", broken), Technique("steady", steady)], ["a", "b"],
               Budget(timeout=30, jobs=2))
    assert out.answers == {"a": 1, "b": 2}
    assert len(out.notes) == 1
    assert out.notes[0].startswith("broken: ")
    expected = {"raise": "ValueError: bad table", "exit": "exit code 3",
                "kill": "signal SIGKILL"}[how]
    assert expected in out.notes[0]


def test_one_job_runs_the_techniques_in_turn_here_and_only_while_keys_are_open():
    ran = []

    def first(budget, emit):
        ran.append(("first", os.getpid()))
        emit("k", 1)

    def second(budget, emit):
        ran.append(("second", os.getpid()))
        emit("k", 2)

    out = race([Technique("first", first), Technique("second", second)], ["k"],
               Budget(jobs=1))
    assert out.answers == {"k": 1}
    assert ran == [("first", os.getpid())]


def test_more_techniques_than_jobs_wait_their_turn():
    def make(key):
        def run(budget, emit):
            emit(key, key.upper())
        return Technique(key, run)

    out = race([make(k) for k in "abcde"], list("abcde"), Budget(timeout=30, jobs=2))
    assert out.answers == {k: k.upper() for k in "abcde"}


def test_budget_jobs_is_checked():
    with pytest.raises(ValueError, match="jobs must be a whole number >= 1"):
        Budget(jobs=0)
    assert Budget(jobs=3).slice(0.5).jobs == 3


def _queries(net):
    p, q = net.place_names[0], net.place_names[-1]
    t = net.transition_names[0]
    return [f"EF {p} >= 2", f"AG {q} <= 3", "EF deadlock", f"EF fireable({t})",
            f"bound({p})", f"AG ({p} >= 1 or {q} >= 1)"]


@settings(max_examples=20, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(plain_nets(max_places=4, max_transitions=4))
def test_racing_never_contradicts_one_job(monkeypatch, net):
    # the quick look sees almost nothing, so that the queries really race
    monkeypatch.setattr(solve_module, "SAMPLE_STATES", 2)
    texts = _queries(net)
    asked = [parse_query(t, net) for t in texts]
    alone = Solver(net, Budget(timeout=5, max_states=20_000, jobs=1)).solve(asked)
    raced = Solver(net, Budget(timeout=5, max_states=20_000, jobs=2)).solve(asked)
    for text, a, b in zip(texts, alone, raced, strict=True):
        if a.value is not None and b.value is not None:
            assert a.value == b.value, (text, a.text(), b.text())
        if b.witness is not None and b.kind in ("EF", "AG"):
            from petrikit.analysis.query.solve import _replays, _target

            assert _replays(net, b.witness, _target(b.query)), (text, b.text())


def test_a_racing_answer_comes_back_with_its_witness():
    b = NetBuilder("grow")
    b.place("p", tokens=1)
    b.place("q")
    b.transition("t")
    b.arc("p", "t")
    b.arc("t", "p")
    b.arc("t", "q")                       # unbounded: the quick look is never complete
    net = b.build()
    [r] = Solver(net, Budget(timeout=20, jobs=2)).solve([parse_query("EF q >= 3", net)])
    assert r.value is True
    assert r.witness == ["t", "t", "t"]


def _report(net, jobs):
    from petrikit.analysis.report import check

    data = check(net, budget=Budget(timeout=60, jobs=jobs)).to_json()
    data.pop("seconds")
    data.pop("state_space")
    return data


@pytest.mark.parametrize("example", ["philosophers.pn", "fms.pn"])
def test_check_says_the_same_with_workers_beside_the_exploration(example):
    import pathlib

    from petrikit.io import load

    net = load(pathlib.Path(__file__).resolve().parents[1] / "examples" / example)
    assert _report(net, 2) == _report(net, 1)


def test_a_failing_worker_beside_checks_exploration_is_reported(monkeypatch):
    from petrikit.analysis import report as report_module
    from petrikit.dsl import parse_net

    real = report_module._invariants
    parent = os.getpid()

    def broken(net, budget):
        if os.getpid() != parent:
            raise RuntimeError("no invariants today")
        return real(net, budget)

    monkeypatch.setattr(report_module, "_invariants", broken)
    net = parse_net("place p = 1\nplace q\ntransition t : p -> q\ntransition u : q -> p")
    data = _report(net, 2)
    assert any("invariants: RuntimeError: no invariants today" in n for n in data["notes"])
    assert data["invariants"]["p"] == 1                 # made here instead
