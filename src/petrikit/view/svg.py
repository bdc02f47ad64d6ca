"""Pictures of nets, state spaces, analysis reports and TPN runs, for notebooks.

Jupyter calls ``_repr_svg_`` / ``_repr_html_`` on an object to show it; the classes
(:class:`~petrikit.core.petri.net.Net`, ``ReachabilityGraph``, ``BehaviourReport``,
``BoundednessReport``, the TPN's ``ExecutionReport``) forward to the functions here.

- :func:`net_svg`: Graphviz (``dot``) draws the net when it is installed; otherwise the
  built-in layout does: places and transitions in layers by their distance from the
  marked places (networkx's ``multipartite_layout``), arcs as straight arrows.
  Nets over :data:`MAX_NODES` nodes get a summary picture instead.
- :func:`graph_svg`: a reachability graph, states in breadth-first layers, each labelled
  with its marking; over :data:`MAX_STATES` states, a summary.
- :func:`report_html`: an analysis report as a table, with its witness traces.
- :func:`run_svg`: a TPN run as a timeline, one row per component, each execution
  symbol a bar, each completion a mark.

Every text that goes into the SVG or HTML is escaped.

>>> from petrikit.dsl import parse_net
>>> svg = net_svg(parse_net("place a = 1\\nplace b\\ntransition t : a -> b"), engine="builtin")
>>> svg.startswith("<svg") and ">t</text>" in svg
True
"""

from __future__ import annotations

import html
import math
import shutil
import subprocess
from collections.abc import Mapping, Sequence
from typing import Any

from petrikit.core.petri.colors import Multiset
from petrikit.core.petri.jsonout import marking_text, tokens_text
from petrikit.core.petri.net import Net

__all__ = ["MAX_NODES", "MAX_STATES", "graph_svg", "net_layers", "net_svg", "report_html",
           "run_svg", "tokens_text"]

MAX_NODES = 400
"""Nets with more places and transitions than this are shown as a summary."""

MAX_STATES = 150
"""State spaces with more states than this are shown as a summary."""

_STYLE = ("font-family:sans-serif;font-size:11px")


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


INSIDE = 4
"""The most characters of tokens drawn inside a place's circle; more are its count."""


def inside_place(value: Any) -> str:
    """What fits inside a place's circle: its tokens when short (``2``, ``'r'``), else
    how many there are (``3``; the tokens themselves are in the place's tooltip).

    >>> inside_place(7), inside_place(Multiset([("r", 1), ("g", 1), ("b", 1)]))
    ('7', '3')
    """
    text = tokens_text(value)
    if len(text) <= INSIDE:
        return text
    return str(value.size if isinstance(value, Multiset) else value)


def _summary(title: str, lines: Sequence[str]) -> str:
    height = 24 + 16 * len(lines)
    body = "".join(f'<text x="10" y="{36 + 16 * i}">{_e(line)}</text>'
                   for i, line in enumerate(lines))
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="520" height="{height + 10}" '
            f'style="{_STYLE}"><text x="10" y="18" font-weight="bold">{_e(title)}</text>'
            f"{body}</svg>")


def _layers(nodes: Sequence[str], edges: Sequence[tuple[str, str]],
            sources: Sequence[str]) -> dict[str, int]:
    """Breadth-first distance from ``sources`` (the rest after, in order)."""
    out: dict[str, int] = {}
    succ: dict[str, list[str]] = {}
    for a, b in edges:
        succ.setdefault(a, []).append(b)
    frontier = [s for s in sources if s in set(nodes)] or list(nodes[:1])
    for s in frontier:
        out[s] = 0
    while frontier:
        nxt = []
        for a in frontier:
            for b in succ.get(a, ()):
                if b not in out:
                    out[b] = out[a] + 1
                    nxt.append(b)
        frontier = nxt
    last = max(out.values(), default=0) + 1
    for n in nodes:
        out.setdefault(n, last)
    return out


def net_layers(net: Net) -> dict[str, int]:
    """Each place's and transition's breadth-first distance from the marked places along
    the arcs (inhibitor arcs aside; the unreached after the rest): the layers both the
    built-in picture and the page of ``petrikit view`` lay a net out in, left to right."""
    places = [p.name for p in net.places]
    edges = [((a.transition, a.place) if a.kind == "output" else (a.place, a.transition))
             for a in net.arcs if a.kind != "inhibitor"]
    marked = [p for p in places if net.initial_marking[p]]
    return _layers(places + list(net.transition_names), edges, marked or places[:1])


