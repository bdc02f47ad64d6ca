"""The layered layout (petrikit.view.layout) of the philosophers: time for 25, 200 and
1,000 places, and the crossings against igraph's Sugiyama layout when igraph is
installed (pytest-benchmark; not in the test run).

    python -m pytest benchmarks/test_bench_layout.py --benchmark-only -p no:xdist -s
"""

from __future__ import annotations

import itertools
import pathlib

import pytest

from petrikit.dsl import load_net
from petrikit.view.layout import layered, net_drawing

NET = pathlib.Path(__file__).resolve().parents[1] / "examples" / "philosophers.pn"


@pytest.mark.parametrize("n", [5, 40, 200])
def test_layout_of_the_philosophers(benchmark, n):
    net = load_net(NET, defines={"N": n})
    drawing = benchmark.pedantic(net_drawing, args=(net,), rounds=3, iterations=1)
    print(f"\n{5 * n} places: {drawing.crossings} crossings, radial={drawing.radial}, "
          f"{drawing.width:.0f} x {drawing.height:.0f} px")


@pytest.mark.parametrize("n", [5, 40])
def test_crossings_against_igraph(n):
    igraph = pytest.importorskip("igraph")
    net = load_net(NET, defines={"N": n})
    names = [p.name for p in net.places] + list(net.transition_names)
    index = {name: i for i, name in enumerate(names)}
    edges = [(index[a.transition], index[a.place]) if a.kind == "output"
             else (index[a.place], index[a.transition]) for a in net.arcs]
    graph = igraph.Graph(n=len(names), edges=edges, directed=True)
    theirs = graph.layout_sugiyama(maxiter=100)
    # count igraph's crossings the same way: segments between adjacent layers
    segments: dict[float, list[tuple[float, float]]] = {}
    for e, (u, v) in enumerate(edges):
        points = [tuple(theirs.coords[u]), *map(tuple, theirs.edge_routing[e]),
                  tuple(theirs.coords[v])]
        if points[0][1] > points[-1][1]:
            points.reverse()
        for (x1, y1), (x2, _) in itertools.pairwise(points):
            segments.setdefault(y1, []).append((x1, x2))
    crossed = sum(1 for seg in segments.values() for i, (a1, b1) in enumerate(seg)
                  for a2, b2 in seg[i + 1:] if (a1 - a2) * (b1 - b2) < 0)
    ours = layered(names, edges, widths=[1.0] * len(names)).crossings
    print(f"\n{5 * n} places: igraph {crossed} crossings, petrikit {ours}")
    assert ours < crossed
