"""State spaces as decision diagrams, built by saturation: counts past memory.

The explicit kernel stores every marking; this engine stores *sets* of markings as
multi-valued decision diagrams (one level per place, one child per token count) and
builds the reachable set by saturation (Ciardo et al.), in the C kernel
``_mdd.c``.  A regular net of 10^20 markings often takes a few thousand nodes.
The package: :mod:`.build` (which nets, which order, the kernel's runs),
:mod:`.space` (what a finished diagram answers), :mod:`.tables` (exact counting),
:mod:`.order` (FORCE and the names' order).

It needs a bound for every place (structural boundedness, else the state equation): a
net without one is refused with the place named, and left to the other engines.  The
places' order decides the diagram's size; ``order="auto"`` tries FORCE
(:func:`force_order`), the numbers in the place names (:func:`names_order`) and
definition order in rounds of growing node ceilings.  docs/symbolic.md has the rest.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> net = parse_net('''
... place idle = 3
... place busy
... transition start : idle -> busy
... transition stop  : busy -> idle''')
>>> space = symbolic_space(net)
>>> space.states, space.edges, space.max_tokens_in_place, space.max_tokens_per_marking
(4, 6, 3, 3)
>>> space.satisfies(Le(Linear.of({1: 1}, -2)))      # some marking has busy <= 2
True
>>> space.count(space.dead())                       # no dead marking
0
"""

from __future__ import annotations

from petrikit.analysis.symbolic.build import (
    BYTES_PER_NODE,
    CEILINGS,
    MAX_CACHE,
    MAX_LOCAL,
    ORDERS,
    finished_space,
    symbolic_space,
)
from petrikit.analysis.symbolic.order import force_order, names_order, touched
from petrikit.analysis.symbolic.space import SymbolicError, SymbolicSpace, SymbolicStopped
from petrikit.core.petri.formula import Le, Linear  # noqa: F401 - the examples use them

__all__ = ["BYTES_PER_NODE", "CEILINGS", "MAX_CACHE", "MAX_LOCAL", "ORDERS", "SymbolicError",
           "SymbolicSpace", "SymbolicStopped", "finished_space", "force_order", "names_order",
           "symbolic_space", "touched"]
