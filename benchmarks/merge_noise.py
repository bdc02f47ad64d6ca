"""Noisy demonstrations of one task (tests/test_merge_noise.py's: random three-component
tasks, minimum-jerk moves, 2 % jitter on durations, 20 ms on starts, sensor noise, two of
five with an ornament): how many sets of five merge with the default options, how many
sets mixing two tasks are refused, and how far the learned move starts lie from the
script's, for the merged net and for single demonstrations (the starts the learned
places carry).

    python benchmarks/merge_noise.py [SETS] [NOISE]
"""

from __future__ import annotations

import sys

import numpy as np

sys.path.insert(0, "tests")
from test_merge_noise import random_task, recordings

from petrikit.profiles.tpn.align import MergeError
from petrikit.profiles.tpn.learn import learn
from petrikit.profiles.tpn.merge import learn_many

START = 0.2


def truth(script: dict) -> dict[str, list[float]]:
    """Each component's move starts as the script says (no jitter)."""
    out = {}
    for c, steps in script.items():
        t, starts = START, []
        for step in steps:
            if step[0] == "move":
                starts.append(t)
            t += step[2] if step[0] == "move" else step[1]
        out[c] = starts
    return out


def start_error(net, expected: dict[str, list[float]]) -> float | None:
    """Mean |learned start - script start| over the moves of the main performance (each
    move place's ``start``), both from the first move, in ms; None when the net has another number of moves than
    the script for some component (the merge keeps the ornament as a branch, off the
    main performance)."""
    learned: dict[str, list[float]] = {}
    for p in net.places:
        info = dict(p.annotations)
        if info.get("primitive") == "move" and info.get("support", 1.0) >= 0.5 and \
                "branch" not in info:
            learned.setdefault(info["component"], []).append(float(info["start"]))
    if any(len(learned.get(c, [])) != len(starts) for c, starts in expected.items()):
        return None
    # both timed from their first move: a recording's own start is no part of the task
    first_learned = min(min(v) for v in learned.values())
    first_script = min(min(v) for v in expected.values())
    errors = [abs((a - first_learned) - (b - first_script))
              for c, starts in expected.items()
              for a, b in zip(sorted(learned[c]), starts, strict=True)]
    return 1000 * float(np.mean(errors))


def main(count: int = 20, noise: float = 0.0003) -> None:
    for smooth, ornaments in ((True, 2), (True, 0), (False, 0), (False, 2)):
        merged_ok, refused, merged_err, single_err = 0, 0, [], []
        for seed in range(count):
            expected = truth(random_task(np.random.default_rng(seed)))
            demos = recordings(seed, noise, ornaments=ornaments, smooth=smooth)
            try:
                e = start_error(learn_many(demos).net, expected)
                merged_ok += 1
                if e is not None:
                    merged_err.append(e)
            except MergeError:
                pass
            for demo in demos[ornaments:]:
                e = start_error(learn(demo), expected)
                if e is not None:
                    single_err.append(e)
            try:
                learn_many(recordings(seed, noise, n=3, ornaments=0, smooth=smooth)
                           + recordings(seed + 1, noise, n=2, ornaments=0, smooth=smooth))
            except MergeError:
                refused += 1
        print(f"{'minimum-jerk' if smooth else 'constant-speed'} moves, {ornaments} of 5 "
              f"with an ornament, noise {noise}: {merged_ok} of {count} sets of one task "
              f"merged, {refused} of {count} sets of two tasks refused; move starts "
              f"{np.mean(merged_err):.1f} ms from the script merged ({len(merged_err)} nets),"
              f" {np.mean(single_err):.1f} ms single ({len(single_err)} nets)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20,
         float(sys.argv[2]) if len(sys.argv) > 2 else 0.0003)
