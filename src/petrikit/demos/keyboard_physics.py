"""The keyboard experiment in the physics world: the learned net played on the simulated
robot (``keyboard-physics`` executor), its TPN controller at 300 Hz on the simulator's
clock.

>>> from petrikit.profiles.tpn.learn import learn
>>> from petrikit.worlds.keyboard_teacher import MELODY, record_demonstration
>>> rec = record_demonstration(seed=5)
>>> played = play_physics(learn(rec.demonstration), rec.demonstration, speed=1.0)
>>> [e.key[0] for e in played.events if e.kind == "on"] == list(MELODY)
True
"""

from __future__ import annotations

import json
import pathlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from petrikit.core.petri.net import Net
from petrikit.errors import RunnerError, WorldError
from petrikit.io.demo import Demonstration
from petrikit.profiles.tpn.controller import ExecutionReport, TPNController
from petrikit.worlds.keyboard_physics import KeyEvent, set_points
from petrikit.worlds.keyboard_robot import KeyboardRobot, RobotOptions

__all__ = ["CONTROL_RATE", "PhysicsRun", "play_physics", "run_physics_demo", "start_pose"]

CONTROL_RATE = 300.0             # the TPN controller's rate (thesis 4.7), Hz


@dataclass
class PhysicsRun:
    events: list[KeyEvent]          # what the keys played
    report: ExecutionReport         # what the controller dispatched and when it completed
    robot: KeyboardRobot


def start_pose(demo: Demonstration) -> list[float]:
    """The robot's pose at the demonstration's first sample (COMPONENTS order)."""
    return [float(x) for x in set_points(demo)[0]]


def play_physics(net: Net, demo: Demonstration, *, speed: float = 1.0,
                 compensate: bool = False, keyboard_offset: float = 0.0,
                 settle: float = 0.5,
                 events: Mapping[str, Mapping[str, Any]] | None = None) -> PhysicsRun:
    """Play ``net`` at ``speed`` on a new simulated robot posed as the demonstration
    starts; the world runs ``settle`` seconds past the last completion, so that the
    last key comes back up.  ``events`` (name -> payload) are signalled at the start:
    the observations a net learned with ``observe`` waits for."""
    robot = KeyboardRobot(RobotOptions.model_validate({"keyboard_offset": keyboard_offset}))
    robot.place(start_pose(demo))
    tick = 1.0 / CONTROL_RATE
    controller = TPNController(net, robot, seed=1.0 / speed, mode="tick", tick=tick,
                               compensate=compensate)
    for name, payload in (events or {}).items():
        controller.signal(name, at=0.0, **payload)
    limit = float(demo.times[-1]) / speed * 3 + 5.0       # a run that hangs still ends
    while robot.world.time < limit:
        controller.advance()
        robot.advance_to(controller.runner.time)
        busy = any(d.status == "running" for d in controller.dispatched)
        if not busy and controller.runner.next_due() is None:
            break
    robot.advance_to(robot.world.time + settle)
    controller.advance()
    return PhysicsRun(list(robot.world.events), controller.report(), robot)


OBSERVE = "keyboard_offset(dx): arm.x = x + dx"
"""The observation rule of the demo's ``observe``: the arm's sideways goals follow the
keyboard's measured offset (metres)."""


def run_physics_demo(*, speeds: Sequence[float] = (1, 2, 3), seed: int = 5,
                     keyboard_offset: float = 0.0, observe: bool = False,
                     out: str | pathlib.Path | None = None,
                     progress: Callable[[str], object] | None = None) -> dict[str, Any]:
    """The experiment of chapter 5 on the physics world: the teacher's recording, the
    learned net at each speed (plain and compensated) on the ``keyboard-physics``
    executor, and the impedance replay at high and low stiffness.  ETE and IETE are
    over every note-on and note-off; execution delays are the executor's measured ones.
    With ``keyboard_offset`` the keyboard is shifted under a robot that plays blindly,
    and the report lists the wrong notes.  With ``observe`` a second net, learned with
    :data:`OBSERVE`, is told the offset (``keyboard_offset`` with ``dx`` in metres) at
    its start and plays as ``tpn-observed``."""
    from petrikit.demos.keyboard import SPEEDS

    low, high = SPEEDS
    for speed in speeds:
        if not (isinstance(speed, int | float) and low <= speed <= high):
            raise RunnerError(f"speed {speed!r} is outside {low:g} to {high:g} (times the "
                              "demonstration's pace)")
    try:
        return _run(speeds, seed, keyboard_offset, observe, out, progress)
    except WorldError as err:
        if out is None or not (err.events or err.samples):
            raise
        kept = _keep_partial(pathlib.Path(out), err)
        raise WorldError(f"{err}; the partial recording is in {kept}", events=err.events,
                         samples=err.samples) from None


def _keep_partial(folder: pathlib.Path, err: WorldError) -> pathlib.Path:
    """The key events and 100 Hz samples of a run that went unstable, as MIDI and CSV."""
    from petrikit.io.atomic import write_text
    from petrikit.worlds.keyboard_physics import COMPONENTS
    from petrikit.worlds.keyboard_teacher import write_key_midi

    folder.mkdir(parents=True, exist_ok=True)
    write_key_midi(folder / "partial.mid", err.events)
    rows = [",".join(["time", *COMPONENTS])]
    rows += [",".join(repr(float(v)) for v in (s.time, *s.positions)) for s in err.samples]
    write_text(folder / "partial.csv", "\n".join(rows) + "\n")
    return folder / "partial.mid"


