"""Layered (Sugiyama) drawings: where every node of a net or a state space goes, and
the path every arc takes.  One layout feeds the notebook picture (:mod:`.svg`) and the
page of ``petrikit view`` (:mod:`.page`), so both show the same drawing.

The steps are the classic ones (Sugiyama, Tagawa and Toda 1981; Healy and Nikolov,
"Hierarchical drawing algorithms", Handbook of Graph Drawing and Visualization, ch. 13):

1. **Cycles** are broken by reversing the arcs that go backwards in the order of
   Eades, Lin and Smyth's greedy heuristic for a small feedback arc set (1993).
2. **Layers** by longest path, sources pulled down next to what they feed; an arc
   over several layers gets a bend point (a dummy node) in each layer between.
3. **Order within the layers.**  The first order comes from a depth-first walk in
   definition order, so a net written as a ring of components starts as the ring
   unrolled.  Barycenter sweeps and adjacent swaps then reduce crossings, and the
   order with the fewest crossings counted is kept; the first order competes too.
4. **Coordinates.**  Each layer in turn is given the positions nearest, by least
   squares, to those of its nodes' neighbours, under the order and the spacing that
   the labels need.  That fit is exact: pool-adjacent-violators.  Long arcs weigh
   most, so they run straight, as in Graphviz.

A drawing far wider than tall is wrapped around a circle (a radial layered drawing,
Bachmaier 2007): the layers become rings, and what sat at the two ends of a layer
meet.  A ring of components then reads as a ring.

Why not a library: igraph 1.0's ``layout_sugiyama`` keeps no definition order and
folds a ring in two (136 crossings for the 25-place philosophers and 1,344 for the
200-place ones, where this gives 91 and 123 on a line, 20 and 123 as drawn; see
``benchmarks/test_bench_layout.py``); Graphviz's ``dot`` is a system program (the one
wheel that bundles it, pygraphviz 2.0's, unpacks to 114 MB) and took 28 s for the
200-place net; the JavaScript engines (elkjs, viz-js) would leave the notebook picture
out.  Everything here is deterministic:
ties keep definition order and no step is random, so the same net gives the same
drawing, byte for byte.

>>> drawing = layered(["a", "t", "b"], [(0, 1), (1, 2)], widths=[36, 32, 36])
>>> [round(y) for _, y in drawing.positions]
[30, 100, 170]
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from petrikit.core.petri.net import Net

__all__ = ["Drawing", "NetDrawing", "crossings", "label_width", "layered", "net_drawing"]

Point = tuple[float, float]
Extents = tuple[Sequence[float], Sequence[float]]
"""How far each node reaches left and right of its centre."""

LAYER_GAP = 70.0
"""Distance between consecutive layers, px."""

NODE_GAP = 14.0
"""Least gap between two nodes of a layer (beyond their widths), px."""

MARGIN = 30.0

WRAP_RATIO = 3.5
"""A drawing this many times wider than tall is wrapped around a circle."""

DUMMY_WIDTH = 10.0


@dataclass(frozen=True)
class Drawing:
    """Node centres (in the order the nodes were given), each arc's path from its
    source to its target (the centres at both ends and the bends between), and the
    picture's size, all in px."""

    positions: tuple[Point, ...]
    routes: tuple[tuple[Point, ...], ...]
    width: float
    height: float
    layers: tuple[int, ...]
    radial: bool = False
    crossings: int = 0
    """Pairs of arc segments that cross between adjacent layers, as counted in the
    order chosen (around the circle when radial)."""


