"""Pictures of nets, state spaces, analysis reports and TPN runs, for notebooks.

Jupyter calls ``_repr_svg_`` / ``_repr_html_`` on an object to show it; the classes
(:class:`~petrikit.core.petri.net.Net`, ``ReachabilityGraph``, ``BehaviourReport``,
``BoundednessReport``, the TPN's ``ExecutionReport``) forward to the functions here.

- :func:`net_svg`: the net in petrikit's layered layout (:mod:`petrikit.view.layout`,
  the drawing the page of ``petrikit view`` shows too), every arc with its whole
  inscription; Graphviz's when asked.  Nets over :data:`MAX_NODES` nodes get a
  summary picture instead (:func:`drawn_net` draws them anyway).
- :func:`graph_svg`: a reachability graph in the same layout, each state labelled
  with its marking; over :data:`MAX_STATES` states, a summary.
- :func:`report_html`: an analysis report as a table, with its witness traces.
- :func:`run_svg`: a TPN run as a timeline, one row per component, each execution
  symbol a bar, each completion a mark.

Every text that goes into the SVG or HTML is escaped.

>>> from petrikit.dsl import parse_net
>>> svg = net_svg(parse_net("place a = 1\\nplace b\\ntransition t : a -> b"))
>>> svg.startswith("<svg") and ">t</text>" in svg
True
"""

from __future__ import annotations

import html
import itertools
import math
import shutil
import subprocess
from collections.abc import Sequence
from typing import Any

from petrikit.core.petri.colors import Multiset
from petrikit.core.petri.jsonout import marking_text, tokens_text
from petrikit.core.petri.net import Net
from petrikit.io.formats import NetFormat

__all__ = [
    "MAX_NODES",
    "MAX_STATES",
    "SVG_FORMAT",
    "arc_label",
    "drawn_net",
    "graph_svg",
    "net_svg",
    "report_html",
    "run_svg",
    "tokens_text",
]

MAX_NODES = 1000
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


MAX_WIDTH = 1200
"""A picture wider than this is shown at this width in a notebook (scaled; its viewBox
keeps the whole drawing)."""


def _frame(width: float, height: float, marker: str) -> str:
    shown = min(width, MAX_WIDTH)
    scale = shown / width if width else 1.0
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{shown:.0f}" '
            f'height="{height * scale:.0f}" viewBox="0 0 {width:.0f} {height:.0f}" '
            f'style="{_STYLE}"><defs><marker id="{marker}" viewBox="0 0 10 10" refX="10" '
            'refY="5" markerWidth="7" markerHeight="7" orient="auto-start-reverse">'
            '<path d="M0,0 L10,5 L0,10 z"/></marker></defs>')


def _points(route: Sequence[tuple[float, float]]) -> str:
    return " ".join(f"{x:.1f},{y:.1f}" for x, y in route)


def halfway(route: Sequence[tuple[float, float]]) -> tuple[float, float]:
    """The point half the way along a path (where its label goes)."""
    lengths = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(route)]
    left = sum(lengths) / 2
    for (a, b), length in zip(itertools.pairwise(route), lengths, strict=False):
        if left <= length and length:
            f = left / length
            return a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])
        left -= length
    return route[-1]


def _halo_text(x: float, y: float, text: str, fill: str = "#225",
               anchor: str = "middle") -> str:
    # a white halo keeps a label readable over lines and nodes
    return (f'<text x="{x:.1f}" y="{y:.1f}" text-anchor="{anchor}" fill="{fill}" '
            f'stroke="white" stroke-width="3" paint-order="stroke">{_e(text)}</text>')


def _name(x: float, y: float, text: str) -> str:
    """A node's name, to its right, with a halo."""
    return _halo_text(x, y, text, fill="black", anchor="start")


def net_svg(net: Net, *, engine: str = "builtin") -> str:
    """The net as SVG text, drawn by petrikit's layered layout (``engine="builtin"``,
    the same drawing as the page of ``petrikit view``) or by Graphviz's ``dot``
    (``engine="graphviz"``, when it is installed)."""
    if engine not in ("builtin", "graphviz"):
        raise ValueError(f"net_svg: engine is 'builtin' or 'graphviz', not {engine!r}")
    size = len(net.places) + len(net.transitions)
    if size > MAX_NODES:
        marked = sum(1 for p in net.places if net.initial_marking[p.name])
        return _summary(f"net {net.name}", [
            (f"{len(net.places)} places ({marked} marked), {len(net.transitions)} "
            f"transitions, {len(net.arcs)} arcs"),
            f"too large to draw here (over {MAX_NODES} nodes): petrikit view shows it",
            "(up to 1,000 places), and petrikit convert --to svg draws it whole"])
    if engine == "graphviz":
        drawn = _graphviz(net)
        if drawn is None:
            from petrikit.errors import InterchangeError
            from petrikit.io.dot import GRAPHVIZ_HINT

            raise InterchangeError(GRAPHVIZ_HINT)
        return drawn
    return drawn_net(net)


