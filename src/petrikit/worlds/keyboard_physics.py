"""The keyboard world on MuJoCo: the scene stepped at 1 kHz, its keys' switches, and
what a real set-up records.

:class:`KeyboardWorld` owns one simulation.  Its caller sets the motor commands
(:meth:`~KeyboardWorld.command`: forces on the two carriages, torques on the three
fingers) and steps it; each key's switch turns the key's angle into MIDI: note-on when
the angle passes the switch threshold going down, note-off when it comes back above
the release threshold, with a velocity from the key's speed at the crossing, as a MIDI
keyboard's switch does.  So a press needs force and travel: a finger that arrives
slowly, or not far enough, presses late or not at all.  Every tenth step (100 Hz) the
component positions are sampled, as a motion-capture set-up would.

The simulation is deterministic: the same commands give the same states and the same
MIDI.  A state that is not finite, or a key pushed through its end stop, stops the
run with a :class:`~petrikit.errors.WorldError` naming the component and the time;
what was recorded until then stays in ``events`` and ``samples``.

MuJoCo is imported here only, on first use (:func:`load_mujoco`).

>>> world = KeyboardWorld()
>>> [(e.key, e.kind) for e in world.step(200)]   # motors off: the hand falls on C4, D4
[('C4', 'on'), ('D4', 'on'), ('C4', 'off'), ('D4', 'off')]
>>> round(world.time, 3), len(world.samples)
(0.2, 20)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from petrikit.errors import WorldError
from petrikit.extras import require
from petrikit.worlds.keyboard_scene import KeyboardScene

__all__ = ["COMPONENTS", "JOINTS", "KeyEvent", "KeyboardWorld", "Sample", "load_mujoco",
           "set_points"]

COMPONENTS = ("arm_x", "arm_z", "finger1", "finger2", "finger3")
JOINTS = {"arm": (0, 1), "finger1": (2,), "finger2": (3,), "finger3": (4,)}
"""The joints (indexes into COMPONENTS) that each recorded component's dimensions are:
the arm's ``x`` and ``z``, each finger's ``q``."""
SAMPLE_EVERY = 10                   # steps between two samples: 100 Hz at 1 kHz
_THROUGH_STOP = 0.02                # rad past a key's end stop that no real key survives


def load_mujoco() -> Any:
    """The ``mujoco`` module, or a MissingExtraError that names the extra and the fallback."""
    return require("mujoco", extra="robot",
                   purpose="the physics keyboard world (the fast model, '--world kinematic', "
                           "needs no physics engine)")


@dataclass(frozen=True)
class KeyEvent:
    """A switch of the keyboard: ``kind`` is ``"on"`` or ``"off"``."""

    time: float
    key: str
    note: int
    kind: str
    velocity: int
    by: str = ""          # the component that moved the key: "arm" or "finger1".."finger3"


@dataclass(frozen=True)
class Sample:
    """Component positions at one instant (carriages in m, fingers in rad)."""

    time: float
    positions: tuple[float, ...]      # in COMPONENTS order


class KeyboardWorld:
    """One simulation of the keyboard scene (see the module docs)."""

    def __init__(self, scene: KeyboardScene | None = None) -> None:
        mujoco = load_mujoco()
        self.scene = scene if scene is not None else KeyboardScene()
        try:
            self.model = mujoco.MjModel.from_xml_string(self.scene.mjcf())
        except ValueError as err:           # (MuJoCo's compiler errors)
            raise WorldError(f"the keyboard scene does not load in MuJoCo: {err}") from None
        self.data = mujoco.MjData(self.model)
        self._mj = mujoco
        joints = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, n)
                  for n in (*COMPONENTS, *(f"key_{k.name}" for k in self.scene.keys))]
        q = [int(self.model.jnt_qposadr[j]) for j in joints]
        v = [int(self.model.jnt_dofadr[j]) for j in joints]
        n = len(COMPONENTS)
        self._component_q, self._component_v = np.array(q[:n]), np.array(v[:n])
        self.keys = self.scene.keys
        self._key_q, self._key_v = np.array(q[n:]), np.array(v[n:])
        self._down = np.zeros(len(self.keys), dtype=bool)
        self._on, self._off = self.scene.switch_angles
        self._steps = 0
        warn = mujoco.mjtWarning
        self._bad_kinds = (int(warn.mjWARN_BADQPOS), int(warn.mjWARN_BADQVEL),
                           int(warn.mjWARN_BADQACC))
        self._seen: dict[int, int] = {}
        self.events: list[KeyEvent] = []
        self.samples: list[Sample] = []
        mujoco.mj_forward(self.model, self.data)

    # ------------------------------------------------------------ state

    @property
    def time(self) -> float:
        """Simulated seconds since the start (the world's own clock)."""
        return self._steps * self.scene.timestep

    def positions(self) -> np.ndarray:
        """Component positions now, in COMPONENTS order."""
        return np.array(self.data.qpos[self._component_q], dtype=float)

    def snapshot(self) -> np.ndarray:
        """Every joint's position now (keys included): enough to draw the instant."""
        return np.array(self.data.qpos, dtype=float)

    def velocities(self) -> np.ndarray:
        return np.array(self.data.qvel[self._component_v], dtype=float)

    def key_angles(self) -> np.ndarray:
        """Each key's angle below its rest position (rad), in key order."""
        return np.array(self.data.qpos[self._key_q], dtype=float)

    # ------------------------------------------------------------ driving it

    def place(self, positions: np.ndarray | list[float]) -> None:
        """Put the components at ``positions`` (COMPONENTS order), at rest: the pose a
        run starts from."""
        q = np.asarray(positions, dtype=float)
        if q.shape != (len(COMPONENTS),) or not np.isfinite(q).all():
            raise WorldError(f"place: {len(COMPONENTS)} finite positions expected "
                             f"({', '.join(COMPONENTS)}), got {positions!r}")
        self.data.qpos[self._component_q] = q
        self.data.qvel[self._component_v] = 0.0
        self._mj.mj_forward(self.model, self.data)

    def command(self, forces: np.ndarray | list[float]) -> None:
        """Motor commands in COMPONENTS order (N for the carriages, N m for the
        fingers), clipped to the motors' limits."""
        u = np.asarray(forces, dtype=float)
        if u.shape != (len(COMPONENTS),):
            raise WorldError(f"command: {len(COMPONENTS)} values expected "
                             f"({', '.join(COMPONENTS)}), got shape {u.shape}")
        if not np.isfinite(u).all():
            # MuJoCo would zero it with a warning and go on: a controller gone wrong
            bad = COMPONENTS[int(np.flatnonzero(~np.isfinite(u))[0])]
            raise self._stopped(f"the command for {bad} at t = {self.time:.3f} s is not "
                                f"finite ({u[COMPONENTS.index(bad)]})")
        self.data.ctrl[:] = u

    def gravity_load(self) -> np.ndarray:
        """What the motors must give to hold the arm and fingers still against gravity
        (the dynamics compensation of a real controller), in COMPONENTS order."""
        return np.array(self.data.qfrc_bias[self._component_v], dtype=float)

    def step(self, n: int = 1) -> list[KeyEvent]:
        """Advance ``n`` steps of the simulator; the key switches that fired."""
        fired: list[KeyEvent] = []
        mj, model, data = self._mj, self.model, self.data
        for _ in range(n):
            mj.mj_step(model, data)
            self._steps += 1
            self._check()
            fired.extend(self._switches())
            if self._steps % SAMPLE_EVERY == 0:
                self.samples.append(Sample(round(self.time, 9),
                                           tuple(data.qpos[self._component_q].tolist())))
        self.events.extend(fired)
        return fired

    # ------------------------------------------------------------ inside

    def _bad_values(self) -> str | None:
        """The component MuJoCo found a bad value in at this step (it then resets the
        state and goes on, which would hide the failure), or None."""
        warning = self.data.warning
        for kind in self._bad_kinds:
            count = int(warning[kind].number)
            if count > self._seen.get(kind, 0):
                self._seen[kind] = count
                return _dof_name(self, int(warning[kind].lastinfo))
        return None

    def _switches(self) -> list[KeyEvent]:
        angles = self.data.qpos[self._key_q]
        pressed = np.where(self._down, angles > self._off, angles >= self._on)
        changed = np.flatnonzero(pressed != self._down)
        out = []
        for k in changed.tolist():
            key = self.keys[k]
            kind = "on" if pressed[k] else "off"
            speed = abs(float(self.data.qvel[self._key_v[k]])) * self.scene.key_length
            out.append(KeyEvent(round(self.time, 9), key.name, key.note, kind,
                                _velocity(speed) if kind == "on" else 64,
                                self._mover(kind)))
        self._down = pressed
        return out

    def _mover(self, kind: str) -> str:
        """Which component moved the hand's fingertips down (``on``) or up (``off``)
        fastest at this instant: the arm by lowering the hand (minus the lift's
        speed), or a finger by flexing (its tip's vertical speed)."""
        q, v = self.positions(), self.velocities()
        down = {"arm": -float(v[1])}
        for f in range(3):
            down[f"finger{f + 1}"] = (self.scene.finger_length * float(np.cos(q[2 + f]))
                                      * float(v[2 + f]))
        sign = 1.0 if kind == "on" else -1.0
        return max(down, key=lambda c: sign * down[c])

    def _check(self) -> None:
        data = self.data
        warned = self._bad_values()     # (MuJoCo has then reset the state: name its DOF)
        if warned is None and not (np.isfinite(data.qpos).all() and
                                   np.isfinite(data.qvel).all()):
            bad = [c for c, q, v in zip(COMPONENTS, self._component_q, self._component_v,
                                        strict=True)
                   if not (math.isfinite(data.qpos[q]) and math.isfinite(data.qvel[v]))]
            bad += [f"key {k.name}" for k, q in zip(self.keys, self._key_q, strict=True)
                    if not math.isfinite(data.qpos[q])]
            warned = ", ".join(bad) or "the state"
        if warned is not None:
            raise self._stopped(f"the simulation became unstable at t = {self.time:.3f} s: "
                                f"{warned} is not finite")
        angles = data.qpos[self._key_q]
        through = np.flatnonzero(angles > self.scene.key_travel + _THROUGH_STOP)
        if len(through):
            key = self.keys[int(through[0])]
            raise self._stopped(f"key {key.name} went through its end stop at "
                                f"t = {self.time:.3f} s ({float(angles[through[0]]):.3f} "
                                f"rad, the stop is at {self.scene.key_travel:.3f})")

    def _stopped(self, what: str) -> WorldError:
        """The error that ends a run, carrying what was recorded until then."""
        return WorldError(f"{what}; the {len(self.events)} key events and "
                          f"{len(self.samples)} samples before it are kept",
                          events=self.events, samples=self.samples)


def set_points(demo: Any) -> np.ndarray:
    """A demonstration of this world (components as in :data:`JOINTS`) as joint
    positions, one row per sample, COMPONENTS order."""
    out = np.empty((len(demo.times), len(COMPONENTS)))
    for component, joints in JOINTS.items():
        out[:, list(joints)] = demo.components[component]
    return out


def _dof_name(world: KeyboardWorld, dof: int) -> str:
    for c, v in zip(COMPONENTS, world._component_v.tolist(), strict=True):
        if v == dof:
            return c
    for k, v in zip(world.keys, world._key_v.tolist(), strict=True):
        if v == dof:
            return f"key {k.name}"
    return f"degree of freedom {dof}"


def _velocity(speed: float) -> int:
    """MIDI velocity of a key whose front moves at ``speed`` (m/s) at the switch: 1 m/s
    (a firm press) is about 100, as on common keyboards' velocity curves."""
    return max(1, min(127, round(100 * speed)))