def layered(names: Sequence[str], edges: Sequence[tuple[int, int]], *,
            widths: Sequence[float], labels: Sequence[float] | None = None,
            first: Sequence[int] = (), wrap: bool = True) -> Drawing:
    """Lay out a directed graph: ``names`` its nodes (only their number and order
    matter), ``edges`` its arcs as index pairs, ``widths`` the room each node's shape
    needs across its layer, ``labels`` the room its label takes to the right of it (none
    when not given: say a label under the node by its width), ``first`` the nodes
    that should start the flow where a cycle leaves a choice (a net's marked places).
    Parallel arcs and self-loops are allowed; a self-loop's route is its one node."""
    n = len(names)
    if len(widths) != n or (labels is not None and len(labels) != n):
        raise ValueError("layered: one width (and label width) per node")
    proper = [(u, v) for u, v in edges if u != v]
    order = _feedback_order(n, proper, first)
    rank = {v: k for k, v in enumerate(order)}
    forward = [(u, v) if rank[u] < rank[v] else (v, u) for u, v in proper]
    layer = _longest_path(n, forward, order)
    # the layered graph: nodes 0..n-1, then one dummy per layer an arc passes over
    node_layer = list(layer)
    left = [w / 2 for w in widths]
    right = [w / 2 + (labels[v] if labels is not None else 0.0) for v, w in enumerate(widths)]
    chains: list[list[int]] = []                    # per proper arc, top to bottom
    for u, v in forward:
        chain = [u]
        for k in range(layer[u] + 1, layer[v]):
            node_layer.append(k)
            left.append(DUMMY_WIDTH / 2)
            right.append(DUMMY_WIDTH / 2)
            chain.append(len(node_layer) - 1)
        chain.append(v)
        chains.append(chain)
    total = len(node_layer)
    down: list[list[int]] = [[] for _ in range(total)]
    up: list[list[int]] = [[] for _ in range(total)]
    for chain in chains:
        for a, b in itertools.pairwise(chain):
            down[a].append(b)
            up[b].append(a)
    rows = _initial_order(n, total, node_layer, down, up)
    height_layers = max(node_layer, default=0)
    height = MARGIN * 2 + height_layers * LAYER_GAP
    widest = max(sum(left[v] + right[v] + NODE_GAP for v in row) for row in rows)
    radial = wrap and widest > WRAP_RATIO * height and len(rows) > 1
    rows, crossed = _reduce_crossings(rows, down, up, cyclic=radial)
    xs, span = _coordinates(rows, (left, right), down, up, n, cyclic=radial)
    ys = [MARGIN + k * LAYER_GAP for k in node_layer]
    width = max((xs[v] + right[v] for v in range(total)), default=0.0) + MARGIN
    if radial:
        xs, ys, width, height = _wrap(xs, node_layer, right, span)
    points = list(zip(xs, ys, strict=True))
    routes: list[tuple[Point, ...]] = []
    proper_iter = iter(chains)
    for u, v in edges:
        if u == v:
            routes.append((points[u],))
            continue
        chain = next(proper_iter)
        path = tuple(points[c] for c in chain)
        routes.append(path if chain[0] == u else path[::-1])
    return Drawing(tuple(points[:n]), tuple(routes), width, height,
                   tuple(node_layer[:n]), radial, crossed)


def _feedback_order(n: int, edges: Sequence[tuple[int, int]],
                    first: Sequence[int]) -> list[int]:
    """Eades, Lin and Smyth: sinks go to the back, sources to the front, and otherwise
    the node with the most more arcs out than in goes to the front (``first`` before
    others, then the lowest index).  Arcs that point backwards in the result form a
    small feedback arc set."""
    out_deg = [0] * n
    in_deg = [0] * n
    succ: list[list[int]] = [[] for _ in range(n)]
    pred: list[list[int]] = [[] for _ in range(n)]
    for u, v in edges:
        out_deg[u] += 1
        in_deg[v] += 1
        succ[u].append(v)
        pred[v].append(u)
    preferred = set(first)
    alive = [True] * n
    front: list[int] = []
    back: list[int] = []
    sinks = [v for v in range(n) if out_deg[v] == 0]
    sources = [v for v in range(n) if in_deg[v] == 0 and out_deg[v] > 0]
    heapq.heapify(sinks)
    heapq.heapify(sources)

    def key(v: int) -> tuple[int, int, int]:
        return (in_deg[v] - out_deg[v], v not in preferred, v)

    best = [key(v) for v in range(n)]
    heapq.heapify(best)

    def remove(v: int) -> None:
        alive[v] = False
        for w in succ[v]:
            if alive[w]:
                in_deg[w] -= 1
                if in_deg[w] == 0 and out_deg[w] > 0:
                    heapq.heappush(sources, w)
                heapq.heappush(best, key(w))
        for w in pred[v]:
            if alive[w]:
                out_deg[w] -= 1
                if out_deg[w] == 0:
                    heapq.heappush(sinks, w)
                heapq.heappush(best, key(w))

    left = n
    while left:
        while sinks:
            v = heapq.heappop(sinks)
            if alive[v] and out_deg[v] == 0:
                back.append(v)
                remove(v)
                left -= 1
        while sources:
            v = heapq.heappop(sources)
            if alive[v] and in_deg[v] == 0 and out_deg[v] > 0:
                front.append(v)
                remove(v)
                left -= 1
        while left and best:
            entry = heapq.heappop(best)
            v = entry[2]
            if alive[v] and entry == key(v) and out_deg[v] > 0 and in_deg[v] > 0:
                front.append(v)
                remove(v)
                left -= 1
                break
    return front + back[::-1]


