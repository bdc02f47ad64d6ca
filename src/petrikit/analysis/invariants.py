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
    "t_invariant_basis",
    "t_invariants",
]

MAX_ROWS = 200_000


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
    m = len(matrix[0]) if n else 0
    # each row: (remaining columns of A, identity part, support bit set)
    rows = [(list(matrix[i]), [1 if j == i else 0 for j in range(n)], 1 << i) for i in range(n)]
    remaining = list(range(m))
    while remaining:
        # eliminate the column that creates the fewest new rows first
        costs = {c: _cost(rows, c) for c in remaining}
        col = min(remaining, key=costs.__getitem__)
        remaining.remove(col)
        keep = [r for r in rows if r[0][col] == 0]
        pos = [r for r in rows if r[0][col] > 0]
        neg = [r for r in rows if r[0][col] < 0]
        new = []
        for a in pos:
            for b in neg:
                support = a[2] | b[2]
                ka, kb = -b[0][col], a[0][col]
                combined = _normalize([ka * x + kb * y for x, y in zip(a[0] + a[1], b[0] + b[1],
                                                                          strict=True)])
                new.append((combined[:m], combined[m:], support))
                if budget is not None and len(new) % 1000 == 0:
                    budget.check()
                if len(keep) + len(new) > max_rows:
                    raise ArithmeticError(f"the Farkas algorithm needs more than {max_rows:,} "
                                          "rows here; the net has too many minimal invariants")
        rows = _minimal(keep + new, budget)
    return sorted({tuple(_normalize(r[1])) for r in rows if any(r[1])}, reverse=True)


def _cost(rows: list[tuple[list[int], list[int], int]], c: int) -> int:
    pos = sum(1 for r in rows if r[0][c] > 0)
    neg = sum(1 for r in rows if r[0][c] < 0)
    return pos * neg - pos - neg


def _minimal(rows: list[tuple[list[int], list[int], int]], budget: Budget | None = None
             ) -> list[tuple[list[int], list[int], int]]:
    """Drop rows whose support strictly contains another's (and duplicate supports)."""
    rows = sorted(rows, key=lambda r: r[2].bit_count())
    kept: list[tuple[list[int], list[int], int]] = []
    supports: list[int] = []
    for i, r in enumerate(rows):
        if budget is not None and i % 256 == 255:
            budget.check()
        s = r[2]
        if any(t & s == t for t in supports):
            continue
        kept.append(r)
        supports.append(s)
    return kept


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
