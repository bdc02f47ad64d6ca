"""Whole-process figures: the commands a user runs, start to exit, imports included.

    python -m pytest benchmarks/test_bench_pipeline.py --benchmark-only

Each case runs ``python -m petrikit.cli ...`` in a fresh process; the time is
pytest-benchmark's, the peak resident memory (the child's ``ru_maxrss``, read
with ``os.wait4``) goes to ``extra_info["peak_mb"]`` and, for explorations,
``extra_info["bytes_per_state"]``.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import tempfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
MCC = ROOT / "tests" / "data" / "mcc"


def _run(args: list[str]) -> tuple[int, str, int]:
    """Exit code, standard output and peak RSS in bytes of one petrikit process."""
    with tempfile.TemporaryFile("w+") as out, subprocess.Popen(
            [sys.executable, "-m", "petrikit.cli", *args], stdout=out,
            stderr=subprocess.DEVNULL, cwd=ROOT) as proc:
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        return proc.returncode, out.read(), usage.ru_maxrss * 1024


def _measure(benchmark, args: list[str], rounds: int = 3) -> tuple[int, str]:
    peaks: list[int] = []
    result: list[tuple[int, str]] = []

    def once() -> None:
        code, out, peak = _run(args)
        peaks.append(peak)
        result.append((code, out))

    benchmark.pedantic(once, rounds=rounds, iterations=1)
    benchmark.extra_info["peak_mb"] = round(max(peaks) / 2**20, 1)
    benchmark.extra_info["command"] = "petrikit " + " ".join(args)
    return result[-1]


@pytest.mark.benchmark(group="whole process: reach --symbolic")
@pytest.mark.parametrize(("net", "n", "states"), [("kanban", 20, 805_422_366_595),
                                                  ("philosophers", 100, 3**100)])
def test_reach_symbolic(benchmark, net, n, states):
    args = ["reach", str(EXAMPLES / f"{net}.pn"), "-D", f"N={n}", "--symbolic", "--json"]
    code, out = _measure(benchmark, args)
    assert (code, json.loads(out)["states"]) == (0, states)


@pytest.mark.benchmark(group="whole process: reach --no-edges")
@pytest.mark.parametrize(("net", "n", "states", "jobs"), [("kanban", 5, 2_546_432, None),
                                                          ("philosophers", 13, 1_594_323, None),
                                                          ("kanban", 6, 11_261_376, None),
                                                          ("kanban", 6, 11_261_376, 1)])
def test_reach_states_only(benchmark, net, n, states, jobs):
    """As the README's rows: every core by default, and Kanban(6) on one thread."""
    args = ["reach", str(EXAMPLES / f"{net}.pn"), "-D", f"N={n}", "--no-edges", "--json"]
    if jobs is not None:
        args += ["--jobs", str(jobs)]
    code, out = _measure(benchmark, args)
    data = json.loads(out)
    assert code == 0
    assert (data["states"], data["complete"]) == (states, True)
    benchmark.extra_info["bytes_per_state"] = round(
        benchmark.extra_info["peak_mb"] * 2**20 / states, 1)


@pytest.mark.benchmark(group="whole process: check --require bounded")
@pytest.mark.parametrize(("path", "defines", "expected"), [
    (EXAMPLES / "kanban.pn", ["-D", "N=20"], 0),
    (EXAMPLES / "producer_consumer.pn", [], 1),
    (MCC / "DoubleLock-PT-p1s1" / "model.pnml", [], 1),
    (MCC / "FunctionPointer-PT-a002" / "model.pnml", [], 1),
], ids=["kanban20", "producer_consumer", "DoubleLock-PT-p1s1", "FunctionPointer-PT-a002"])
def test_check_bounded(benchmark, path, defines, expected):
    code, out = _measure(benchmark, ["check", str(path), *defines, "--require", "bounded",
                                     "--json"])
    assert code == expected
    data = json.loads(out)
    assert data["bounded"] is (expected == 0)
    if expected:
        assert data["witnesses"]          # a replayed pumping sequence names the places


@pytest.mark.benchmark(group="whole process: MCC examinations (60 s each)")
@pytest.mark.parametrize("exam", ["StateSpace", "UpperBounds", "ReachabilityCardinality",
                                  "ReachabilityFireability", "ReachabilityDeadlock",
                                  "OneSafe", "StableMarking", "QuasiLiveness", "Liveness"])
def test_mcc_kanban5(benchmark, exam):
    code, out = _measure(benchmark, ["mcc", str(MCC / "Kanban-PT-00005"), "--examination",
                                     exam, "--timeout", "60"], rounds=1)
    assert code == 0
    assert "CANNOT_COMPUTE" not in out


@pytest.mark.benchmark(group="whole process: a symmetric net, analysed on its unfolding")
def test_check_philosophers_colored(benchmark):
    """``petrikit check`` of the MCC's Philosophers-COL-000005 (target: under 2 s)."""
    code, out = _measure(benchmark, ["check", str(MCC / "Philosophers-COL-000005" /
                                                  "model.pnml"), "--json"])
    assert code == 0
    data = json.loads(out)
    assert data["state_space"]["states"] == 243
    assert data["state_space"]["engine"].startswith("unfolding (25 places, 25 transitions)")


@pytest.mark.benchmark(group="whole process: CTL and LTL")
def test_query_press_release(benchmark):
    """The README's small CTL and LTL example."""
    code, out = _measure(benchmark, ["query", "examples/press_release.pn", "AG EF up",
                                     "A G (down -> F (up or off))"])
    assert code == 1          # AG EF up is FALSE
    assert "TRUE (LTL_SCC)" in out


@pytest.mark.benchmark(group="whole process: CTL and LTL")
def test_query_kanban5_ltl_whole_product(benchmark):
    """An LTL formula that holds on Kanban(5), so nothing short of the whole space and
    product decides it (target: under 5 s)."""
    code, out = _measure(benchmark, ["query", str(MCC / "Kanban-PT-00005" / "model.pnml"),
                                     "A G (P1 >= 5 -> X P1 >= 4)"])
    assert code == 0
    assert "TRUE (LTL_SCC)" in out


@pytest.mark.benchmark(group="whole process: CTL and LTL")
def test_mcc_kanban5_ctl_fireability(benchmark):
    code, out = _measure(benchmark, ["mcc", str(MCC / "Kanban-PT-00005"), "--examination",
                                     "CTLFireability", "--timeout", "60"], rounds=1)
    assert code == 0
    assert out.count("FORMULA") == 16
