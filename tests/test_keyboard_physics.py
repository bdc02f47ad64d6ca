"""The MuJoCo keyboard world: the invariants of its physics, not the numbers of a run."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from petrikit.errors import MissingExtraError, WorldError

pytest.importorskip("mujoco")

from petrikit.worlds.keyboard_physics import COMPONENTS, KeyboardWorld
from petrikit.worlds.keyboard_scene import KeyboardScene

KP = np.array([2000.0, 2000.0, 0.5, 0.5, 0.5])
KD = np.array([100.0, 80.0, 0.02, 0.02, 0.02])


def hold(world, target, steps):
    """Joint PD with gravity compensation towards ``target`` for ``steps`` steps."""
    fired = []
    for _ in range(steps):
        world.command(KP * (np.asarray(target) - world.positions()) - KD * world.velocities()
                      + world.gravity_load())
        fired += world.step(1)
    return fired


def test_a_key_registers_only_past_its_switch_threshold():
    world = KeyboardWorld()
    rest = [world.scene.hand_x(0), 0.05, 0, 0, 0]       # hand lifted well clear
    on, off = world.scene.switch_angles
    e4 = [k.name for k in world.keys].index("E4")
    dof = world._key_v[e4]
    # a torque that holds the key at about half its travel: no switch
    assert hold(world, rest, 300) == []
    for torque in np.linspace(0, 0.05, 400):
        world.data.qfrc_applied[dof] = torque
        assert hold(world, rest, 1) == []
    assert 0 < world.key_angles()[e4] < on
    # pushed on slowly: note-on the step the angle passes the threshold, not before
    before = world.key_angles()[e4]
    fired = []
    for torque in np.linspace(0.05, 0.12, 700):
        world.data.qfrc_applied[dof] = torque
        before = world.key_angles()[e4]
        fired = hold(world, rest, 1)
        if fired:
            break
    assert [(e.key, e.kind, e.note) for e in fired] == [("E4", "on", 64)]
    assert before < on <= world.key_angles()[e4]
    # released: note-off once it comes back above the release angle
    world.data.qfrc_applied[dof] = 0.0
    fired = hold(world, rest, 300)
    assert [(e.key, e.kind) for e in fired] == [("E4", "off")]
    assert world.key_angles()[e4] < off


def test_a_finger_press_plays_the_key_under_it_and_a_weak_one_does_not():
    world = KeyboardWorld()
    over_c = [world.scene.hand_x(0), 0.0, 0.0, 0.0, 0.0]
    hold(world, over_c, 300)
    assert hold(world, [*over_c[:3], 0.6, 0.0], 400)[0].key == "D4"   # finger 2
    hold(world, over_c, 300)
    weak = KeyboardWorld(KeyboardScene(finger_torque=0.01))   # cannot beat the spring
    hold(weak, over_c, 300)
    assert hold(weak, [*over_c[:3], 0.6, 0.0], 400) == []


def test_the_same_commands_give_the_same_midi_and_samples():
    def run():
        world = KeyboardWorld()
        rng = np.random.default_rng(7)
        target = np.array([world.scene.hand_x(1), 0.0, 0.0, 0.0, 0.0])
        for _ in range(6):
            target[2:] = rng.uniform(-0.1, 0.7, size=3)
            hold(world, target, 150)
        return world.events, world.samples

    events, samples = run()
    assert events                               # the random presses played something
    assert (events, samples) == run()


def test_an_unstable_simulation_stops_naming_the_component_and_keeps_the_recording():
    world = KeyboardWorld()
    hold(world, [world.scene.hand_x(0), 0.0, 0.0, 0.6, 0.0], 400)
    kept = list(world.events)
    assert kept
    world.data.qvel[world._component_v[COMPONENTS.index("finger3")]] = np.nan
    with pytest.raises(WorldError, match=r"unstable at t = 0\.40\d s: finger3"):
        world.step(1)
    assert world.events == kept
    assert world.samples


def test_a_key_pushed_through_its_stop_is_an_error():
    world = KeyboardWorld()
    world.data.qfrc_applied[world._key_v[0]] = 500.0
    with pytest.raises(WorldError, match="key C4 went through its end stop at t = "):
        world.step(50)


def test_a_bad_command_is_refused_by_shape():
    with pytest.raises(WorldError, match="5 values expected"):
        KeyboardWorld().command([1.0, 2.0])


def test_without_mujoco_the_error_names_the_extra_and_the_fallback(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)     # what an uninstalled module does
    with pytest.raises(MissingExtraError,
                       match=r"'mujoco' package.*petrikit\[robot\]") as err:
        KeyboardWorld()
    assert "--world kinematic" in str(err.value)
    assert err.value.extra == "robot"


def test_the_keyboard_offset_shifts_the_keys_under_the_hand():
    plain, shifted = KeyboardScene(), KeyboardScene(offset=1.0)
    assert [k.x for k in shifted.keys] == pytest.approx(
        [k.x + plain.pitch for k in plain.keys])
    world = KeyboardWorld(shifted)
    over_c = [plain.hand_x(0), 0.0, 0.0, 0.0, 0.0]
    hold(world, over_c, 300)
    # finger 2 was over D4; with the keyboard one key to the right it is over C4
    assert hold(world, [*over_c[:3], 0.6, 0.0], 400)[0].key == "C4"


def test_the_trapezoid_reaches_its_goal_with_a_continuous_speed():
    from petrikit.worlds.keyboard_control import Trapezoid

    move = Trapezoid(0.2, -0.1, 0.4)
    ts = np.linspace(-0.1, 0.5, 601)
    pos, vel = np.array([move.at(t) for t in ts]).T
    assert pos[0] == 0.2
    assert pos[-1] == -0.1
    assert np.all(np.diff(pos) <= 1e-12)                  # monotone towards the goal
    assert np.max(np.abs(np.diff(vel))) < 0.02            # no jump in speed
    assert vel.min() == pytest.approx(-0.3 / (0.4 * 0.75), rel=1e-3)   # the cruise speed
    with pytest.raises(ValueError, match="duration"):
        Trapezoid(0, 1, float("nan"))


def _track(controller, world, axis, moves):
    """Follow trapezoids on one axis, the others held; the largest tracking error."""
    from petrikit.worlds.keyboard_control import Trapezoid

    goal = world.positions()
    goal[1] = 0.03
    worst = 0.0
    for start, end, duration in moves:
        move = Trapezoid(start, end, duration)
        for k in range(int(duration / world.scene.timestep) + 200):
            p, v = move.at(k * world.scene.timestep)
            target, speed = goal.copy(), np.zeros(5)
            target[axis], speed[axis] = p, v
            world.command(controller(world, target, speed))
            world.step()
            worst = max(worst, abs(world.positions()[axis] - p))
    return worst


def test_a_stiffer_impedance_controller_tracks_the_set_point_more_closely():
    from petrikit.worlds.keyboard_control import Impedance

    moves = [(0.0, 0.07, 0.3), (0.07, 0.02, 0.2)]
    errors = {}
    for stiffness in (1000.0, 4000.0):
        world = KeyboardWorld()
        errors[stiffness] = _track(Impedance(stiffness), world, 0, moves)
    assert errors[4000.0] < errors[1000.0]
    assert errors[4000.0] < 0.01                           # within a key's width


def test_a_tracked_finger_settles_at_its_goal_after_its_move():
    from petrikit.worlds.keyboard_control import JointPID, Trapezoid, settled

    world = KeyboardWorld()
    pid = JointPID()
    hold_at = world.positions()
    hold_at[1] = 0.03                                    # lifted: the finger meets no key
    move = Trapezoid(0.0, 0.5, 0.15)
    done_at = None
    for k in range(600):
        p, v = move.at(k * world.scene.timestep)
        target, speed = hold_at.copy(), np.zeros(5)
        target[2], speed[2] = p, v
        world.command(pid(world, target, speed))
        world.step()
        if done_at is None and k * world.scene.timestep >= 0.15 and \
                settled(world, 2, 0.5, tolerance=0.02, speed=0.5):
            done_at = world.time
    assert done_at is not None
    assert 0.15 <= done_at < 0.4                         # a measured delay, not a drawn one


def test_a_finger_that_arrives_slowly_presses_later_and_softer():
    from petrikit.worlds.keyboard_control import JointPID, Trapezoid

    def press(duration):
        world = KeyboardWorld()
        pid = JointPID()
        start = world.positions()
        start[0] = world.scene.hand_x(0)
        world.place(start)
        move = Trapezoid(0.0, 0.55, duration)
        for k in range(700):
            target, speed = start.copy(), np.zeros(5)
            target[3], speed[3] = move.at(k * world.scene.timestep)
            world.command(pid(world, target, speed))
            if world.step():
                return world.events[0]
        raise AssertionError("no note")

    quick, slow = press(0.08), press(0.2)
    assert (quick.key, slow.key) == ("D4", "D4")
    assert quick.time < slow.time
    assert quick.velocity > slow.velocity


def test_the_teacher_records_trajectories_and_the_keys_midi(tmp_path):
    from petrikit.cli import main
    from petrikit.io.demo import load_csv
    from petrikit.worlds.keyboard_teacher import MELODY, record_demonstration

    rec = record_demonstration(seed=3)
    ons = [e for e in rec.events if e.kind == "on"]
    assert [e.key[0] for e in ons] == list(MELODY)
    assert len(rec.events) == 28                         # every note on and off
    assert np.allclose(np.diff(rec.demonstration.times), 0.01)      # 100 Hz
    csv, mid = rec.write(tmp_path / "a")
    again = record_demonstration(seed=3).write(tmp_path / "b")
    assert csv.read_bytes() == again[0].read_bytes()
    assert mid.read_bytes() == again[1].read_bytes()
    other = record_demonstration(seed=4).write(tmp_path / "c")
    assert mid.read_bytes() != other[1].read_bytes()
    back = load_csv(csv)
    assert np.array_equal(back.components["arm"], rec.demonstration.components["arm"])
    assert main(["learn", str(csv), "-o", str(tmp_path / "task.pn")]) == 0
    assert "transition" in (tmp_path / "task.pn").read_text()


def test_the_arm_presses_the_thesiss_events_9_19_and_25_and_the_net_learns_it():
    """In the thesis's passage the pressing force at events 9, 19 and 25 was "fully
    supplied by the arm" (section 5.4); ours had the fingers make every press."""
    from petrikit.profiles.tpn.learn import learn
    from petrikit.worlds.keyboard_teacher import record_demonstration

    rec = record_demonstration(seed=5)
    by = [e.by for e in rec.events]
    assert [k + 1 for k, b in enumerate(by) if b == "arm"] == [9, 10, 19, 20, 25, 26]
    assert set(by) - {"arm"} == {"finger1", "finger2", "finger3"}
    net = learn(rec.demonstration)
    lowered = [p for p in net.places if dict(p.annotations).get("component") == "arm"
               and dict(p.annotations).get("primitive") == "move"
               and dict(p.annotations)["goal"][1] < -0.005]     # the hand lowered 13 mm
    assert len(lowered) == 3


