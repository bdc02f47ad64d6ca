"""The figures of docs/merging.md on the physics keyboard: ten recordings of the teacher
merged into one net, whole process; and how close the note-on intervals of the nets
played on the simulated robot come to the score's (the teacher's beat, no jitter).

    python benchmarks/merge_keyboard.py
"""

from __future__ import annotations

import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

from petrikit.demos.keyboard_physics import play_physics
from petrikit.profiles.tpn.learn import learn
from petrikit.profiles.tpn.merge import learn_many
from petrikit.worlds.keyboard_teacher import MELODY, record_demonstration

OPTIONS = {"min_wait": 0.05, "min_goal_distance": 0.005}


def score_intervals(beat: float = 0.5) -> np.ndarray:
    onsets, t = [], 1.2
    for i in range(len(MELODY)):
        if i == 7:
            t += beat
        onsets.append(t)
        t += beat
    return np.diff(onsets)


def interval_error(events: list) -> float:
    ons = [e.time for e in events if e.kind == "on"]
    return 1000 * float(np.mean(np.abs(np.diff(ons) - score_intervals())))


if __name__ == "__main__":
    recs = [record_demonstration(seed=s) for s in range(5, 15)]
    with tempfile.TemporaryDirectory() as tmp:
        paths = [str(r.write(pathlib.Path(tmp) / f"take{k}")[0]) for k, r in enumerate(recs)]
        begin = time.perf_counter()
        subprocess.run([sys.executable, "-m", "petrikit", "learn", *paths, "--option",
                        "min_wait=0.05", "--option", "min_goal_distance=0.005", "-o",
                        str(pathlib.Path(tmp) / "merged.pn")], check=True,
                       capture_output=True)
        print(f"petrikit learn, 10 recordings: {time.perf_counter() - begin:.2f} s "
              "whole process")
    print(f"the recordings: {np.mean([interval_error(r.events) for r in recs]):.1f} ms")
    single = [interval_error(play_physics(learn(r.demonstration, options=OPTIONS),
                                          r.demonstration).events) for r in recs[:5]]
    print(f"nets of single recordings: {np.mean(single):.1f} ms "
          f"({min(single):.1f}-{max(single):.1f})")
    for n in (3, 5, 10):
        net = learn_many([r.demonstration for r in recs[:n]], options=OPTIONS).net
        played = play_physics(net, recs[0].demonstration)
        print(f"merging {n}: {interval_error(played.events):.1f} ms")
