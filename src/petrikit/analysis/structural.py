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
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.net import Net

__all__ = ["StructuralResult", "state_equation_bounds", "structural_boundedness"]

_TOL = 1e-7


@dataclass(frozen=True)
class StructuralResult:
    """``bounded`` is True when a weight vector ``y >= 1`` with ``y^T W <= 0`` exists."""

    bounded: bool
    weights: npt.NDArray[np.float64] | None = None
    bounds: tuple[int, ...] | None = None     # M(p) <= y.M0 / y_p for each place


def _linprog() -> Any:
    from scipy.optimize import linprog

    return linprog


def structural_boundedness(net: Net) -> StructuralResult:
    """Look for ``y >= 1`` with ``y^T W <= 0`` (minimizing ``y^T M0`` for tight bounds)."""
    if not net.counts_exact:
        return StructuralResult(False)
    w = net.incidence.astype(float)
    n_p, n_t = w.shape
    if n_p == 0:
        return StructuralResult(True, np.zeros(0), ())
    m0 = net.initial_marking.counts.astype(float)
    c = m0 + 1e-6          # prefer small weights where M0 is empty, for tight bounds
    res = _linprog()(c, A_ub=w.T if n_t else None, b_ub=np.zeros(n_t) if n_t else None,
                     bounds=[(1, None)] * n_p, method="highs")
    if res.status != 0:
        return StructuralResult(False)
    y = np.asarray(res.x)
    total = float(y @ m0)
    bounds = tuple(math.floor(total / y[p] + _TOL) for p in range(n_p))
    return StructuralResult(True, y, bounds)


def state_equation_bounds(net: Net, *, places: list[int] | None = None) -> list[int | None]:
    """Upper bound of each place's tokens over the state equation (``None``: no bound).

    The bounds of all places are computed once per net (``check`` needs them both to
    prove bounds and to size the state-space kernel's fields).
    """
    if places is None:
        cached: list[int | None] | None = net._cache.get("state_equation_bounds")
        if cached is None:
            cached = _state_equation_bounds(net, list(range(len(net.places))))
            net._cache["state_equation_bounds"] = cached
        return list(cached)
    return _state_equation_bounds(net, places)


def _state_equation_bounds(net: Net, chosen: list[int]) -> list[int | None]:
    if not net.counts_exact:
        return [None] * len(chosen)
    w = net.incidence.astype(float)
    m0 = net.initial_marking.counts.astype(float)
    n_t = w.shape[1]
    if n_t == 0:
        return [int(m0[p]) for p in chosen]
    linprog = _linprog()
    out: list[int | None] = []
    for p in chosen:
        res = linprog(-w[p], A_ub=-w, b_ub=m0, bounds=[(0, None)] * n_t, method="highs")
        if res.status == 3:        # unbounded
            out.append(None)
        elif res.status == 0:
            out.append(math.floor(m0[p] - res.fun + _TOL))
        else:                       # numerical trouble: claim nothing
            out.append(None)
    return out
