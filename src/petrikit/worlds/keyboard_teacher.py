"""The demonstration, recorded in the physics world: a scripted teacher plays the Ode
to Joy passage, and what is kept is what a real set-up records.

The teacher means to play fourteen notes on a beat, each a little early or late
(15 ms of timing jitter), and moves as a person does: each press to a slightly
different depth and at a slightly different speed, each arm move to a slightly
different place. Its arm and fingers follow those plans through the joint controllers
at 1 kHz. The recording holds the component trajectories sampled at 100 Hz and the
MIDI that the keys' switches produced. The teacher's intended times are not recorded:
a note sounds when a key's switch closes, and that depends on how the finger arrived.

>>> rec = record_demonstration(seed=5)
>>> len(rec.events), [e.key[0] for e in rec.events if e.kind == "on"] == list(MELODY)
(28, True)
>>> sorted(rec.demonstration.components)
['arm', 'finger1', 'finger2', 'finger3']
"""

from __future__ import annotations

import bisect
import dataclasses
import pathlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from petrikit.io.demo import Demonstration, save_csv
from petrikit.worlds.keyboard_control import JointPID, Trapezoid
from petrikit.worlds.keyboard_physics import JOINTS, KeyboardWorld, KeyEvent
from petrikit.worlds.keyboard_scene import KeyboardScene

__all__ = ["MELODY", "Recording", "intended_onsets", "record_demonstration",
           "write_key_midi"]

MELODY = ("E", "E", "F", "G", "G", "F", "E", "D", "C", "C", "D", "E", "E", "D")
_FIRST_KEY = [2] * 7 + [0] * 7        # over E F G for seven notes, then over C D E
_PRESS = 0.55                         # finger angle a press aims at (rad)
_SWITCH_SHARE = 0.55                  # how far into its press a finger closes the switch
ARM_PRESSES = (4, 9, 12)
"""The notes the arm presses, lowering the hand with a finger held (0-based): the
thesis's events 9, 19 and 25, the note-ons of the 5th, 10th and 13th notes (section 5.4:
their "pressing force was fully supplied by the arm")."""
_HOLD = 0.1                           # the held finger's angle: its tip 6 mm over the key (rad)
_ARM_SINK = 0.013                     # how far the arm lowers the hand to press (m)
_ARM_SWITCH_SHARE = 0.72             # how far into its descent the arm closes the switch