def _longest_path(n: int, forward: Sequence[tuple[int, int]],
                  order: Sequence[int]) -> list[int]:
    """Each node one layer below its lowest predecessor, taken in ``order`` (which the
    arcs all follow); then every source moves down to just above the first thing it
    feeds, which shortens its arcs and changes no other."""
    pred: list[list[int]] = [[] for _ in range(n)]
    succ: list[list[int]] = [[] for _ in range(n)]
    for u, v in forward:
        pred[v].append(u)
        succ[u].append(v)
    layer = [0] * n
    for v in order:
        if pred[v]:
            layer[v] = max(layer[u] for u in pred[v]) + 1
    for v in range(n):
        if not pred[v] and succ[v]:
            layer[v] = min(layer[w] for w in succ[v]) - 1
    return layer


def _initial_order(n: int, total: int, node_layer: Sequence[int],
                   down: Sequence[list[int]], up: Sequence[list[int]]) -> list[list[int]]:
    """Layers filled in the order a depth-first walk meets the nodes: from each real
    node in definition order not yet met, along arcs down before arcs up."""
    rows: list[list[int]] = [[] for _ in range(max(node_layer, default=0) + 1)]
    seen = [False] * total
    for start in range(n):
        if seen[start]:
            continue
        stack = [start]
        while stack:
            v = stack.pop()
            if seen[v]:
                continue
            seen[v] = True
            rows[node_layer[v]].append(v)
            nxt = [w for w in down[v] + up[v] if not seen[w]]
            stack.extend(reversed(nxt))
    return rows


def crossings(rows: Sequence[Sequence[int]], down: Sequence[Sequence[int]], *,
              cyclic: bool = False) -> int:
    """How many pairs of arc segments cross between adjacent layers.  On a line, the
    inversions of the lower ends (a Fenwick tree: E log V per pair of layers).  Around
    a circle (``cyclic``), where each segment takes the shorter way, two segments cross
    when the angle between them changes sign from one layer to the next (numpy, E^2)."""
    if cyclic:
        return _cyclic_crossings(rows, down)
    total = 0
    for k in range(len(rows) - 1):
        lower = {v: i for i, v in enumerate(rows[k + 1])}
        ends = [lower[w] for v in rows[k] for w in sorted(down[v], key=lower.__getitem__)]
        tree = [0] * (len(rows[k + 1]) + 1)
        for seen, e in enumerate(ends):
            i, below = e + 1, 0
            while i > 0:
                below += tree[i]
                i -= i & -i
            total += seen - below
            i = e + 1
            while i < len(tree):
                tree[i] += 1
                i += i & -i
    return total


def _around(rows: Sequence[Sequence[int]]) -> dict[int, float]:
    """Each node's place around the circle, as a fraction of a turn."""
    return {v: (i + 0.5) / len(row) for row in rows for i, v in enumerate(row)}


def _wrapped(d: np.ndarray) -> np.ndarray:
    out: np.ndarray = d - np.round(d)
    return out


def _cyclic_crossings(rows: Sequence[Sequence[int]], down: Sequence[Sequence[int]]) -> int:
    turn = _around(rows)
    total = 0
    for k in range(len(rows) - 1):
        pairs = [(turn[v], turn[w]) for v in rows[k] for w in down[v]]
        if len(pairs) < 2:
            continue
        a, b = np.array(pairs).T
        d = _wrapped(b - a)
        for lo in range(0, len(a), 512):
            ai, di = a[lo:lo + 512, None], d[lo:lo + 512, None]
            start = _wrapped(a[None, :] - ai)
            end = start + d[None, :] - di
            crossed = (start * end) < 0
            total += int(np.triu(crossed, k=lo + 1).sum())     # each pair once
    return total


