"""Controllers for the keyboard world: trajectory generation and joint tracking (thesis
section 4.8), and the Cartesian impedance law of the replay baseline (equation 5.3).

- :class:`Trapezoid`: a move from ``start`` to ``goal`` in ``duration`` seconds with a
  trapezoidal velocity profile (constant acceleration, cruise, constant deceleration),
  which is how the thesis's arm trajectory generator shapes a motion.
- :class:`JointPID`: each component tracks its set-point with a PID plus the velocity
  feed-forward of the set-point and gravity compensation, like the hand's firmware
  controllers.
- :class:`Impedance`: ``tau = J^T (Kc (x_d - x) + F) + D(xdot_d - xdot) + g(q)``. For the
  gantry arm, the Cartesian axes are the joint axes (``J = I``). ``D`` is set from the
  damping ratio ``zeta``: KUKA's Cartesian impedance controller takes a normalized
  damping ratio, and the thesis's "0.7" is read as one (``D = 2 zeta sqrt(Kc m)``).
- :func:`settled`: whether a component has come to rest at its goal within a tolerance.
  This is the completion an executor reports to the TPN controller, so execution delays
  are measured rather than modelled.

>>> move = Trapezoid(0.0, 0.1, 0.5)
>>> [round(move.at(t)[0], 4) for t in (0.0, 0.25, 0.5, 0.7)]
[0.0, 0.05, 0.1, 0.1]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from petrikit.worlds.keyboard_physics import COMPONENTS, KeyboardWorld

__all__ = ["ARM", "Impedance", "JointPID", "Trapezoid", "settled"]

Floats = npt.NDArray[np.float64]
ARM = (0, 1)                        # the Cartesian (x, z) axes: the gantry's carriages


@dataclass(frozen=True)
class Trapezoid:
    """A trapezoidal velocity profile from ``start`` to ``goal`` over ``duration`` s,
    accelerating for ``ramp`` of the time and decelerating for as long."""

    start: float
    goal: float
    duration: float
    ramp: float = 0.25

    def __post_init__(self) -> None:
        if not (self.duration >= 0 and math.isfinite(self.duration)):
            raise ValueError(f"a move's duration must be finite and >= 0, got {self.duration}")
        if not 0 < self.ramp <= 0.5:
            raise ValueError(f"ramp must be in (0, 0.5], got {self.ramp}")

    def at(self, t: float) -> tuple[float, float]:
        """(position, velocity) at ``t`` seconds after the start."""
        d, total = self.goal - self.start, self.duration
        if t >= total or total == 0:
            return self.goal, 0.0
        if t <= 0:
            return self.start, 0.0
        ta = self.ramp * total
        v = d / (total - ta)                     # cruise speed
        a = v / ta
        if t < ta:
            return self.start + 0.5 * a * t * t, a * t
        if t <= total - ta:
            return self.start + 0.5 * a * ta * ta + v * (t - ta), v
        left = total - t
        return self.goal - 0.5 * a * left * left, a * left



class SampledMove:
    """A move given as samples (a DMP's rollout): position and velocity interpolated,
    the last sample held after the end."""

    def __init__(self, times: np.ndarray, positions: np.ndarray) -> None:
        self.times = np.asarray(times, dtype=float) - float(times[0])
        self.positions = np.asarray(positions, dtype=float)
        self.velocities = (np.gradient(self.positions, self.times) if len(self.times) > 1
                           else np.zeros_like(self.positions))
        self.velocities[-1] = 0.0
        self.goal = float(self.positions[-1])

    def at(self, t: float) -> tuple[float, float]:
        if t >= self.times[-1]:
            return self.goal, 0.0
        if t <= 0:
            return float(self.positions[0]), 0.0
        return (float(np.interp(t, self.times, self.positions)),
                float(np.interp(t, self.times, self.velocities)))


@dataclass
class JointPID:
    """PID per component with set-point velocity feed-forward and gravity compensation;
    gains in COMPONENTS order (the carriages' in N/m, N/(m s), N s/m).  The defaults are
    a position-controlled robot's: the lift holds the hand at 40 kN/m (a finger's press
    moves it by a tenth of a millimetre), both carriages damped at a ratio of about 0.7.
    A finger's stiffness is what lets it hold a key down: 2 N m/rad gives, at the
    settling tolerance of 0.03 rad, the 0.06 N m the key's spring needs at its switch
    (a finger of 0.5 N m/rad stalled on the key short of its goal and played a second
    late); its damping ratio is about 1."""

    kp: Floats = field(default_factory=lambda: np.array([5000.0, 40000.0, 2.0, 2.0, 2.0]))
    ki: Floats = field(default_factory=lambda: np.array([500.0, 2000.0, 2.0, 2.0, 2.0]))
    kd: Floats = field(default_factory=lambda: np.array([200.0, 400.0, 0.04, 0.04, 0.04]))
    integral: Floats = field(default_factory=lambda: np.zeros(len(COMPONENTS)))

    def __call__(self, world: KeyboardWorld, position: Floats, velocity: Floats) -> Floats:
        error = position - world.positions()
        self.integral = np.clip(self.integral + error * world.scene.timestep, -0.05, 0.05)
        return np.asarray(self.kp * error + self.ki * self.integral
                          + self.kd * (velocity - world.velocities())
                          + world.gravity_load(), dtype=float)


@dataclass
class Impedance:
    """The replay baseline's Cartesian stiffness control of the arm (equation 5.3); the
    fingers follow their set-points with :class:`JointPID`."""

    stiffness: float = 4000.0         # Kc, N/m (the thesis: 4000 high, 1000 low)
    zeta: float = 0.7                 # damping ratio
    fingers: JointPID = field(default_factory=JointPID)

    def __call__(self, world: KeyboardWorld, position: Floats, velocity: Floats) -> Floats:
        out = self.fingers(world, position, velocity)
        s = world.scene
        moved = (s.carriage_mass + s.lift_mass + s.hand_mass + 3 * s.finger_mass,
                 s.lift_mass + s.hand_mass + 3 * s.finger_mass)
        x, v, g = world.positions(), world.velocities(), world.gravity_load()
        for axis, mass in zip(ARM, moved, strict=True):
            damping = 2 * self.zeta * math.sqrt(self.stiffness * mass)
            out[axis] = (self.stiffness * (position[axis] - x[axis])
                         + damping * (velocity[axis] - v[axis]) + g[axis])
        return out


def settled(world: KeyboardWorld, component: int, goal: float, *, tolerance: float,
            speed: float) -> bool:
    """Whether ``component`` is within ``tolerance`` of ``goal`` and slower than
    ``speed`` (its units: m and m/s for the carriages, rad and rad/s for fingers)."""
    return abs(float(world.positions()[component]) - goal) <= tolerance and \
        abs(float(world.velocities()[component])) <= speed
