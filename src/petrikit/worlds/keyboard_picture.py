"""A picture of the keyboard scene at a few instants: MuJoCo's offscreen renderer when
the machine has one, otherwise the geometry drawn with matplotlib (and it says so).

Offscreen rendering needs an OpenGL platform (EGL here). Choosing one happens when
``mujoco`` is imported, and a missing library can fail that import, so the renderer
runs in a child process. The world the caller holds is never put at risk: the child
gets the scene's parameters and the joint positions as JSON on its standard input.

>>> from petrikit.worlds.keyboard_physics import KeyboardWorld
>>> import tempfile, pathlib
>>> world = KeyboardWorld()
>>> path = pathlib.Path(tempfile.mkdtemp()) / "scene.png"
>>> how = picture(world.scene, [(0.0, world.snapshot())], path)
>>> how in ("rendered", "drawn") and path.exists()
True
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import subprocess
import sys
from collections.abc import Sequence

import numpy as np

from petrikit.worlds.keyboard_scene import KeyboardScene

__all__ = ["picture"]

_RENDER = """
import json, sys
import numpy as np
import mujoco
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from petrikit.worlds.keyboard_scene import KeyboardScene
job = json.load(sys.stdin)
scene = KeyboardScene(**job["scene"])
model = mujoco.MjModel.from_xml_string(scene.mjcf())
data = mujoco.MjData(model)
renderer = mujoco.Renderer(model, 360, 480)
shots = job["shots"]
fig, axes = plt.subplots(1, len(shots), figsize=(4.2 * len(shots), 3.4), squeeze=False)
for ax, (t, qpos) in zip(axes[0], shots):
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    renderer.update_scene(data, camera="front")
    ax.imshow(renderer.render())
    ax.set_title(f"t = {t:.2f} s")
    ax.axis("off")
fig.tight_layout()
fig.savefig(job["path"], dpi=100, bbox_inches="tight")
"""


def picture(scene: KeyboardScene, shots: Sequence[tuple[float, np.ndarray]],
            path: str | pathlib.Path) -> str:
    """Write one image of the scene per ``(time, qpos)`` side by side to ``path``;
    ``"rendered"`` when MuJoCo drew them offscreen, else ``"drawn"`` (matplotlib)."""
    job = {"scene": _scene_fields(scene), "path": str(path),
           "shots": [(float(t), [float(x) for x in q]) for t, q in shots]}
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    try:
        done = subprocess.run([sys.executable, "-c", _RENDER], input=json.dumps(job),
                              capture_output=True, text=True, env=env, timeout=120, check=False)
    except (OSError, subprocess.TimeoutExpired):
        done = None
    if done is not None and done.returncode == 0 and pathlib.Path(path).exists():
        return "rendered"
    _draw(scene, shots, pathlib.Path(path))
    return "drawn"


def _scene_fields(scene: KeyboardScene) -> dict[str, object]:
    fields = dataclasses.asdict(scene)
    fields["key_names"] = list(scene.key_names)
    return fields


def _draw(scene: KeyboardScene, shots: Sequence[tuple[float, np.ndarray]],
          path: pathlib.Path) -> None:
    """The scene seen from the front, from its geometry: keys (a pressed one lower),
    the hand and its fingertips."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from petrikit.worlds.keyboard_physics import KeyboardWorld

    world = KeyboardWorld(scene)
    fig, axes = plt.subplots(1, len(shots), figsize=(4.2 * len(shots), 2.6), squeeze=False)
    for ax, (t, qpos) in zip(axes[0], shots, strict=True):
        world.data.qpos[:] = qpos
        world._mj.mj_forward(world.model, world.data)
        for key, angle in zip(world.keys, world.key_angles().tolist(), strict=True):
            drop = angle * (scene.key_length - scene.tip_from_front)
            ax.add_patch(Rectangle((key.x - scene.pitch / 2 + 0.0006, -0.02 - drop),
                                   scene.pitch - 0.0012, 0.02, facecolor="0.95",
                                   edgecolor="0.3"))
        x, z = world.positions()[:2]
        knuckle_z = scene.tip_radius + scene.hover + z
        ax.add_patch(Rectangle((x - 1.5 * scene.pitch, knuckle_z), 3 * scene.pitch, 0.016,
                               facecolor="#d9b39a"))
        for i, q in enumerate(world.positions()[2:].tolist()):
            tip_z = knuckle_z - scene.finger_length * np.sin(q)
            ax.plot([x + (i - 1) * scene.pitch] * 2, [knuckle_z, tip_z], color="#b07a60",
                    linewidth=4)
        ax.set_xlim(-0.03, scene.pitch * (len(world.keys) + 1))
        ax.set_ylim(-0.04, 0.06)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.2f} s (drawn: no offscreen OpenGL)")
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
