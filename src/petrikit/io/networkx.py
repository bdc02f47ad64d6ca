"""Nets and reachability graphs as networkx graphs, for networkx's algorithms.

- A :class:`~petrikit.core.petri.net.Net` becomes a bipartite ``DiGraph``: one node per
  place (``kind="place"``, ``bipartite=0``, ``tokens`` its initial marking as text,
  ``color``, ``annotations``) and per transition (``kind="transition"``,
  ``bipartite=1``, ``trigger``, ``guard``, ``priority``), one edge per arc (``kind``
  input, output or inhibitor, ``weight``, ``inscription``).
- A reachability graph (``petrikit.analysis.reachability_graph``, explored with edges)
  becomes a ``MultiDiGraph``: one node per state (``marking``, a dict of the marked
  places, the initial state is 0), one edge per firing (``transition``, and
  ``binding`` for colored nets), so parallel firings between two states stay apart.

GraphML and GEXF take only text, numbers and booleans as attribute values.  With
``flat=True`` every attribute is one of those: a dict (a marking, annotations, a
binding) is its JSON text with sorted keys, and an attribute with no value (a guard
a transition does not have) is left out, so that ``nx.write_graphml`` and
``nx.write_gexf`` write the graph and Gephi, yEd or Cytoscape read it;
``petrikit convert --to graphml`` (or ``gexf``) does that for a net.

>>> from petrikit.analysis import reachability_graph
>>> from petrikit.dsl import parse_net
>>> net = parse_net("place a = 1\\nplace b\\ntransition t : a -> b\\ntransition u : b -> a")
>>> g = to_networkx(net)
>>> sorted(g.nodes(data="kind")), list(g.edges("t"))
([('a', 'place'), ('b', 'place'), ('t', 'transition'), ('u', 'transition')], [('t', 'b')])
>>> states = to_networkx(reachability_graph(net))
>>> states.nodes[1]["marking"], [d["transition"] for _, _, d in states.edges(data=True)]
({'b': 1}, ['t', 'u'])
>>> to_networkx(reachability_graph(net), flat=True).nodes[1]["marking"]
'{"b": 1}'
"""

from __future__ import annotations

import json
from typing import Any

from petrikit.core.petri.expr import format_value
from petrikit.core.petri.marking import Marking
from petrikit.core.petri.net import Net
from petrikit.errors import InterchangeError

__all__ = ["to_networkx", "write_graph"]


def _marking_dict(marking: Marking) -> dict[str, Any]:
    """The marked places: a count, or for a colored place ``{token text: count}``."""
    out: dict[str, Any] = {}
    for name, value in marking.to_dict(skip_empty=True).items():
        out[name] = ({format_value(k) if not isinstance(k, str) else k: v
                      for k, v in value.items()} if isinstance(value, dict) else value)
    return out


def _net_graph(net: Net) -> Any:
    import networkx as nx

    g = nx.DiGraph(name=net.name)
    for p in net.places:
        initial = net.initial_marking[p.name]
        g.add_node(p.name, kind="place", bipartite=0, color=p.color.name,
                   tokens=str(initial) if not isinstance(initial, int) else initial,
                   annotations=dict(p.annotations))
    for t in net.transitions:
        g.add_node(t.name, kind="transition", bipartite=1, trigger=str(t.trigger),
                   guard=None if t.guard is None else str(t.guard), priority=t.priority,
                   annotations=dict(t.annotations))
    for a in net.arcs:
        ends = (a.transition, a.place) if a.kind == "output" else (a.place, a.transition)
        g.add_edge(*ends, kind=a.kind, weight=a.weight,
                   inscription=None if a.inscription is None else str(a.inscription))
    return g


def _state_graph(graph: Any) -> Any:
    import networkx as nx

    if getattr(graph, "offsets", None) is None:
        raise InterchangeError("this reachability graph was explored without edges: "
                               "explore it with edges=True to export it")
    g = nx.MultiDiGraph(name=graph.net.name, complete=bool(graph.complete))
    for i in range(graph.n_states):
        g.add_node(i, marking=_marking_dict(graph.marking(i)))
    names = graph.net.transition_names
    bindings = graph.edge_bindings
    for i in range(graph.n_states):
        lo, hi = int(graph.offsets[i]), int(graph.offsets[i + 1])
        for e in range(lo, hi):
            data: dict[str, Any] = {"transition": names[int(graph.labels[e])]}
            if bindings is not None and bindings[e]:
                data["binding"] = {k: format_value(v) for k, v in bindings[e].items()}
            g.add_edge(i, int(graph.targets[e]), **data)
    return g


def to_networkx(obj: Any, *, flat: bool = False) -> Any:
    """A networkx graph of a net or of a reachability graph (see the module docs);
    ``flat=True`` makes every attribute text, a number or a boolean (for GraphML and
    GEXF).

    Raises
    ------
    InterchangeError
        For anything else, or a reachability graph explored without edges.
    """
    if isinstance(obj, Net):
        g = _net_graph(obj)
    elif all(hasattr(obj, a) for a in ("n_states", "marking", "offsets", "net")):
        g = _state_graph(obj)
    else:
        raise InterchangeError(f"to_networkx takes a Net or a reachability graph, not "
                               f"{type(obj).__name__}")
    return _flattened(g) if flat else g


def _flattened(g: Any) -> Any:
    """The same graph with every attribute a scalar (dicts as JSON text, no None)."""
    def flat(data: dict[str, Any]) -> None:
        for key, value in list(data.items()):
            if value is None:
                del data[key]
            elif isinstance(value, dict | list | tuple):
                data[key] = json.dumps(value, sort_keys=True, default=str)

    flat(g.graph)
    for _, data in g.nodes(data=True):
        flat(data)
    for *_, data in g.edges(data=True):
        flat(data)
    return g


def write_graph(net: Net, path: Any, *, fmt: str) -> None:
    """Write ``net`` as GraphML or GEXF (``fmt``), through networkx, atomically."""
    import networkx as nx

    from petrikit.io.atomic import replacing

    g = to_networkx(net, flat=True)
    with replacing(path) as tmp:
        (nx.write_graphml if fmt == "graphml" else nx.write_gexf)(g, tmp)
