"""Implicit places: a place whose tokens never disable a transition, proved by an LP
whose answer is checked again in exact arithmetic.

A place ``p`` is implicit when there are weights ``y >= 0`` on other places and a
number ``mu`` with (Silva, Teruel and Colom, "Linear algebraic and linear
programming techniques for the analysis of place/transition net systems", 1998):

1. every transition ``t``: ``y . C(t) <= C(p, t)``, so that ``M(p) - y . M`` never
   decreases along a firing;
2. every transition ``t`` taking from ``p``: ``y . Pre(t) + mu >= Pre(p, t)``;
3. ``M0(p) - y . M0 >= mu``.

In every reachable marking ``M``, then, ``M(p) >= y . M + mu``; where the other
places enable ``t`` (``M >= Pre(t)``), ``M(p) >= y . Pre(t) + mu >= Pre(p, t)``. So
``p`` never disables anything, the markings without ``p`` are a bisimulation
quotient of those with it, and removing ``p`` keeps every question that does not
name it (reachability, deadlock, CTL and LTL).

The LP (HiGHS, through scipy) only proposes ``y``: it is rounded to fractions and
the three conditions are checked exactly before ``p`` is removed, so a rounding
error can cost a reduction, never an answer.  ``y`` is looked for on the places
next to ``p`` (sharing a transition with it), which keeps each LP small.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

__all__ = ["is_implicit"]

Rows = Sequence[dict[int, int]]


def is_implicit(p: int, pre: Rows, post: Rows, m0: Sequence[int], live: Sequence[int],
                touch: Sequence[set[int]], *, seconds: float = 1.0) -> bool:
    """Is place ``p`` implicit in the net of the ``live`` transitions' rows (see the
    module's text)?  True only with a certificate checked exactly."""
    live_set = set(live)
    mine = [t for t in touch[p] if t in live_set]
    consumers = [t for t in mine if pre[t].get(p, 0) > 0]
    if not consumers:
        return False                 # it disables nothing already: another rule's job
    near = sorted({q for t in mine for row in (pre[t], post[t]) for q in row} - {p})
    if not near:
        return False
    column = {q: i for i, q in enumerate(near)}
    around = sorted(t for t in {t for q in near for t in touch[q]} | set(mine)
                    if t in live_set)

    def change(t: int, q: int) -> int:
        return post[t].get(q, 0) - pre[t].get(q, 0)

    # variables: y over `near`, then mu (free); rows: (1), (2), (3)
    n = len(near) + 1
    rows, cols, vals, rhs = [], [], [], []
    r = 0
    for t in around:
        entries = [(column[q], change(t, q)) for q in set(pre[t]) | set(post[t])
                   if q in column and change(t, q)]
        if not entries and change(t, p) >= 0:
            continue
        for c, v in entries:
            rows.append(r)
            cols.append(c)
            vals.append(v)
        rhs.append(change(t, p))
        r += 1
    for t in consumers:
        for q, w in pre[t].items():
            if q in column:
                rows.append(r)
                cols.append(column[q])
                vals.append(-w)
        rows.append(r)
        cols.append(n - 1)
        vals.append(-1)
        rhs.append(-pre[t][p])
        r += 1
    for q in near:
        if m0[q]:
            rows.append(r)
            cols.append(column[q])
            vals.append(m0[q])
    rows.append(r)
    cols.append(n - 1)
    vals.append(1)
    rhs.append(m0[p])
    r += 1
    a = sp.csr_array((np.array(vals, dtype=float), (rows, cols)), shape=(r, n))
    cost = np.ones(n)
    cost[-1] = 0.0
    try:
        out = linprog(cost, A_ub=a, b_ub=np.array(rhs, dtype=float),
                      bounds=[(0, None)] * (n - 1) + [(None, None)], method="highs",
                      options={"time_limit": max(0.01, seconds)})
    except (ValueError, MemoryError):      # pragma: no cover - HiGHS refusing the model
        return False
    if out.status != 0 or out.x is None:
        return False
    y = {q: Fraction(float(v)).limit_denominator(1000) for q, v in zip(near, out.x[:-1],
                                                                          strict=True)}
    y = {q: v for q, v in y.items() if v > 0}
    return _certified(p, y, pre, post, m0, around, consumers)


def _certified(p: int, y: dict[int, Fraction], pre: Rows, post: Rows, m0: Sequence[int],
               around: Sequence[int], consumers: Sequence[int]) -> bool:
    """The three conditions, in exact arithmetic, with the best ``mu`` for ``y``.
    Transitions away from ``p`` and from ``y``'s places satisfy (1) as ``0 <= 0``."""
    for t in around:
        lhs = sum((w * (post[t].get(q, 0) - pre[t].get(q, 0)) for q, w in y.items()),
                  Fraction(0))
        if lhs > post[t].get(p, 0) - pre[t].get(p, 0):
            return False
    mu = m0[p] - sum((w * m0[q] for q, w in y.items()), Fraction(0))
    return all(sum((w * pre[t].get(q, 0) for q, w in y.items()), Fraction(0)) + mu
               >= pre[t][p] for t in consumers)
