"""Graphviz DOT export, and rendering to SVG or PNG when ``dot`` is installed.

Places are circles labelled with their name and tokens, transitions boxes
labelled with their name, trigger, guard and priority, arcs carry their
weight and inscription.
"""

from __future__ import annotations

import pathlib
import shutil
import subprocess
from typing import Any

from petrikit.core.petri.colors import Multiset
from petrikit.core.petri.net import Net
from petrikit.errors import InterchangeError
from petrikit.io.atomic import replacing

__all__ = ["GRAPHVIZ_HINT", "graph_to_dot", "render", "to_dot"]

GRAPHVIZ_HINT = ("Graphviz's 'dot' program is not installed, so petrikit cannot draw SVG or "
                 "PNG; install Graphviz (e.g. 'apt-get install graphviz') or write DOT with "
                 "--to dot")
_MAX_LABEL = 60


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _short(text: str) -> str:
    return text if len(text) <= _MAX_LABEL else text[: _MAX_LABEL - 3] + "..."


def to_dot(net: Net) -> str:
    """The net as a DOT digraph (places ``p<i>``, transitions ``t<i>``)."""
    lines = [f"digraph {_quote(net.name)} {{", "  rankdir=LR;",
             '  node [fontname="Helvetica", fontsize=11];',
             '  edge [fontname="Helvetica", fontsize=10];']
    marking = net.initial_marking
    for i, p in enumerate(net.places):
        tokens = marking.colored[i]
        if isinstance(tokens, Multiset):
            shown = str(tokens) if tokens else ""
        else:
            shown = str(int(marking.counts[i])) if marking.counts[i] else ""
        label = p.name + (f"\n{_short(shown)}" if shown else "")
        if not p.color.is_unit:
            label += f"\n: {p.color.name}"
        lines.append(f"  p{i} [shape=circle, label={_quote(label)}];")
    for j, t in enumerate(net.transitions):
        parts = [t.name]
        if t.trigger.kind != "immediate":
            parts.append(_short(str(t.trigger)))
        if t.guard is not None:
            parts.append(_short(f"[{t.guard}]"))
        if t.priority:
            parts.append(f"priority {t.priority}")
        style = ', style=filled, fillcolor="#dddddd"' if t.trigger.kind == "on" else ""
        lines.append(f"  t{j} [shape=box, label={_quote(chr(10).join(parts))}{style}];")
    for a in net.arcs:
        place_id = f"p{net.place_index(a.place)}"
        transition_id = f"t{net.transition_index(a.transition)}"
        words = []
        if a.weight != 1:
            words.append(str(a.weight))
        if a.inscription is not None:
            words.append(_short(str(a.inscription)))
        attributes = ["arrowhead=odot"] if a.kind == "inhibitor" else []    # the usual circle
        if words:
            attributes.insert(0, f"label={_quote(' '.join(words))}")
        attrs = f" [{', '.join(attributes)}]" if attributes else ""
        src, dst = (transition_id, place_id) if a.kind == "output" else (place_id, transition_id)
        lines.append(f"  {src} -> {dst}{attrs};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def render(net: Net, path: str | pathlib.Path, *, fmt: str = "svg") -> None:
    """Draw the net with Graphviz into ``path`` (``fmt`` is ``svg`` or ``png``).

    Raises
    ------
    InterchangeError
        When ``dot`` is not installed (one clear line saying how to get it) or fails.
    """
    if fmt not in ("svg", "png"):
        raise InterchangeError(f"cannot render {fmt!r}; choose svg or png")
    dot = shutil.which("dot")
    if dot is None:
        raise InterchangeError(GRAPHVIZ_HINT)
    with replacing(path) as tmp:
        try:
            result = subprocess.run([dot, f"-T{fmt}", "-o", str(tmp)], input=to_dot(net),
                                    text=True, capture_output=True, timeout=120, check=False)
        except (OSError, subprocess.TimeoutExpired) as err:
            raise InterchangeError(f"Graphviz failed: {err}") from None
        if result.returncode != 0:
            raise InterchangeError(f"Graphviz failed: "
                                   f"{result.stderr.strip() or result.returncode}")


def graph_to_dot(graph: Any) -> str:
    """A reachability graph as DOT: states labelled by their non-empty places."""
    net = graph.net
    lines = [f"digraph {_quote(net.name + ' (reachability)')} {{",
             '  node [shape=box, fontname="Helvetica", fontsize=10];',
             '  edge [fontname="Helvetica", fontsize=9];']
    names = net.place_names
    for i in range(graph.n_states):
        counts = graph.marking(i).to_dict(skip_empty=True)
        label = " ".join(f"{k}={v}" if not isinstance(v, dict) else
                         f"{k}{{{', '.join(f'{n}x{val}' for val, n in v.items())}}}"
                         for k, v in counts.items()) or "(empty)"
        extra = ", peripheries=2" if i == 0 else ""
        lines.append(f"  s{i} [label={_quote(_short(label))}{extra}];")
    del names
    for i in range(graph.n_states):
        for t, j in graph.successors(i):
            lines.append(f"  s{i} -> s{j} [label={_quote(t)}];")
    lines.append("}")
    return "\n".join(lines) + "\n"
