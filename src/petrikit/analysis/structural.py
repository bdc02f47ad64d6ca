"""Linear-programming checks that answer without exploring any state.

All of them reason on the state equation ``M = M0 + W x`` (``x >= 0``), which
every reachable marking satisfies, so their answers are sound for the real
net: a bound they prove holds for every reachable marking.  They may be loose
(a bound may not be reached), and they say nothing about colored nets whose
inscriptions move a varying number of tokens (``Net.counts_exact``).

- :func:`structural_boundedness`: is there ``y >= 1`` with ``y^T W <= 0``?
  Then ``y^T M`` never grows, every place is bounded for *any* initial
  marking, and ``M(p) <= y^T M0 / y_p``.
- :func:`state_equation_bounds`: per place, the largest ``M(p)`` the state
  equation allows (``None`` when it is unbounded, which does *not* prove the
  place unbounded).

Examples
--------
>>> from petrikit import NetBuilder
>>> b = NetBuilder("loop"); b.place("a", tokens=2); b.place("b")
>>> b.transition("t"); b.transition("u")
>>> b.arc("a", "t"); b.arc("t", "b"); b.arc("b", "u"); b.arc("u", "a")
>>> state_equation_bounds(b.build())
[2, 2]
>>> structural_boundedness(b.build()).bounded
True
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.analysis.budget import Budget
from petrikit.core.petri.matrices import LP_LIMIT, incidence, lp_trusted, steps
from petrikit.core.petri.net import Net

__all__ = ["StructuralResult", "linear_bound", "state_equation_bounds",
           "structural_boundedness"]

@dataclass(frozen=True)
class StructuralResult:
    """``bounded`` is True when a weight vector ``y >= 1`` with ``y^T W <= 0`` exists."""

    bounded: bool
    weights: npt.NDArray[np.float64] | None = None
    bounds: tuple[int, ...] | None = None     # M(p) <= y.M0 / y_p for each place


def _linprog() -> Any:
    from scipy.optimize import linprog

    return linprog


def lp_options(budget: Budget | None) -> dict[str, float]:
    """HiGHS options that keep one solve inside what is left of ``budget``."""
    left = None if budget is None else budget.remaining()
    return {} if left is None else {"time_limit": max(left, 0.01)}


def structural_boundedness(net: Net, budget: Budget | None = None) -> StructuralResult:
    """Look for ``y >= 1`` with ``y^T W <= 0`` (minimizing ``y^T M0`` for tight bounds)."""
    if not lp_trusted(net):
        return StructuralResult(False)
    n_p, n_t = len(net.places), len(net.transitions)
    if n_p == 0:
        return StructuralResult(True, np.zeros(0), ())
    m0 = net.initial_marking.counts.astype(float)
    if n_t and (steps(net).gains() <= 0).all():
        # y = 1 already works (no transition adds tokens): no LP, and no scipy import
        y1 = np.ones(n_p)
        total1 = float(m0.sum())
        return StructuralResult(True, y1, tuple(_floor(total1) for _ in range(n_p)))
    w = incidence(net)
    a_ub, b_ub = (w.T, np.zeros(n_t)) if n_t else (None, None)
    if n_p * n_t > 1_000_000:
        # on a large net that is not structurally bounded, HiGHS takes a minute to
        # give up with the objective below and a second without it: ask "is there
        # any y?" first, and optimize only when there is one
        res = _linprog()(np.zeros(n_p), A_ub=a_ub, b_ub=b_ub, bounds=[(1, None)] * n_p,
                         method="highs", options=lp_options(budget))
        if res.status != 0:
            return StructuralResult(False)
    c = m0 + 1e-6          # prefer small weights where M0 is empty, for tight bounds
    res = _linprog()(c, A_ub=a_ub, b_ub=b_ub, bounds=[(1, None)] * n_p, method="highs",
                     options=lp_options(budget))
    if res.status != 0:
        return StructuralResult(False)
    y = np.asarray(res.x)
    total = float(y @ m0)
    if total >= LP_LIMIT:
        return StructuralResult(False)      # too large to read off floats: claim nothing
    bounds = tuple(_floor(total / y[p]) for p in range(n_p))
    return StructuralResult(True, y, bounds)


PLACE_LP_SECONDS = 5.0
"""The most time the per-place LPs of :func:`state_equation_bounds` take together."""


def state_equation_bounds(net: Net, *, places: list[int] | None = None,
                          budget: Budget | None = None) -> list[int | None]:
    """Upper bound of each place's tokens over the state equation (``None``: no bound).

    One LP per place, as long as ``budget`` lasts and for at most
    :data:`PLACE_LP_SECONDS` in all (on a net of tens of thousands of transitions one
    LP takes a tenth of a second, and hundreds of them would hold up everything
    else); the places not reached get the bound of the total token count, one more
    LP.  Bounds are kept per net, so ``check`` and the examinations never solve the
    same LP twice.
    """
    chosen = list(range(len(net.places))) if places is None else list(places)
    if not lp_trusted(net):
        return [None] * len(chosen)
    known = net.derived(_place_bounds)
    memo = net.derived(_total_bound)
    missing = [p for p in chosen if p not in known]
    started = time.monotonic()
    for p in missing:
        if budget is not None and budget.exhausted():
            break
        if time.monotonic() - started > PLACE_LP_SECONDS:
            break
        found = linear_bound(net, _unit(len(net.places), p), budget)
        if found is not None or budget is None or budget.exhausted() is None:
            known[p] = found    # a None the time limit cut short is not kept as an answer
    if all(p in known for p in chosen):
        return [known[p] for p in chosen]
    # out of budget: the total token count bounds the places not reached
    if "total" not in memo:
        memo["total"] = linear_bound(net, np.ones(len(net.places)), budget)
    total = memo["total"]
    return [known.get(p, total) for p in chosen]


def _place_bounds(net: Net) -> dict[int, int | None]:
    """Per place, its state-equation bound once an LP gave one (filled as they are)."""
    del net
    return {}


def _total_bound(net: Net) -> dict[str, int | None]:
    del net
    return {}


def _unit(n: int, p: int) -> npt.NDArray[np.float64]:
    e = np.zeros(n)
    e[p] = 1.0
    return e


def _floor(value: float) -> int:
    """Round an LP optimum down to a whole bound, leaning up against solver tolerance."""
    return math.floor(value + 1e-6 * max(1.0, abs(value)))


def linear_bound(net: Net, weights: Any, budget: Budget | None = None) -> int | None:
    """The largest ``weights . M`` over the state equation, rounded down; None if unbounded.

    ``weights`` must be non-negative for the bound to mean "tokens"; any weights
    give a sound upper bound of the weighted sum over the reachable markings.
    """
    if not lp_trusted(net):
        return None
    m0 = net.initial_marking.counts.astype(float)
    c = np.asarray(weights, dtype=float)
    base = float(c @ m0)
    n_t = len(net.transitions)
    if n_t == 0:
        return _floor(base)
    w = incidence(net)
    res = _linprog()(-(w.T @ c), A_ub=-w, b_ub=m0, bounds=[(0, None)] * n_t, method="highs",
                     options=lp_options(budget))
    if res.status == 0 and abs(base - res.fun) < LP_LIMIT:
        return _floor(base - res.fun)
    # unbounded (status 3), numerical trouble, or an optimum too large for the
    # solver's floats to be read as a whole number: claim nothing
    return None
