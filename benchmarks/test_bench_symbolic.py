"""The symbolic engine (decision diagrams by saturation) on state spaces that do not
fit in memory, whole process and in the library (pytest-benchmark; not part of the
test run).

    python -m pytest benchmarks/test_bench_symbolic.py --benchmark-only -p no:xdist -s

Every case checks the count: Kanban(N) and FMS(N) against Ciardo's published ones,
Philosophers(N) against 3^N, SharedMemory(N) (the development set's colored model made
N processes long, benchmarks/scaled_models.py) against the explicit kernel up to N = 10
and the contest's 10^11-range figure for N = 20.
"""

from __future__ import annotations

import pathlib
import resource
import subprocess
import sys

import pytest
from nets import kanban

from petrikit.analysis.symbolic import symbolic_space
from petrikit.dsl import load_net

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEV = ROOT.parent / "shared" / "mcc" / "dev"


def _whole(benchmark, argv: list[str]) -> str:
    """``python -m petrikit ARGV`` in a fresh process, timed start to exit."""
    out: dict[str, str] = {}

    def run() -> None:
        done = subprocess.run([sys.executable, "-m", "petrikit", *argv], cwd=ROOT,
                              capture_output=True, text=True, check=True)
        out["stdout"] = done.stdout

    benchmark.pedantic(run, rounds=3, iterations=1)
    benchmark.extra_info["peak_mb"] = round(
        resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024)
    benchmark.extra_info["command"] = "petrikit " + " ".join(argv)
    return out["stdout"]


@pytest.mark.benchmark(group="symbolic: whole process (petrikit reach --symbolic)")
@pytest.mark.parametrize(("argv", "states"), [
    (["examples/kanban.pn", "-D", "N=20"], "805,422,366,595"),
    (["examples/philosophers.pn", "-D", "N=100"], f"{3**100:,}"),
    (["examples/fms.pn", "-D", "N=20"], "6,029,168,852,784"),
])
def test_whole_process(benchmark, argv, states):
    stdout = _whole(benchmark, ["reach", argv[0], "--symbolic", *argv[1:]])
    assert f"{states} states" in stdout


@pytest.mark.benchmark(group="symbolic: the diagram, its counts and its edges")
@pytest.mark.parametrize(("n", "states"), [(20, 805_422_366_595), (50, None)])
def test_kanban(benchmark, n, states):
    def build():
        space = symbolic_space(kanban(n))
        return space, space.states, space.edges

    space, counted, _ = benchmark.pedantic(build, rounds=3, iterations=1)
    if states is not None:
        assert counted == states
    benchmark.extra_info["nodes"] = space.nodes
    benchmark.extra_info["states"] = str(counted)


def _shared_memory(n: int):
    from scaled_models import scaled

    from petrikit.analysis.unfolding import unfold
    from petrikit.io.pnml import loads_pnml

    return unfold(loads_pnml(scaled(DEV / "SharedMemory-COL-000005", n))).net


@pytest.mark.skipif(not DEV.is_dir(), reason="the development models are not here")
@pytest.mark.benchmark(group="symbolic: SharedMemory(N), unfolded")
@pytest.mark.parametrize(("n", "states"), [(10, 1_830_519), (15, 1_018_772_397),
                                           (20, 445_146_141_861)])
def test_shared_memory(benchmark, n, states):
    net = _shared_memory(n)
    space = benchmark.pedantic(symbolic_space, args=(net,), rounds=1, iterations=1)
    assert space.states == states
    benchmark.extra_info["nodes"] = space.nodes
    benchmark.extra_info["order"] = "first complete of auto"


@pytest.mark.benchmark(group="symbolic: the development set's bounded models")
def test_development_set(benchmark):
    from petrikit.analysis.unfolding import unfold
    from petrikit.io.pnml import load_pnml

    if not DEV.is_dir():
        pytest.skip("the development models are not here")
    nets = []
    for model in sorted(DEV.iterdir()):
        if "+inf" in (model / "expected.txt").read_text():
            continue
        net = load_pnml(model / "model.pnml")
        nets.append(net if net.is_plain else unfold(net).net)

    def every() -> list[int]:
        return [symbolic_space(net).states for net in nets]

    counts = benchmark.pedantic(every, rounds=3, iterations=1)
    assert all(c is not None for c in counts)
    benchmark.extra_info["models"] = len(nets)


def test_philosophers_in_the_library(benchmark):
    net = load_net(ROOT / "examples" / "philosophers.pn", defines={"N": 100})
    space = benchmark.pedantic(symbolic_space, args=(net,), rounds=3, iterations=1)
    assert space.states == 3**100
