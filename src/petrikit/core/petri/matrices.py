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

from petrikit.core.petri.marking import MAX_TOKENS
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

    shape = (len(net.places), len(net.transitions))
    r_in, c_in, v_in = net.arc_arrays("input")
    r_out, c_out, v_out = net.arc_arrays("output")
    w = sp.csr_array((np.concatenate([-v_in, v_out]).astype(float),
                      (np.concatenate([r_in, r_out]), np.concatenate([c_in, c_out]))),
                     shape=shape)
    w.sum_duplicates()
    w.eliminate_zeros()
    return w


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
    n_t = len(net.transitions)
    r_in, c_in, v_in = net.arc_arrays("input")
    order = np.lexsort((r_in, c_in))
    r_in, c_in, v_in = r_in[order], c_in[order], v_in[order]
    # parallel arcs between one place and one transition add up
    change: dict[tuple[int, int], int] = {}
    need: dict[tuple[int, int], int] = {}
    for p, t, w in zip(r_in.tolist(), c_in.tolist(), v_in.tolist(), strict=True):
        need[(t, p)] = need.get((t, p), 0) + w
        change[(t, p)] = change.get((t, p), 0) - w
    r_out, c_out, v_out = net.arc_arrays("output")
    for p, t, w in zip(r_out.tolist(), c_out.tolist(), v_out.tolist(), strict=True):
        change[(t, p)] = change.get((t, p), 0) + w
    ins = sorted(need.items())
    chg = sorted((k, v) for k, v in change.items() if v)

    def ptr(keys: list[int]) -> I64:
        return np.searchsorted(np.array(keys, dtype=np.int64),
                               np.arange(n_t + 1)).astype(np.int64)

    limits: list[list[tuple[int, int]]] = [[] for _ in range(n_t)]
    for (t, p), v in chg:
        if v > 0:
            limits[t].append((p, MAX_TOKENS - v))
    return Steps(
        n_t,
        ptr([t for (t, _), _ in ins]),
        np.array([p for (_, p), _ in ins], dtype=np.int64),
        np.array([w for _, w in ins], dtype=np.int64),
        np.array([t for (t, _), _ in ins], dtype=np.int64),
        ptr([t for (t, _), _ in chg]),
        np.array([p for (_, p), _ in chg], dtype=np.int64),
        np.array([v for _, v in chg], dtype=np.int64),
        tuple(tuple(x) for x in limits),
        *_inhibitors(net))


def _inhibitors(net: Net) -> tuple[I64, I64, I64, I64]:
    tb = net.tables                 # the engine's own rows of inhibitor arcs
    return tb.h_ptr, tb.h_place, tb.h_weight, tb.inh_owner.astype(np.int64, copy=False)
