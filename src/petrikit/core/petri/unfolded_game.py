"""The batched token game for finite colored nets: the runner plays their unfolding.

A colored net whose color sets are finite, with immediate transitions only, run with
the built-in priority or random policy, is its unfolding as far as the token game is
concerned: each binding is one P/T transition.  For the choices to be exactly those of
the general runner, the unfolded transitions are put in the order of its candidates:
colored transitions in definition order, and within one, bindings in the order in
which the binding search finds them (the token values its binder terms take, each
place's values in canonical order).  The kernel then picks among enabled positions
the way the runner picks among candidates, and the same random draws give the same
firings.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.colors import sort_key
from petrikit.core.petri.marking import Marking
from petrikit.core.petri.net import Net
from petrikit.core.petri.semantics import Binding, _terms
from petrikit.core.petri.unfolding import UnfoldError, Unfolding, unfold

__all__ = ["MAX_GAME_TRANSITIONS", "UnfoldedGame", "bindings_bound", "unfolded_game"]

MAX_GAME_TRANSITIONS = 500_000
"""Past this many bindings the runner plays the colored net itself: unfolding it would
cost more than most runs."""


@dataclass(frozen=True)
class UnfoldedGame:
    unfolding: Unfolding
    net: Net                            # the unfolding, transitions in candidate order
    colored: tuple[int, ...]            # per transition of ``net``: the colored one ...
    binding: tuple[Binding, ...]        # ... and its binding

    def counts(self, marking: Marking) -> npt.NDArray[np.int64] | None:
        """``marking`` of the colored net as counts of the unfolding (None when a token
        lies outside its color set: then only the general runner can say what happens)."""
        out = np.zeros(len(self.unfolding.places), dtype=np.int64)
        index = self._index
        colored = marking.colored
        for p, ms in enumerate(colored):
            if ms is None:
                out[index[p, None]] = marking.counts[p]
                continue
            for value, n in ms.items():
                k = index.get((p, value))
                if k is None:
                    return None
                out[k] = n
        return out

    def marking(self, counts: npt.NDArray[np.int64]) -> Marking:
        return self.unfolding.colored_marking(counts)

    @cached_property
    def _index(self) -> dict[tuple[int, Any], int]:
        return {key: i for i, key in enumerate(self.unfolding.places)}


def unfolded_game(net: Net, firings: int | None = None) -> UnfoldedGame | None:
    """The unfolded game of ``net`` (built once), or None when the colored net must be
    played as it is: an infinite color set, too many bindings, an unfolding error (which
    the general runner then meets at the same firing), or, for a run of ``firings``,
    more bindings to unfold than firings to make (a short run of a net with large color
    sets is cheaper as it is)."""
    if firings is not None and net.derived(bindings_bound) > max(10_000, 10 * firings):
        return None
    game: UnfoldedGame | None = net.derived(_build)
    return game


def bindings_bound(net: Net) -> int:
    """At most how many bindings the unfolding has: per transition, the product of its
    variables' domain sizes (guards only prune)."""
    from petrikit.core.petri.unfolding import _domains

    total = 0
    for ct in net.compiled:
        size = 1
        for values in _domains(net, ct.index).values():
            size *= len(values)
        total += size
    return total



def _build(net: Net) -> UnfoldedGame | None:
    try:
        u = unfold(net, max_transitions=MAX_GAME_TRANSITIONS)
    except UnfoldError:
        return None
    keys = [(t, _search_key(net, t, b)) for t, b in u.transitions]
    order = sorted(range(len(keys)), key=keys.__getitem__)      # stable: usually as made
    flat = u.net
    if order != list(range(len(order))):
        flat = _reordered(u.net, order)
    return UnfoldedGame(u, flat, tuple(u.transitions[i][0] for i in order),
                        tuple(u.transitions[i][1] for i in order))


def _search_key(net: Net, t: int, binding: Binding) -> tuple[Any, ...]:
    """Where the binding search meets ``binding``: the token value each binder term takes
    while it still binds a free variable (the others take tokens, and do not branch)."""
    env = dict(binding)
    bound: set[str] = set()
    key = []
    for _p, _weight, _count, matcher, value_of, binds, _arc in _terms(net, net.compiled[t]):
        if matcher is not None and not binds <= bound:
            key.append(sort_key(value_of(env)))
            bound |= binds
    return tuple(key)


def _reordered(net: Net, order: list[int]) -> Net:
    parts = net._parts
    assert parts is not None                # (an unfolding is made from its rows)
    return Net.from_rows(net.name, net.places, parts.reordered(order))
