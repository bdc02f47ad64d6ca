"""Goals that follow the world and loops that end on an event (issue 14, part 3)."""

from __future__ import annotations

import json

import pytest

from petrikit.dsl import parse_net, print_net
from petrikit.io.demo import save_csv
from petrikit.plugins.executors.sim import SimExecutor
from petrikit.profiles.tpn.controller import TPNController
from petrikit.profiles.tpn.learn import learn
from petrikit.profiles.tpn.observe import ObserveError, parse_loop_exit, parse_observation
from petrikit.worlds.scripted import perform

REACH = {"arm": [("move", (1.0, 0.5), 0.5), ("wait", 0.4), ("move", (2.0, 0.5), 0.5),
                 ("wait", 0.4), ("move", (0.0, 0.0), 0.5)]}
SHIFT = "target(dx): arm.x0 = x0 + dx"
BODY = [("wait", 0.3), ("move", 2.0, 0.3), ("wait", 0.3), ("move", 1.0, 0.3)]
LOOP = {"arm": [("move", 1.0, 0.4), *BODY * 3, ("wait", 0.3), ("move", 0.0, 0.4)]}


def played(net, *events):
    controller = TPNController(net, SimExecutor())
    for name, at, payload in events:
        controller.signal(name, at=at, **payload)
    return controller.run()


def goals(report):
    return [tuple(round(g, 2) for g in d.symbol.goal) for d in report.dispatched]


def test_goals_follow_the_observed_value_and_the_net_waits_for_it():
    demo = perform(REACH, seed=1, jitter=0.0)
    blind = learn(demo)
    seeing = learn(demo, observe=[SHIFT])
    assert goals(played(blind)) == [(1.0, 0.5), (2.0, 0.5), (0.0, 0.0)]
    assert goals(played(seeing, ("target", 0.0, {"dx": 0.25}))) == [
        (1.25, 0.5), (2.25, 0.5), (0.25, 0.0)]
    # the observation arrives late: the task starts then, not before
    late = played(seeing, ("target", 2.0, {"dx": -1.0}))
    assert late.dispatched[0].start == 2.0
    assert goals(late)[0] == (0.0, 0.5)
    # never observed: nothing starts
    assert played(seeing).dispatched == []
    # the rules survive printing and parsing
    again = parse_net(print_net(seeing))
    assert goals(played(again, ("target", 0.0, {"dx": 0.25}))) == goals(
        played(seeing, ("target", 0.0, {"dx": 0.25})))


def test_an_expression_may_scale_and_use_several_fields():
    demo = perform(REACH, seed=1, jitter=0.0)
    net = learn(demo, observe=["seen(dx, k): arm.x0 = x0 * k + dx",
                               "seen(dx, k): arm.x1 = goal - dx"])
    assert goals(played(net, ("seen", 0.0, {"dx": 0.5, "k": 2.0}))) == [
        (2.5, 0.0), (4.5, 0.0), (0.5, -0.5)]


def test_a_loop_repeats_until_its_event_and_finishes_the_pass_under_way():
    from petrikit.analysis import deadlocks, is_bounded, reachability_graph

    demo = perform(LOOP, seed=1, jitter=0.0)
    net = learn(demo, loop_exits=["done"])
    passes = [goals(played(net, ("done", at, {}))).count((2.0,)) for at in (0.5, 2.5, 6.0)]
    assert passes == [1, 2, 5]
    for at in (0.5, 2.5, 6.0):
        assert goals(played(net, ("done", at, {})))[-1] == (0.0,)
    # bounded, and its only dead marking is the end
    assert is_bounded(net)
    graph = reachability_graph(net)
    ends = [graph.marking(s).to_dict(skip_empty=True) for s in deadlocks(graph)]
    assert [sorted(e) for e in ends] == [["P6", "stopped_done"]]
    # without the event the loop goes on: the run is cut at a time limit
    controller = TPNController(net, SimExecutor())
    controller.run(until=10.0)
    assert goals(controller.report()).count((2.0,)) >= 8      # demonstrated: 3


