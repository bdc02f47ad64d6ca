"""Symmetric nets (issue 25): the pruned unfolding and the quotient by a symmetry, whole
process where a user would compare.

    python -m pytest benchmarks/test_bench_symmetric_nets.py --benchmark-only
"""

from __future__ import annotations

import json
import pathlib
import tempfile

import pytest
from nets import colored_philosophers
from test_bench_pipeline import MCC, _measure

from petrikit.analysis import unfold
from petrikit.dsl import parse_net


@pytest.fixture(scope="module")
def philosophers_13() -> pathlib.Path:
    path = pathlib.Path(tempfile.mkdtemp()) / "philosophers_13.pn"
    path.write_text(colored_philosophers(13))
    return path


@pytest.mark.benchmark(group="whole process: reach, 13 colored philosophers")
@pytest.mark.parametrize("switch", [["--symmetry"], []], ids=["quotient", "every-marking"])
def test_reach_philosophers_13(benchmark, philosophers_13, switch):
    code, out = _measure(benchmark, ["reach", str(philosophers_13), "--no-edges", "--json",
                                     *switch])
    data = json.loads(out)
    assert code == 0
    assert data["states"] == 1_594_323
    benchmark.extra_info["stored"] = data.get("classes", data["states"])


@pytest.mark.benchmark(group="whole process: mcc StateSpace, Philosophers-COL-000005")
def test_mcc_state_space_on_the_quotient(benchmark):
    code, out = _measure(benchmark, ["mcc", str(MCC / "Philosophers-COL-000005"),
                                     "--examination", "StateSpace", "--timeout", "20"])
    assert code == 0
    assert "STATE_SPACE STATES 243 TECHNIQUES EXPLICIT SYMMETRIES" in out


@pytest.mark.benchmark(group="pruned unfolding")
def test_unfold_a_billion_value_range(benchmark):
    # a counter over 0..10**9 - 1 of which a thousand values are ever used
    net = parse_net("colorset L = int 0..999999999\nplace p : L = 3\nplace done\n"
                    "transition t when x < 1000 : p(x) -> p(x + 1)\n"
                    "transition stop when x == 1000 : p(x) -> done")
    u = benchmark.pedantic(unfold, args=(net,), rounds=3, iterations=1)
    assert len(u.net.transitions) == 998
    benchmark.extra_info["left_out_colors"] = u.pruned_places
