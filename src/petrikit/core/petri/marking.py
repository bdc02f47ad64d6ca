"""Markings: immutable, canonical, hashable values, never stored in a net.

A :class:`Marking` has a ``counts`` vector (``int64``, read-only, indexed like
the net's places) that gives the number of tokens of *every* place, and for
colored places the :class:`~petrikit.core.petri.colors.Multiset` of their
values (``None`` for plain places).  Two markings built in any order from the
same tokens are equal and hash equal.

Examples
--------
>>> from petrikit import NetBuilder
>>> b = NetBuilder("m"); b.place("a", tokens=2); b.place("c", color="int", tokens=[3, 1])
>>> m = b.build().initial_marking
>>> m["a"], m["c"]
(2, Multiset({1: 1, 3: 1}))
>>> m.counts
array([2, 2])
>>> m.to_dict()
{'a': 2, 'c': {1: 1, 3: 1}}
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.colors import Multiset
from petrikit.errors import MarkingError, TokenOverflowError

__all__ = ["MAX_TOKENS", "Marking", "checked_count"]

Counts = npt.NDArray[np.int64]

MAX_TOKENS = 2**63 - 1
"""The most tokens one place holds: counts are ``int64`` in every path, kernels included."""


def checked_count(count: int, where: str) -> int:
    """``count`` when a place can hold it, else :class:`TokenOverflowError` naming ``where``."""
    if count > MAX_TOKENS:
        raise TokenOverflowError(f"{where} would hold {_digits(count)} tokens, more than "
                                 "2**63 - 1 (the most a place can hold)")
    return count


_INDEXES: dict[int, tuple[tuple[str, ...], dict[str, int]]] = {}


def _place_index(places: tuple[str, ...]) -> dict[str, int]:
    """Place name -> position, made once per places tuple (the markings of one net share
    it), so that ``marking[name]`` does not scan the places."""
    hit = _INDEXES.get(id(places))
    if hit is not None and hit[0] is places:
        return hit[1]
    if len(_INDEXES) >= 256:
        _INDEXES.clear()
    index = {name: i for i, name in enumerate(places)}
    _INDEXES[id(places)] = (places, index)
    return index


def _digits(n: int) -> str:
    """A huge count shown without converting all of it (str() refuses 4,300+ digits)."""
    bits = n.bit_length()
    return str(n) if bits <= 200 else f"about 2**{bits - 1}"


class Marking:
    """A distribution of tokens over a net's places (see the module docs)."""

    __slots__ = ("_colored", "_counts", "_hash", "_places")

    _counts: Counts
    _colored: tuple[Multiset | None, ...] | None
    _places: tuple[str, ...]
    _hash: int | None

    def __init__(self, places: tuple[str, ...], counts: Any,
                 colored: tuple[Multiset | None, ...] | None = None) -> None:
        try:
            arr = np.array(counts, dtype=np.int64, copy=True)
        except OverflowError:
            for name, n in zip(places, counts, strict=False):
                checked_count(int(n), f"place {name!r}")
            raise MarkingError("a marking's counts must be whole numbers >= 0") from None
        if arr.shape != (len(places),):
            raise MarkingError(f"a marking of {len(places)} places needs {len(places)} counts, "
                               f"got shape {arr.shape}")
        if (arr < 0).any():
            bad = int(np.flatnonzero(arr < 0)[0])
            raise MarkingError(f"place {places[bad]!r} has a negative token count {arr[bad]}")
        if colored is not None:
            if len(colored) != len(places):
                raise MarkingError("colored part has the wrong number of places")
            for i, ms in enumerate(colored):
                if ms is not None and ms.size != arr[i]:
                    raise MarkingError(f"place {places[i]!r}: count {arr[i]} disagrees with its "
                                       f"{ms.size} colored tokens")
            if all(ms is None for ms in colored):
                colored = None
        arr.flags.writeable = False
        self._counts = arr
        self._colored = colored
        self._places = places
        self._hash = None

    @classmethod
    def _trusted(cls, places: tuple[str, ...], counts: Counts,
                 colored: tuple[Multiset | None, ...] | None) -> Marking:
        """Wrap an already checked, read-only counts array (the firing hot path)."""
        if colored is not None and all(ms is None for ms in colored):
            colored = None  # one canonical form for "no colored place", so hashes agree
        m = object.__new__(cls)
        m._counts = counts
        m._colored = colored
        m._places = places
        m._hash = None
        return m

    @property
    def counts(self) -> Counts:
        """Tokens per place (read-only ``int64`` array, in place order)."""
        return self._counts

    @property
    def colored(self) -> tuple[Multiset | None, ...]:
        """Per place: its multiset of values, or ``None`` for a plain place."""
        if self._colored is None:
            return (None,) * len(self._places)
        return self._colored

    @property
    def places(self) -> tuple[str, ...]:
        return self._places

    @property
    def is_plain(self) -> bool:
        """Whether every place of this marking is a plain (count-only) place."""
        return self._colored is None or all(ms is None for ms in self._colored)

    def _index(self, place: str) -> int:
        i = _place_index(self._places).get(place)
        if i is None:
            raise MarkingError(f"no place named {place!r} in this marking")
        return i

    def __getitem__(self, place: str) -> int | Multiset:
        """The tokens of ``place``: a count for a plain place, a multiset otherwise."""
        i = self._index(place)
        if self._colored is not None and self._colored[i] is not None:
            return self._colored[i]  # type: ignore[return-value]
        return int(self._counts[i])

    def __iter__(self) -> Iterator[str]:
        return iter(self._places)

    def __len__(self) -> int:
        return len(self._places)

    def to_dict(self, *, skip_empty: bool = False) -> dict[str, Any]:
        """Place name -> count, or -> ``{value: count}`` for colored places."""
        out: dict[str, Any] = {}
        colored = self.colored
        for i, name in enumerate(self._places):
            n = int(self._counts[i])
            if skip_empty and n == 0:
                continue
            ms = colored[i]
            out[name] = ms.as_dict() if ms is not None else n
        return out

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Marking):
            return NotImplemented
        return (self._counts.shape == other._counts.shape
                and bool(np.array_equal(self._counts, other._counts))
                and self.colored == other.colored)

    def __reduce__(self) -> tuple[Any, ...]:
        return (Marking, (self._places, self._counts, self._colored))

    def __hash__(self) -> int:
        if self._hash is None:
            self._hash = hash((self._counts.tobytes(), self._colored))
        return self._hash

    def __ge__(self, other: Marking) -> bool:
        """Covering: every place holds at least the tokens ``other`` holds."""
        if not bool((self._counts >= other._counts).all()):
            return False
        return all(b is None or (a is not None and b <= a)
                   for a, b in zip(self.colored, other.colored, strict=True))

    def __le__(self, other: Marking) -> bool:
        return other >= self

    def __repr__(self) -> str:
        parts = []
        for name, value in self.to_dict(skip_empty=True).items():
            if isinstance(value, dict):
                inner = ", ".join(f"{v!r}: {n}" for v, n in value.items())
                parts.append(f"{name}: {{{inner}}}")
            else:
                parts.append(f"{name}: {value}")
        return "Marking({" + ", ".join(parts) + "})"
