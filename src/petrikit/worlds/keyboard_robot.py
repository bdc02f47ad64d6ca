"""The ``keyboard-physics`` executor: the TPN's symbols run on the simulated robot.

Each symbol of a component (``arm`` with goal ``(x, z)``, ``finger1``..``finger3`` with
goal ``(q,)``) becomes a trapezoidal move from where the component's set-point is to
the goal over the symbol's duration (the thesis's trajectory generator, section 4.8),
or, when it carries a learned DMP (``extra["shape"]``) and ``primitives`` is ``"dmp"``,
that shape toward the goal over the duration,
tracked by the joint controllers at 1 kHz. The symbol completes when the component has
settled at its goal within a tolerance, no sooner than its duration. So an execution
delay is what the dynamics make it: a finger held up by a key's spring, or an arm
still ringing.

The executor owns a :class:`~petrikit.worlds.keyboard_physics.KeyboardWorld`. Whoever
runs the controller steps it: :meth:`KeyboardRobot.advance_to` moves the simulation
on to a time of the controller's clock, reporting completions on the way.
``petrikit.demos`` does this at 300 Hz. The executor is registered through the
``petrikit`` entry-point group in petrikit's own ``pyproject.toml``, the way a
third-party package would register its executors.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, Literal

import numpy as np
from pydantic import Field

from petrikit.errors import PluginError
from petrikit.plugins.hookspecs import hookimpl
from petrikit.plugins.interfaces import Executor
from petrikit.plugins.specs import ExecutorSpec, PluginOptions
from petrikit.symbols import ExecSymbol
from petrikit.worlds.keyboard_control import JointPID, SampledMove, Trapezoid
from petrikit.worlds.keyboard_physics import JOINTS, KeyboardWorld
from petrikit.worlds.keyboard_scene import KeyboardScene

__all__ = ["JOINTS", "KeyboardRobot", "RobotOptions"]



class RobotOptions(PluginOptions):
    keyboard_offset: float = Field(0.0, description="the keyboard shifted sideways, in keys")
    arm_tolerance: float = Field(0.002, gt=0, description="arm settled within this (m)")
    arm_speed: float = Field(0.02, gt=0, description="... and slower than this (m/s)")
    finger_tolerance: float = Field(0.03, gt=0, description="finger settled within (rad)")
    finger_speed: float = Field(0.5, gt=0, description="... and slower than this (rad/s)")
    primitives: Literal["dmp", "straight"] = Field(
        "dmp", description="run a symbol that carries a learned DMP as that shape (else "
        "trapezoidal), or every symbol as a trapezoidal move")


class KeyboardRobot(Executor):
    """Runs execution symbols on the physics keyboard world (see the module docs)."""

    def __init__(self, options: RobotOptions | None = None, *,
                 world: KeyboardWorld | None = None) -> None:
        super().__init__()
        self.options = options or RobotOptions.model_validate({})
        self.world = world if world is not None else KeyboardWorld(
            KeyboardScene(offset=self.options.keyboard_offset))
        self.pid = JointPID()
        self.clock: Callable[[], float] = lambda: self.world.time
        now = self.world.positions()
        # per joint: (start time, move); the set-point is the last move's
        self.moves: list[tuple[float, Any]] = [(0.0, Trapezoid(q, q, 0.0))
                                                     for q in now.tolist()]
        self.pending: dict[int, tuple[ExecSymbol, tuple[int, ...], float]] = {}
        self.log: list[tuple[ExecSymbol, float, float]] = []     # symbol, start, end
        self._logged: dict[int, int] = {}

    def set_clock(self, clock: Callable[[], float]) -> None:
        self.clock = clock

    def place(self, positions: Iterable[float]) -> None:
        """Start from ``positions`` (COMPONENTS order), at rest, set-points there."""
        q = [float(x) for x in positions]
        self.world.place(q)
        self.moves = [(self.world.time, Trapezoid(x, x, 0.0)) for x in q]

    def _start(self, symbol: ExecSymbol) -> None:
        joints = JOINTS.get(symbol.component)
        if joints is None:
            self._failed(symbol, f"the keyboard robot has no component "
                                 f"{symbol.component!r}; it has {', '.join(JOINTS)}")
            return
        goal = [float(g) for g in symbol.goal]
        if len(goal) != len(joints):
            self._failed(symbol, f"{symbol.component}: a goal of {len(joints)} values "
                                 f"expected, got {len(goal)}")
            return
        now = self.clock()
        duration = max(0.0, float(symbol.duration))
        here = [self.moves[j][1].at(now - self.moves[j][0])[0] for j in joints]
        shape = symbol.extra.get("shape") if self.options.primitives == "dmp" else None
        if shape is not None and shape.dims == len(joints) and duration > 0:
            from petrikit.primitives import rollout

            t, y = rollout(shape, start=here, goal=goal, duration=duration,
                           dt=self.world.scene.timestep)
            for k, j in enumerate(joints):
                self.moves[j] = (now, SampledMove(t, y[:, k]))
        else:
            for j, x, g in zip(joints, here, goal, strict=True):
                self.moves[j] = (now, Trapezoid(x, g, duration))
        self.pending[symbol.id] = (symbol, joints, now + duration)
        self._logged[symbol.id] = len(self.log)
        self.log.append((symbol, now, float("nan")))

    def _cancel(self, symbol: ExecSymbol) -> None:
        self.pending.pop(symbol.id, None)
        super()._cancel(symbol)

    def set_point(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        out = np.array([move.at(t - start) for start, move in self.moves])
        return out[:, 0], out[:, 1]

    def advance_to(self, t: float) -> None:
        """Step the world until its clock reaches ``t``, reporting every symbol whose
        component settles on the way (at the step it settled)."""
        world = self.world
        if not np.isfinite(t):
            raise PluginError(f"advance_to needs a finite time, got {t!r}")
        while world.time < t - 1e-9:
            position, velocity = self.set_point(world.time)
            world.command(self.pid(world, position, velocity))
            world.step()
            if self.pending:
                self._settle()

    def _settle(self) -> None:
        world, o = self.world, self.options
        now = world.time
        q, v = world.positions(), world.velocities()
        for sid, (symbol, joints, due) in list(self.pending.items()):
            if now + 1e-9 < due:
                continue
            arm = symbol.component == "arm"
            tolerance = o.arm_tolerance if arm else o.finger_tolerance
            speed = o.arm_speed if arm else o.finger_speed
            goals = [self.moves[j][1].goal for j in joints]
            if all(abs(q[j] - g) <= tolerance and abs(v[j]) <= speed
                   for j, g in zip(joints, goals, strict=True)):
                del self.pending[sid]
                k = self._logged[sid]
                self.log[k] = (symbol, self.log[k][1], now)
                self._done(symbol, at=now)


@hookimpl
def petrikit_executors() -> list[ExecutorSpec]:
    return [ExecutorSpec("keyboard-physics", KeyboardRobot, RobotOptions,
                         "the keyboard robot simulated on MuJoCo: trapezoidal moves, "
                         "joint controllers, completion when settled")]

