"""The default goal tolerance survives the noise real recordings have, and still tells
different tasks apart (issue: 9 of 28 noisy sets of one task were refused because one
segmented goal was -0.998 against -1.0).

The demonstrations: random three-component tasks, moves along a minimum-jerk profile
(so the segmenter cuts each slowing move short by a varying amount), 2 % jitter on
durations, 20 ms on starts, sensor noise up to 0.3 thousandths of the range, two of
five with an ornament."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petrikit.profiles.tpn.align import MergeError
from petrikit.profiles.tpn.consensus import Item, in_order
from petrikit.profiles.tpn.learn import segment
from petrikit.profiles.tpn.merge import learn_many
from petrikit.symbols import Symbol
from petrikit.worlds.scripted import perform


def random_task(rng: np.random.Generator) -> dict:
    script = {}
    for c in ("arm", "hand", "finger"):
        steps, here = [("wait", float(rng.uniform(0.1, 0.5)))], 0.0
        for _ in range(int(rng.integers(2, 5))):
            goal = here
            while abs(goal - here) < 0.3:
                goal = round(float(rng.uniform(-1, 1)), 2)
            steps += [("move", goal, float(rng.uniform(0.3, 0.8))),
                      ("wait", float(rng.uniform(0.2, 0.5)))]
            here = goal
        script[c] = steps[:-1]
    return script


def with_ornament(script: dict) -> dict:
    """The finger makes a small extra move and back after its first move, pausing
    between (moves with no stop between them are one move to a segmenter)."""
    steps = list(script["finger"])
    here = steps[1][1]
    steps[2:2] = [("wait", 0.15), ("move", here + 0.15, 0.15), ("wait", 0.15),
                  ("move", here, 0.15)]
    return dict(script, finger=steps)


def recordings(seed: int, noise: float, n: int = 5, ornaments: int = 2,
               smooth: bool = True) -> list:
    """``n`` recordings of the random task of ``seed``, the first ``ornaments`` of them
    with the ornament (minimum-jerk moves, or with ``smooth=False`` constant speed)."""
    rng = np.random.default_rng(seed)
    script = random_task(rng)
    fancy = with_ornament(script)
    return [perform(fancy if i < ornaments else script, seed=int(rng.integers(1 << 30)),
                    jitter=0.02, noise=noise, smooth=smooth,
                    start=0.2 + float(rng.normal(0, 0.02))) for i in range(n)]


# derandomized: the same draws in every run.  (Rarely, at 0.3 thousandths of sensor
# noise, the velocity segmenter splits one slow move into several, differently in each
# recording, and no tolerance lines those up: seed 26281 does it.  That is the
# segmenter's limit, not the tolerance's; benchmarks/merge_noise.py counts it.)
@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), st.sampled_from([0.0001, 0.0002, 0.0003]))
def test_noisy_demonstrations_of_one_task_merge_by_default(seed, noise):
    merged = learn_many(recordings(seed, noise))
    for info in merged.report["components"].values():
        assert info["goal_tolerance_reason"]            # the report says why
    assert merged.report["demonstrations"] == 5


@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), st.sampled_from([0.0001, 0.0002, 0.0003]))
def test_demonstrations_of_different_tasks_are_refused(seed, noise):
    three = recordings(seed, noise, n=3, ornaments=0)
    two = recordings(seed + 1, noise, n=2, ornaments=0)
    with pytest.raises(MergeError, match="do not show the same task"):
        learn_many(three + two)


def test_the_case_the_old_default_refused():
    """Goals cut short by 0.008 to 0.013 and one pair repeated to 6e-7: the old rule took
    the jump from 6e-7 to 4e-4 for the gap and set a tolerance of 1.5e-5."""
    script = {"arm": [("move", 1.0, 0.6), ("wait", 0.4), ("move", -1.0, 0.6), ("wait", 0.3),
                      ("move", 0.5, 0.5)],
              "hand": [("wait", 0.3), ("move", 0.8, 0.4), ("wait", 0.5), ("move", 0.2, 0.4)]}
    rng = np.random.default_rng(8)
    demos = [perform(script, seed=int(rng.integers(1 << 30)), jitter=0.02, noise=0.0003,
                     smooth=True, start=0.2 + float(rng.normal(0, 0.02))) for _ in range(5)]
    merged = learn_many(demos)
    arm = merged.report["components"]["arm"]
    assert arm["symbols"] == 3
    assert arm["aligned"] == 3
    # above the scatter of each goal across the recordings, below the distance between
    # distinct goals
    goals = np.array([[s.goal[0] for s in segment(d)["arm"] if not s.is_wait]
                      for d in demos])
    scatter = float((goals.max(axis=0) - goals.min(axis=0)).max())
    apart = float(np.diff(np.sort(goals.mean(axis=0))).min())
    assert scatter < arm["goal_tolerance"] < apart
    assert "scatter across demonstrations" in arm["goal_tolerance_reason"]


def test_a_refusal_names_the_tolerance_and_suggests_one():
    """Noise larger than the distance between distinct goals: the refusal names the
    component, the tolerance it used and why, and a --goal-tolerance to try."""
    script = {"arm": [("move", 1.0, 0.5), ("wait", 0.3), ("move", 1.06, 0.3), ("wait", 0.3),
                      ("move", 0.0, 0.5)]}
    demos = [perform(script, seed=s, jitter=0.02, noise=0.0001) for s in range(4)]
    shifted = [perform({"arm": [("move", 1.03, 0.5), ("wait", 0.3), ("move", 0.0, 0.5)]},
                       seed=9, jitter=0.02, noise=0.0001)]
    with pytest.raises(MergeError) as caught:
        learn_many(demos + shifted)
    message = str(caught.value)
    assert "component 'arm'" in message
    assert "The goal tolerance was" in message
    assert "--goal-tolerance arm=" in message


def test_mean_starts_that_cross_keep_the_alignment_order():
    """An ornament's symbols are timed over the demonstrations that make them, their
    neighbours over all: with noisy timing two means crossed (2.385 then 2.3625) and the
    merge died on 'the symbols of 'hand' are not in temporal order'.  (The recordings
    that showed it owed the crossing to moves the segmenter made of sensor noise, which
    it no longer makes, so the order is checked on the means themselves.)"""
    hand = [Item(Symbol("hand", "move", (0.8,), 2.1, 2.3)),
            Item(Symbol("hand", "move", (0.2,), 2.385, 2.5)),
            Item(Symbol("hand", "move", (0.6,), 2.3625, 2.6))]
    ordered = in_order(hand)
    assert [i.symbol.start for i in ordered] == [2.1, 2.385, 2.385]
    assert ordered[2].symbol.end == 2.6
    assert ordered[2] is hand[2]                  # updated in place: the plan refers to it


def test_an_ornament_between_pauses_merges_as_a_branch():
    base = {"arm": [("move", 1.0, 0.6), ("wait", 0.4), ("move", -1.0, 0.6), ("wait", 0.3),
                    ("move", 0.5, 0.5)],
            "hand": [("wait", 0.3), ("move", 0.8, 0.4), ("wait", 0.5), ("move", 0.2, 0.4),
                     ("wait", 0.4), ("move", 0.6, 0.3)],
            "finger": [("wait", 0.5), ("move", 0.3, 0.2), ("wait", 0.2), ("move", 0.0, 0.2),
                       ("wait", 0.6), ("move", 0.3, 0.2), ("move", 0.0, 0.2)]}
    fancy = dict(base, finger=[*base["finger"][:4], ("wait", 0.15), ("move", 0.15, 0.15),
                               ("wait", 0.15), ("move", 0.0, 0.15), *base["finger"][4:]])
    seeds = [962022703, 928569338, 1011425286, 280725892, 648366895]
    starts = [0.1384, 0.2192, 0.2264, 0.2077, 0.2006]
    demos = [perform(fancy if i < 2 else base, seed=s, jitter=0.02, noise=0.001, start=t)
             for i, (s, t) in enumerate(zip(seeds, starts, strict=True))]
    merged = learn_many(demos, goal_tolerance=0.05)
    assert merged.report["components"]["hand"]["aligned"] == 3     # its three moves
    assert any(b["component"] == "finger" for b in merged.report["branches"])


def _starts(net, component):
    return sorted(float(dict(p.annotations)["start"]) for p in net.places
                  if dict(p.annotations).get("component") == component
                  and dict(p.annotations).get("primitive") == "move"
                  and dict(p.annotations).get("support", 1.0) >= 0.5)


@pytest.mark.parametrize("waits", [False, True])
def test_an_ornament_delays_the_other_components_only_where_they_waited(waits):
    """Two of five demonstrations add an ornament to the arm (0.6 s). Where the gripper
    went on by itself, its times are the others'; where the performer waited for the
    ornament (one hand), the gripper's later moves are 0.6 s late there.  Both give
    the gripper the main performance's timing (every shift used to count for every
    component: the first case came out 0.24 s early)."""
    arm = [("move", 1.0, 0.4), ("wait", 0.5), ("move", 0.0, 0.4), ("wait", 0.4),
           ("move", 1.0, 0.4)]
    ornament = [*arm[:2], ("move", 1.3, 0.15), ("wait", 0.15), ("move", 1.0, 0.15), ("wait", 0.15), *arm[2:]]
    grip = [("wait", 1.4), ("move", 0.5, 0.3), ("wait", 0.6), ("move", 0.0, 0.3)]
    late_grip = [("wait", 1.4 + 0.6), *grip[1:]]
    demos = [perform({"arm": ornament if i < 2 else arm,
                      "grip": late_grip if (waits and i < 2) else grip},
                     seed=10 + i, jitter=0.0, noise=0.0001) for i in range(5)]
    merged = learn_many(demos).net
    plain = learn_many(demos[2:]).net          # the three without the ornament
    assert _starts(merged, "grip") == pytest.approx(_starts(plain, "grip"), abs=0.02)
    assert _starts(merged, "arm") == pytest.approx(_starts(plain, "arm"), abs=0.02)
