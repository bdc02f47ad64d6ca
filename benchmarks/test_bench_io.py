"""DSL and PNML reading speed (pytest-benchmark; not part of the test run).

    python -m pytest benchmarks/test_bench_io.py --benchmark-only
"""

from __future__ import annotations

import pytest
from nets import ring

from petrikit.dsl import parse_net
from petrikit.io.pnml import dumps_pnml, loads_pnml


def _explicit_dsl(n: int) -> str:
    """n places and n transitions written out one per line (no loops)."""
    lines = [f"net generated_{n}"]
    lines += [f"place p{i} = {1 if i % 3 == 0 else 0}" for i in range(n)]
    lines += [f"transition t{i} : p{i} + p{(i + 3) % n} -> p{(i + 1) % n} + 2 p{(i + 4) % n}"
              for i in range(n)]
    return "\n".join(lines) + "\n"


@pytest.mark.benchmark(group="DSL parse and compile")
def test_parse_10000_transitions(benchmark):
    text = _explicit_dsl(10_000)
    net = benchmark.pedantic(parse_net, args=(text,), rounds=3, iterations=1)
    assert len(net.transitions) == 10_000
    benchmark.extra_info["bytes"] = len(text)


@pytest.mark.benchmark(group="DSL parse and compile")
def test_parse_10_kilobytes(benchmark):
    text = _explicit_dsl(180)
    assert 9_000 < len(text) < 12_000
    benchmark(parse_net, text)
    benchmark.extra_info["bytes"] = len(text)


@pytest.mark.benchmark(group="PNML load")
def test_load_pnml_1000_by_1000(benchmark):
    text = dumps_pnml(ring(1000))
    # time the P/T reader: drop petrikit's own (DSL) part so the XML path is what is measured
    start = text.index("<toolspecific")
    end = text.index("</toolspecific>") + len("</toolspecific>")
    skeleton = text[:start] + text[end:]
    net = benchmark(loads_pnml, skeleton)
    assert len(net.places) == 1000
    assert len(net.transitions) == 1000
    benchmark.extra_info["bytes"] = len(skeleton)


@pytest.mark.benchmark(group="PNML load")
def test_load_petrikit_pnml_1000_by_1000(benchmark):
    text = dumps_pnml(ring(1000))
    net = benchmark(loads_pnml, text)
    assert len(net.transitions) == 1000