def _positions(nodes: Sequence[str], layers: Mapping[str, int], gap_x: float,
               gap_y: float, edges: Sequence[tuple[str, str]] = ()
               ) -> dict[str, tuple[float, float]]:
    """Columns by layer, each ordered to cross few arcs: nodes start in definition order
    and are re-sorted by the mean position of their neighbours in the column before,
    then in the column after, a few sweeps (the barycenter step of a layered, Sugiyama,
    drawing).  Ties keep the order they had, so the same net gives the same picture,
    whatever the hash seed."""
    columns: dict[int, list[str]] = {}
    for n in nodes:
        columns.setdefault(layers[n], []).append(n)
    near: dict[str, list[str]] = {n: [] for n in nodes}
    for a, b in edges:
        if a in near and b in near and a != b:
            near[a].append(b)
            near[b].append(a)
    order = sorted(columns)

    def sweep(sequence: list[int], side: int) -> None:
        for layer in sequence:
            where = {n: k for k, n in enumerate(columns.get(layer - side, ()))}
            if not where:
                continue
            current = columns[layer]
            keys = {}
            for k, n in enumerate(current):
                seen = [where[m] for m in near[n] if m in where]
                keys[n] = sum(seen) / len(seen) if seen else float(k)
            current.sort(key=lambda n: keys[n])     # stable: ties keep their order

    for _ in range(4):
        sweep(order[1:], 1)
        sweep(order[-2::-1], -1)
    out = {}
    for layer, members in columns.items():
        for k, n in enumerate(members):
            out[n] = (40 + layer * gap_x, 40 + k * gap_y)
    return out


def arc_label(arc: Any) -> str:
    """An arc's whole inscription: ``2 P1(y)`` is the weight and the term (the weight
    alone for a plain arc, nothing for weight 1)."""
    weight = f"{arc.weight}" if arc.weight != 1 else ""
    if arc.inscription is None:
        return weight
    return f"{weight} {arc.inscription}".strip()


def _arrow(x1: float, y1: float, x2: float, y2: float, r1: float, r2: float) -> tuple[
        float, float, float, float]:
    dx, dy = x2 - x1, y2 - y1
    length = math.hypot(dx, dy) or 1.0
    ux, uy = dx / length, dy / length
    return x1 + ux * r1, y1 + uy * r1, x2 - ux * r2, y2 - uy * r2


