"""The net's matrices in the form each analysis can afford.

Dense ``places x transitions`` matrices are fastest for small nets and
impossible for large ones (a 20,000-place net would need 3 GB each).  These
helpers give sparse forms, built once per net from its arcs and kept in the
net's cache:

- :func:`incidence` as a scipy CSR matrix (floats, for the LPs);
- :class:`Steps`: per transition its input places and weights and its net
  change, for enabling tests and firing one marking at a time in O(arcs).

Token counts are read off arc weights, which is exact for place/transition
nets and for colored nets whose arcs move fixed numbers of tokens
(``Net.counts_exact``); the analyses that use them check that first.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.core.petri._compiled import _change_of_rows, gain_limits
from petrikit.core.petri.net import Net
from petrikit.errors import TokenOverflowError

__all__ = ["DENSE_LIMIT", "LP_LIMIT", "Steps", "incidence", "is_small", "lp_trusted", "steps"]

I64 = npt.NDArray[np.int64]
DENSE_LIMIT = 4_000_000       # places x transitions below which dense matrices are used


LP_LIMIT = 1 << 31
"""Weights, counts and constants up to this size keep the LP solvers' float arithmetic
(tolerances near 1e-7, 53-bit mantissas) far from changing an answer."""


def lp_trusted(net: Net) -> bool:
    """May the state-equation LPs and ILPs decide anything on ``net``?

    Only when token counts are exact and every weight and initial count is below
    ``LP_LIMIT``: with counts near 2**62 a float LP rounds a reachable deadlock or
    bound away, and an answer from it would be wrong, not merely loose.
    """
    return net.counts_exact and net.derived(_small_numbers)


def _small_numbers(net: Net) -> bool:
    for kind in ("input", "output"):
        weights = net.arc_arrays(kind)[2]
        if weights.size and int(np.abs(weights).max()) >= LP_LIMIT:
            return False
    counts = net.initial_marking.counts
    return not counts.size or int(np.abs(counts).max()) < LP_LIMIT


def is_small(net: Net) -> bool:
    """Can the dense matrices be made and scanned cheaply?"""
    return len(net.places) * len(net.transitions) <= DENSE_LIMIT


def incidence(net: Net) -> Any:
    """W = W+ - W- as a scipy CSR matrix of floats (places x transitions), kept per net."""
    return net.derived(_incidence)


def _incidence(net: Net) -> Any:
    import scipy.sparse as sp

    ptr, place, change = _change(net)
    shape = (len(net.places), len(net.transition_names))
    return sp.csc_array((change.astype(float), place, ptr), shape=shape).tocsr()


def _change(net: Net) -> tuple[I64, I64, I64]:
    """Each transition's net change as compressed rows, read once off ``net.rows``."""
    return net.derived(_change_of_rows)


@dataclass(frozen=True)
class Steps:
    """Inputs and changes of every transition, in compressed rows."""

    n_transitions: int
    in_ptr: I64
    in_place: I64
    in_weight: I64
    in_owner: I64          # the transition of each input arc
    change_ptr: I64
    change_place: I64
    change_value: I64
    # per transition: (place, most tokens it may hold before firing) where it adds
    gain_limits: tuple[tuple[tuple[int, int], ...], ...]
    # inhibitor arcs, by transition: enabled only while the place holds fewer tokens
    inh_ptr: I64
    inh_place: I64
    inh_weight: I64
    inh_owner: I64

    def inputs(self, t: int) -> tuple[I64, I64]:
        a, b = self.in_ptr[t], self.in_ptr[t + 1]
        return self.in_place[a:b], self.in_weight[a:b]

    def inhibitors(self, t: int) -> tuple[I64, I64]:
        a, b = self.inh_ptr[t], self.inh_ptr[t + 1]
        return self.inh_place[a:b], self.inh_weight[a:b]

    def enabled(self, m: I64) -> npt.NDArray[np.bool_]:
        """Which transitions ``m`` enables (one pass over the input arcs)."""
        short = m[self.in_place] < self.in_weight
        blocked = np.bincount(self.in_owner[short], minlength=self.n_transitions)
        if len(self.inh_place):
            held = m[self.inh_place] >= self.inh_weight
            blocked += np.bincount(self.inh_owner[held], minlength=self.n_transitions)
        enabled: npt.NDArray[np.bool_] = blocked == 0
        return enabled

    def fire(self, m: I64, t: int) -> I64:
        """``m`` after ``t`` (enabled); :class:`TokenOverflowError` rather than a count
        that wraps past 2**63 - 1."""
        for p, most in self.gain_limits[t]:
            if m[p] > most:
                raise TokenOverflowError(f"a place would hold more than 2**63 - 1 tokens "
                                         f"after transition {t}")
        out = m.copy()
        a, b = self.change_ptr[t], self.change_ptr[t + 1]
        out[self.change_place[a:b]] += self.change_value[a:b]
        return out

    def change(self, t: int, n_places: int) -> I64:
        out = np.zeros(n_places, dtype=np.int64)
        a, b = self.change_ptr[t], self.change_ptr[t + 1]
        out[self.change_place[a:b]] = self.change_value[a:b]
        return out

    def gains(self) -> npt.NDArray[np.object_]:
        """Per transition, the tokens it adds in all (negative: it removes), as exact
        Python integers: a sum of int64 changes can pass what int64 or float64 hold."""
        out = np.zeros(self.n_transitions, dtype=object)
        ptr, values = self.change_ptr.tolist(), self.change_value.tolist()
        for t in range(self.n_transitions):
            out[t] = sum(values[ptr[t]:ptr[t + 1]])
        return out


def steps(net: Net) -> Steps:
    """The :class:`Steps` of ``net``: its P/T skeleton, where every arc, colored ones
    too, moves its weight in tokens (kept per net)."""
    return net.derived(_steps)


def _steps(net: Net) -> Steps:
    rows = net.rows
    n_t = len(rows)
    in_ptr, in_place, in_weight = rows.arrays("input")
    change_ptr, change_place, change_value = _change(net)
    inh_ptr, inh_place, inh_weight = rows.arrays("inhibitor")
    return Steps(n_t, in_ptr, in_place, in_weight, _owners(in_ptr), change_ptr, change_place,
                 change_value, gain_limits(change_ptr, change_place, change_value), inh_ptr, inh_place,
                 inh_weight, _owners(inh_ptr))


def _owners(ptr: I64) -> I64:
    return np.repeat(np.arange(len(ptr) - 1, dtype=np.int64), np.diff(ptr))
