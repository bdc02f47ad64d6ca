"""Analysis as free functions over a Net: state spaces, coverability, boundedness,
invariants, behavioural properties.

Start with :func:`check` (every property at once, as ``petrikit check``) and
:func:`query` (one question, as ``petrikit query``); both show themselves as tables in
a notebook.

>>> from petrikit.dsl import parse_net
>>> net = parse_net("place a = 1\\nplace b\\ntransition t : a -> b")
>>> reachability_graph(net).n_states, is_bounded(net), p_invariants(net)
(2, True, [(1, 1)])
"""

from petrikit.analysis.boundedness import (
    BoundednessReport,
    PlaceBound,
    Witness,
    boundedness,
    is_bounded,
    is_k_bounded,
    is_safe,
    place_bounds,
)
from petrikit.analysis.coverability import (
    OMEGA,
    CoverabilitySet,
    KarpMillerTree,
    karp_miller,
    minimal_coverability_set,
)
from petrikit.analysis.invariants import (
    p_invariant_basis,
    p_invariants,
    t_invariant_basis,
    t_invariants,
)
from petrikit.analysis.properties import (
    BehaviourReport,
    analyse,
    deadlocks,
    shortest_sequence,
    strongly_connected,
)
from petrikit.analysis.query import QueryResult, query, run_queries
from petrikit.analysis.reachability import (
    DEFAULT_MAX_STATES,
    AnalysisError,
    ReachabilityGraph,
    reachability_graph,
)
from petrikit.analysis.report import CheckReport, check
from petrikit.analysis.structural import (
    StructuralResult,
    state_equation_bounds,
    structural_boundedness,
)
from petrikit.analysis.unfolding import UnfoldError, Unfolding, unfold

__all__ = [
    "DEFAULT_MAX_STATES",
    "OMEGA",
    "AnalysisError",
    "BehaviourReport",
    "BoundednessReport",
    "CheckReport",
    "CoverabilitySet",
    "KarpMillerTree",
    "PlaceBound",
    "QueryResult",
    "ReachabilityGraph",
    "StructuralResult",
    "UnfoldError",
    "Unfolding",
    "Witness",
    "analyse",
    "boundedness",
    "check",
    "deadlocks",
    "is_bounded",
    "is_k_bounded",
    "is_safe",
    "karp_miller",
    "minimal_coverability_set",
    "p_invariant_basis",
    "p_invariants",
    "place_bounds",
    "query",
    "reachability_graph",
    "run_queries",
    "shortest_sequence",
    "state_equation_bounds",
    "strongly_connected",
    "structural_boundedness",
    "t_invariant_basis",
    "t_invariants",
    "unfold",
]