def _reduce_crossings(rows: list[list[int]], down: Sequence[list[int]],
                      up: Sequence[list[int]], *, cyclic: bool = False,
                      sweeps: int = 12) -> tuple[list[list[int]], int]:
    """The order with the fewest crossings seen, and how many it has."""
    best = [list(r) for r in rows]
    best_count = crossings(best, down, cyclic=cyclic)
    current = [list(r) for r in rows]
    stale = 0
    for sweep in range(sweeps):
        if best_count == 0 or stale >= 3:
            break
        downward = sweep % 2 == 0
        sequence = range(1, len(current)) if downward else range(len(current) - 2, -1, -1)
        near = up if downward else down
        for k in sequence:
            ref = current[k - 1] if downward else current[k + 1]
            keys = (_cyclic_keys if cyclic else _line_keys)(current[k], ref, near)
            current[k].sort(key=keys.__getitem__)        # stable: ties keep their order
        _transpose(current, down, up, cyclic=cyclic)
        count = crossings(current, down, cyclic=cyclic)
        if count < best_count:
            best, best_count, stale = [list(r) for r in current], count, 0
        else:
            stale += 1
    return best, best_count


def _line_keys(row: Sequence[int], ref: Sequence[int],
               near: Sequence[list[int]]) -> dict[int, float]:
    """Barycenters: the mean place of each node's neighbours in the layer ``ref``
    (a node with none keeps its own place, scaled to that layer)."""
    where = {v: i for i, v in enumerate(ref)}
    keys = {}
    for i, v in enumerate(row):
        seen = [where[w] for w in near[v]]
        keys[v] = sum(seen) / len(seen) if seen else i * len(ref) / max(1, len(row))
    return keys


def _cyclic_keys(row: Sequence[int], ref: Sequence[int],
                 near: Sequence[list[int]]) -> dict[int, float]:
    """Barycenters around a circle: each neighbour counted the shorter way from the
    node's own place, so two ends of the circle pull together, not to the middle."""
    where = {v: (i + 0.5) / len(ref) for i, v in enumerate(ref)}
    keys = {}
    for i, v in enumerate(row):
        own = (i + 0.5) / len(row)
        seen = [where[w] - own for w in near[v]]
        shift = sum(d - round(d) for d in seen) / len(seen) if seen else 0.0
        keys[v] = (own + shift) % 1.0
    return keys


TRANSPOSE_MAX = 300
"""Layers wider than this skip the adjacent-swap step (quadratic in the degrees)."""


def _transpose(rows: list[list[int]], down: Sequence[list[int]],
               up: Sequence[list[int]], *, cyclic: bool = False) -> None:
    """Swap neighbours in a layer while that removes crossings with both adjacent
    layers (Gansner et al.'s transpose step), at most a few rounds."""
    position = _around(rows) if cyclic else {v: float(i) for row in rows
                                              for i, v in enumerate(row)}

    def cross(a: int, b: int) -> int:
        # crossings between a's and b's segments when a stands left of b
        count = 0
        for near in (up, down):
            for x in near[a]:
                px = position[x]
                for y in near[b]:
                    d = position[y] - px
                    if (d - round(d) if cyclic else d) < 0:
                        count += 1
        return count

    for _ in range(4):
        improved = False
        for row in rows:
            if len(row) > TRANSPOSE_MAX:
                continue
            for i in range(len(row) - 1):
                a, b = row[i], row[i + 1]
                if cross(a, b) > cross(b, a):
                    row[i], row[i + 1] = b, a
                    if cyclic:
                        position[a], position[b] = position[b], position[a]
                    else:
                        position[a], position[b] = i + 1, i
                    improved = True
        if not improved:
            break


def _weight(a: int, b: int, n: int) -> float:
    """How much an arc segment pulls its ends into line: 1 between real nodes, 2 from a
    real node to a bend, 8 between two bends (Graphviz's weights)."""
    return 1.0 if a < n and b < n else (8.0 if a >= n and b >= n else 2.0)