def _graphviz(net: Net) -> str | None:
    from petrikit.io.dot import to_dot

    dot = shutil.which("dot")
    if dot is None:
        return None
    try:
        result = subprocess.run([dot, "-Tsvg"], input=to_dot(net), text=True,
                                capture_output=True, timeout=60, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if result.returncode != 0:
        return None
    text = result.stdout
    return text[text.find("<svg"):] if "<svg" in text else None


def net_svg(net: Net, *, engine: str = "auto") -> str:
    """The net as SVG text: ``engine`` ``"graphviz"``, ``"builtin"`` or ``"auto"``
    (Graphviz when ``dot`` is installed)."""
    size = len(net.places) + len(net.transitions)
    if size > MAX_NODES:
        marked = sum(1 for p in net.places if net.initial_marking[p.name])
        return _summary(f"net {net.name}", [
            (f"{len(net.places)} places ({marked} marked), {len(net.transitions)} "
            f"transitions, {len(net.arcs)} arcs"),
            f"too large to draw here (over {MAX_NODES} nodes): petrikit view shows it",
            "as a summary, and petrikit convert --to svg draws it with Graphviz"])
    if engine in ("auto", "graphviz"):
        drawn = _graphviz(net)
        if drawn is not None:
            return drawn
        if engine == "graphviz":
            from petrikit.errors import InterchangeError
            from petrikit.io.dot import GRAPHVIZ_HINT

            raise InterchangeError(GRAPHVIZ_HINT)
    return _builtin_net(net)


def _builtin_net(net: Net) -> str:
    places = [p.name for p in net.places]
    transitions = [t.name for t in net.transitions]
    edges = [((a.transition, a.place) if a.kind == "output" else (a.place, a.transition))
             for a in net.arcs]
    pos = _positions(places + transitions, net_layers(net), 110.0, 60.0, edges)
    width = max((x for x, _ in pos.values()), default=0) + 80
    height = max((y for _, y in pos.values()), default=0) + 60
    parts = [(f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" '
             f'height="{height:.0f}" style="{_STYLE}">'),
             ('<defs><marker id="pk-arrow" viewBox="0 0 10 10" refX="10" refY="5" '
             'markerWidth="7" markerHeight="7" orient="auto-start-reverse">'
             '<path d="M0,0 L10,5 L0,10 z"/></marker></defs>')]
    radius = dict.fromkeys(places, 16.0) | dict.fromkeys(transitions, 12.0)
    for a in net.arcs:
        src, dst = ((a.transition, a.place) if a.kind == "output"
                    else (a.place, a.transition))
        (x1, y1), (x2, y2) = pos[src], pos[dst]
        sx, sy, ex, ey = _arrow(x1, y1, x2, y2, radius[src], radius[dst])
        end = ('marker-end="url(#pk-arrow)"' if a.kind != "inhibitor" else "")
        parts.append(f'<line x1="{sx:.1f}" y1="{sy:.1f}" x2="{ex:.1f}" y2="{ey:.1f}" '
                     f'stroke="#444" {end}/>')
        if a.kind == "inhibitor":
            parts.append(f'<circle cx="{ex:.1f}" cy="{ey:.1f}" r="4" fill="white" '
                         'stroke="#444"/>')
        label = arc_label(a)
        if label:       # a white halo keeps it readable over lines and places
            parts.append(f'<text x="{(sx + ex) / 2:.1f}" y="{(sy + ey) / 2 - 3:.1f}" '
                         f'text-anchor="middle" fill="#225" stroke="white" '
                         f'stroke-width="3" paint-order="stroke">{_e(label)}</text>')
    for p in net.places:
        x, y = pos[p.name]
        held = net.initial_marking[p.name]
        tokens = inside_place(held)
        whole = tokens_text(held, color=p.color)
        hover = f"<title>{_e(p.name)}: {_e(whole)}</title>" if whole else ""
        parts.append(f'<g class="place">{hover}<circle cx="{x:.1f}" cy="{y:.1f}" r="16" '
                     f'fill="white" stroke="black"/><text x="{x:.1f}" y="{y + 4:.1f}" '
                     f'text-anchor="middle">{_e(tokens)}</text><text x="{x:.1f}" '
                     f'y="{y + 30:.1f}" text-anchor="middle">{_e(p.name)}</text></g>')
    for t in net.transitions:
        x, y = pos[t.name]
        fill = {"immediate": "black", "after": "white", "on": "#ddd"}[t.trigger.kind]
        parts.append(f'<g class="transition"><rect x="{x - 5:.1f}" y="{y - 12:.1f}" '
                     f'width="10" height="24" fill="{fill}" stroke="black"/><text '
                     f'x="{x:.1f}" y="{y - 16:.1f}" text-anchor="middle">{_e(t.name)}'
                     "</text></g>")
    parts.append("</svg>")
    return "".join(parts)


def graph_svg(graph: Any) -> str:
    """A reachability graph as SVG (a summary over :data:`MAX_STATES` states)."""
    dead = [int(i) for i in graph.dead]
    if graph.n_states > MAX_STATES or getattr(graph, "offsets", None) is None:
        lines = [f"{graph.n_states} states, {graph.n_edges} edges, "
                 + ("complete" if graph.complete else f"incomplete ({graph.reason})"),
                 f"{len(dead)} dead states"]
        if dead and getattr(graph, "parents", None) is not None:
            trace = graph.trace_to(dead[0])
            lines.append("shortest trace to a dead state: " + (" ".join(trace[:12]) or "(none)")
                         + (" ..." if len(trace) > 12 else ""))
        if graph.n_states > MAX_STATES:
            lines.append(f"(over {MAX_STATES} states: not drawn)")
        return _summary(f"state space of {graph.net.name}", lines)
    nodes = [str(i) for i in range(graph.n_states)]
    edges = [(str(i), str(j)) for i in range(graph.n_states) for _, j in graph.successors(i)]
    layers = _layers(nodes, edges, ["0"])
    pos = _positions(nodes, layers, 150.0, 44.0, edges)
    width = max(x for x, _ in pos.values()) + 140
    height = max(y for _, y in pos.values()) + 40
    parts = [(f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" '
             f'height="{height:.0f}" style="{_STYLE}"><defs><marker id="pk-arrow2" '
             'viewBox="0 0 10 10" refX="10" refY="5" markerWidth="7" markerHeight="7" '
             'orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z"/></marker></defs>')]
    for i in range(graph.n_states):
        for name, j in graph.successors(i):
            (x1, y1), (x2, y2) = pos[str(i)], pos[str(j)]
            sx, sy, ex, ey = _arrow(x1, y1, x2, y2, 14, 14)
            parts.append(f'<line x1="{sx:.1f}" y1="{sy:.1f}" x2="{ex:.1f}" y2="{ey:.1f}" '
                         'stroke="#666" marker-end="url(#pk-arrow2)"/><text '
                         f'x="{(sx + ex) / 2:.1f}" y="{(sy + ey) / 2 - 3:.1f}" '
                         f'fill="#225">{_e(name)}</text>')
    for i in range(graph.n_states):
        x, y = pos[str(i)]
        fill = "#fdd" if i in dead else ("#dfd" if i == 0 else "white")
        parts.append(f'<g class="state"><rect x="{x - 14:.1f}" y="{y - 10:.1f}" width="28" '
                     f'height="20" rx="6" fill="{fill}" stroke="black"/><text '
                     f'x="{x:.1f}" y="{y + 4:.1f}" text-anchor="middle">{i}</text><text '
                     f'x="{x + 18:.1f}" y="{y + 16:.1f}" fill="#555">'
                     f"{_e(marking_text(graph.marking(i), most=2, net=graph.net))}</text></g>")
    parts.append("</svg>")
    return "".join(parts)


def _row(name: str, value: Any) -> str:
    shown = {True: "yes", False: "no", None: "unknown"}.get(value, value) \
        if isinstance(value, bool | None) else value
    return f"<tr><th style='text-align:left'>{_e(name)}</th><td>{_e(shown)}</td></tr>"


def report_html(report: Any) -> str:
    """A ``BehaviourReport`` or ``BoundednessReport`` as an HTML table with its traces."""
    rows: list[str] = []
    if hasattr(report, "deadlock_trace"):
        g = report.graph
        rows += [_row("states", f"{g.n_states} ({'complete' if g.complete else g.reason})"),
                 _row("deadlock-free", report.deadlock_free),
                 _row("quasi-live", report.quasi_live), _row("live", report.live),
                 _row("reversible", report.reversible)]
        if report.deadlock_trace is not None:
            rows.append(_row("shortest trace to a deadlock",
                             " ".join(report.deadlock_trace) or "(the initial marking)"))
        if report.dead_transitions:
            rows.append(_row("dead transitions", ", ".join(report.dead_transitions)))
        title = f"behaviour of {g.net.name}"
    else:
        rows += [_row("bounded", report.bounded), _row("safe", report.safe)]
        for p in report.places:
            bound = "unbounded" if p.decided and p.bound is None else (
                p.bound if p.decided else "unknown")
            text = f"{bound} ({p.method})"
            if p.witness is not None:
                w = p.witness
                text += (f"; witness: {' '.join(w.prefix) or '(start)'}, then pump "
                         f"{' '.join(w.pump)}")
            rows.append(_row(p.place, text))
        title = f"bounds of {report.net.name}"
    return (f"<div><b>{_e(title)}</b><table>{''.join(rows)}</table></div>")


def run_svg(report: Any) -> str:
    """A TPN ``ExecutionReport`` as a timeline: a row per component, bars per symbol."""
    dispatched = list(report.dispatched)
    components = list(dict.fromkeys(d.symbol.component for d in dispatched))
    end = max([report.time, *(d.end or d.start for d in dispatched)]) or 1.0
    scale = 640.0 / end
    height = 30 + 26 * len(components)
    parts = [(f'<svg xmlns="http://www.w3.org/2000/svg" width="760" height="{height + 20}" '
             f'style="{_STYLE}">')]
    for k, c in enumerate(components):
        y = 20 + 26 * k
        parts.append(f'<text x="4" y="{y + 14}">{_e(c)}</text>')
    colors = {"done": "#8bc", "failed": "#e88", "timeout": "#eb8", "running": "#ccc"}
    for d in dispatched:
        k = components.index(d.symbol.component)
        y = 20 + 26 * k
        x = 100 + d.start * scale
        stop = d.end if d.end is not None else report.time
        w = max(1.5, (stop - d.start) * scale)
        parts.append(f'<g class="symbol"><rect x="{x:.1f}" y="{y}" width="{w:.1f}" '
                     f'height="18" fill="{colors.get(d.status, "#ccc")}" stroke="#345">'
                     f"<title>{_e(d.symbol.primitive)} {_e(d.place)} goal "
                     f"{_e(', '.join(f'{g:g}' for g in d.symbol.goal))}: {d.start:.3f}-"
                     f"{stop:.3f} s ({_e(d.status)})</title></rect>")
        if d.end is not None:
            parts.append(f'<line x1="{x + w:.1f}" y1="{y - 3}" x2="{x + w:.1f}" '
                         f'y2="{y + 21}" stroke="black"/>')
        parts.append("</g>")
    axis = 20 + 26 * len(components) + 6
    parts.append(f'<line x1="100" y1="{axis}" x2="{100 + end * scale:.1f}" y2="{axis}" '
                 f'stroke="black"/><text x="100" y="{axis + 14}">0 s</text><text '
                 f'x="{100 + end * scale:.1f}" y="{axis + 14}" text-anchor="end">'
                 f"{end:.3g} s</text></svg>")
    return "".join(parts)
