"""The figures of docs/dmp.md: a DMP against a straight move on a curved demonstrated
segment, at the demonstrated goal and at shifted goals, and the physics keyboard robot
played with learned shapes against trapezoids (mean |IETE| over the 28 events).

    python benchmarks/dmp_shape.py
"""

from __future__ import annotations

import numpy as np

from petrikit.primitives import Shape, rms, rollout, straight
from petrikit.profiles.tpn.learn import learn
from petrikit.worlds.scripted import perform

BOW = {"arm": [("move", (1.0, 0.0), 0.8, (0.0, 0.25)), ("wait", 0.5),
               ("move", (0.0, 0.0), 0.6)]}


def shape_errors() -> list[tuple[str, float, float]]:
    demo = perform(BOW, seed=3, jitter=0.0)
    info = dict(learn(demo, dmp=True).place("P0").annotations)
    shape = Shape.from_annotations(info)
    assert shape is not None
    inside = (demo.times >= info["start"] - 1e-9) & (demo.times <= info["end"] + 1e-9)
    seg = demo.components["arm"][inside]
    a, b, n = seg[0], seg[-1], len(seg)
    rows = []
    for shift in ((0.0, 0.0), (0.3, 0.0), (0.3, 0.2), (-0.3, 0.1)):
        goal = b + np.asarray(shift)
        u = np.linspace(0.0, 1.0, n)[:, None]
        wanted = a + u * (goal - a) + (seg - (a + u * (b - a)))
        _, path = rollout(shape, start=a, goal=goal, duration=info["duration"])
        rows.append((f"{shift}", rms(path, wanted), rms(straight(a, goal, n), wanted)))
    return rows


def keyboard_iete() -> dict[bool, list[float]]:
    from petrikit.demos.keyboard_physics import play_physics
    from petrikit.profiles.tpn.metrics import iete
    from petrikit.worlds.keyboard_teacher import record_demonstration

    rec = record_demonstration(seed=5)
    demo_times = [e.time for e in rec.events]
    out: dict[bool, list[float]] = {}
    for dmp in (False, True):
        net = learn(rec.demonstration, options={"min_wait": 0.05}, dmp=dmp)
        out[dmp] = []
        for speed in (1, 2, 3):
            times = [e.time for e in play_physics(net, rec.demonstration, speed=speed).events]
            n = min(len(times), len(demo_times))
            errors = iete([t / speed for t in demo_times[:n]], times[:n])
            out[dmp].append(1000 * float(np.mean(np.abs(errors))))
    return out


if __name__ == "__main__":
    print("shift of the goal   DMP RMS    straight RMS")
    for shift, ours, line in shape_errors():
        print(f"{shift:18s}  {1000 * ours:6.1f} mm  {1000 * line:6.1f} mm")
    for dmp, values in keyboard_iete().items():
        print(("DMP        " if dmp else "trapezoids ") + "mean |IETE| x1/x2/x3: "
              + " / ".join(f"{v:.1f}" for v in values) + " ms")