@pytest.mark.parametrize("seed", [11, 12, 14])
def test_every_arm_press_sounds_whatever_the_timing_jitter(seed):
    """In these seeds a finger's hold for an arm press was planned before its last
    release began; the set-point follows the move begun last, so the finger went to
    rest, and the arm's press (the C, or the last E) did not sound."""
    from petrikit.worlds.keyboard_teacher import MELODY, record_demonstration

    rec = record_demonstration(seed=seed)
    ons = [e for e in rec.events if e.kind == "on"]
    assert [e.key[0] for e in ons] == list(MELODY)
    assert [k for k, e in enumerate(ons) if e.by == "arm"] == [4, 9, 12]


def test_the_physics_executor_is_registered_through_the_entry_point_group():
    from petrikit.plugins import registry
    from petrikit.worlds.keyboard_robot import KeyboardRobot

    robot = registry().create("executor", "keyboard-physics", {"keyboard_offset": 1})
    assert isinstance(robot, KeyboardRobot)
    assert robot.world.scene.offset == 1.0


def test_a_symbol_for_a_component_the_robot_lacks_fails_with_its_name():
    from petrikit.symbols import ExecSymbol
    from petrikit.worlds.keyboard_robot import KeyboardRobot

    robot = KeyboardRobot()
    got = []
    robot.bind(got.append)
    robot.start(ExecSymbol(1, "elbow", "move", (0.1,), 0.2))
    robot.start(ExecSymbol(2, "arm", "move", (0.1,), 0.2))
    assert [c.status for c in got] == ["failed", "failed"]
    assert "no component 'elbow'" in got[0].detail
    assert "2 values expected" in got[1].detail


