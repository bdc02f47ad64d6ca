"""What fitting each move's speed profile costs the velocity segmenter: 1,500 minimum-jerk
moves recorded at 100 Hz (105,000 samples, sensor noise 0.0003), segmented with the
thesis's thresholds alone and with the fitted profiles (the default), in this process
(pytest-benchmark; not in the test run).

    python -m pytest benchmarks/test_bench_segment.py --benchmark-only -p no:xdist
"""

from __future__ import annotations

import numpy as np
import pytest

from petrikit.plugins.segmenters.velocity import VelocityOptions, VelocitySegmenter
from petrikit.worlds.scripted import perform


@pytest.fixture(scope="module")
def long_recording():
    rng = np.random.default_rng(0)
    steps = []
    for _ in range(1500):
        steps += [("move", float(rng.uniform(-1, 1)), float(rng.uniform(0.2, 0.6))),
                  ("wait", 0.3)]
    demo = perform({"arm": steps}, seed=1, noise=0.0003, smooth=True)
    return demo.times, demo.components["arm"]


@pytest.mark.benchmark(group="velocity segmenter, 1,500 moves")
@pytest.mark.parametrize("profile", ["thresholds", "auto"])
def test_segment_a_long_recording(benchmark, long_recording, profile):
    times, samples = long_recording
    segmenter = VelocitySegmenter(VelocityOptions(profile=profile))
    symbols = benchmark.pedantic(segmenter.segment, args=(times, samples, "arm"), rounds=3,
                                 iterations=1)
    assert sum(not s.is_wait for s in symbols) > 1000
