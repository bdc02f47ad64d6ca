"""P- and T-invariants: minimal semi-positive ones, and integer bases.

A P-invariant is ``y`` with ``y^T W = 0``: the weighted token sum ``y . M`` is
the same in every reachable marking.  A T-invariant is ``x`` with ``W x = 0``:
firing every transition ``x_t`` times (in an order that is possible) returns
to the marking it started from.

:func:`p_invariants` and :func:`t_invariants` compute the minimal
semi-positive invariants (non-negative, with minimal support; the generators
of all semi-positive ones) with the Farkas algorithm as refined by Martinez
and Silva: eliminate one column of the incidence matrix at a time, combining
rows of opposite signs, and keep only rows of minimal support.  Arithmetic is
exact (Python integers).  :func:`p_invariant_basis` and
:func:`t_invariant_basis` give integer bases of the whole null spaces.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> net = parse_net("place a = 1\\nplace b\\ntransition t : a -> b\\ntransition u : b -> a")
>>> p_invariants(net)
[(1, 1)]
>>> t_invariants(net)
[(1, 1)]
"""

from __future__ import annotations

from fractions import Fraction
from math import gcd

from petrikit.analysis.budget import Budget
from petrikit.core.petri.net import Net

__all__ = [
    "MAX_ROWS",
    "farkas",
    "p_invariant_basis",
    "p_invariants",
    "positive_invariant",
    "t_invariant_basis",
    "t_invariants",
]

MAX_ROWS = 200_000


Row = tuple[dict[int, int], dict[int, int], int]
"""A candidate: the non-zero entries of ``y^T A`` left to eliminate, the non-zero entries
of ``y``, and the support of ``y`` as a bit set.  Rows are sparse: an MCC net's incidence
matrix has a handful of entries per row, so work follows the arcs, not places x transitions."""


