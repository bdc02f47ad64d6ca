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

The layout is d3-force's (vendored, ISC), run in the page: about 1 s for 500 places.
Nets over :data:`MAX_PLACES` places get a summary instead.

>>> from petrikit.dsl import parse_net
>>> model = page_model(parse_net("place a = 1\\nplace b\\ntransition t : a -> b"))
>>> model["states"], model["edges"]
([{'a': '1'}, {'b': '1'}], [[[0, '', 1, None]], []])
"""

from __future__ import annotations

import json
import math
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

from petrikit.core.petri.expr import compile_expression, format_value
from petrikit.core.petri.jsonout import tokens_text
from petrikit.core.petri.marking import Marking
from petrikit.core.petri.net import Net
from petrikit.errors import PetriError, ViewError
from petrikit.view.svg import arc_label, net_layers

__all__ = ["MAX_PLACES", "MAX_STATES", "ViewError", "marking_text", "page_html", "page_model",
           "read_trace",
           "write_page"]

MAX_PLACES = 1000
"""Nets with more places are shown as a summary (the layout would take too long)."""

MAX_STATES = 20_000
"""The token game covers at most this many states of the state space."""

HERE = pathlib.Path(__file__).parent
VENDOR = ("d3-dispatch", "d3-quadtree", "d3-timer", "d3-force")


def marking_text(marking: Marking, net: Net | None = None) -> dict[str, str]:
    """A marking as the page shows it: the marked places, each as text (as the DSL
    writes tokens; with the ``net``, enumeration members bare)."""
    colored = marking.colored
    return {name: tokens_text(colored[i] if colored[i] is not None else int(n),
                              color=net.places[i].color if net is not None else None)
            for i, (name, n) in enumerate(zip(marking.places, marking.counts, strict=True))
            if n}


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
        model.update(states=[marking_text(net.initial_marking, net)], edges=[[]], complete=False,
                     reason=f"over {MAX_PLACES} places: a summary only", expanded=0)
        return model
    depth = net_layers(net)
    for item in model["places"] + model["transitions"]:
        item["layer"] = depth[item["name"]]
    from petrikit.analysis import AnalysisError

    try:
        model.update(_state_space(net, max_states), game=True)
    except AnalysisError as err:
        # e.g. a transition binds an event's payload (an observation): no state space,
        # so the page shows the net without a token game, and says why
        model.update(states=[marking_text(net.initial_marking, net)], edges=[[]], complete=False,
                     reason=str(err), expanded=0, game=False)
    if trace is not None:
        model["trace"] = {"name": trace_name, "steps": list(trace),
                          "path": _path(net, model["edges"], list(trace))}
    if run is not None:
        model["run"] = {**run, "frames": [[t, marking_text(m, net)] for t, m in run["frames"]]}
    return model


def _state_space(net: Net, max_states: int) -> dict[str, Any]:
    """The engine's state space as the page needs it: markings and firings."""
    from petrikit.analysis import reachability_graph

    graph = reachability_graph(net, max_states=max_states)
    edges: list[list[list[Any]]] = []
    bindings = graph.edge_bindings
    assert graph.offsets is not None
    assert graph.labels is not None
    assert graph.targets is not None
    for i in range(graph.n_states):
        lo, hi = int(graph.offsets[i]), int(graph.offsets[i + 1])
        row = []
        for e in range(lo, hi):
            t = int(graph.labels[e])
            binding = bindings[e] if bindings is not None else None
            text = ", ".join(f"{k}={format_value(v)}" for k, v in (binding or {}).items())
            row.append([t, text, int(graph.targets[e]), _delay(net, t, binding)])
        edges.append(row)
    return {"states": [marking_text(graph.marking(i), net) for i in range(graph.n_states)],
            "edges": edges, "complete": bool(graph.complete), "reason": str(graph.reason),
            "expanded": int(graph.expanded)}


def _path(net: Net, edges: list[list[list[Any]]], trace: list[str]) -> list[int]:
    """The states a trace goes through (the first edge of that transition each time)."""
    names = net.transition_names
    state, path = 0, [0]
    for k, name in enumerate(trace, start=1):
        if name not in names:
            raise ViewError(f"step {k} of the trace: the net has no transition {name!r}")
        if state >= len(edges):
            raise ViewError(f"step {k} of the trace leaves the exported state space")
        nxt = [e[2] for e in edges[state] if names[e[0]] == name]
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
    """The page: the model as JSON, the vendored scripts and the page's own inlined."""
    scripts = "\n".join((HERE / "vendor" / f"{name}.min.js").read_text(encoding="utf-8")
                        for name in VENDOR)
    data = embedded_json(model)
    template = (HERE / "page.html").read_text(encoding="utf-8")
    return (template.replace("/*VENDOR*/", scripts)
            .replace("/*STYLE*/", (HERE / "page.css").read_text(encoding="utf-8"))
            .replace("/*PAGE*/", (HERE / "page.js").read_text(encoding="utf-8"))
            .replace('"/*MODEL*/"', data))


def write_page(net: Net, path: str | pathlib.Path, **options: Any) -> pathlib.Path:
    """Write the page of ``net`` to ``path`` (options: :func:`page_model`'s)."""
    from petrikit.io.atomic import write_text

    out = pathlib.Path(path)
    write_text(out, page_html(page_model(net, **options)))
    return out