def drawn_net(net: Net) -> str:
    """The built-in picture at any size (:func:`net_svg` summarises large nets)."""
    from petrikit.view.layout import BAR, LABEL_GAP, PLACE_RADIUS, net_drawing

    drawing = net_drawing(net)
    parts = [_frame(drawing.width, drawing.height, "pk-arrow")]
    for a, route in zip(net.arcs, drawing.arcs, strict=True):
        end = 'marker-end="url(#pk-arrow)" ' if a.kind != "inhibitor" else ""
        parts.append(f'<polyline points="{_points(route)}" fill="none" stroke="#444" '
                     f'{end}/>')
        if a.kind == "inhibitor":
            x, y = route[-1]
            parts.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="4" fill="white" '
                         'stroke="#444"/>')
        label = arc_label(a)
        if label:
            x, y = halfway(route)
            parts.append(_halo_text(x, y + 4, label))
    r = PLACE_RADIUS
    for p in net.places:
        x, y = drawing.places[p.name]
        held = net.initial_marking[p.name]
        whole = tokens_text(held, color=p.color)
        hover = f"<title>{_e(p.name)}: {_e(whole)}</title>" if whole else ""
        parts.append(f'<g class="place">{hover}<circle cx="{x:.1f}" cy="{y:.1f}" r="{r:g}" '
                     f'fill="white" stroke="black"/><text x="{x:.1f}" y="{y + 4:.1f}" '
                     f'text-anchor="middle">{_e(inside_place(held))}</text>'
                     f"{_name(x + r + LABEL_GAP, y + 4, p.name)}</g>")
    w, h = BAR
    for t in net.transitions:
        x, y = drawing.transitions[t.name]
        fill = {"immediate": "black", "after": "white", "on": "#ddd"}[t.trigger.kind]
        parts.append(f'<g class="transition"><rect x="{x - w / 2:.1f}" y="{y - h / 2:.1f}" '
                     f'width="{w:g}" height="{h:g}" fill="{fill}" stroke="black"/>'
                     f"{_name(x + w / 2 + LABEL_GAP, y + 4, t.name)}</g>")
    parts.append("</svg>")
    return "".join(parts)


def _svg_file(net: Net) -> str:
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + drawn_net(net) + "\n"


SVG_FORMAT = NetFormat("svg", (".svg",), "SVG, petrikit's layered drawing (written only)",
                       dumps=_svg_file)
"""``petrikit convert --to svg`` and ``io.save(net, "net.svg")``: the drawing of the
notebook and the page, at any size, registered through the ``petrikit.net_formats``
entry point (``io`` sits below the view and does not import it)."""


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


def arc_label(arc: Any) -> str:
    """An arc's whole inscription: ``2 P1(y)`` is the weight and the term (the weight
    alone for a plain arc, nothing for weight 1)."""
    weight = f"{arc.weight}" if arc.weight != 1 else ""
    if arc.inscription is None:
        return weight
    return f"{weight} {arc.inscription}".strip()


def graph_svg(graph: Any) -> str:
    """A reachability graph as SVG, in the same layered layout as nets (a summary over
    :data:`MAX_STATES` states)."""
    from petrikit.view.layout import label_width, layered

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
    markings = [marking_text(graph.marking(i), net=graph.net) for i in range(graph.n_states)]
    firings = [(i, name, j) for i in range(graph.n_states) for name, j in graph.successors(i)]
    # a state shows its number, and its marking when the picture has room for it
    # (always in its tooltip); a firing its transition when there are few of them
    short = graph.n_states <= LABELLED_STATES and all(len(m) <= 32 for m in markings)
    named = len(firings) <= LABELLED_FIRINGS
    drawing = layered([str(i) for i in range(graph.n_states)],
                      [(i, j) for i, _, j in firings],
                      widths=[28.0] * graph.n_states,
                      labels=[4 + label_width(m) if short else 0.0 for m in markings],
                      first=[0], wrap=False)
    pos = drawing.positions
    parts = [_frame(drawing.width, drawing.height, "pk-arrow2")]
    for (i, name, j), route in zip(firings, drawing.routes, strict=True):
        tip = f"<title>{_e(name)}: {i} \u2192 {j}</title>"
        if i == j:      # a firing that leaves the marking as it was: a loop above
            x, y = pos[i]
            parts.append(f'<path d="M{x - 6:.1f},{y - 10:.1f} C{x - 14:.1f},{y - 34:.1f} '
                         f'{x + 14:.1f},{y - 34:.1f} {x + 6:.1f},{y - 10:.1f}" fill="none" '
                         f'stroke="#666" marker-end="url(#pk-arrow2)">{tip}</path>'
                         + (_halo_text(x, y - 30, name) if named else ""))
            continue
        clipped = _state_clip(route)
        lx, ly = halfway(clipped)
        parts.append(f'<polyline points="{_points(clipped)}" fill="none" stroke="#666" '
                     f'marker-end="url(#pk-arrow2)">{tip}</polyline>'
                     + (_halo_text(lx, ly + 4, name) if named else ""))
    for i in range(graph.n_states):
        x, y = pos[i]
        fill = "#fdd" if i in dead else ("#dfd" if i == 0 else "white")
        parts.append(f'<g class="state"><title>state {i}: {_e(markings[i])}</title><rect '
                     f'x="{x - 14:.1f}" y="{y - 10:.1f}" width="28" height="20" rx="6" '
                     f'fill="{fill}" stroke="black"/><text x="{x:.1f}" y="{y + 4:.1f}" '
                     f'text-anchor="middle">{i}</text>'
                     + (_name(x + 18, y + 4, markings[i]) if short else "") + "</g>")
    parts.append("</svg>")
    return "".join(parts)


LABELLED_STATES = 30
"""State spaces up to this size show each state's marking beside it (if short)."""

LABELLED_FIRINGS = 40
"""Up to this many firings, each arrow is labelled with its transition."""


def _state_clip(route: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """Cut a firing's path at the 28 x 20 boxes of its two states."""
    from petrikit.view.layout import _clip

    return list(_clip(tuple(route), (28.0, 20.0), (28.0, 20.0)))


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