def test_the_learned_net_plays_the_melody_on_the_simulated_robot_with_measured_delays():
    from petrikit.demos.keyboard_physics import play_physics
    from petrikit.profiles.tpn.learn import learn
    from petrikit.worlds.keyboard_teacher import MELODY, record_demonstration

    rec = record_demonstration(seed=5)
    run = play_physics(learn(rec.demonstration), rec.demonstration, speed=2.0)
    assert [e.key[0] for e in run.events if e.kind == "on"] == list(MELODY)
    assert len(run.events) == 28
    done = [d for d in run.report.dispatched if d.status == "done"]
    assert done
    assert len(done) == len(run.report.dispatched)
    # completion when settled, never before the commanded duration
    assert all(d.end - d.start >= d.symbol.duration - 1e-9 for d in done)
    assert len({round(d.end - d.start - d.symbol.duration, 4) for d in done}) > 3


def test_the_impedance_replay_plays_the_demonstration_at_each_speed():
    from petrikit.worlds.keyboard_replay import replay_on_world
    from petrikit.worlds.keyboard_teacher import MELODY, record_demonstration

    rec = record_demonstration(seed=5)
    for speed, stiffness in ((1.0, 4000.0), (3.0, 1000.0)):
        events = replay_on_world(rec.demonstration, speed=speed, stiffness=stiffness)
        assert "".join(e.key[0] for e in events if e.kind == "on") == "".join(MELODY)
        assert len(events) == 28
    with pytest.raises(ValueError, match="speed"):
        replay_on_world(rec.demonstration, speed=0.0)


