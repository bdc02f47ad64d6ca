"""The explicit state-space kernel on one thread and on two, whole process, paired
(pytest-benchmark; not part of the test run).

    python -m pytest benchmarks/test_bench_threads.py --benchmark-only -p no:xdist -s

Each case runs ``petrikit reach FILE --no-edges --jobs N`` in a fresh process, start to
exit (imports, parsing, the pilot exploration and the report included), with N = 1 and
N = 2 alternating in one run, and checks that both print the same counts.  The ratio
printed at the end is the issue's figure: two threads' time over one thread's.
"""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAIRS = 3

CASES = [("examples/kanban.pn", "N=6", "11,261,376 states, 115,708,992 edges"),
         ("examples/philosophers.pn", "N=13", "1,594,323 states, 16,120,377 edges")]


def _reach(path: str, define: str, jobs: int, edges: bool) -> tuple[float, str]:
    argv = [sys.executable, "-m", "petrikit", "reach", path, "-D", define, "--jobs", str(jobs)]
    if not edges:
        argv.append("--no-edges")
    started = time.perf_counter()
    done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, check=True)
    return time.perf_counter() - started, done.stdout


@pytest.mark.benchmark(group="threads: whole process, paired (petrikit reach --jobs)")
@pytest.mark.parametrize("edges", [False, True], ids=["states only", "with edges"])
@pytest.mark.parametrize(("path", "define", "counts"), CASES, ids=["Kanban(6)", "Philosophers(13)"])
def test_two_threads_against_one(benchmark, path, define, counts, edges):
    times: dict[int, list[float]] = {1: [], 2: []}

    def pairs() -> None:
        for _ in range(PAIRS):
            for jobs in (1, 2):
                seconds, out = _reach(path, define, jobs, edges)
                assert counts in out, out
                times[jobs].append(seconds)

    benchmark.pedantic(pairs, rounds=1, iterations=1)
    ratios = [two / one for one, two in zip(times[1], times[2], strict=True)]
    benchmark.extra_info.update(one=[round(t, 2) for t in times[1]],
                                two=[round(t, 2) for t in times[2]],
                                ratios=[round(r, 3) for r in ratios])
    name = re.sub(r"\W+", " ", path).split()[1]
    print(f"\n{name}({define[2:]}) {'edges' if edges else 'states'}: one thread "
          f"{min(times[1]):.2f}-{max(times[1]):.2f} s, two {min(times[2]):.2f}-"
          f"{max(times[2]):.2f} s, paired ratios {', '.join(f'{r:.2f}' for r in ratios)}")
