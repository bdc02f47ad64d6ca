"""Exact counting on a forest's node table, level by level with numpy: markings, paths
from the root, enabled markings, extremes of linear sums (int64 where it holds them,
Python integers where it does not)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["Tables"]


class Tables:
    """The forest's node table as numpy arrays, for exact counting level by level."""

    def __init__(self, forest: Any) -> None:
        lvl, sz, off, kids = forest.export()
        self.made = forest.nodes
        self.level = np.frombuffer(lvl, dtype=np.int32)
        self.size = np.frombuffer(sz, dtype=np.int32)
        self.off = np.frombuffer(off, dtype=np.int64)
        self.kids = np.frombuffer(kids, dtype=np.int32)
        self._reach: dict[Any, Any] = {}

    def reachable(self, root: int) -> tuple[list[npt.NDArray[np.int64]], Any]:
        """Per level (index = level), the nodes under ``root``; and per such node its
        children's flat positions (value, parent index within the level)."""
        if root in self._reach:
            return self._reach[root]  # type: ignore[no-any-return]
        top = int(self.level[root])
        by_level: list[npt.NDArray[np.int64]] = [np.zeros(0, dtype=np.int64)] * (top + 1)
        by_level[top] = np.array([root], dtype=np.int64)
        edges: list[Any] = [None] * (top + 1)
        for lv in range(top, 0, -1):
            nodes = by_level[lv]
            sizes = self.size[nodes].astype(np.int64)
            parent = np.repeat(np.arange(len(nodes)), sizes)
            starts = np.repeat(self.off[nodes] - np.cumsum(sizes) + sizes, sizes)
            pos = starts + np.arange(int(sizes.sum()))
            child = self.kids[pos].astype(np.int64)
            value = pos - np.repeat(self.off[nodes], sizes)
            keep = child != 0
            child, value, parent = child[keep], value[keep], parent[keep]
            below = np.unique(child)
            edges[lv] = (child, value, parent, below)
            if lv > 1:
                by_level[lv - 1] = below
        self._reach[root] = (by_level, edges)
        return by_level, edges

    def count(self, root: int) -> int:
        """Markings under ``root``, exact (Python integers where int64 would not hold
        them)."""
        return int(self._all_counts(root)[-1][0])

    def _wide(self, root: int) -> bool:
        key = ("wide", root)
        if key not in self._reach:
            self._reach[key] = self._estimate_wide(root)
        return bool(self._reach[key])

    def _estimate_wide(self, root: int) -> bool:
        by_level, edges = self.reachable(root)
        approx = np.ones(1)
        ids = np.array([1], dtype=np.int64)
        for lv in range(1, len(by_level)):
            child, _, parent, _ = edges[lv]
            total = np.zeros(len(by_level[lv]))
            with np.errstate(over="ignore"):    # past 1e308 is wide all the same
                np.add.at(total, parent, approx[np.searchsorted(ids, child)])
            ids, approx = by_level[lv], total
        return not approx[0] < 2.0**62 / 64      # room for the edge sums too

    def enabled_count(self, root: int, conditions: tuple[tuple[int, int, int], ...]) -> int:
        """Markings under ``root`` that meet every ``(level, least, below)`` condition
        (``least <= count``, and ``count < below`` unless ``below`` is 0): paths through
        the condition levels with a count that meets them, times the paths above."""
        if not conditions:
            return int(self._all_counts(root)[-1][0])
        need = {lv: (least, below) for lv, least, below in conditions}
        top, bot = max(need), min(need)
        by_level, edges = self.reachable(root)
        up = self._paths_from(root)
        counts = self._all_counts(root)
        dtype = object if self._wide(root) else np.int64
        ids = by_level[bot - 1] if bot > 1 else np.array([1], dtype=np.int64)
        got_below = counts[bot - 1] if bot > 1 else np.ones(1, dtype=dtype)
        for lv in range(bot, top + 1):
            child, value, parent, _ = edges[lv]
            contrib = got_below[np.searchsorted(ids, child)]
            if lv in need:
                least, below = need[lv]
                ok = value >= least
                if below:
                    ok &= value < below
                contrib = np.where(ok, contrib, 0).astype(dtype)
            total = np.zeros(len(by_level[lv]), dtype=dtype)
            np.add.at(total, parent, contrib)
            ids, got_below = by_level[lv], total
        return int((up[top] * got_below).sum())

    def _all_counts(self, root: int) -> list[Any]:
        key = ("counts", root)
        if key in self._reach:
            return self._reach[key]  # type: ignore[no-any-return]
        by_level, edges = self.reachable(root)
        dtype = object if self._wide(root) else np.int64
        out: list[Any] = [np.ones(1, dtype=dtype)]
        ids = np.array([1], dtype=np.int64)
        for lv in range(1, len(by_level)):
            child, _, parent, _ = edges[lv]
            total = np.zeros(len(by_level[lv]), dtype=dtype)
            np.add.at(total, parent, out[-1][np.searchsorted(ids, child)])
            out.append(total)
            ids = by_level[lv]
        self._reach[key] = out
        return out

    def _paths_from(self, root: int) -> list[Any]:
        """Per level, for each node, the number of paths to it from ``root``."""
        key = ("up", root)
        if key in self._reach:
            return self._reach[key]  # type: ignore[no-any-return]
        by_level, edges = self.reachable(root)
        dtype = object if self._wide(root) else np.int64
        top = len(by_level) - 1
        up: list[Any] = [None] * (top + 1)
        up[top] = np.ones(1, dtype=dtype)
        for lv in range(top, 1, -1):
            child, _, parent, below = edges[lv]
            into = np.zeros(len(below), dtype=dtype)
            np.add.at(into, np.searchsorted(below, child), up[lv][parent])
            up[lv - 1] = into
        self._reach[key] = up
        return up

    def max_per_level(self, root: int) -> list[int]:
        by_level, edges = self.reachable(root)
        out = [0] * len(by_level)
        for lv in range(1, len(by_level)):
            value = edges[lv][1]
            out[lv] = int(value.max()) if len(value) else 0
        return out

    def max_sum(self, root: int) -> int:
        return self.extremes(root, [1] * len(self.reachable(root)[0]))[1]

    def extremes(self, root: int, weights: Sequence[int]) -> tuple[int, int]:
        """The least and the most of ``sum(weights[level] * count)`` over the markings
        under ``root``, exact (int64 where no partial sum can pass it, else Python
        integers)."""
        by_level, edges = self.reachable(root)
        reach = sum(abs(int(w)) * max(int(edges[lv][1].max(initial=0)), 1)
                    for lv, w in enumerate(weights) if lv and lv < len(by_level))
        dtype: Any = np.int64 if reach < 2**62 else object
        low, high = np.zeros(1, dtype=dtype), np.zeros(1, dtype=dtype)
        ids = np.array([1], dtype=np.int64)
        for lv in range(1, len(by_level)):
            child, value, parent, _ = edges[lv]
            at = np.searchsorted(ids, child)
            term = value.astype(dtype) * int(weights[lv])
            n = len(by_level[lv])
            lo = np.empty(n, dtype=dtype)
            hi = np.empty(n, dtype=dtype)
            first = np.r_[True, parent[1:] != parent[:-1]]      # parents come in order
            lo[:] = (term + low[at])[first]
            hi[:] = (term + high[at])[first]
            np.minimum.at(lo, parent, term + low[at])
            np.maximum.at(hi, parent, term + high[at])
            ids, low, high = by_level[lv], lo, hi
        return int(low[0]), int(high[0])