def test_demo_keyboard_runs_on_the_physics_world_by_default(tmp_path, capsys):
    import json

    from petrikit.cli import main

    assert main(["demo", "keyboard", "--speeds", "2", "--out", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["world"] == "physics"
    runs = {r["method"]: r for r in data["runs"]}
    assert set(runs) == {"tpn", "tpn-compensated", "replay-high", "replay-low"}
    assert all(r["events"] == 28 and r["in_order"] for r in runs.values())
    assert set(runs["tpn"]["delays"]) == {"arm", "finger1", "finger2", "finger3"}
    # Table 5.1 pools the fingers as the hand; the pooled mean lies among the fingers'
    pooled = runs["tpn"]["pooled_delays"]
    assert set(pooled) == {"arm", "hand"}
    fingers = [runs["tpn"]["delays"][f]["mean"] for f in ("finger1", "finger2", "finger3")]
    assert min(fingers) <= pooled["hand"]["mean"] <= max(fingers)
    table = data["table_5_1"]
    assert table["columns"] == ["TPN x2", "TPN-C x2", "R-HS x2", "R-LS x2"]
    assert table["rows"]["mean |IETE|"][0] == round(runs["tpn"]["iete_abs_mean"], 1)
    assert table["thesis"]["mean |IETE|"] == [39.5, None, 25.3, 48.7]
    # compensation never makes timing worse, and the strokes commanded faster than the
    # fingers have been seen to move are counted
    assert runs["tpn-compensated"]["iete_abs_mean"] <= runs["tpn"]["iete_abs_mean"]
    assert sum(runs["tpn"]["below_capability"].values()) > 0
    # every key event names who pressed it; the learned net presses with the arm where
    # the teacher did
    arm = [k for k, b in enumerate(data["demonstration_pressed_by"]) if b == "arm"]
    assert [k + 1 for k in arm] == [9, 10, 19, 20, 25, 26]
    assert all(len(r["pressed_by"]) == r["events"] for r in runs.values())
    assert [runs["tpn"]["pressed_by"][k] for k in arm] == ["arm"] * 6
    for name in ("demonstration.csv", "demonstration.mid", "tpn-x2.mid", "report.json",
                 "iete.png", "keyboard.pn", "scene.png"):
        assert (tmp_path / name).exists(), name
    saved = json.loads((tmp_path / "report.json").read_text())
    assert saved["picture"] in ("rendered", "drawn")


def test_compensation_at_three_times_speed_no_longer_overdrives_the_fingers():
    """Finger strokes commanded 17-27 ms take about 30 ms at best; compensation then
    commanded 8-13 ms, the fingers overshot, and mean |IETE| rose from 16.7 to 37.6 ms.
    It now never commands a stroke faster than the finger has been seen to make one."""
    from petrikit.demos.keyboard_physics import run_physics_demo

    report = run_physics_demo(speeds=(3,))
    runs = {r["method"]: r for r in report["runs"]}
    assert runs["tpn-compensated"]["iete_abs_mean"] <= runs["tpn"]["iete_abs_mean"]
    assert runs["tpn"]["below_capability"]["finger1"] > 0


def test_a_shifted_keyboard_played_blindly_gives_wrong_notes(capsys):
    from petrikit.cli import main
    from petrikit.demos.keyboard_physics import run_physics_demo

    report = run_physics_demo(speeds=(2,), keyboard_offset=-1, observe=True)
    runs = {r["method"]: r for r in report["runs"]}
    tpn = runs["tpn"]
    assert not tpn["in_order"]
    assert tpn["wrong_notes"][0] == {"note": 1, "expected": 64, "played": 65}   # E -> F
    # the net that observes the offset at its start plays every note right
    assert runs["tpn-observed"]["in_order"]
    assert runs["tpn-observed"]["wrong_notes"] == []
    assert runs["tpn-observed"]["events"] == 28
    assert main(["demo", "keyboard", "--world", "kinematic", "--keyboard-offset", "1"]) == 2
    assert "physics world" in capsys.readouterr().err


def test_the_kinematic_world_is_still_there(tmp_path, capsys):
    import json

    from petrikit.cli import main

    assert main(["demo", "keyboard", "--world", "kinematic", "--speeds", "3", "--out",
                 str(tmp_path), "--json"]) == 0
    assert "world" not in json.loads(capsys.readouterr().out)


def test_without_offscreen_opengl_the_scene_is_drawn_and_says_so(tmp_path, monkeypatch):
    from petrikit.worlds.keyboard_picture import picture

    world = KeyboardWorld()
    monkeypatch.setenv("MUJOCO_GL", "no-such-platform")      # the child cannot render
    path = tmp_path / "scene.png"
    assert picture(world.scene, [(0.0, world.snapshot()), (0.1, world.snapshot())],
                   path) == "drawn"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_run_gone_wrong_names_the_component_and_keeps_the_partial_recording(
        tmp_path, monkeypatch):
    from petrikit.demos.keyboard_physics import run_physics_demo
    from petrikit.worlds import keyboard_control

    real = keyboard_control.JointPID.__call__

    def broken(self, world, position, velocity):
        out = real(self, world, position, velocity)
        if world.time > 2.0:
            out[3] = np.nan                  # finger2's controller goes wrong at 2 s
        return out

    monkeypatch.setattr(keyboard_control.JointPID, "__call__", broken)
    with pytest.raises(WorldError, match=r"command for finger2 at t = 2\.00\d s.*partial") as err:
        run_physics_demo(speeds=(1,), out=tmp_path)
    assert err.value.events                  # the notes before 2 s
    assert (tmp_path / "partial.mid").exists()
    lines = (tmp_path / "partial.csv").read_text().splitlines()
    assert lines[0] == "time,arm_x,arm_z,finger1,finger2,finger3"
    assert len(lines) == 1 + 200             # 2 s at 100 Hz


def test_an_ideal_executor_reproduces_the_demonstrated_timeline_exactly():
    """With zero latency (the kinematic world's ideal case) the learned net starts every
    move of every component when the demonstration did, less the idle time before the
    first move: what the physics run adds to that is the dynamics' doing."""
    from petrikit.plugins.executors.sim import SimExecutor
    from petrikit.profiles.tpn.controller import TPNController
    from petrikit.profiles.tpn.learn import learn, segment
    from petrikit.worlds.keyboard_teacher import record_demonstration

    rec = record_demonstration(seed=5)
    options = {"min_wait": 0.05}
    streams = segment(rec.demonstration, options=options)
    report = TPNController(learn(rec.demonstration, options=options), SimExecutor()).run()
    assert report.ok
    idle = min(s.start for symbols in streams.values() for s in symbols
               if s.primitive == "move")
    for component, symbols in streams.items():
        demonstrated = [s.start - idle for s in symbols if s.primitive == "move"]
        reproduced = [d.start for d in report.dispatched if d.symbol.component == component]
        assert reproduced == pytest.approx(demonstrated, abs=1e-9), component
    assert all(d.end == pytest.approx(d.start + d.symbol.duration) for d in report.dispatched)