def _coordinates(rows: Sequence[list[int]], extents: Extents,
                 down: Sequence[list[int]], up: Sequence[list[int]], n: int, *,
                 cyclic: bool = False) -> tuple[list[float], float]:
    """x of every node, and the length of a layer around the circle (``cyclic``: the
    circumference of the innermost ring; else the widest layer)."""
    left, right = extents
    x = [0.0] * len(left)
    extent = [sum(left[v] + right[v] + NODE_GAP for v in row) for row in rows]
    span = max(extent, default=0.0)
    for row in rows:
        at = 0.0
        for i, v in enumerate(row):
            if cyclic:
                x[v] = (i + 0.5) / len(row) * span
                continue
            if i:
                at += right[row[i - 1]] + left[v] + NODE_GAP
            x[v] = at
    if not cyclic:
        centre = max((x[row[-1]] for row in rows if row), default=0.0) / 2
        for row in rows:
            if row:
                shift = centre - (x[row[0]] + x[row[-1]]) / 2
                for v in row:
                    x[v] += shift
    plan = ([(k, (up,)) for k in range(1, len(rows))]
            + [(k, (down,)) for k in range(len(rows) - 2, -1, -1)])
    both = [(k, (up, down)) for k in range(len(rows))]
    for sweep in range(5):
        for k, sides in (plan if sweep < 4 else both):
            _fit_layer(rows[k], x, extents, sides, n, span if cyclic else 0.0)
        if cyclic:
            span = max(span, *(_around_extent(row, x, extents) for row in rows if row))
    if cyclic:
        return [value % span for value in x], span
    low = min((x[v] - left[v] for v in range(len(left))), default=0.0)
    return [value - low + MARGIN for value in x], 0.0


def _around_extent(row: Sequence[int], x: Sequence[float], extents: Extents) -> float:
    """The circumference a layer needs as it is placed: its first to its last node,
    and the gap from the last back round to the first."""
    left, right = extents
    first, last = row[0], row[-1]
    return x[last] - x[first] + right[last] + left[first] + NODE_GAP


def _fit_layer(row: list[int], x: list[float], extents: Extents,
               sides: Sequence[Sequence[list[int]]], n: int, span: float) -> None:
    """Least-squares positions for one layer: each node as near as the weighted mean
    of its neighbours (in the layers ``sides`` name), keeping the order and the gaps.
    With y = x minus the gaps so far, the constraint is y non-decreasing: isotonic
    regression, solved exactly by pooling adjacent violators.  Around a circle of
    length ``span``, each neighbour counts at its nearest turn."""
    if not row:
        return
    left, right = extents
    offsets = [0.0]
    for i in range(1, len(row)):
        offsets.append(offsets[-1] + right[row[i - 1]] + left[row[i]] + NODE_GAP)
    targets, weights = [], []
    for i, v in enumerate(row):
        total = mass = 0.0
        for near in sides:
            for w in near[v]:
                weight = _weight(v, w, n)
                there = x[w]
                if span:
                    there += span * round((x[v] - there) / span)
                total += weight * there
                mass += weight
        if mass:
            targets.append(total / mass - offsets[i])
            weights.append(mass)
        else:
            targets.append(x[v] - offsets[i])
            weights.append(0.01)
    blocks: list[list[float]] = []          # [mean, weight, count]
    for target, weight in zip(targets, weights, strict=True):
        blocks.append([target, weight, 1.0])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            m2, w2, c2 = blocks.pop()
            m1, w1, c1 = blocks.pop()
            blocks.append([(m1 * w1 + m2 * w2) / (w1 + w2), w1 + w2, c1 + c2])
    i = 0
    for mean, _, count in blocks:
        for _ in range(int(count)):
            x[row[i]] = mean + offsets[i]
            i += 1


def _wrap(xs: list[float], node_layer: Sequence[int], right: Sequence[float],
          span: float) -> tuple[list[float], list[float], float, float]:
    """Bend the drawing around a circle: layer k becomes the ring of radius r0 + k *
    LAYER_GAP, and x the angle, so lengths along the innermost ring stay as they were
    (nothing there moves closer) and the two ends of each layer meet."""
    r0 = span / (2 * math.pi)
    outer = r0 + max(node_layer, default=0) * LAYER_GAP + max(right, default=0)
    centre = outer + MARGIN
    out_x, out_y = [], []
    for value, k in zip(xs, node_layer, strict=True):
        angle = 2 * math.pi * value / span - math.pi / 2
        radius = r0 + k * LAYER_GAP
        out_x.append(centre + radius * math.cos(angle))
        out_y.append(centre + radius * math.sin(angle))
    return out_x, out_y, 2 * centre, 2 * centre


PLACE_RADIUS = 16.0
BAR = (28.0, 10.0)
"""A transition's bar, across the flow: width and height, px."""

