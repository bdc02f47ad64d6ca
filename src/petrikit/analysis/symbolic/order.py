"""The places' order in the diagram (level 1 first): FORCE, and the numbers in the
place names; and what each transition does to each place it touches."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.net import Net

__all__ = ["force_order", "names_order", "touched"]


def touched(net: Net) -> list[dict[int, list[int]]]:
    """Per transition: place -> [pre, post, inh] (inh 0: no inhibitor arc)."""
    from petrikit.core.petri.matrices import steps as steps_of

    steps = steps_of(net)
    out: list[dict[int, list[int]]] = []
    for t in range(steps.n_transitions):
        entry: dict[int, list[int]] = {}
        places, weights = steps.inputs(t)
        for p, w in zip(places.tolist(), weights.tolist(), strict=True):
            entry.setdefault(p, [0, 0, 0])[0] = w
        a, b = steps.change_ptr[t], steps.change_ptr[t + 1]
        for p, d in zip(steps.change_place[a:b].tolist(), steps.change_value[a:b].tolist(),
                        strict=True):
            row = entry.setdefault(p, [0, 0, 0])
            row[1] = row[0] + d
        for p, w in zip(*(x.tolist() for x in steps.inhibitors(t)), strict=True):
            entry.setdefault(p, [0, 0, 0])[2] = w
        for p, row in entry.items():
            if row[1] == 0 and p not in dict.fromkeys(steps.change_place[a:b].tolist()):
                row[1] = row[0]       # a read arc: taken and given back
        out.append(entry)
    return out


def force_order(net: Net, rounds: int = 60) -> list[int]:
    """The places in an order where each transition's places lie close together: FORCE
    (Aloul, Markov and Sakallah, 2003), from definition order.  Each round moves every
    place to the mean of the centres of the transitions it touches; the order with the
    least total span (the sum over transitions of their last level minus their first)
    is kept.  Deterministic: ties keep definition order."""
    import scipy.sparse as sp

    n = len(net.places)
    entries = touched(net)
    rows = [t for t, entry in enumerate(entries) for _ in entry]
    cols = [p for entry in entries for p in entry]
    if n <= 2 or not rows:
        return list(range(n))
    inc = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(entries), n))
    inc = inc[np.flatnonzero(np.diff(inc.indptr) > 0)]
    deg_t = np.asarray(inc.sum(axis=1)).ravel()
    deg_p = np.asarray(inc.sum(axis=0)).ravel()
    lonely = deg_p == 0
    ptr = inc.indptr[:-1]

    def span(pos: npt.NDArray[np.float64]) -> float:
        at = pos[inc.indices]
        return float((np.maximum.reduceat(at, ptr) - np.minimum.reduceat(at, ptr)).sum())

    pos = np.arange(n, dtype=float)
    best, best_span, stale = pos.copy(), span(pos), 0
    for _ in range(rounds):
        centre = (inc @ pos) / deg_t
        target = np.where(lonely, pos, (inc.T @ centre) / np.maximum(deg_p, 1))
        pos = np.empty(n)
        pos[np.lexsort((np.arange(n), target))] = np.arange(n)
        s = span(pos)
        if s < best_span - 1e-9:
            best, best_span, stale = pos.copy(), s, 0
        else:
            stale += 1
            if stale >= 5:
                break
    return [int(p) for p in np.argsort(best, kind="stable")]


def names_order(net: Net) -> list[int]:
    """The places sorted by the numbers in their names, then in definition order: the
    places of one process, cell or color (``Active[pId3]``, ``Pm3``, ``Think_3``)
    side by side, as a parameterized model's author numbered them."""
    import re

    def key(p: int) -> tuple[tuple[int, ...], int]:
        return tuple(int(x) for x in re.findall(r"\d+", net.places[p].name)[:4]), p

    return sorted(range(len(net.places)), key=key)
