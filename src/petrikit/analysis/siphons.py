"""Deadlock freedom by siphons and traps (Commoner's argument, solved as integer programs).

In a net whose input arcs all have weight 1, a dead marking leaves every
transition with an empty input place, so its empty places S form a *siphon* (every
transition that puts tokens into S takes one from S) that meets the preset of every
transition.  A *trap* Q (every transition that takes from Q puts back into Q) marked
at M0 stays marked forever, so no such S can contain one.  Hence: if every set S
with an input place of every transition contains a trap marked at M0, the net has
no reachable dead marking.

:func:`deadlock_free` looks for a counterexample S with an integer program (one
binary per place, one row per transition: "some input place is in S"); for each S
it finds, it computes the largest trap inside S.  When that trap is marked at M0, no
S containing it can be a dead marking's empty places, and a cut says so; when it is
not, the argument cannot exclude S and the answer is "not proved".  No S left: the
net is deadlock-free.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> ring = parse_net("place a = 1\\nplace b\\ntransition t : a -> b\\ntransition u : b -> a")
>>> deadlock_free(ring)
True
>>> stops = parse_net("place a = 1\\nplace b\\ntransition t : a -> b")
>>> deadlock_free(stops)
False
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from petrikit.analysis.budget import Budget
from petrikit.core.petri.net import Net

__all__ = ["MAX_CUTS", "applies", "deadlock_free", "largest_trap"]

MAX_CUTS = 200      # traps excluded before the argument gives up


def applies(net: Net) -> str:
    """Why the argument does not apply to ``net`` ('' when it does)."""
    if not net.is_plain:
        return "a colored net"
    if net.has_inhibitors:
        return "inhibitor arcs (they disable a transition whose input places are marked)"
    _, _, weights = net.arc_arrays("input")
    if len(weights) and int(weights.max()) > 1:
        return "input arcs of weight more than 1 (a dead marking's places need not be empty)"
    return ""


def largest_trap(net: Net, places: set[int]) -> set[int]:
    """The largest trap inside ``places`` (every transition taking from it gives back)."""
    ins, in_t, _ = net.arc_arrays("input")
    outs, out_t, _ = net.arc_arrays("output")
    takes: dict[int, list[int]] = {}
    for p, t in zip(ins.tolist(), in_t.tolist(), strict=True):
        takes.setdefault(p, []).append(t)
    gives: dict[int, set[int]] = {}
    for p, t in zip(outs.tolist(), out_t.tolist(), strict=True):
        gives.setdefault(t, set()).add(p)
    trap = set(places)
    changed = True
    while changed:
        changed = False
        for p in list(trap):
            if any(not (gives.get(t, set()) & trap) for t in takes.get(p, ())):
                trap.discard(p)
                changed = True
    return trap


def _smaller_marked_trap(net: Net, trap: set[int], m0: np.ndarray) -> set[int]:
    """A trap inside ``trap`` still marked at M0, made small by dropping places one at a
    time (the cut "not all of it" then excludes every set holding the smaller one)."""
    for p in sorted(trap, key=lambda q: (-int(m0[q] == 0), q)):   # unmarked ones first
        if p not in trap:
            continue
        inner = largest_trap(net, trap - {p})
        if inner and int(m0[sorted(inner)].sum()):
            trap = inner
    return trap


def deadlock_free(net: Net, budget: Budget | None = None) -> bool:
    """True when the siphon-trap argument proves that no dead marking is reachable;
    False when it does not (which proves nothing: a deadlock may or may not exist)."""
    if applies(net):
        return False
    n_p, n_t = len(net.places), len(net.transitions)
    if n_t == 0:
        return False                       # M0 itself is dead
    ins, in_t, _ = net.arc_arrays("input")
    if len(np.unique(in_t)) < n_t:
        return True                        # a transition without inputs is always enabled
    from scipy.optimize import Bounds, LinearConstraint, milp

    from petrikit.analysis.structural import lp_options

    # row t: sum of s_p over the input places of t >= 1
    cover = sp.csr_array((np.ones(len(ins)), (in_t, ins)), shape=(n_t, n_p))
    cover.sum_duplicates()
    cover.data[:] = 1.0
    m0 = net.initial_marking.counts
    cuts: list[np.ndarray] = []
    for _ in range(MAX_CUTS):
        if budget is not None and budget.exhausted():
            return False
        rows = [LinearConstraint(cover, lb=1.0, ub=np.inf)]
        if cuts:
            cut = np.array(cuts)
            rows.append(LinearConstraint(cut, lb=-np.inf, ub=cut.sum(axis=1) - 1.0))
        res = milp(np.ones(n_p), constraints=rows, integrality=np.ones(n_p),
                   bounds=Bounds(0, 1), options=lp_options(budget))
        if res.status == 2:                # infeasible: every candidate holds a marked trap
            return True
        if res.status != 0 or res.x is None:
            return False                   # a time limit or numerical trouble: no proof
        chosen = {p for p in range(n_p) if res.x[p] > 0.5}
        trap = largest_trap(net, chosen)
        if not trap or not int(m0[sorted(trap)].sum()):
            return False                   # an S the argument cannot exclude
        trap = _smaller_marked_trap(net, trap, m0)   # a smaller trap: a stronger cut
        row = np.zeros(n_p)
        row[sorted(trap)] = 1.0
        cuts.append(row)
    return False