CHAR_WIDTH = 6.2
"""Roughly how wide a character of the 11 px sans-serif labels is, px."""


LABEL_GAP = 3.0
"""From a node's border to its name, which stands to its right."""


def label_width(text: str) -> float:
    return CHAR_WIDTH * len(text) + 4.0


@dataclass(frozen=True)
class NetDrawing:
    """A net laid out: the centre of every place and transition, and for every arc (in
    the net's order) its path from source to target, cut where it meets the borders
    of the two nodes, so an arrow drawn at its end touches the target's border."""

    places: dict[str, Point]
    transitions: dict[str, Point]
    arcs: tuple[tuple[Point, ...], ...]
    width: float
    height: float
    radial: bool
    crossings: int


def net_drawing(net: Net) -> NetDrawing:
    """The layered drawing of ``net`` (see the module docs); marked places start the flow."""
    places = [p.name for p in net.places]
    transitions = list(net.transition_names)
    index = {name: i for i, name in enumerate(places)}
    index.update((name, len(places) + k) for k, name in enumerate(transitions))
    edges = [(index[a.transition], index[a.place]) if a.kind == "output"
             else (index[a.place], index[a.transition]) for a in net.arcs]
    widths = [2 * PLACE_RADIUS] * len(places) + [BAR[0]] * len(transitions)
    labels = [LABEL_GAP + label_width(name) for name in places + transitions]
    marked = [i for i, p in enumerate(places) if net.initial_marking[p]]
    drawing = layered(places + transitions, edges, widths=widths, labels=labels,
                      first=marked)
    shape = [None] * len(places) + [BAR] * len(transitions)
    routes = _spread(edges, drawing.routes)
    arcs = tuple(_clip(route, shape[u], shape[v]) for (u, v), route
                 in zip(edges, routes, strict=True))
    pos = drawing.positions
    return NetDrawing({p: pos[i] for i, p in enumerate(places)},
                      {t: pos[len(places) + k] for k, t in enumerate(transitions)},
                      arcs, drawing.width, drawing.height, drawing.radial, drawing.crossings)


PARALLEL_GAP = 7.0


def _spread(edges: Sequence[tuple[int, int]], routes: Sequence[tuple[Point, ...]]
            ) -> list[tuple[Point, ...]]:
    """Arcs between the same two nodes (a place read by a transition: an arc each way)
    would lie on one line: move them apart, side by side."""
    groups: dict[tuple[int, int], list[int]] = {}
    for k, (u, v) in enumerate(edges):
        groups.setdefault((min(u, v), max(u, v)), []).append(k)
    out = list(routes)
    for (low, _), members in groups.items():
        if len(members) < 2:
            continue
        for rank, k in enumerate(members):
            route = routes[k]
            (x1, y1), (x2, y2) = route[0], route[-1]
            if edges[k][0] != low:                  # measure every one the same way
                (x1, y1), (x2, y2) = (x2, y2), (x1, y1)
            length = math.hypot(x2 - x1, y2 - y1) or 1.0
            nx_, ny_ = -(y2 - y1) / length, (x2 - x1) / length
            shift = (rank - (len(members) - 1) / 2) * PARALLEL_GAP
            out[k] = tuple((x + nx_ * shift, y + ny_ * shift) for x, y in route)
    return out


def _clip(route: tuple[Point, ...], start: tuple[float, float] | None,
          end: tuple[float, float] | None) -> tuple[Point, ...]:
    """Cut the path's first and last segments at the borders of its end nodes (a
    circle of :data:`PLACE_RADIUS` when the shape is None, else a box)."""
    if len(route) < 2:
        return route

    def border(centre: Point, toward: Point, shape: tuple[float, float] | None) -> Point:
        dx, dy = toward[0] - centre[0], toward[1] - centre[1]
        length = math.hypot(dx, dy)
        if length == 0:
            return centre
        ux, uy = dx / length, dy / length
        if shape is None:
            reach = PLACE_RADIUS
        else:
            half_w, half_h = shape[0] / 2, shape[1] / 2
            reach = min(half_w / abs(ux) if ux else math.inf,
                        half_h / abs(uy) if uy else math.inf)
        reach = min(reach, length)
        return centre[0] + ux * reach, centre[1] + uy * reach

    points = list(route)
    points[0] = border(route[0], route[1], start)
    points[-1] = border(route[-1], route[-2], end)
    return tuple(points)