@dataclass
class _Plan:
    """Per component, moves ``(start time, Trapezoid)`` in time order."""

    moves: list[list[tuple[float, Trapezoid]]]

    def set_point(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        position, velocity = np.zeros(len(self.moves)), np.zeros(len(self.moves))
        for c, moves in enumerate(self.moves):
            k = bisect.bisect_right([m[0] for m in moves], t) - 1
            start, move = moves[max(k, 0)]
            position[c], velocity[c] = move.at(t - start) if k >= 0 else (move.start, 0.0)
        return position, velocity


@dataclass
class Recording:
    """What the set-up recorded: ``demonstration`` (100 Hz trajectories) and ``events``
    (the keys' MIDI switches, in time order)."""

    demonstration: Demonstration
    events: list[KeyEvent]
    snapshots: list[tuple[float, np.ndarray]] = dataclasses.field(default_factory=list)

    def write(self, directory: str | pathlib.Path) -> tuple[pathlib.Path, pathlib.Path]:
        """``demonstration.csv`` and ``demonstration.mid`` in ``directory``."""
        out = pathlib.Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        csv, mid = out / "demonstration.csv", out / "demonstration.mid"
        save_csv(self.demonstration, csv)
        write_key_midi(mid, self.events)
        return csv, mid


def write_key_midi(path: str | pathlib.Path, events: list[KeyEvent]) -> None:
    """The key switches as a one-track MIDI file, note-on with its velocity."""
    from petrikit.io.midi import write_midi_events

    write_midi_events(str(path), [(e.time, e.kind == "on", e.note,
                                   e.velocity if e.kind == "on" else 0)
                                  for e in sorted(events, key=lambda e: e.time)])


def intended_onsets(rng: np.random.Generator, beat: float) -> list[float]:
    """When the teacher means to play each note: on the beat from 1.2 s, with a rest
    after the seventh while the arm moves the hand over C D E, each 15 ms early or late
    at random (the first draws of ``rng``)."""
    onsets, t = [], 1.2
    for i in range(len(MELODY)):
        if i == 7:
            t += beat
        onsets.append(t + float(rng.normal(0.0, 0.015)))
        t += beat
    return onsets


def _plan(scene: KeyboardScene, rng: np.random.Generator, beat: float
          ) -> tuple[_Plan, float, list[float]]:
    """The teacher's moves, when the performance ends, and the intended onsets."""
    onsets = intended_onsets(rng, beat)
    end = onsets[-1] + 1.0
    names = [k.name[0] for k in KeyboardScene().keys]      # (unshifted: the teacher's view)

    def near(x: float) -> float:   # an arm move ends near its goal, not on it
        return x + float(rng.normal(0.0, 0.0003))

    start_x = scene.hand_x(0)
    over_efg, over_cde = near(scene.hand_x(2)), near(scene.hand_x(0))
    arm_x = [(0.0, Trapezoid(start_x, start_x, 0.0)),
             (0.3, Trapezoid(start_x, over_efg, 0.5)),
             (onsets[6] + 0.3, Trapezoid(over_efg, over_cde, onsets[7] - onsets[6] - 0.5))]
    arm_z = [(0.0, Trapezoid(0.0, 0.0, 0.0))]
    fingers: list[list[tuple[float, Trapezoid]]] = [[(0.0, Trapezoid(0.0, 0.0, 0.0))]
                                                    for _ in range(3)]
    for i, note in enumerate(MELODY):
        f = names.index(note) - _FIRST_KEY[i]
        depth = _PRESS + float(rng.normal(0.0, 0.03))
        down = 0.09 + float(rng.normal(0.0, 0.008))
        hold = 0.2 + float(rng.normal(0.0, 0.01))
        if i in ARM_PRESSES:
            # the arm presses: the finger is set a little down, its tip 6 mm over the
            # key (on it, a lifted arm still ringing would press again), held, and the
            # arm lowers the whole hand (slower: a heavy carriage)
            lower = 0.12 + float(rng.normal(0.0, 0.01))
            sink = _ARM_SINK + float(rng.normal(0.0, 0.0005))
            press = onsets[i] - _ARM_SWITCH_SHARE * lower
            # never before the finger's last release began: the set-point follows the
            # move begun last, so a hold planned before it was lost, the arm pressed
            # with the finger at rest, and the note did not sound (seeds 11, 12, 14)
            lifted = max([t for t, m in fingers[f] if m.goal == 0.0], default=0.0)
            fingers[f].append((max(press - 0.15, lifted), Trapezoid(0.0, _HOLD, 0.1)))
            fingers[f].append((press + lower + hold + lower, Trapezoid(_HOLD, 0.0, 0.1)))
            arm_z.append((press, Trapezoid(0.0, -sink, lower)))
            arm_z.append((press + lower + hold, Trapezoid(-sink, 0.0, lower)))
            continue
        press = onsets[i] - _SWITCH_SHARE * down
        fingers[f].append((press, Trapezoid(0.0, depth, down)))
        fingers[f].append((press + down + hold, Trapezoid(depth, 0.0, down)))
    moves = [arm_x, arm_z, *fingers]
    for m in moves:
        m.sort(key=lambda move: move[0])
    return _Plan(moves), end, onsets


def record_demonstration(*, seed: int = 5, beat: float = 0.5,
                         scene: KeyboardScene | None = None,
                         snapshot_at: Sequence[float] = ()) -> Recording:
    """The teacher's performance in a new world (the same seed, the same recording);
    the whole pose is kept at the instants ``snapshot_at`` (for a picture)."""
    rng = np.random.default_rng(seed)
    world = KeyboardWorld(scene)
    plan, end, _onsets = _plan(world.scene, rng, beat)
    position, _ = plan.set_point(0.0)
    world.place(position)
    pid = JointPID()
    steps = round(end / world.scene.timestep)
    wanted = sorted(round(t / world.scene.timestep) for t in snapshot_at)
    snapshots: list[tuple[float, np.ndarray]] = []
    for k in range(steps):
        position, velocity = plan.set_point(k * world.scene.timestep)
        world.command(pid(world, position, velocity))
        world.step()
        while wanted and wanted[0] <= k + 1:
            wanted.pop(0)
            snapshots.append((world.time, world.snapshot()))
    samples = world.samples
    times = np.array([s.time for s in samples])
    table = np.array([s.positions for s in samples])
    components = {c: table[:, list(joints)] for c, joints in JOINTS.items()}
    dims = {c: ["x", "z"] if c == "arm" else ["q"] for c in JOINTS}
    return Recording(Demonstration(times, components, dims), list(world.events), snapshots)
