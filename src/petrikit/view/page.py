"""``petrikit view``: one self-contained HTML page with the net, its token game, a trace
to step through and a TPN run to scrub.

The page does not know Petri-net semantics.  Python explores the net's state space
with petrikit's own engine (``petrikit.analysis.reachability_graph``) and writes it
into the page: for every state its marking and, for every firing, the transition,
its binding and the state it leads to.  Clicking a transition follows one of those
edges, so the page cannot disagree with the engine; beyond the exported states it says
so instead of guessing.  (Pyodide would run the engine itself in the browser, but it
is a download of tens of MB, which an offline page cannot make.)  A trace becomes a
path through the same states; a TPN run is replayed through the TPN controller, and
the page shows the marking the controller had at each instant.

The drawing is petrikit's layered layout (:mod:`petrikit.view.layout`), computed in
Python and written into the page, so the page and the notebook picture are one drawing
and the same net gives the same page, byte for byte.  Nets over :data:`MAX_PLACES`
places get a summary instead.

>>> from petrikit.dsl import parse_net
>>> model = page_model(parse_net("place a = 1\\nplace b\\ntransition t : a -> b"))
>>> model["states"], model["edges"]       # state 1: from state 0, place 0 emptied, 1 marked
([[-1, [[0, '1']]], [0, [[0, ''], [1, '1']]]], [[[0, 1]], []])
"""

from __future__ import annotations

import json
import math
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from petrikit.core.petri.expr import compile_expression, format_value
from petrikit.core.petri.jsonout import tokens_text
from petrikit.core.petri.marking import Marking
from petrikit.core.petri.net import Net
from petrikit.errors import PetriError, ViewError
from petrikit.view.svg import INSIDE, arc_label, halfway

__all__ = ["MAX_PLACES", "MAX_STATES", "ViewError", "marking_text", "page_html", "page_model",
           "read_trace",
           "write_page"]

MAX_PLACES = 1000
"""Nets with more places are shown as a summary (the layout would take too long)."""

MAX_STATES = 20_000
"""The token game covers at most this many states of the state space."""

HERE = pathlib.Path(__file__).parent


def marking_text(marking: Marking, net: Net | None = None) -> dict[str, Any]:
    """A marking as the page shows it: the marked places by name, each as text (as the
    DSL writes tokens; with the ``net``, enumeration members bare), or as ``[text,
    count]`` when the text is too long for the place's circle."""
    names = marking.places
    return {names[i]: value for i, value in _place_texts(marking, net).items()}


def _info(annotations: Sequence[tuple[str, Any]]) -> str:
    """What a place of a task net stands for (component, primitive, goal, duration), for
    its tooltip; empty for other places."""
    info = dict(annotations)
    if "component" not in info:
        return ""
    goal = ", ".join(f"{float(g):.6g}" for g in info.get("goal") or ())
    duration = info.get("duration")
    return (f"{info['component']} {info.get('primitive', '')} ({goal})"
            + (f" in {float(duration):.6g} s" if isinstance(duration, int | float) else ""))


def _delay(net: Net, transition: int, binding: Mapping[str, Any] | None) -> float | None:
    t = net.transitions[transition]
    if t.trigger.kind != "after" or t.trigger.delay is None:
        return None
    try:
        value = compile_expression(t.trigger.delay, net.constants)(dict(binding or {}))
    except PetriError:
        return None
    return float(value) if isinstance(value, int | float) and math.isfinite(value) else None


