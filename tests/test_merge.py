"""Several demonstrations merged into one task net (issue 14, part 1), on demonstrations
generated with a known truth (petrikit.worlds.scripted)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petrikit.dsl import print_net
from petrikit.io.demo import Demonstration, save_csv
from petrikit.plugins.executors.sim import SimExecutor
from petrikit.profiles.tpn.controller import TPNController
from petrikit.profiles.tpn.learn import learn
from petrikit.profiles.tpn.merge import (
    DEFAULT_GOAL_TOLERANCE,
    MergeError,
    learn_many,
    merge_streams,
)
from petrikit.symbols import Symbol
from petrikit.worlds.scripted import perform

MAIN = [("move", 1.0, 0.5), ("wait", 0.5), ("move", 2.0, 0.5), ("wait", 0.4),
        ("move", 0.0, 0.6)]
ORNAMENT = [("wait", 0.2), ("move", 2.5, 0.25), ("wait", 0.2), ("move", 2.0, 0.25)]
WITH_ORNAMENT = MAIN[:3] + ORNAMENT + MAIN[3:]
TAKEN = (1, 3)                 # the demonstrations that play the ornament


def ornament_demos(order=range(5)):
    return [perform({"arm": WITH_ORNAMENT if i in TAKEN else MAIN}, seed=i) for i in order]


MERGE_ANNOTATIONS = r", (duration_std|duration_min|duration_max|goal_std|support|" \
                    r"demonstrations) = (\([^)]*\)|[^,\n]*)"


def without_spreads(net):
    return re.sub(MERGE_ANNOTATIONS, "", print_net(net))


def played(net, policy="loop-first"):
    sim = SimExecutor()
    report = TPNController(net, sim, policy=policy).run()
    sim.close()
    return report


class BranchFirst:
    """A policy that always takes a grafted branch when it can."""

    def choose(self, net, marking, candidates, time):
        for i, c in enumerate(candidates):
            if net.transitions[c.transition].annotation("branch", None):
                return i
        return 0


def goals(report, component="arm"):
    return [round(d.symbol.goal[0], 1) for d in report.dispatched
            if d.symbol.component == component]


def test_an_ornament_taken_in_two_of_five_demonstrations_is_a_branch_with_its_support():
    merged = learn_many(ornament_demos())
    (branch,) = merged.report["branches"]
    assert branch["kept"]
    assert branch["support"] == 0.4
    assert branch["sources"] == ["demonstration 2", "demonstration 4"]
    net = merged.net
    first = [t for t in net.transitions if t.annotation("branch", None)]
    assert len(first) == 1
    assert first[0].annotation("weight") == 0.4
    rival = [t for t in net.transitions if t.trigger == first[0].trigger and t is not first[0]]
    assert [t.annotation("support") for t in rival] == [0.6]
    # the main performance leaves the ornament out, the branch plays it
    assert goals(played(net)) == [1.0, 2.0, 0.0]
    assert goals(played(net, "first")) == [1.0, 2.0, 0.0]
    assert goals(played(net, BranchFirst())) == [1.0, 2.0, 2.5, 2.0, 0.0]
    # weighted: over many seeds both happen, the ornament less often
    took = sum(2.5 in goals(played(net, __import__("petrikit.plugins", fromlist=["policy"])
                                   .policy("weighted", seed=s))) for s in range(40))
    assert 0 < took < 25


def test_the_branch_keeps_the_demonstrated_timing_of_the_ornament():
    merged = learn_many(ornament_demos())
    places = {p.name: dict(p.annotations) for p in merged.net.places}
    ornament = [a for a in places.values() if a.get("branch") and a["primitive"] == "move"]
    assert [round(a["goal"][0], 1) for a in ornament] == [2.5, 2.0]
    for a in ornament:
        assert abs(a["duration"] - 0.25) < 0.04
        assert a["support"] == 0.4
        assert a["demonstrations"] == 2
    # the main wait after the second move is the demonstrations' 0.4 s, not shortened by
    # the ornament demonstrations' 0.2 s wait before their ornament
    waits = [a for a in places.values() if a.get("primitive") == "wait" and not a.get("branch")]
    assert abs(waits[1]["duration"] - 0.4) < 0.03
    assert waits[1]["duration_min"] > 0.3


def test_branches_under_the_minimum_support_are_dropped_and_reported():
    merged = learn_many(ornament_demos(), min_support=0.5)
    (branch,) = merged.report["branches"]
    assert not branch["kept"]
    assert "support under 0.5" in branch["reason"]
    assert not any(t.annotation("branch", None) for t in merged.net.transitions)
    assert any("dropped" in line for line in merged.lines())
    assert "support under 0.5" in merged._repr_html_()


def loop_script(passes):
    body = [("wait", 0.3), ("move", 2.0, 0.3), ("wait", 0.3), ("move", 1.0, 0.3)]
    return [("move", 1.0, 0.4), *body * passes, ("wait", 0.3), ("move", 0.0, 0.4)]


def test_loops_of_three_and_four_passes_merge_into_their_mean_count():
    demos = [perform({"arm": loop_script(p)}, seed=i) for i, p in enumerate((3, 4, 4, 4, 3))]
    merged = learn_many(demos)
    (loop,) = merged.report["loops"]
    assert loop["passes"] == [3, 4, 4, 4, 3]
    assert loop["count"] == 4
    assert goals(played(merged.net)).count(2.0) == 4
    # folded (without timing jitter the passes are alike), the count place keeps the spread
    demos = [perform({"arm": loop_script(p)}, seed=i, jitter=0.0)
             for i, p in enumerate((3, 4, 4, 4, 3))]
    folded = learn_many(demos).net
    (count,) = [p for p in folded.places if p.annotation("passes_mean") is not None]
    assert (count.annotation("passes_mean"), count.annotation("passes_min"),
            count.annotation("passes_max")) == (3.6, 3, 4)
    assert goals(played(folded)).count(2.0) == 4
    # and three passes where three is the mean
    demos = [perform({"arm": loop_script(p)}, seed=i) for i, p in enumerate((3, 4, 3))]
    assert goals(played(learn_many(demos).net)).count(2.0) == 3


def test_several_noisy_demonstrations_give_durations_closer_to_the_truth():
    truth = [0.5, 0.5, 0.4, 0.5, 0.6]        # the script's move durations (no jitter)
    script = {"arm": [("move", 1.0, 0.5), ("wait", 0.5), ("move", 2.0, 0.5), ("wait", 0.4),
                      ("move", 1.0, 0.4), ("wait", 0.5), ("move", 2.0, 0.5), ("wait", 0.3),
                      ("move", 0.0, 0.6)]}
    demos = [perform(script, seed=100 + i, jitter=0.08) for i in range(8)]

    def error(net):
        moves = [dict(p.annotations)["duration"] for p in net.places
                 if dict(p.annotations).get("primitive") == "move"]
        return float(np.mean(np.abs(np.subtract(moves, truth))))

    single = [error(learn(d)) for d in demos]
    merged = error(learn_many(demos).net)
    assert merged < 0.6 * float(np.mean(single))
    assert merged < min(single) * 1.5


@settings(max_examples=12, deadline=None)
@given(order=st.permutations(range(5)))
def test_any_order_of_the_demonstrations_gives_the_same_net(order):
    reference = print_net(learn_many(ornament_demos()).net)
    assert print_net(learn_many(ornament_demos(order)).net) == reference


def test_merging_is_independent_of_the_order_of_the_demonstrations():
    forward = learn_many(ornament_demos())
    backward = learn_many(ornament_demos(order=range(4, -1, -1)))
    assert print_net(forward.net) == print_net(backward.net)
    assert print_net(learn_many(ornament_demos()).net) == print_net(forward.net)


steps = st.lists(st.tuples(st.sampled_from([0.0, 1.0, 2.0, 3.0]),
                           st.floats(0.3, 0.8), st.floats(0.15, 0.6)), min_size=1, max_size=6)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(arm=steps, grip=steps, seed=st.integers(0, 1000))
def test_merging_one_demonstration_is_learning_it_alone(arm, grip, seed):
    def script(moves):
        out = []
        last = 0.0
        for goal, duration, pause in moves:
            if goal == last:
                goal += 0.5
            out += [("move", goal, duration), ("wait", pause)]
            last = goal
        return out[:-1]

    demo = perform({"arm": script(arm), "grip": script(grip)}, seed=seed)
    try:
        alone = print_net(learn(demo))
    except Exception as err:                     # noqa: BLE001 - then merging fails too
        with pytest.raises(type(err)):
            learn_many([demo])
        return
    assert without_spreads(learn_many([demo]).net) == alone


def test_a_merged_two_component_net_is_bounded_and_ends_only_at_its_end():
    from petrikit.analysis import deadlocks, is_bounded, reachability_graph

    grip = [("wait", 0.9), ("move", 1.0, 0.4), ("wait", 0.6), ("move", 0.0, 0.4)]
    demos = [perform({"arm": WITH_ORNAMENT if i in TAKEN else MAIN, "grip": grip}, seed=i)
             for i in range(5)]
    merged = learn_many(demos)
    assert [b["kept"] for b in merged.report["branches"]] == [True]
    assert is_bounded(merged.net)
    graph = reachability_graph(merged.net)
    last = {p.name for p in merged.net.places
            if not any(a.place == p.name and a.kind == "input" for a in merged.net.arcs)}
    dead = deadlocks(graph)
    assert len(dead) == 2                     # one end for each way through the branch
    for state in dead:
        marked = set(graph.marking(state).to_dict(skip_empty=True))
        assert marked <= last, marked
    # both ways, every symbol of the gripper is carried out
    for policy in ("first", BranchFirst()):
        result = played(merged.net, policy)
        assert result.ok
        assert goals(result, "grip") == [1.0, 0.0]


def test_demonstrations_of_different_tasks_are_refused_with_a_report():
    a = perform({"arm": MAIN}, seed=1)
    b = perform({"arm": [("move", 3.0, 0.5), ("wait", 0.5), ("move", 4.0, 0.5),
                         ("wait", 0.5), ("move", 5.0, 0.5)]}, seed=2)
    with pytest.raises(MergeError, match="do not show the same task") as err:
        learn_many([a, b])
    assert "demonstration 2: move@" in str(err.value)


def test_bad_sets_of_demonstrations_are_refused_by_name():
    a = perform({"arm": MAIN}, seed=1)
    with pytest.raises(MergeError, match="no demonstrations"):
        learn_many([])
    two = perform({"arm": MAIN, "grip": MAIN}, seed=2)
    with pytest.raises(MergeError, match=r"demonstration 2 has other components.*adds grip"):
        learn_many([a, two])
    slow = perform({"arm": MAIN}, seed=3, rate=50.0)
    with pytest.raises(MergeError, match=r"sampled at 50 Hz.*100 Hz"):
        learn_many([a, slow])
    still = Demonstration(a.times, {"arm": np.zeros_like(a.components["arm"])}, a.dimensions)
    with pytest.raises(MergeError, match="demonstration 2 is empty: no component moves"):
        learn_many([a, still])
    with pytest.raises(MergeError, match="demonstration 2 is empty: it has 1 samples"):
        learn_many([a, Demonstration(a.times[:1], {"arm": a.components["arm"][:1]},
                                     a.dimensions)])
    broken = a.components["arm"].copy()
    broken[50, 0] = np.nan
    with pytest.raises(MergeError, match="demonstration 2: component 'arm': sample 50"):
        learn_many([a, Demonstration(a.times, {"arm": broken}, a.dimensions)])
    streams = {"arm": [Symbol("arm", "move", float("nan"), 0.0, 1.0)]}
    with pytest.raises(MergeError, match="demonstration 1: component 'arm' has a goal that "
                                         "is not a number"):
        merge_streams([streams])
    with pytest.raises(MergeError, match="goal tolerance is given for hand"):
        learn_many([a, a], goal_tolerance={"hand": 0.1})


def test_petrikit_learn_merges_several_files(tmp_path, capsys):
    from petrikit.cli import main

    paths = []
    for i, demo in enumerate(ornament_demos()):
        paths.append(str(tmp_path / f"take{i + 1}.csv"))
        save_csv(demo, paths[-1])
    out = tmp_path / "task.pn"
    assert main(["learn", *paths, "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "5 demonstrations merged" in err
    assert "support 0.40" in err
    assert "kept" in err
    assert 'branch = "arm:' in out.read_text()
    assert main(["play", str(out), "--policy", "first"]) == 0
    capsys.readouterr()
    assert main(["learn", *paths, "--min-support", "0.5", "--json"]) == 0
    import json

    data = json.loads(capsys.readouterr().out)
    assert data["merge"]["branches"][0]["kept"] is False
    assert main(["learn", *paths, "--goal-tolerance", "arm=x"]) == 2
    assert "--goal-tolerance" in capsys.readouterr().err
    assert main(["learn", paths[0], str(tmp_path / "a.mid")]) == 2
    assert "different kinds" in capsys.readouterr().err


def test_midi_performances_merge_too(tmp_path, capsys):
    from petrikit.cli import main
    from petrikit.io.midi import write_midi

    melody = [(60, 0.0, 0.4), (62, 0.5, 0.9), (64, 1.0, 1.4), (60, 1.5, 1.9)]
    files = []
    for i, shift in enumerate((0.0, 0.03, -0.02)):
        files.append(str(tmp_path / f"take{i}.mid"))
        write_midi(files[-1], [(n, a + shift * k, b + shift * k)
                               for k, (n, a, b) in enumerate(melody)])
    assert main(["learn", *files, "--option", 'groups={"hand": [60, 62, 64]}', "-o",
                 str(tmp_path / "m.pn")]) == 0
    assert "3 demonstrations merged" in capsys.readouterr().err


def test_the_shipped_takes_merge_into_one_net_with_the_ornament_as_a_branch(tmp_path, capsys):
    import pathlib

    from petrikit.cli import main

    takes = sorted(str(p) for p in (pathlib.Path(__file__).parent.parent / "examples"
                                    / "ornament").glob("take*.csv"))
    assert len(takes) == 5
    assert main(["learn", *takes, "-o", str(tmp_path / "merged.pn")]) == 0
    err = capsys.readouterr().err
    assert "support 0.40" in err
    assert main(["play", str(tmp_path / "merged.pn"), "--policy", "weighted", "--seed",
                 "1"]) == 0
    assert "7 of 7 execution symbols" in capsys.readouterr().out


def test_a_branch_at_a_loop_makes_the_merge_keep_the_loop_unfolded():
    body = [("wait", 0.3), ("move", 2.0, 0.3), ("wait", 0.3), ("move", 1.0, 0.3)]
    plain = [("move", 1.0, 0.4), *body * 3, ("wait", 0.3), ("move", 0.0, 0.4)]
    fancy = [*plain[:-2], ("wait", 0.2), ("move", 3.0, 0.3), *plain[-2:]]
    demos = [perform({"arm": fancy if i in TAKEN else plain}, seed=i, jitter=0.0)
             for i in range(5)]
    merged = learn_many(demos)
    assert merged.report["folded"] is False
    assert "loops not folded" in merged.lines()[0]
    assert merged.report["loops"] == [{"component": "arm", "passes": [3] * 5, "count": 3}]
    assert [round(g) for g in goals(played(merged.net))] == [1, 2, 1, 2, 1, 2, 1, 0]
    assert [round(g) for g in goals(played(merged.net, BranchFirst()))][-2:] == [3, 0]


def _compress_reference(labels):
    """compress_loops' rule, tried at every length (cubic, for the test only)."""
    out, i, n = [], 0, len(labels)
    while i < n:
        best = None
        for length in range(2, (n - i) // 2 + 1):
            body = labels[i:i + length]
            if any(length % q == 0 and body == body[:q] * (length // q)
                   for q in range(1, length)):
                continue
            passes = 1
            while labels[i + passes * length:i + (passes + 1) * length] == body:
                passes += 1
            if passes > 1 and (best is None or (passes * length, -length) > best):
                best = (passes * length, -length)
        if best is None:
            out.append((labels[i], 1))
            i += 1
        else:
            out.append((("loop", tuple(labels[i:i - best[1]])), best[0] // -best[1]))
            i += best[0]
    return out


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 3), max_size=40), st.lists(st.integers(0, 3), max_size=40))
def test_loop_compression_and_alignment_lengths_match_their_plain_definitions(a, b):
    from petrikit.profiles.tpn.align import _lcs_pairs, compress_loops, lcs_length

    assert lcs_length(a, b) == len(_lcs_pairs(a, b))
    units = compress_loops([(x, Symbol("c", "move", float(x), k, k + 1.0))
                            for k, x in enumerate(a)])
    assert [(u.label, u.passes) for u in units] == _compress_reference(a)


def test_many_evenly_spread_targets_stay_distinct_symbols_by_default():
    targets = [float(k) for k in range(12)]
    script = {"arm": [step for g in targets + targets[::-1]
                      for step in (("move", g, 0.3), ("wait", 0.2))][:-1]}
    demos = [perform(script, seed=s) for s in range(3)]
    merged = learn_many(demos)
    info = merged.report["components"]["arm"]
    assert info["symbols"] == 12
    # a tenth of the range (1.1) would have chained them all into one
    assert info["goal_tolerance"] < 1.0 < DEFAULT_GOAL_TOLERANCE * 11


def test_a_loop_that_swallows_a_pass_others_end_otherwise_is_aligned_move_by_move():
    """Three recordings press and release four times, resting half-way after the last
    press; two release the last press straight to rest, so their loop has four passes
    and the others' three and a tail.  As loop units, one of four lines up (the merge
    refused ten keyboard recordings this way); move by move, eight of nine do."""
    press = [("move", 1.0, 0.2), ("wait", 0.3), ("move", 0.0, 0.2), ("wait", 0.3)]
    tail = [("move", 1.0, 0.2), ("wait", 0.3), ("move", 0.4, 0.15), ("wait", 0.3),
            ("move", 0.0, 0.15)]
    halfway = press * 3 + tail
    straight = press * 4
    demos = [perform({"arm": halfway if i < 3 else straight[:-1]}, seed=i, jitter=0.01)
             for i in range(5)]
    merged = learn_many(demos)
    arm = merged.report["components"]["arm"]
    assert arm["aligned"] == 8
    # the main path rests half-way (three of five); straight to rest is the branch
    assert [(b["path"], b["support"]) for b in merged.report["branches"]] == [("", 0.4)]
    assert merged.report["loops"] == []
    with pytest.raises(MergeError, match="do not show the same task"):
        learn_many(demos[:3] + [perform({"arm": [("move", 0.4, 0.3)] * 1}, seed=9)] * 2)
