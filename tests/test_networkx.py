"""petrikit.io.to_networkx: nets as bipartite graphs, state spaces with their labels."""

from __future__ import annotations

import itertools
import pathlib

import networkx as nx
import pytest

from petrikit.analysis import deadlocks, reachability_graph
from petrikit.dsl import parse_net
from petrikit.errors import InterchangeError
from petrikit.io import load, to_networkx

EXAMPLES = pathlib.Path(__file__).parent.parent / "examples"


def test_a_net_is_a_bipartite_graph_with_its_arcs():
    net = load(EXAMPLES / "fig3_3.pn")
    g = to_networkx(net)
    assert nx.is_bipartite(g)
    places = {n for n, d in g.nodes(data=True) if d["bipartite"] == 0}
    assert places == {"P0", "P1", "P2", "P3", "P4"}
    assert g.nodes["P0"]["tokens"] == 1
    assert g.edges["T0", "P3"] == {"kind": "output", "weight": 2, "inscription": None}
    # a networkx algorithm on it: every transition lies on a cycle back to P0
    cycles = list(nx.simple_cycles(g))
    assert {n for c in cycles for n in c if n.startswith("T")} == {"T0", "T1", "T2", "T3"}


def test_a_state_space_keeps_transition_labels_and_markings():
    net = load(EXAMPLES / "philosophers.pn")
    graph = reachability_graph(net)
    g = to_networkx(graph)
    assert g.number_of_nodes() == graph.n_states
    assert g.number_of_edges() == int(graph.offsets[-1])
    assert g.nodes[0]["marking"] == graph.marking(0).to_dict(skip_empty=True)
    # a networkx algorithm on it: the shortest way to a deadlock, as transition names
    dead = deadlocks(graph)[0]
    path = nx.shortest_path(g, 0, dead)
    names = [next(iter(g.get_edge_data(a, b).values()))["transition"]
             for a, b in itertools.pairwise(path)]
    assert len(names) == len(graph.trace_to(dead))
    state = 0
    for name in names:            # the labels replay: each is a firing of the net
        state = next(t for n, t in graph.successors(state) if n == name)
    assert state in deadlocks(graph)


def test_colored_firings_keep_their_bindings():
    net = parse_net("colorset C = int 1..2\nplace a : C = 1 ++ 2\nplace b : C\n"
                    "transition t : a(x) -> b(x)")
    g = to_networkx(reachability_graph(net))
    bindings = sorted(d["binding"]["x"] for _, _, d in g.out_edges(0, data=True))
    assert bindings == ["1", "2"]


def test_what_cannot_be_exported_is_refused():
    with pytest.raises(InterchangeError, match="takes a Net or a reachability graph"):
        to_networkx(42)
    net = load(EXAMPLES / "fig3_3.pn")
    with pytest.raises(InterchangeError, match="without edges"):
        to_networkx(reachability_graph(net, edges=False))


@pytest.mark.parametrize("writer", ["write_graphml", "write_gexf"])
def test_graphs_are_written_as_graphml_and_gexf_and_read_back(tmp_path, writer):
    """Gephi and yEd read these: every attribute is text, a number or a boolean (dicts
    as JSON text, no None), for a colored net and for its reachability graph."""
    import json

    import networkx as nx

    from petrikit.analysis import reachability_graph
    from petrikit.dsl import load_net
    from petrikit.io import to_networkx

    net = load_net(EXAMPLES / "fig3_5.pn")
    with pytest.raises((TypeError, nx.NetworkXError)):   # the graph as it is: refused
        getattr(nx, writer)(to_networkx(net), tmp_path / "raw")
    for obj in (net, reachability_graph(net)):
        path = tmp_path / f"g.{writer}"
        getattr(nx, writer)(to_networkx(obj, flat=True), path)
        back = (nx.read_graphml if writer == "write_graphml" else nx.read_gexf)(path)
        assert back.number_of_nodes() == to_networkx(obj).number_of_nodes()
    state = next(d for _, d in back.nodes(data=True) if "marking" in d)
    assert isinstance(json.loads(state["marking"]), dict)


def test_convert_writes_graphml(tmp_path):
    import networkx as nx

    from petrikit.cli import main

    assert main(["convert", str(EXAMPLES / "fig3_5.pn"), "--to", "graphml", "-o",
                 str(tmp_path / "n.graphml")]) == 0
    g = nx.read_graphml(tmp_path / "n.graphml")
    assert {d["kind"] for _, d in g.nodes(data=True)} == {"place", "transition"}
