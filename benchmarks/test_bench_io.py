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


def _mcc_style_pnml(places: int, transitions: int, seed: int = 1) -> str:
    """A contest-style P/T file (names, markings, inscriptions, graphics): two input and
    two output arcs per transition."""
    import random

    rng = random.Random(seed)
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           '<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml">',
           '<net id="big" type="http://www.pnml.org/version-2009/grammar/ptnet">',
           '<page id="page0"><name><text>DEFAULT_PAGE</text></name>']
    for i in range(places):
        mark = "<initialMarking><text>1</text></initialMarking>" if i % 10 == 0 else ""
        out.append(f'<place id="p{i}"><name><text>p{i}</text></name>'
                   f'<graphics><position x="{i}" y="0"/></graphics>{mark}</place>')
    out += [f'<transition id="t{j}"><name><text>t{j}</text></name></transition>'
            for j in range(transitions)]
    k = 0
    for j in range(transitions):
        for source, target in [(f"p{rng.randrange(places)}", f"t{j}") for _ in range(2)] + \
                [(f"t{j}", f"p{rng.randrange(places)}") for _ in range(2)]:
            out.append(f'<arc id="a{k}" source="{source}" target="{target}"><inscription>'
                       '<text>1</text></inscription></arc>')
            k += 1
    return "\n".join([*out, "</page>", "</net>", "</pnml>"])


@pytest.mark.benchmark(group="PNML load")
def test_load_contest_style_pnml_27370_transitions(benchmark):
    # issue 24's held-out case had 754 places and 27,370 transitions (8.3 s to load then)
    data = _mcc_style_pnml(754, 27_370).encode()
    net = benchmark.pedantic(loads_pnml, args=(data,), kwargs={"ids": True}, rounds=3,
                             iterations=1)
    assert len(net.transitions) == 27_370
    benchmark.extra_info["transitions_per_second"] = round(
        27_370 / benchmark.stats.stats.mean)
