"""Queries: ask a net "can this be reached?", "does this always hold?", "how many at most?".

>>> from petrikit.dsl import parse_net
>>> net = parse_net("place p = 2\\nplace q\\ntransition t : p -> q")
>>> r = query(net, "EF q >= 2")
>>> r.value, r.techniques, r.witness
(True, ('EXPLICIT',), ['t', 't'])
>>> query(net, "AG p + q == 2").value
True
>>> query(net, "bound(q)").value
2
>>> query(net, "AG EF q >= 2").value                   # CTL
True
>>> r = query(net, "A G F p >= 1")                     # LTL: the run t t ends, p empty
>>> r.value, r.witness, r.ends_dead
(False, ['t', 't'], True)

The language is in :mod:`.parse`, the objects in :mod:`petrikit.core.petri.formula`
(below the analyses, so that the readers of files may make them too), the methods and
their order in :mod:`.solve` (reachability and bounds) and :mod:`.temporal` (CTL:
:mod:`.ctl`; LTL: :mod:`.ltl`, :mod:`.lasso`; both over :mod:`.space`); the Model
Checking Contest's XML property files are read by :mod:`petrikit.io.properties` into
the same objects.
"""

from __future__ import annotations

from petrikit.analysis.budget import Budget
from petrikit.analysis.query.parse import QueryError, parse_query
from petrikit.analysis.query.solve import QueryResult, Solver
from petrikit.core.petri.formula import Query
from petrikit.core.petri.net import Net

__all__ = ["Query", "QueryError", "QueryResult", "Solver", "net_queries", "parse_query",
           "query", "run_queries"]


def query(net: Net, text: str | Query, *, budget: Budget | None = None,
          timeout: float | None = None, reduce: bool = True, por: bool = True
          ) -> QueryResult:
    """Answer one query (text in petrikit's language, or a :class:`Query`).

    ``reduce=False`` explores the net itself, not the net structural reductions
    make for the query (see :mod:`petrikit.analysis.reduction`); ``por=False``
    explores every interleaving where stubborn sets would do for a deadlock."""
    b = budget if budget is not None else Budget(timeout=timeout)
    if isinstance(text, str):
        from petrikit.analysis.unfolding import finite_unfolding

        unfolding = finite_unfolding(net, budget=b)   # a finite colored net: on the kernel
        if unfolding is not None:
            q = parse_query(text, unfolding.net, unfolding=unfolding)
            return Solver(unfolding.net, b, reduce=reduce, por=por).solve([q])[0]
        return Solver(net, b, reduce=reduce, por=por).solve([parse_query(text, net)])[0]
    return Solver(net, b, reduce=reduce, por=por).solve([text])[0]


def run_queries(net: Net, queries: list[Query], *, budget: Budget | None = None,
                reduce: bool = True, por: bool = True) -> list[QueryResult]:
    """Answer several queries, sharing one state space and the LPs among them."""
    return Solver(net, budget if budget is not None else Budget(), reduce=reduce,
                  por=por).solve(queries)


def net_queries(net: Net) -> list[Query]:
    """The queries written in a net's ``query`` declarations, parsed (in file order)."""
    out = []
    for name, text in net.queries:
        out.append(parse_query(text, net, name=name, where=f"query {name}"))
    return out