def page_model(net: Net, *, max_states: int = MAX_STATES, trace: Sequence[str] | None = None,
               trace_name: str = "trace", run: Mapping[str, Any] | None = None
               ) -> dict[str, Any]:
    """What the page shows, as JSON-ready data (see the module docs).  ``run`` is a TPN
    run replayed by :func:`petrikit.profiles.tpn.replay.replay_run`."""
    model: dict[str, Any] = {
        "name": net.name,
        "places": [{"name": p.name, "color": p.color.name, "plain": p.color.is_unit,
                    "info": _info(p.annotations)} for p in net.places],
        "transitions": [{"name": t.name, "kind": t.trigger.kind, "event": t.trigger.event,
                         "delay": None if t.trigger.delay is None else str(t.trigger.delay)}
                        for t in net.transitions],
        "arcs": [{"place": a.place, "transition": a.transition, "kind": a.kind,
                  "label": arc_label(a)} for a in net.arcs],
        "summary": len(net.places) > MAX_PLACES, "trace": None, "run": None,
    }
    if model["summary"]:
        model.update(states=[_first(net)], edges=[[]], complete=False,
                     reason=f"over {MAX_PLACES} places: a summary only", expanded=0)
        return model
    from petrikit.view.layout import net_drawing

    drawing = net_drawing(net)
    for item in model["places"]:
        item["at"] = _rounded(drawing.places[item["name"]])
    for item in model["transitions"]:
        item["at"] = _rounded(drawing.transitions[item["name"]])
    for item, route in zip(model["arcs"], drawing.arcs, strict=True):
        item["route"] = [_rounded(point) for point in route]
        if item["label"]:               # where the notebook picture puts it too
            item["label_at"] = _rounded(halfway(route))
    model["size"] = [round(drawing.width), round(drawing.height)]
    from petrikit.analysis import AnalysisError

    try:
        model.update(_state_space(net, max_states), game=True)
    except AnalysisError as err:
        # e.g. a transition binds an event's payload (an observation): no state space,
        # so the page shows the net without a token game, and says why
        model.update(states=[_first(net)], edges=[[]], complete=False,
                     reason=str(err), expanded=0, game=False)
    if trace is not None:
        model["trace"] = {"name": trace_name, "steps": list(trace),
                          "path": _path(net, model["edges"], list(trace))}
    if run is not None:
        model["run"] = {**run, "frames": [[t, marking_text(m, net)] for t, m in run["frames"]]}
    return model


def _first(net: Net) -> list[Any]:
    """The initial marking as the first state of the page's list."""
    return [-1, [[i, v] for i, v in _place_texts(net.initial_marking, net).items()]]


def _rounded(point: tuple[float, float]) -> list[float]:
    return [round(point[0], 1), round(point[1], 1)]


def _state_space(net: Net, max_states: int) -> dict[str, Any]:
    """The engine's state space as the page needs it, compactly: each state as its
    breadth-first parent and the places whose tokens differ from the parent's
    (``[parent, [[place, text], ...]]``, text "" for an emptied place; the first
    state lists its marked places), and each state's firings as ``[transition,
    target]``, with the binding's text and the delay after them where there are any.
    (Written out whole, the markings of the 200-place philosophers took 27 MB.)"""
    from petrikit.analysis import reachability_graph

    graph = reachability_graph(net, max_states=max_states)
    assert graph.offsets is not None
    assert graph.labels is not None
    assert graph.targets is not None
    assert graph.parents is not None
    edges: list[list[list[Any]]] = []
    bindings = graph.edge_bindings
    offsets, labels, targets = (a.tolist() for a in (graph.offsets, graph.labels,
                                                     graph.targets))
    timed = any(t.trigger.kind == "after" for t in net.transitions)
    for i in range(graph.n_states):
        row: list[list[Any]] = []
        for e in range(offsets[i], offsets[i + 1]):
            t = labels[e]
            binding = bindings[e] if bindings is not None else None
            delay = _delay(net, t, binding) if timed else None
            if binding or delay is not None:
                text = ", ".join(f"{k}={format_value(v)}" for k, v in (binding or {}).items())
                row.append([t, targets[e], text, delay])
            else:
                row.append([t, targets[e]])
        edges.append(row)
    return {"states": _state_deltas(net, graph), "edges": edges,
            "complete": bool(graph.complete), "reason": str(graph.reason),
            "expanded": int(graph.expanded)}


def _state_deltas(net: Net, graph: Any) -> list[list[Any]]:
    parents = graph.parents.tolist()
    colored = graph._markings is not None and not all(p.color.is_unit for p in net.places)
    if colored:
        texts = [_place_texts(graph.marking(i), net) for i in range(graph.n_states)]
    else:
        counts = graph.counts()
        texts = None
    out: list[list[Any]] = []
    for i in range(graph.n_states):
        parent = parents[i]
        if texts is not None:
            now = texts[i]
            before = texts[parent] if parent >= 0 else {}
            changed = [[k, v] for k, v in now.items() if before.get(k) != v]
            changed += [[k, ""] for k in before if k not in now]
        else:
            row = counts[i]
            places = (np.flatnonzero(row) if parent < 0
                      else np.flatnonzero(row != counts[parent]))
            changed = [[int(k), str(row[k]) if row[k] else ""] for k in places]
        out.append([parent, changed])
    return out


