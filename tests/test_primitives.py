"""Dynamic Movement Primitives (issue 14, part 2): learned from a curved demonstrated
move, stored with the net, run by the executors toward the demonstrated goal or another."""

from __future__ import annotations

import numpy as np
import pytest

from petrikit.dsl import parse_net, print_net
from petrikit.errors import PrimitiveError, RunnerError
from petrikit.plugins.executors.sim import SimExecutor, SimOptions
from petrikit.primitives import Shape, average, fit, rms, rollout, straight
from petrikit.profiles.tpn.controller import TPNController
from petrikit.profiles.tpn.learn import learn, segment_shape
from petrikit.worlds.scripted import perform

BOW = {"arm": [("move", (1.0, 0.0), 0.8, (0.0, 0.25)), ("wait", 0.5),
               ("move", (0.0, 0.0), 0.6)]}


def first_move(net):
    return next(dict(p.annotations) for p in net.places
                if dict(p.annotations).get("primitive") == "move")


def segment_of(demo, info):
    inside = (demo.times >= info["start"] - 1e-9) & (demo.times <= info["end"] + 1e-9)
    return demo.components["arm"][inside]


def test_a_dmp_reproduces_a_curved_move_that_a_straight_move_cannot():
    demo = perform(BOW, seed=3, jitter=0.0)
    info = first_move(learn(demo, dmp=True))
    shape = Shape.from_annotations(info)
    seg = segment_of(demo, info)
    a, b, n = seg[0], seg[-1], len(seg)
    _, path = rollout(shape, start=a, goal=b, duration=info["duration"])
    assert rms(path, seg) < 0.03
    assert rms(straight(a, b, n), seg) > 0.15
    # toward a shifted goal: the demonstrated bow, moved to end there
    for shift in ((0.3, 0.0), (-0.3, 0.1)):
        goal = b + np.asarray(shift)
        u = np.linspace(0.0, 1.0, n)[:, None]
        wanted = a + u * (goal - a) + (seg - (a + u * (b - a)))
        _, moved = rollout(shape, start=a, goal=goal, duration=info["duration"])
        assert np.allclose(moved[-1], goal)
        assert rms(moved, wanted) < 0.5 * rms(straight(a, goal, n), wanted)


def test_a_dmp_run_faster_keeps_its_shape():
    t = np.linspace(0.0, 1.0, 101)
    curve = np.stack([t, 0.3 * np.sin(np.pi * t)], axis=1)
    shape = fit(t, curve)
    _, slow = rollout(shape, start=curve[0], goal=curve[-1], duration=1.0)
    quick_times, quick = rollout(shape, start=curve[0], goal=curve[-1], duration=0.25)
    assert quick_times[-1] == pytest.approx(0.25, abs=0.002)
    assert rms(quick, slow) < 0.01


def test_shapes_round_trip_through_the_dsl_and_pnml(tmp_path):
    from petrikit.io.pnml import load_pnml, save_pnml

    net = learn(perform(BOW, seed=3), dmp=True)
    shape = Shape.from_annotations(first_move(net))
    again = parse_net(print_net(net))
    assert Shape.from_annotations(first_move(again)) == shape
    save_pnml(net, tmp_path / "task.pnml")
    assert Shape.from_annotations(first_move(load_pnml(tmp_path / "task.pnml"))) == shape


def test_merged_demonstrations_store_the_mean_of_their_shapes():
    from petrikit.profiles.tpn.merge import learn_many

    demos = [perform(BOW, seed=s) for s in (1, 2, 3)]
    merged = Shape.from_annotations(first_move(learn_many(demos, dmp=True).net))
    alone = [Shape.from_annotations(first_move(learn(d, dmp=True))) for d in demos]
    assert merged == average(alone)
    assert merged != alone[0]


def test_the_sim_executor_runs_the_shape_and_straight_moves_where_told():
    net = learn(perform(BOW, seed=3, jitter=0.0), dmp=True)
    paths = {}
    for kind in ("dmp", "straight"):
        sim = SimExecutor(SimOptions.model_validate({"primitives": kind}))
        TPNController(net, sim).run()
        t, y = sim.path("arm")
        paths[kind] = (t, y)
    # half-way through the first move: the bow is up at about 0.25, the line at 0
    t, y = paths["dmp"]
    middle = y[np.searchsorted(t, 0.4)]
    assert 0.15 < middle[1] < 0.35
    t, y = paths["straight"]
    assert abs(y[np.searchsorted(t, 0.4)][1]) < 0.01
    # without a stored shape both are straight
    sim = SimExecutor()
    TPNController(learn(perform(BOW, seed=3, jitter=0.0)), sim).run()
    t, y = sim.path("arm")
    assert abs(y[np.searchsorted(t, 0.4)][1]) < 0.01


def test_a_malformed_shape_is_refused_naming_the_place():
    text = print_net(learn(perform(BOW, seed=3), dmp=True))
    broken = text.replace("dmp_weights = (", "dmp_weights = (1.0, ", 1)
    with pytest.raises(RunnerError, match=r"place 'P0'.*dmp_weights has 21 numbers"):
        TPNController(parse_net(broken), SimExecutor())
    with pytest.raises(PrimitiveError, match="at least 5 samples"):
        fit([0.0, 0.1], [[0.0], [1.0]])
    with pytest.raises(PrimitiveError, match="positive duration"):
        rollout(Shape(((0.0,) * 10,), (0.0,)), start=[0.0], goal=[1.0], duration=0.0)


def test_a_segment_too_short_for_a_shape_gets_none():
    demo = perform(BOW, seed=3)
    from petrikit.symbols import Symbol

    assert segment_shape(demo, Symbol("arm", "move", (1.0, 0.0), 0.5, 0.52)) is None


def test_the_physics_robot_plays_the_melody_with_learned_shapes():
    pytest.importorskip("mujoco")
    from petrikit.demos.keyboard_physics import play_physics
    from petrikit.worlds.keyboard_teacher import MELODY, record_demonstration

    rec = record_demonstration(seed=5)
    net = learn(rec.demonstration, options={"min_wait": 0.05}, dmp=True)
    run = play_physics(net, rec.demonstration, speed=1.0)
    assert "".join(e.key[0] for e in run.events if e.kind == "on") == "".join(MELODY)
    kinds = {type(m).__name__ for _, m in run.robot.moves}
    assert "SampledMove" in kinds


def test_petrikit_learn_dmp(tmp_path, capsys):
    from petrikit.cli import main
    from petrikit.io.demo import save_csv

    save_csv(perform(BOW, seed=3), tmp_path / "bow.csv")
    assert main(["learn", str(tmp_path / "bow.csv"), "--dmp", "-o",
                 str(tmp_path / "bow.pn")]) == 0
    assert "dmp_weights" in (tmp_path / "bow.pn").read_text()
    assert main(["play", str(tmp_path / "bow.pn")]) == 0
    assert main(["learn", str(tmp_path / "a.mid"), "--dmp"]) == 2
    assert "no trajectories" in capsys.readouterr().err


@pytest.mark.parametrize("wrong", ['"text", ', "(1.0, 2.0), ", "true, "])
def test_a_shape_holding_text_or_tuples_is_refused_naming_the_place(wrong):
    text = print_net(learn(perform(BOW, seed=3), dmp=True))
    broken = text.replace("dmp_weights = (", f"dmp_weights = ({wrong}", 1)
    with pytest.raises(RunnerError, match=r"place 'P0'.*numbers only"):
        TPNController(parse_net(broken), SimExecutor())
