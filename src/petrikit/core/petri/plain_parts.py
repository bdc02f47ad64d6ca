"""A net's arcs as compressed rows: the one table every matrix of a net is read from.

Every :class:`~petrikit.core.petri.net.Net` has its rows (``net.rows``): per transition,
its input, output and inhibitor places with their weights.  The dense and sparse
``pre``/``post``/``incidence``, the analyses' :class:`~petrikit.core.petri.matrices.Steps`
and incidence, and the engine's tables of a place/transition net are all read off them,
each once.  A net a :class:`NetBuilder` made gets its rows from its arcs; a net made
from rows gets its objects from them.

An unfolding has hundreds of thousands of transitions, and a :class:`Transition`, its
:class:`Arc` objects and its compiled form cost about 2 kB and 10 us each to make in
Python, while the C kernels and the LP read nothing but the arcs' compressed rows.
:class:`PlainParts` is those rows (one row per transition, places ascending) with the
transition names and, per transition, the kind it shares with others (trigger,
priority, annotations).  A :class:`~petrikit.core.petri.net.Net` made from parts
(``Net.from_rows``) answers names, indexes, the initial marking, the arc arrays and
the engine's tables from the arrays; ``net.transitions``, ``net.arcs`` and
``net.compiled`` are made on first use, the same objects a :class:`NetBuilder` would
have made.

>>> import numpy as np
>>> from petrikit.core.petri.net import Net, Place, Transition
>>> parts = PlainParts.from_rows(["t"], [0], (Transition("t"),),
...                              inputs=[[(0, 1)]], outputs=[[(1, 2)]])
>>> net = Net.from_rows("n", (Place("p", initial=1), Place("q")), parts)
>>> net.incidence.tolist()
[[-1], [2]]
>>> [str(a) for a in net.arcs]
['p -> t', 't -> q']
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
import numpy.typing as npt

from petrikit.core.petri._compiled import CompiledTransition, compile_transition, plain_transition

if TYPE_CHECKING:
    from petrikit.core.petri.net import Arc, Net, Transition

__all__ = ["PlainParts", "merge_rows"]

Ints = npt.NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class PlainParts:
    """Transitions ``0..n-1`` of a place/transition net as compressed rows: the entries
    of transition ``t`` are ``[ptr[t], ptr[t + 1])`` of the arrays after each ``ptr``,
    places ascending, one entry per place, weights from 1 to 2**63 - 1."""

    names: tuple[str, ...]
    kind_of: Ints                        # per transition: its entry in ``kinds``
    kinds: tuple[Transition, ...]        # trigger, priority, annotations (names unused)
    in_ptr: Ints
    in_place: Ints
    in_weight: Ints
    out_ptr: Ints
    out_place: Ints
    out_weight: Ints
    inh_ptr: Ints
    inh_place: Ints
    inh_weight: Ints

    @classmethod
    def of_arcs(cls, net: Net) -> PlainParts:
        """The rows of a net built from objects: each transition is its own kind (guards,
        triggers and chosen variables stay on the objects, which this net keeps)."""
        n = len(net.transition_names)
        pidx, tidx = net._place_index, net._transition_index
        sides = []
        for kind in ("input", "output", "inhibitor"):
            chosen = [a for a in net.arcs if a.kind == kind]
            sides.append(merge_rows(
                n, np.array([tidx[a.transition] for a in chosen], dtype=np.int64),
                np.array([pidx[a.place] for a in chosen], dtype=np.int64),
                np.array([a.weight for a in chosen], dtype=np.int64)))
        return cls(net.transition_names, np.arange(n, dtype=np.int64), net.transitions,
                   *sides[0], *sides[1], *sides[2])

    @classmethod
    def from_rows(cls, names: Sequence[str], kind_of: Sequence[int],
                  kinds: tuple[Transition, ...], *,
                  inputs: Sequence[Sequence[tuple[int, int]]],
                  outputs: Sequence[Sequence[tuple[int, int]]],
                  inhibitors: Sequence[Sequence[tuple[int, int]]] | None = None
                  ) -> PlainParts:
        """Parts from per-transition lists of ``(place, weight)``."""
        n = len(names)

        def coo(rows: Sequence[Sequence[tuple[int, int]]] | None
                ) -> tuple[Ints, Ints, Ints]:
            owner = [t for t, row in enumerate(rows or ()) for _ in row]
            pairs = [pair for row in rows or () for pair in row]
            return (np.array(owner, dtype=np.int64),
                    np.array([p for p, _ in pairs], dtype=np.int64),
                    np.array([w for _, w in pairs], dtype=np.int64))

        return cls(tuple(names), np.asarray(kind_of, dtype=np.int64), kinds,
                   *merge_rows(n, *coo(inputs)), *merge_rows(n, *coo(outputs)),
                   *merge_rows(n, *coo(inhibitors)))

    def __len__(self) -> int:
        return len(self.names)

    @property
    def has_inhibitors(self) -> bool:
        return len(self.inh_place) > 0

    @property
    def all_immediate(self) -> bool:
        return all(k.trigger.kind == "immediate" for k in self.kinds)

    def priorities(self) -> Ints:
        by_kind = np.array([k.priority for k in self.kinds] or [0], dtype=np.int64)
        return by_kind[self.kind_of]

    def arrays(self, kind: str) -> tuple[Ints, Ints, Ints]:
        if kind == "input":
            return self.in_ptr, self.in_place, self.in_weight
        if kind == "output":
            return self.out_ptr, self.out_place, self.out_weight
        return self.inh_ptr, self.inh_place, self.inh_weight

    def triples(self, kind: str) -> tuple[Ints, Ints, Ints]:
        """Place, transition and weight of every arc of one kind, in arc order."""
        ptr, place, weight = self.arrays(kind)
        owner = np.repeat(np.arange(len(self.names), dtype=np.int64), np.diff(ptr))
        return place, owner, weight

    def change(self) -> tuple[Ints, Ints, Ints]:
        """Each transition's net change as compressed rows (zero changes left out)."""
        n = len(self.names)
        i_owner = np.repeat(np.arange(n, dtype=np.int64), np.diff(self.in_ptr))
        o_owner = np.repeat(np.arange(n, dtype=np.int64), np.diff(self.out_ptr))
        ptr, place, value = merge_rows(
            n, np.concatenate([i_owner, o_owner]),
            np.concatenate([self.in_place, self.out_place]),
            np.concatenate([-self.in_weight, self.out_weight]), drop_zero=True)
        return ptr, place, value

    def reordered(self, order: Sequence[int]) -> PlainParts:
        """The same transitions in ``order`` (position ``k`` holds transition ``order[k]``)."""
        order_a = np.asarray(order, dtype=np.int64)

        def take(ptr: Ints, place: Ints, weight: Ints) -> tuple[Ints, Ints, Ints]:
            counts = np.diff(ptr)[order_a]
            new_ptr = np.zeros(len(order_a) + 1, dtype=np.int64)
            np.cumsum(counts, out=new_ptr[1:])
            starts = np.repeat(ptr[:-1][order_a] - new_ptr[:-1], counts)
            at = np.arange(int(new_ptr[-1]), dtype=np.int64) + starts
            return new_ptr, place[at], weight[at]

        return PlainParts(tuple(self.names[i] for i in order_a.tolist()),
                          self.kind_of[order_a], self.kinds,
                          *take(*self.arrays("input")), *take(*self.arrays("output")),
                          *take(*self.arrays("inhibitor")))

    # ------------------------------------------------------------ the objects

    def _lists(self, kind: str) -> tuple[list[int], list[int], list[int]]:
        """One arc kind's rows as Python lists (cheaper to index one by one)."""
        ptr, place, weight = self.arrays(kind)
        return ptr.tolist(), place.tolist(), weight.tolist()

    def transitions(self) -> tuple[Transition, ...]:
        from petrikit.core.petri.net import Transition

        kinds = [self.kinds[k] for k in self.kind_of.tolist()]
        return tuple(Transition(name, None, k.trigger, k.priority, k.annotations)
                     for name, k in zip(self.names, kinds, strict=True))

    def arcs(self, place_names: Sequence[str]) -> tuple[Arc, ...]:
        """Every arc, in the canonical order: by transition, inputs, inhibitors, outputs."""
        from petrikit.core.petri.net import Arc

        sides: list[tuple[Literal["input", "output", "inhibitor"], list[int], list[int],
                          list[int]]] = []
        kinds: tuple[Literal["input", "output", "inhibitor"], ...] = (
            "input", "inhibitor", "output")
        for kind in kinds:
            sides.append((kind, *self._lists(kind)))
        out: list[Arc] = []
        for t, name in enumerate(self.names):
            for kind, ptr, place, weight in sides:
                out.extend(Arc(place_names[place[k]], name, kind, weight[k])
                           for k in range(ptr[t], ptr[t + 1]))
        return tuple(out)

    def compiled(self, net: Net) -> tuple[CompiledTransition, ...]:
        """Each transition's compiled form: made here for an immediate one (plain
        arcs: nothing to compile), by the general compiler for a timed one."""
        rows = {kind: self._lists(kind) for kind in ("input", "output", "inhibitor")}

        def pairs(kind: str, t: int) -> list[tuple[int, int]]:
            ptr, place, weight = rows[kind]
            a, b = ptr[t], ptr[t + 1]
            return list(zip(place[a:b], weight[a:b], strict=True))

        immediate = [self.kinds[k].trigger.kind == "immediate" for k in range(len(self.kinds))]
        out = []
        for t, (name, k) in enumerate(zip(self.names, self.kind_of.tolist(), strict=True)):
            if immediate[k]:
                out.append(plain_transition(t, name, pairs("input", t), pairs("output", t),
                                            pairs("inhibitor", t)))
            else:
                out.append(compile_transition(net, t, list(net.arcs_of(t))))
        return tuple(out)


def merge_rows(n: int, owner: Ints, place: Ints, weight: Ints, *, drop_zero: bool = False
               ) -> tuple[Ints, Ints, Ints]:
    """Entries ``(owner, place, weight)`` as compressed rows of ``n`` owners, places
    ascending, the weights of one owner's place added up (the caller makes sure that
    the sums fit in 64 bits)."""
    if not len(owner):
        return (np.zeros(n + 1, dtype=np.int64), np.zeros(0, dtype=np.int64),
                np.zeros(0, dtype=np.int64))
    span = int(place.max()) + 1
    key = owner * span + place
    order = np.argsort(key, kind="stable")
    key = key[order]
    first = np.ones(len(key), dtype=bool)
    first[1:] = key[1:] != key[:-1]
    starts = np.flatnonzero(first)
    sums = np.add.reduceat(weight[order], starts)
    key = key[starts]
    if drop_zero:
        keep = sums != 0
        key, sums = key[keep], sums[keep]
    owners = key // span
    ptr = np.searchsorted(owners, np.arange(n + 1, dtype=np.int64)).astype(np.int64)
    return ptr, (key % span).astype(np.int64), sums.astype(np.int64)