def _run(speeds: Sequence[float], seed: int, keyboard_offset: float, observe: bool,
         out: str | pathlib.Path | None,
         progress: Callable[[str], object] | None) -> dict[str, Any]:
    from petrikit.demos.keyboard import NOTE, KeyboardRun, _measure, _plots
    from petrikit.demos.keyboard_table import HAND, table_5_1
    from petrikit.profiles.tpn.learn import learn, with_observations
    from petrikit.profiles.tpn.metrics import delays
    from petrikit.worlds.keyboard_replay import replay_on_world
    from petrikit.worlds.keyboard_teacher import MELODY, record_demonstration

    say = progress or (lambda text: None)
    say("recording the demonstration in the physics world")
    rec = record_demonstration(seed=seed, snapshot_at=(0.9, 1.2, 4.3))
    demo_times = [e.time for e in rec.events]
    demo_notes = [e.note for e in rec.events if e.kind == "on"]
    say("segmenting and learning the task Petri net")
    net = learn(rec.demonstration, name="keyboard", options={"min_wait": 0.05})
    # the same net, its arm goals following the observed offset (not learned again)
    seeing = (with_observations(net, [OBSERVE], (), rec.demonstration.dimensions)
              if observe else None)
    from petrikit.worlds.keyboard_scene import KeyboardScene

    offset_m = keyboard_offset * KeyboardScene().pitch
    runs: list[tuple[KeyboardRun, list[KeyEvent]]] = []

    def measured(method: str, speed: float, events: list[KeyEvent],
                 report: ExecutionReport | None = None) -> None:
        run = KeyboardRun(method, speed, [e.time for e in events],
                          [e.note for e in events if e.kind == "on"])
        run.pressed_by = [e.by for e in events]
        if report is not None:
            run.delays = delays(report.dispatched)
            run.pooled_delays = delays(report.dispatched, HAND)
            for below in report.below_capability:
                c = below["component"]
                run.below_capability[c] = run.below_capability.get(c, 0) + 1
        runs.append((_measure(run, demo_times), events))

    for speed in speeds:
        say(f"reproducing at speed {speed:g}")
        for compensate in (False, True):
            played = play_physics(net, rec.demonstration, speed=speed, compensate=compensate,
                                  keyboard_offset=keyboard_offset)
            measured("tpn-compensated" if compensate else "tpn", speed, played.events,
                     played.report)
        if seeing is not None:
            played = play_physics(seeing, rec.demonstration, speed=speed,
                                  keyboard_offset=keyboard_offset,
                                  events={"keyboard_offset": {"dx": offset_m}})
            measured("tpn-observed", speed, played.events, played.report)
        for method, stiffness in (("replay-high", 4000.0), ("replay-low", 1000.0)):
            measured(method, speed, replay_on_world(rec.demonstration, speed=speed,
                                                    stiffness=stiffness,
                                                    keyboard_offset=keyboard_offset))
    report: dict[str, Any] = {
        "world": "physics", "keyboard_offset": keyboard_offset, "observe": observe,
        "melody": [NOTE[n] for n in MELODY],
        "demonstration_notes": demo_notes, "demonstration_events": demo_times,
        "demonstration_pressed_by": [e.by for e in rec.events],
        "net": {"places": len(net.places), "transitions": len(net.transitions)},
        "runs": [run.row() | {"events": len(events), "notes_played": run.notes,
                              "event_times": run.onsets, "ete": run.ete, "iete": run.iete,
                              "delays": run.delays, "pooled_delays": run.pooled_delays,
                              "below_capability": run.below_capability,
                              "pressed_by": run.pressed_by,
                              "wrong_notes": _wrong(demo_notes, run.notes)}
                 for run, events in runs]}
    report["table_5_1"] = table_5_1(report["runs"])
    if out is not None:
        from petrikit.dsl import print_net
        from petrikit.io.atomic import write_text
        from petrikit.worlds.keyboard_teacher import write_key_midi

        say("writing MIDI files, the recording, the net, report.json and plots")
        folder = pathlib.Path(out)
        rec.write(folder)
        write_text(folder / "keyboard.pn", print_net(net))
        for run, events in runs:
            write_key_midi(folder / f"{run.method}-x{run.speed:g}.mid", events)
        from petrikit.worlds.keyboard_picture import picture
        from petrikit.worlds.keyboard_scene import KeyboardScene

        # the hand over E F G, pressing the first E, and crossing to C D E in the rest
        report["picture"] = picture(KeyboardScene(), rec.snapshots, folder / "scene.png")
        write_text(folder / "report.json", json.dumps(report, indent=2))
        _plots(folder, [run for run, _ in runs])
    return report


def _wrong(expected: list[int], played: list[int]) -> list[dict[str, int | None]]:
    """Note-ons that are not the demonstration's, by position."""
    out: list[dict[str, int | None]] = []
    for i in range(max(len(expected), len(played))):
        want = expected[i] if i < len(expected) else None
        got = played[i] if i < len(played) else None
        if want != got:
            out.append({"note": i + 1, "expected": want, "played": got})
    return out