def _normalize(row: list[int]) -> list[int]:
    g = 0
    for x in row:
        g = gcd(g, x)
    return [x // g for x in row] if g > 1 else row


def farkas(matrix: list[list[int]], *, max_rows: int = MAX_ROWS,
           budget: Budget | None = None) -> list[tuple[int, ...]]:
    """Minimal semi-positive solutions ``y >= 0`` of ``y^T A = 0`` (``A`` given by rows).

    Raises
    ------
    ArithmeticError
        When more than ``max_rows`` candidate rows would be needed (the number
        of minimal invariants can grow exponentially).
    BudgetExhausted
        When ``budget`` runs out first (it is polled every thousand combinations).
    """
    n = len(matrix)
    rows: list[Row] = [({j: v for j, v in enumerate(r) if v}, {i: 1}, 1 << i)
                       for i, r in enumerate(matrix)]
    remaining = {j for r in rows for j in r[0]}
    made = 0
    while remaining:
        col = _cheapest(rows, remaining)
        remaining.discard(col)
        keep = [r for r in rows if col not in r[0]]
        pos = [r for r in rows if r[0].get(col, 0) > 0]
        neg = [r for r in rows if r[0].get(col, 0) < 0]
        new: list[Row] = []
        for a in pos:
            for b in neg:
                new.append(_combine(a, b, col))
                made += 1
                if budget is not None and made % 1000 == 0:
                    budget.check()
                if len(keep) + len(new) > max_rows:
                    raise ArithmeticError(f"the Farkas algorithm needs more than {max_rows:,} "
                                          "rows here; the net has too many minimal invariants")
        rows = _minimal(keep, new, budget)
    found = set()
    for _a, y, _s in rows:
        if y:
            found.add(tuple(_normalize([y.get(i, 0) for i in range(n)])))
    return sorted(found, reverse=True)


def _cheapest(rows: list[Row], remaining: set[int]) -> int:
    """The column whose elimination makes the fewest new rows (ties: the lowest index)."""
    pos: dict[int, int] = {}
    neg: dict[int, int] = {}
    for a, _y, _s in rows:
        for j, v in a.items():
            counts = pos if v > 0 else neg
            counts[j] = counts.get(j, 0) + 1
    return min(remaining, key=lambda c: (pos.get(c, 0) * neg.get(c, 0) - pos.get(c, 0)
                                         - neg.get(c, 0), c))


def _combine(a: Row, b: Row, col: int) -> Row:
    ka, kb = -b[0][col], a[0][col]        # both > 0: the combination stays semi-positive
    left: dict[int, int] = {}
    for j in a[0].keys() | b[0].keys():
        v = ka * a[0].get(j, 0) + kb * b[0].get(j, 0)
        if v:
            left[j] = v
    y = {i: ka * a[1].get(i, 0) + kb * b[1].get(i, 0) for i in a[1].keys() | b[1].keys()}
    g = 0
    for v in (*left.values(), *y.values()):
        g = gcd(g, v)
    if g > 1:
        left = {j: v // g for j, v in left.items()}
        y = {i: v // g for i, v in y.items()}
    return left, y, a[2] | b[2]


def _minimal(keep: list[Row], new: list[Row], budget: Budget | None = None) -> list[Row]:
    """Keep the rows of minimal support.  The kept rows were minimal among themselves, so
    only the new rows are checked against everything, and the kept ones against them."""
    new = sorted(new, key=lambda r: r[2].bit_count())
    supports = [r[2] for r in keep]
    fresh: list[Row] = []
    for i, r in enumerate(new):
        if budget is not None and i % 256 == 255:
            budget.check()
        s = r[2]
        if any(t & s == t for t in supports):
            continue        # contains (or equals) a support already kept
        fresh.append(r)
        supports.append(s)
    if fresh:
        small = [r[2] for r in fresh]
        keep = [r for r in keep if not any(r[2] & s == s for s in small)]
    return keep + fresh


def p_invariants(net: Net, *, budget: Budget | None = None) -> list[tuple[int, ...]]:
    """Minimal semi-positive P-invariants, as tuples indexed like ``net.places``."""
    return farkas(net.incidence.tolist(), budget=budget)


def t_invariants(net: Net, *, budget: Budget | None = None) -> list[tuple[int, ...]]:
    """Minimal semi-positive T-invariants, as tuples indexed like ``net.transitions``."""
    return farkas(net.incidence.T.tolist(), budget=budget)


def _null_space(matrix: list[list[int]], n: int) -> list[tuple[int, ...]]:
    """Integer basis of {y : y^T A = 0} for A with n rows (exact, by fractions)."""
    # solve A^T y = 0: rows of A^T are the columns of A
    cols = len(matrix[0]) if matrix else 0
    a = [[Fraction(matrix[i][j]) for i in range(n)] for j in range(cols)]
    pivots: list[int] = []
    r = 0
    for c in range(n):
        pivot = next((i for i in range(r, len(a)) if a[i][c] != 0), None)
        if pivot is None:
            continue
        a[r], a[pivot] = a[pivot], a[r]
        lead = a[r][c]
        a[r] = [x / lead for x in a[r]]
        for i in range(len(a)):
            if i != r and a[i][c] != 0:
                factor = a[i][c]
                a[i] = [x - factor * y for x, y in zip(a[i], a[r], strict=True)]
        pivots.append(c)
        r += 1
        if r == len(a):
            break
    free = [c for c in range(n) if c not in pivots]
    basis = []
    for free_col in free:
        v = [Fraction(0)] * n
        v[free_col] = Fraction(1)
        for row, pc in enumerate(pivots):
            v[pc] = -a[row][free_col]
        denom = 1
        for x in v:
            denom = denom * x.denominator // gcd(denom, x.denominator)
        ints = _normalize([int(x * denom) for x in v])
        basis.append(tuple(ints))
    return basis


def p_invariant_basis(net: Net) -> list[tuple[int, ...]]:
    """An integer basis of all P-invariants (entries may be negative)."""
    return _null_space(net.incidence.tolist(), len(net.places))


def t_invariant_basis(net: Net) -> list[tuple[int, ...]]:
    """An integer basis of all T-invariants (entries may be negative)."""
    return _null_space(net.incidence.T.tolist(), len(net.transitions))


def positive_invariant(net: Net, *, most: int = 400) -> tuple[int, ...] | None:
    """A P-invariant with every entry positive (every marking keeps ``y . M = y . M0``,
    so every place is bounded), or None.  A cheap try, not a decision: ``y`` is the
    projection of all ones onto the invariants, by a numpy SVD of the incidence
    matrix, for nets of at most ``most`` places and transitions (cubic; no scipy to
    import).  The float vector is made an integer one and checked exactly, so a
    rounding can cost an answer, never give a wrong one.  None does not mean that no
    such invariant exists: :func:`petrikit.analysis.coverability.minimal_coverability_set`
    asks an LP after this."""
    import math

    import numpy as np

    n_p, n_t = len(net.places), len(net.transitions)
    if not net.is_plain or not 0 < n_p <= most or not 0 < n_t <= most:
        return None
    change = np.asarray(net.incidence, dtype=np.int64)
    _, sizes, rows = np.linalg.svd(change.T.astype(float))
    rank = int((sizes > 1e-9 * max(1.0, float(sizes.max(initial=0.0)))).sum())
    basis = rows[rank:]
    if not len(basis):
        return None
    y = basis.T @ (basis @ np.ones(n_p))
    if y.min() <= 1e-9 * y.max():
        return None
    ratios = [Fraction(float(v)).limit_denominator(1000) for v in y / y.min()]
    scale = math.lcm(*(r.denominator for r in ratios))
    whole = [int(r * scale) for r in ratios]
    if max(whole) >= 1 << 40 or min(whole) <= 0:
        return None
    # in Python integers: an int64 product could wrap to zero and prove a falsehood
    if (np.array(whole, dtype=object) @ change.astype(object)).any():
        return None
    return tuple(whole)
