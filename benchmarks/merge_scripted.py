"""The timing figure of docs/merging.md: the learned move durations' mean error against
the script's, for one demonstration and for merging 2, 4, 8 and 16 (8 % jitter).

    python benchmarks/merge_scripted.py
"""

from __future__ import annotations

import numpy as np

from petrikit.profiles.tpn.learn import learn
from petrikit.profiles.tpn.merge import learn_many
from petrikit.worlds.scripted import perform

TRUTH = [0.5, 0.5, 0.4, 0.5, 0.6]
SCRIPT = {"arm": [("move", 1.0, 0.5), ("wait", 0.5), ("move", 2.0, 0.5), ("wait", 0.4),
                  ("move", 1.0, 0.4), ("wait", 0.5), ("move", 2.0, 0.5), ("wait", 0.3),
                  ("move", 0.0, 0.6)]}


def error(net) -> float:
    moves = [dict(p.annotations)["duration"] for p in net.places
             if dict(p.annotations).get("primitive") == "move"]
    return 1000 * float(np.mean(np.abs(np.subtract(moves, TRUTH))))


if __name__ == "__main__":
    demos = [perform(SCRIPT, seed=100 + i, jitter=0.08) for i in range(16)]
    print(f"one demonstration (mean over 16): {np.mean([error(learn(d)) for d in demos]):.1f} ms")
    for n in (2, 4, 8, 16):
        print(f"merging {n}: {error(learn_many(demos[:n]).net):.1f} ms")
