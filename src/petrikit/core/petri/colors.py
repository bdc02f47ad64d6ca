"""Color sets (the types of token values) and the immutable multiset of tokens.

A place's color set says which values its tokens may carry.  ``UNIT`` is the
color set of plain places: their tokens are indistinguishable and a marking
stores only how many there are.  Every other color set stores a
:class:`Multiset` of values.

Values are plain Python data: ``bool``, ``int``, ``float``, ``str`` (also the
members of an :class:`EnumColors`), and tuples of those (products).

Examples
--------
>>> RGB = EnumColors("RGB", ("b", "r", "g"))
>>> RGB.contains("r"), RGB.contains("y")
(True, False)
>>> Multiset.of("r", "g", "r")
Multiset({'g': 1, 'r': 2})
>>> IntColors("Level", low=0, high=3).values()
(0, 1, 2, 3)
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from petrikit.errors import ColorError

__all__ = [
    "BOOL",
    "INT",
    "REAL",
    "STRING",
    "UNIT",
    "BoolColors",
    "ColorSet",
    "EnumColors",
    "IntColors",
    "Multiset",
    "ProductColors",
    "RealColors",
    "StringColors",
    "UnitColors",
    "sort_key",
]


def sort_key(value: Any) -> tuple[Any, ...]:
    """A total order over token values, so multisets have one canonical form."""
    if isinstance(value, bool):
        return (0, value)
    if isinstance(value, int | float):
        return (1, value)
    if isinstance(value, str):
        return (2, value)
    if isinstance(value, tuple):
        return (3, tuple(sort_key(v) for v in value))
    return (4, repr(value))


class ColorSet:
    """Base of all color sets.  Subclasses are frozen dataclasses."""

    name: str

    @property
    def is_unit(self) -> bool:
        return False

    def contains(self, value: Any) -> bool:
        """Whether ``value`` is a member of this color set."""
        raise NotImplementedError

    def normalize(self, value: Any) -> Any:
        """Return the canonical form of a member (reals become ``float``)."""
        return value

    def check(self, value: Any, where: str) -> Any:
        """Return ``value`` normalized, or raise :class:`ColorError` naming ``where``."""
        if not self.contains(value):
            raise ColorError(f"{where}: token {value!r} is not in color set {self.describe()}")
        return self.normalize(value)

    def values(self) -> tuple[Any, ...] | None:
        """All members in canonical order, or ``None`` when the set is infinite.

        Raises :class:`ColorError` for a finite set too large to list (more than
        ``MAX_LISTED`` members): ask :meth:`cardinality` first.
        """
        return None

    def cardinality(self) -> int | None:
        """How many members the set has (None: infinite), without listing them."""
        members = self.values()
        return None if members is None else len(members)

    def describe(self) -> str:
        return self.name


@dataclass(frozen=True, slots=True)
class UnitColors(ColorSet):
    """Plain black tokens: a place of this color holds a count."""

    name: str = "unit"

    @property
    def is_unit(self) -> bool:
        return True

    def contains(self, value: Any) -> bool:
        return isinstance(value, tuple) and not value

    def values(self) -> tuple[Any, ...]:
        return ((),)


@dataclass(frozen=True, slots=True)
class BoolColors(ColorSet):
    name: str = "bool"

    def contains(self, value: Any) -> bool:
        return isinstance(value, bool)

    def values(self) -> tuple[Any, ...]:
        return (False, True)


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


@dataclass(frozen=True, slots=True)
class IntColors(ColorSet):
    """Integers, optionally within ``[low, high]``."""

    name: str = "int"
    low: int | None = None
    high: int | None = None

    def contains(self, value: Any) -> bool:
        if not _is_int(value):
            return False
        return (self.low is None or value >= self.low) and (self.high is None or value <= self.high)

    def values(self) -> tuple[Any, ...] | None:
        size = self.cardinality()
        if size is None:
            return None
        _listable(self, size)
        return tuple(range(self.low, self.high + 1))  # type: ignore[arg-type, operator]

    def cardinality(self) -> int | None:
        if self.low is None or self.high is None:
            return None
        return max(0, self.high - self.low + 1)

    def describe(self) -> str:
        if self.low is None and self.high is None:
            return self.name
        low = "" if self.low is None else self.low
        high = "" if self.high is None else self.high
        return f"{self.name} [{low}..{high}]"


@dataclass(frozen=True, slots=True)
class RealColors(ColorSet):
    """Finite real numbers, optionally within ``[low, high]``; stored as ``float``."""

    name: str = "real"
    low: float | None = None
    high: float | None = None

    def contains(self, value: Any) -> bool:
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        if not math.isfinite(value):
            return False
        return (self.low is None or value >= self.low) and (self.high is None or value <= self.high)

    def normalize(self, value: Any) -> Any:
        return float(value)

    def describe(self) -> str:
        if self.low is None and self.high is None:
            return self.name
        low = "" if self.low is None else self.low
        high = "" if self.high is None else self.high
        return f"{self.name} [{low}..{high}]"


@dataclass(frozen=True, slots=True)
class StringColors(ColorSet):
    name: str = "string"

    def contains(self, value: Any) -> bool:
        return isinstance(value, str)


@dataclass(frozen=True, slots=True)
class EnumColors(ColorSet):
    """A finite set of named constants; the constants are ``str`` values."""

    name: str
    members: tuple[str, ...] = ()
    # the members as a set and in canonical order, made once (a tuple is searched member
    # by member, and an enumeration may have tens of thousands)
    _set: frozenset[str] = field(init=False, repr=False, compare=False, default=frozenset())
    _sorted: tuple[str, ...] = field(init=False, repr=False, compare=False, default=())

    def __post_init__(self) -> None:
        if not self.members:
            raise ColorError(f"enum color set {self.name!r} has no members")
        members = frozenset(self.members)
        if len(members) != len(self.members):
            raise ColorError(f"enum color set {self.name!r} repeats a member")
        object.__setattr__(self, "_set", members)
        object.__setattr__(self, "_sorted", tuple(sorted(self.members, key=sort_key)))

    def contains(self, value: Any) -> bool:
        return isinstance(value, str) and value in self._set

    def values(self) -> tuple[Any, ...]:
        return self._sorted

    def describe(self) -> str:
        return f"{self.name} {{{', '.join(self.members)}}}"


@dataclass(frozen=True, slots=True)
class ProductColors(ColorSet):
    """Tuples whose i-th element is in the i-th component color set."""

    name: str
    components: tuple[ColorSet, ...] = ()

    def contains(self, value: Any) -> bool:
        return (
            isinstance(value, tuple)
            and len(value) == len(self.components)
            and all(c.contains(v) for c, v in zip(self.components, value, strict=True))
        )

    def normalize(self, value: Any) -> Any:
        return tuple(c.normalize(v) for c, v in zip(self.components, value, strict=True))

    def cardinality(self) -> int | None:
        total = 1
        for c in self.components:
            size = c.cardinality()
            if size is None:
                return None
            total *= size
        return total

    def values(self) -> tuple[Any, ...] | None:
        size = self.cardinality()
        if size is None:
            return None
        _listable(self, size)
        parts = [c.values() for c in self.components]
        out: list[tuple[Any, ...]] = [()]
        for p in parts:
            assert p is not None
            out = [(*prefix, v) for prefix in out for v in p]
        return tuple(out)

    def describe(self) -> str:
        return f"{self.name} ({' * '.join(c.describe() for c in self.components)})"


UNIT = UnitColors()
BOOL = BoolColors()
INT = IntColors()
REAL = RealColors()
STRING = StringColors()


def _value(item: tuple[Any, int]) -> Any:
    return item[0]


_PLAIN = (int, str)     # value types whose own order is the canonical one (see _kind)


class Multiset:
    """An immutable, canonical, hashable multiset of token values.

    Equal multisets compare and hash equal whatever order they were built in.
    Iteration yields ``(value, count)`` pairs in canonical order.
    """

    __slots__ = ("_hash", "_items", "_kind", "_size")
    _items: tuple[tuple[Any, int], ...]
    _size: int
    _hash: int | None
    _kind: type | None          # the one type of all values, where it is int or str

    def __init__(self, counts: Mapping[Any, int] | Iterable[tuple[Any, int]] = ()) -> None:
        if type(counts) is tuple and len(counts) == 1:     # one value: nothing to order
            ((value, n),) = counts
            if not _is_int(n) or n < 0:
                raise ColorError(f"token count for {value!r} must be a whole number >= 0, got {n!r}")
            self._items = ((value, n),) if n else ()
            self._size = n
            self._hash = None
            self._kind = type(value) if n and type(value) in _PLAIN else None
            return
        merged: dict[Any, int] = {}
        pairs = counts.items() if isinstance(counts, Mapping) else counts
        for value, n in pairs:
            if not _is_int(n) or n < 0:
                raise ColorError(f"token count for {value!r} must be a whole number >= 0, got {n!r}")
            if n:
                merged[value] = merged.get(value, 0) + n
        self._items = tuple(sorted(merged.items(), key=lambda kv: sort_key(kv[0])))
        self._size = sum(merged.values())
        self._hash = None
        kinds = {type(v) for v in merged}
        self._kind = kinds.pop() if len(kinds) == 1 and \
            not kinds.isdisjoint(_PLAIN) else None

    @classmethod
    def of(cls, *values: Any) -> Multiset:
        """One token for each argument."""
        return cls((v, 1) for v in values)

    @classmethod
    def _canonical(cls, items: tuple[tuple[Any, int], ...], size: int,
                   kind: type | None) -> Multiset:
        ms = object.__new__(cls)
        ms._items = items
        ms._size = size
        ms._hash = None
        ms._kind = kind if items else None
        return ms

    @property
    def size(self) -> int:
        """Total number of tokens."""
        return self._size

    def __len__(self) -> int:
        return self._size

    def __bool__(self) -> bool:
        return self._size > 0

    def items(self) -> tuple[tuple[Any, int], ...]:
        return self._items

    def __iter__(self) -> Iterator[tuple[Any, int]]:
        return iter(self._items)

    def count(self, value: Any) -> int:
        for v, n in self._items:
            if v == value and type(v) is type(value):
                return n
        return 0

    def as_dict(self) -> dict[Any, int]:
        return dict(self._items)

    def _plain_with(self, other: Multiset) -> bool:
        """Are both multisets' values of one type, int or str (``_kind``)?  Then the
        canonical order is the values' own and equal values are equal objects of that
        type, so a few values go in or out by bisection instead of sorting every value
        again (a place that collects tokens would otherwise cost each firing its whole
        size)."""
        return self._kind is not None and self._kind is other._kind and \
            len(other._items) * 8 <= len(self._items)

    def __add__(self, other: Multiset) -> Multiset:
        if not isinstance(other, Multiset):
            return NotImplemented
        if not other._items:
            return self
        if not self._items:
            return other
        if not self._plain_with(other):
            return Multiset(self._items + other._items)
        items = list(self._items)
        for v, n in other._items:
            i = bisect.bisect_left(items, v, key=_value)
            if i < len(items) and items[i][0] == v:
                items[i] = (items[i][0], items[i][1] + n)
            else:
                items.insert(i, (v, n))
        return Multiset._canonical(tuple(items), self._size + other._size, self._kind)

    def __sub__(self, other: Multiset) -> Multiset:
        if not isinstance(other, Multiset):
            return NotImplemented
        if self._items and other._items and self._plain_with(other):
            items = list(self._items)
            for v, n in other._items:
                i = bisect.bisect_left(items, v, key=_value)
                have = items[i][1] if i < len(items) and items[i][0] == v else 0
                if have < n:
                    raise ColorError(f"cannot remove {n} x {v!r}: only {have} present")
                if have == n:
                    del items[i]
                else:
                    items[i] = (items[i][0], have - n)
            return Multiset._canonical(tuple(items), self._size - other._size, self._kind)
        mine = dict(self._items)
        for v, n in other._items:
            have = mine.get(v, 0)
            if have < n:
                raise ColorError(f"cannot remove {n} x {v!r}: only {have} present")
            mine[v] = have - n
        return Multiset(mine)

    def scale(self, k: int) -> Multiset:
        if k == 1:
            return self
        return Multiset((v, n * k) for v, n in self._items)

    def __le__(self, other: Multiset) -> bool:
        theirs = dict(other._items)
        return all(theirs.get(v, 0) >= n for v, n in self._items)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Multiset):
            return NotImplemented
        return self._items == other._items

    def __hash__(self) -> int:
        if self._hash is None:
            self._hash = hash(self._items)
        return self._hash

    def __reduce__(self) -> tuple[Any, ...]:
        # never pickle the cached hash: str hashes differ between processes
        return (Multiset, (self._items,))

    def __repr__(self) -> str:
        inner = ", ".join(f"{v!r}: {n}" for v, n in self._items)
        return f"Multiset({{{inner}}})"

    def __str__(self) -> str:
        return " ++ ".join(f"{n}'{_show(v)}" for v, n in self._items) or "empty"


def _show(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    if isinstance(value, tuple):
        return "(" + ", ".join(_show(v) for v in value) + ")"
    return repr(value)


MAX_LISTED = 5_000_000
"""The most members a color set lists (an int range or a product larger than this is
only ever tested for membership and counted)."""


def _listable(color: ColorSet, size: int) -> None:
    if size > MAX_LISTED:
        raise ColorError(f"color set {color.describe()} has {size:,} members; more than "
                         f"{MAX_LISTED:,} are never listed")
