"""The layered layout: what every drawing keeps, on random graphs, and the exact
least-squares step against scipy's isotonic regression."""

from __future__ import annotations

import itertools
import math
import pathlib

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from petrikit.dsl import load_net
from petrikit.view import layout
from petrikit.view.layout import LAYER_GAP, NODE_GAP, layered, net_drawing

EXAMPLES = pathlib.Path(__file__).parent.parent / "examples"

graphs = st.integers(1, 14).flatmap(lambda n: st.tuples(
    st.just(n),
    st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=3 * n),
    st.lists(st.floats(4, 80), min_size=n, max_size=n)))


@settings(max_examples=150, deadline=None)
@given(graphs)
def test_every_drawing_keeps_its_arcs_layered_and_its_nodes_apart(graph):
    n, edges, widths = graph
    drawing = layered([str(i) for i in range(n)], edges, widths=widths, wrap=False)
    pos = drawing.positions
    assert len(drawing.routes) == len(edges)
    for (u, v), route in zip(edges, drawing.routes, strict=True):
        assert route[0] == pos[u]
        assert route[-1] == pos[v]
        if u != v:      # one layer per step, up or down, never within a layer
            steps = {round(b[1] - a[1], 6) for a, b in itertools.pairwise(route)}
            assert steps in ({LAYER_GAP}, {-LAYER_GAP})
    for k in set(drawing.layers):
        members = sorted((pos[v][0], v) for v in range(n) if drawing.layers[v] == k)
        for (x1, a), (x2, b) in itertools.pairwise(members):
            assert x2 - x1 >= (widths[a] + widths[b]) / 2 + NODE_GAP - 1e-6
    again = layered([str(i) for i in range(n)], edges, widths=widths, wrap=False)
    assert again == drawing                             # deterministic


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-50, 50), min_size=1, max_size=12))
def test_the_least_squares_step_is_exact(targets):
    """Each layer's positions are the weighted isotonic regression of its targets less
    the gaps: the same as scipy's, which is not imported at run time (0.5 s)."""
    from scipy.optimize import isotonic_regression

    n = len(targets)
    row = list(range(n))
    x = [0.0] * n + list(targets)             # one neighbour each, where it pulls
    extents = ([5.0] * 2 * n, [5.0] * 2 * n)
    up = [[n + i] for i in range(n)] + [[] for _ in range(n)]
    layout._fit_layer(row, x, extents, (up,), n=0, span=0.0)   # n=0: all weigh 8
    offsets = np.arange(n) * (10.0 + NODE_GAP)
    expected = isotonic_regression(np.array(targets) - offsets).x + offsets
    assert np.allclose(x[:n], expected, atol=1e-9)


def test_a_ring_of_components_is_drawn_round_in_order():
    """The philosophers sit round the table: philosopher i + 1 next to i, one turn in all."""
    for n in (5, 40):
        drawing = net_drawing(load_net(EXAMPLES / "philosophers.pn", defines={"N": n}))
        assert drawing.radial
        cx, cy = drawing.width / 2, drawing.height / 2
        angles = [math.atan2(drawing.places[f"think[{i}]"][1] - cy,
                             drawing.places[f"think[{i}]"][0] - cx) for i in range(1, n + 1)]
        turn = sum((b - a) % (2 * math.pi)
                   for a, b in zip(angles, angles[1:] + angles[:1], strict=True))
        assert math.isclose(turn, 2 * math.pi)


def test_a_workflow_reads_top_down_with_no_crossing():
    drawing = net_drawing(load_net(EXAMPLES / "fig3_3.pn"))
    assert not drawing.radial
    assert drawing.crossings == 0
    assert drawing.places["P0"][1] < drawing.transitions["T0"][1] < drawing.places["P1"][1]


def test_parallel_arcs_are_drawn_side_by_side():
    from petrikit.dsl import parse_net

    net = parse_net("place a = 1\nplace b\ntransition t : a -> a + b")
    drawing = net_drawing(net)
    into, out_of = drawing.arcs[0], drawing.arcs[1]         # a -> t and t -> a
    assert into[0] != out_of[-1]
    assert into[-1] != out_of[0]