def _place_texts(marking: Marking, net: Net | None) -> dict[int, Any]:
    """A marking's marked places by index: the tokens as text (as the DSL writes them;
    with the ``net``, enumeration members bare), and with the text how many tokens
    there are when it is too long for the place's circle (``[text, count]``)."""
    colored = marking.colored
    out: dict[int, Any] = {}
    for i, n in enumerate(marking.counts.tolist()):
        if not n:
            continue
        value = colored[i] if colored[i] is not None else n
        text = tokens_text(value, color=net.places[i].color if net is not None else None)
        out[i] = text if len(text) <= INSIDE else [text, n]
    return out


def _path(net: Net, edges: list[list[list[Any]]], trace: list[str]) -> list[int]:
    """The states a trace goes through (the first edge of that transition each time)."""
    names = net.transition_names
    state, path = 0, [0]
    for k, name in enumerate(trace, start=1):
        if name not in names:
            raise ViewError(f"step {k} of the trace: the net has no transition {name!r}")
        if state >= len(edges):
            raise ViewError(f"step {k} of the trace leaves the exported state space")
        nxt = [e[1] for e in edges[state] if names[e[0]] == name]
        if not nxt:
            raise ViewError(f"step {k} of the trace: {name} is not enabled after "
                            f"{' '.join(trace[:k - 1]) or 'the start'}")
        state = nxt[0]
        path.append(state)
    return path


def read_trace(path: str | pathlib.Path) -> tuple[list[str], str]:
    """A firing sequence from ``petrikit check --json`` (the deadlock trace), ``petrikit
    query --json`` (the first witness), a JSON list of names, or ``{"trace": [...]}``."""
    from petrikit.schema.jsonin import JSONInputError, loads_json, read_text

    p = pathlib.Path(path)
    text = read_text(p, what="trace file", error=ViewError)
    records = []
    for line in text.splitlines() if "\n" in text.strip() else [text]:
        if line.strip():
            try:
                records.append(loads_json(line))
            except JSONInputError:
                records = []
                break
    if not records:
        try:
            records = [loads_json(text)]
        except JSONInputError as err:
            raise ViewError(f"{p} is not JSON petrikit reads: {err}") from None
    for r in records:
        if isinstance(r, list) and all(isinstance(x, str) for x in r):
            return r, "trace"
        if isinstance(r, dict):
            if isinstance(r.get("deadlock"), dict) and "trace" in r["deadlock"]:
                return [str(x) for x in r["deadlock"]["trace"]], "deadlock trace"
            if isinstance(r.get("witness"), list):
                steps = [str(x) for x in r["witness"]]
                called = "witness" if r.get("value") is not False or r.get("kind") in (
                    "EF", "AG") else "counterexample"
                what = f"{called} of {r.get('query', 'a query')}"
                if isinstance(r.get("cycle"), list) and r["cycle"]:
                    # a lasso: the prefix, then one round of the loop that repeats forever
                    loop = [str(x) for x in r["cycle"]]
                    return [*steps, *loop], (f"{what}: {len(steps)} steps, then "
                                             f"[{' '.join(loop)}] forever (shown once)")
                if r.get("ends_dead"):
                    what += " (the run ends in a dead marking)"
                return steps, what
            if isinstance(r.get("trace"), list):
                return [str(x) for x in r["trace"]], "trace"
    raise ViewError(f"{p} holds no firing sequence: give petrikit check --json output "
                    "(with a deadlock), petrikit query --json output (with a witness), or "
                    "a JSON list of transition names")


def embedded_json(value: Any) -> str:
    """JSON to put inside a ``<script>`` element: ``<``, ``>`` and ``&`` as ``\\u`` escapes
    (same value for JSON), so no text in a net -- ``</script>``, ``<!--<script`` -- can
    end the script or put the HTML parser into its escaped states, which blank the page."""
    text = json.dumps(value, separators=(",", ":"))
    # json.dumps escapes every non-ASCII character already (U+2028 and U+2029 too)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def page_html(model: Mapping[str, Any]) -> str:
    """The page: the model as JSON, and the page's own style and script inlined."""
    data = embedded_json(model)
    template = (HERE / "page.html").read_text(encoding="utf-8")
    return (template.replace("/*STYLE*/", (HERE / "page.css").read_text(encoding="utf-8"))
            .replace("/*PAGE*/", (HERE / "page.js").read_text(encoding="utf-8"))
            .replace('"/*MODEL*/"', data))


def write_page(net: Net, path: str | pathlib.Path, **options: Any) -> pathlib.Path:
    """Write the page of ``net`` to ``path`` (options: :func:`page_model`'s)."""
    from petrikit.io.atomic import write_text

    out = pathlib.Path(path)
    write_text(out, page_html(page_model(net, **options)))
    return out
