"""Building the reachable set by saturation in the C kernel (``_mdd.c``): which nets
it takes, which order, which node ceilings."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from petrikit.analysis.budget import Budget
from petrikit.analysis.symbolic.order import force_order, names_order, touched
from petrikit.analysis.symbolic.space import (
    _STATUS,
    SymbolicError,
    SymbolicSpace,
    _checker,
    _run,
)
from petrikit.core.petri.net import Net

__all__ = ["BYTES_PER_NODE", "CEILINGS", "MAX_CACHE", "MAX_LOCAL", "ORDERS", "finished_space",
           "symbolic_space"]

MAX_LOCAL = 1 << 20
"""The most tokens the engine lets one place hold (a node has one child per count)."""

BYTES_PER_NODE = 64
"""What one node costs with its share of the tables, to turn a memory budget into nodes."""

MAX_CACHE = 1 << 25
"""The most entries (24 bytes each) the operation cache grows to; a quarter of a
memory budget at most."""

_STACK = 512 << 20     # the saturation recurses once or twice per level


ORDERS = ("force", "names", "definition")
"""The orders ``order="auto"`` tries, in turn: no one order suits every net (FORCE
takes Philosophers(10) in 328 nodes where the names' order needs 58,945, and
SharedMemory(15) in 344,118 where the names' order needs 25,064)."""

CEILINGS = (1 << 17, 1 << 20, 1 << 23)
"""The node ceilings of the rounds of ``order="auto"`` before the last, unlimited one."""


def symbolic_space(net: Net, *, budget: Budget | None = None,
                   order: str | Sequence[int] = "auto") -> SymbolicSpace:
    """Build the reachable set of a place/transition ``net`` by saturation.

    ``order`` (bottom level first): ``"auto"`` (default) tries the orders of
    :data:`ORDERS` in rounds of growing node ceilings (:data:`CEILINGS`, then the
    budget's), so that the order that suits the net finishes at about the cost of
    running it alone; ``"force"`` (:func:`force_order`), ``"names"``
    (:func:`names_order`), ``"definition"``, or a permutation of the place indices.
    The result is ``complete=False`` with the ``reason`` when the budget (deadline,
    memory: nodes at :data:`BYTES_PER_NODE` each, Ctrl-C) stops it.  A net with a place
    the state equation does not bound is refused (:class:`SymbolicError`), as is a
    colored net.
    """
    started = time.perf_counter()
    if not net.is_plain:
        raise SymbolicError("the symbolic engine takes place/transition nets; unfold a "
                            "colored net first (petrikit.analysis.unfolding.unfold)")
    _kernel()
    n = len(net.places)
    if n == 0:
        raise SymbolicError("the net has no place")
    m0 = [int(x) for x in net.initial_marking.counts.tolist()]
    _require_bounds(net, m0, budget)
    max_nodes = (1 << 31) - 2
    if budget is not None and budget.max_memory is not None:
        max_nodes = max(1024, min(max_nodes, int(budget.max_memory) // BYTES_PER_NODE))
    arcs = touched(net)
    if not isinstance(order, str):
        levels = [int(p) for p in order]
        if sorted(levels) != list(range(n)):
            raise SymbolicError("order must name every place index once")
        attempts = [(levels, max_nodes)]
    elif order in ORDERS:
        attempts = [(_named_order(net, order), max_nodes)]
    elif order == "auto":
        return _auto(net, arcs, m0, budget, max_nodes, started)
    else:
        raise SymbolicError(f"no order {order!r}: use auto, {', '.join(ORDERS)} or a "
                            "permutation of the place indices")
    levels, ceiling = attempts[0]
    space = _attempt(net, levels, arcs, m0, budget, ceiling)
    space.seconds = time.perf_counter() - started
    return space


def finished_space(net: Net, budget: Budget, then: Budget | None = None
                   ) -> SymbolicSpace | None:
    """The reachable set built within ``budget``, or None when the engine refuses the
    net (colored, a place without a bound) or does not finish; what is asked of the
    diagram afterwards keeps ``then`` (default: ``budget``)."""
    try:
        space = symbolic_space(net, budget=budget)
    except SymbolicError:
        return None
    if not space.complete:
        return None
    space.budget = budget if then is None else then
    return space


def _auto(net: Net, arcs: list[dict[int, list[int]]], m0: list[int],
          budget: Budget | None, max_nodes: int, started: float) -> SymbolicSpace:
    """``order="auto"``: the orders of :data:`ORDERS` in rounds of growing node ceilings;
    after each round the orders are tried by how far up the levels each came before its
    ceiling stopped it (the furthest first; ties keep :data:`ORDERS`' order); in the
    last round, with the budget's ceiling, the first to run has the rest of the budget."""
    candidates: list[list[int]] = []
    for name in ORDERS:
        levels = _named_order(net, name)
        if levels not in candidates:
            candidates.append(levels)
    space: SymbolicSpace | None = None
    for ceiling in [c for c in CEILINGS if c < max_nodes] + [max_nodes]:
        progress = []
        for k, levels in enumerate(candidates):
            space = _attempt(net, levels, arcs, m0, budget, ceiling)
            if space.complete or space.reason != "memory" or ceiling == max_nodes:
                space.forest.limit(max_nodes)     # what is asked of it next has the budget's
                space.seconds = time.perf_counter() - started
                return space
            progress.append((-space._reached, k))
        candidates = [candidates[k] for _, k in sorted(progress)]
    raise AssertionError("unreachable")      # pragma: no cover


def _named_order(net: Net, name: str) -> list[int]:
    if name == "force":
        return force_order(net)
    if name == "names":
        return names_order(net)
    return list(range(len(net.places)))


def _attempt(net: Net, levels: list[int], arcs: list[dict[int, list[int]]],
             m0: list[int], budget: Budget | None, max_nodes: int) -> SymbolicSpace:
    """One saturation with the places in ``levels`` order and at most ``max_nodes``."""
    _mdd = _kernel()
    n = len(net.places)
    level_of = {p: k + 1 for k, p in enumerate(levels)}
    ptr, lev, pre, post, inh = [0], [], [], [], []
    free: list[int] = []
    event_of: dict[int, int] = {}
    transition_of: list[int] = []
    for t, entry in enumerate(arcs):
        if not entry:
            free.append(t)
            continue
        event_of[t] = len(transition_of)
        transition_of.append(t)
        for p in sorted(entry, key=lambda q: -level_of[q]):
            lev.append(level_of[p])
            pre.append(entry[p][0])
            post.append(entry[p][1])
            inh.append(entry[p][2])
        ptr.append(len(lev))
    # the bounds only decide that the engine may start: it finds each place's counts
    # as it goes, and a count past MAX_LOCAL stops it (status UNBOUNDED), so a bound
    # that floating point got wrong could cost an answer, never falsify one
    cap = np.full(n + 1, MAX_LOCAL, dtype=np.int32)
    max_cache = MAX_CACHE
    if budget is not None and budget.max_memory is not None:
        max_cache = max(1 << 16, min(max_cache, int(budget.max_memory) // (4 * 24)))
    arr = [np.asarray(x, dtype=np.int32) for x in (ptr, lev, pre, post, inh)]
    forest = _mdd.Forest(cap, *arr, max_nodes, max_cache)
    initial = np.array([0, *(m0[p] for p in levels)], dtype=np.int32)
    if budget is not None and budget.exhausted() is not None:
        status, root, (bad_level, bad_value) = 1, 0, (0, 0)
    else:
        status, root, (bad_level, bad_value) = _run(forest.generate, initial,
                                                    _checker(budget))
        if status == 0:     # what saturation made on the way is garbage now
            root = forest.compact(root)
    space = SymbolicSpace(net, levels, status == 0, "complete", 0.0, max(root, 0), forest,
                          budget)
    space._events = tuple(arr)
    space._free = free
    space._event_of = event_of
    space._transition_of = transition_of
    space._initial = initial
    space._reached = bad_level
    if status != 0:
        space.reason = _STATUS.get(status, "budget")
        if space.reason == "budget" and budget is not None:
            space.reason = budget.exhausted() or "budget"
        if status == 3:
            place = net.places[levels[bad_level - 1]].name
            space.reason = (f"place {place!r} would hold {bad_value:,} tokens, past the "
                            f"engine's {MAX_LOCAL:,}")
    return space


def _require_bounds(net: Net, m0: list[int], budget: Budget | None) -> None:
    """Refuse a net with a place that neither a positive weighting of the places
    (structural boundedness) nor the state equation bounds, or whose bound is past
    :data:`MAX_LOCAL`: saturation would never end on it."""
    from petrikit.analysis.structural import state_equation_bounds, structural_boundedness

    found = structural_boundedness(net, budget)
    bounds: Sequence[int | None] = found.bounds if found.bounded and found.bounds is not None \
        else state_equation_bounds(net, budget=budget)
    for p, b in enumerate(bounds):
        if b is None:
            raise SymbolicError(f"place {net.places[p].name!r} has no bound from the state "
                                "equation: the net may be unbounded, and this engine needs "
                                "every place bounded")
        if max(b, m0[p]) > MAX_LOCAL:
            raise SymbolicError(f"place {net.places[p].name!r} may hold {b:,} tokens, more "
                                f"than this engine's {MAX_LOCAL:,}")


def _kernel() -> Any:
    try:
        from petrikit.analysis import _mdd  # type: ignore[attr-defined]
    except ImportError as err:      # pragma: no cover - the wheels ship the kernel
        raise SymbolicError("the symbolic engine's C kernel (petrikit.analysis._mdd) is "
                            "not built: run `python setup.py build_ext --inplace`") from err
    return _mdd