def test_bad_rules_are_refused_by_name():
    demo = perform(REACH, seed=1)
    with pytest.raises(ObserveError, match="write an observation as"):
        parse_observation("target dx arm.x0")
    with pytest.raises(ObserveError, match="'dz' is neither a field"):
        parse_observation("target(dx): arm.x0 = x0 + dz")
    with pytest.raises(ObserveError, match="may not be called 'd'"):
        parse_observation("target(d): arm.x0 = x0 + d")
    with pytest.raises(ObserveError, match="no component 'hand'"):
        learn(demo, observe=["target(dx): hand.x0 = x0 + dx"])
    with pytest.raises(ObserveError, match="has dimensions x0, x1, not 'y'"):
        learn(demo, observe=["target(dx): arm.y = y + dx"])
    with pytest.raises(ObserveError, match="already given by"):
        learn(demo, observe=[SHIFT, "other(dy): arm.x0 = x0 + dy"])
    with pytest.raises(ObserveError, match="already uses the event 'end_P0'"):
        learn(demo, observe=["end_P0(dx): arm.x0 = x0 + dx"])
    with pytest.raises(ObserveError, match="the field 'dx' also comes from target"):
        learn(demo, observe=[SHIFT, "other(dx): arm.x1 = x1 + dx"])
    with pytest.raises(ObserveError, match="has no loop to end"):
        learn(demo, loop_exits=["done"])
    with pytest.raises(ObserveError, match="write a loop exit as"):
        parse_loop_exit("arm=done=now")
    with pytest.raises(ObserveError, match="no component 'hand'"):
        learn(perform(LOOP, seed=1), loop_exits=["hand=done"])


def test_a_distant_event_does_not_hold_back_completions():
    demo = perform(LOOP, seed=1, jitter=0.0)
    report = played(learn(demo, loop_exits=["done"]), ("done", 6.0, {}))
    starts = [round(d.start, 2) for d in report.dispatched]
    assert starts[:3] == [0.0, 0.7, 1.3]


def test_petrikit_learn_observe_and_play_event(tmp_path, capsys):
    from petrikit.cli import main

    csv = tmp_path / "reach.csv"
    save_csv(perform(REACH, seed=1, jitter=0.0), csv)
    net = tmp_path / "reach.pn"
    assert main(["learn", str(csv), "--observe", SHIFT, "-o", str(net)]) == 0
    capsys.readouterr()
    assert main(["play", str(net), "--event", "target dx=0.5", "--json"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [round(x["goal"][0], 2) for x in lines if "goal" in x] == [1.5, 2.5, 0.5]
    assert main(["play", str(net)]) == 1
    assert "waits for the observation event(s) target" in capsys.readouterr().err
    events = tmp_path / "events.jsonl"
    events.write_text('{"time": 0.0, "event": "target", "payload": {"dx": -1.0}}\n')
    assert main(["play", str(net), "--events", str(events)]) == 0
    assert main(["play", str(net), "--event", "target"]) == 2
    assert "needs payload field(s) dx" in capsys.readouterr().err
    assert main(["play", str(net), "--event", "target dx=1 @soon"]) == 2
    assert "is not a time" in capsys.readouterr().err
    assert main(["learn", str(csv), "--observe", "target(dx): arm.q = q + dx"]) == 2
    assert "has dimensions x0, x1" in capsys.readouterr().err


def test_a_branch_of_a_merged_net_can_be_chosen_by_an_event():
    from test_merge import ornament_demos

    from petrikit.profiles.tpn.merge import learn_many

    merged = learn_many(ornament_demos(), branch_events=["arm:2.1=ornament"])
    (branch,) = merged.report["branches"]
    assert branch["branch"] == "arm:2.1"
    net = merged.net
    assert [round(g[0], 1) for g in goals(played(net))] == [1.0, 2.0, 0.0]
    assert [round(g[0], 1) for g in goals(played(net, ("ornament", 0.0, {})))] == [
        1.0, 2.0, 2.5, 2.0, 0.0]
    # too late: the branch point has passed
    assert [round(g[0], 1) for g in goals(played(net, ("ornament", 2.5, {})))] == [
        1.0, 2.0, 0.0]
    with pytest.raises(ObserveError, match=r"no such branch \(its branches: arm:2.1\)"):
        learn_many(ornament_demos(), branch_events=["arm:9.9=ornament"])
