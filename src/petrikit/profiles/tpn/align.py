"""Which symbols of several demonstrations are the same, and how their sequences line up.

Three steps, per component, on the *moves* of each demonstration (a wait is the time
between two moves, so it is not aligned on its own):

1. **Symbol identity.** Moves of one primitive are clustered by goal (single linkage:
   a goal within ``tolerance`` of a goal of a cluster belongs to it, so the scatter of
   repeated presses of one key stays one symbol however many demonstrations there are,
   while two keys further apart than the tolerance stay two); a move's label is
   ``(primitive, cluster)``.  Clusters are numbered by first appearance.
2. **Loops.** Immediate repetitions of a run of two or more labels are compressed
   into one loop unit ``("loop", body)`` with its number of passes, so that 3 and 4
   passes of the same body line up as one loop rather than as an extra, optional
   pass.  (Two moves in a row to one goal are two units: a correction, or a note
   played twice, not a loop.)  Where fewer than :data:`MIN_ALIGNED` of the loop units
   line up but more of the moves one by one do (a loop swallowed a pass that other
   demonstrations follow with something else), the component is aligned move by move.
3. **Alignment.** A star alignment: the *centre* is the demonstration whose units are
   closest to all others' (fewest insertions and deletions; a tie goes to the earlier
   demonstration), and every other one is aligned to it by a longest common
   subsequence.  A unit of the centre matched in every demonstration is *core*.
   Between two core units each demonstration took a *path* (the units in between,
   maybe none); equal paths are one alternative, with its support.

>>> from petrikit.symbols import Symbol
>>> def moves(*goals):
...     return [Symbol("arm", "move", g, i, i + 0.5) for i, g in enumerate(goals)]
>>> runs = [{"arm": moves(0, 1, 0)}, {"arm": moves(0, 1, 2, 0)}, {"arm": moves(0, 1, 0)}]
>>> (aligned,) = align(runs, {"arm": 0.1}).values()
>>> [len(c.moves) for c in aligned.core[0]], aligned.centre
([1, 1, 1], 0)
>>> [(alt.labels, alt.demos) for alt in aligned.regions[2]]
[((), (0, 2)), ((('move', 2),), (1,))]
"""

from __future__ import annotations

import itertools
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from petrikit.errors import MergeError
from petrikit.symbols import Symbol

__all__ = [
    "MIN_ALIGNED",
    "Aligned",
    "Alternative",
    "MergeError",
    "Unit",
    "align",
    "compress_loops",
    "label_moves",
    "lcs_length",
    "lined_up",
]


@dataclass(frozen=True)
class Unit:
    """One move, or one loop of ``passes`` repetitions of a body of moves."""

    label: Hashable                      # ("move"-primitive, cluster) or ("loop", body)
    moves: tuple[Symbol, ...]            # a loop's moves, pass after pass
    passes: int = 1

    @property
    def start(self) -> float:
        return self.moves[0].start

    @property
    def end(self) -> float:
        return self.moves[-1].end


@dataclass(frozen=True)
class Alternative:
    """A path between two core units: its labels and the demonstrations that took it."""

    labels: tuple[Hashable, ...]
    demos: tuple[int, ...]
    paths: tuple[tuple[Unit, ...], ...]  # one per demonstration in ``demos``


@dataclass
class Aligned:
    """One component's alignment over all demonstrations."""

    component: str
    centre: int
    core: list[list[Unit]]               # per demonstration, its core units in order
    regions: list[list[Alternative]]     # len(core[0]) + 1 regions; most supported first
    clusters: dict[Hashable, np.ndarray] = field(default_factory=dict)   # label -> mean goal
    units: list[list[Unit]] = field(default_factory=list)   # per demonstration, all its units


def label_moves(runs: Sequence[Mapping[str, Sequence[Symbol]]], component: str,
                tolerance: float) -> tuple[list[list[tuple[Hashable, Symbol]]],
                                           dict[Hashable, np.ndarray]]:
    """Per demonstration, its moves of ``component`` with their labels; and each label's
    mean goal."""
    from scipy.cluster.hierarchy import fcluster, linkage

    moves = [[s for s in run[component] if not s.is_wait] for run in runs]
    labelled: list[list[tuple[Hashable, Symbol]]] = [[] for _ in runs]
    means: dict[Hashable, np.ndarray] = {}
    primitives = list(dict.fromkeys(s.primitive for m in moves for s in m))
    for primitive in primitives:
        where = [(d, k) for d, m in enumerate(moves) for k, s in enumerate(m)
                 if s.primitive == primitive]
        goals = [moves[d][k].goal for d, k in where]
        if len({len(g) for g in goals}) > 1:
            raise MergeError(f"component {component!r}: the goals of its {primitive!r} moves "
                             "have different dimensions in different demonstrations")
        points = np.asarray(goals, dtype=float)
        if len(points) == 1:
            raw = np.ones(1, dtype=int)
        else:
            raw = fcluster(linkage(points, method="single"), t=tolerance,
                           criterion="distance")
        number: dict[int, int] = {}
        for r in raw:                    # by first appearance: demonstration, then time
            number.setdefault(int(r), len(number))
        ids = np.array([number[int(r)] for r in raw])
        for cluster in range(len(number)):
            means[(primitive, cluster)] = points[ids == cluster].mean(axis=0)
        for (d, k), cluster in zip(where, ids.tolist(), strict=True):
            labelled[d].append(((primitive, cluster), moves[d][k]))
    for d in range(len(runs)):
        labelled[d].sort(key=lambda item: item[1].start)
    return labelled, means


def compress_loops(labelled: Sequence[tuple[Hashable, Symbol]]) -> list[Unit]:
    """Moves as units, immediate repetitions of a run of labels as one loop unit (at each
    position the body covering most moves, the shorter on a tie).

    Only the lengths at which the position's label comes again are tried (a body of
    length ``L`` repeats only if ``labels[i + L] == labels[i]``), so a stream without
    repetitions costs linear time, not cubic."""
    import bisect

    labels = [lab for lab, _ in labelled]
    at: dict[Hashable, list[int]] = {}
    for k, lab in enumerate(labels):
        at.setdefault(lab, []).append(k)
    units: list[Unit] = []
    i, n = 0, len(labels)
    while i < n:
        best: tuple[int, int] | None = None          # (covered, -length)
        again = at[labels[i]]
        for j in again[bisect.bisect_right(again, i + 1):]:
            length = j - i                           # >= 2: one move again is not a loop
            if length > (n - i) // 2:
                break
            body = labels[i:j]
            if labels[j:j + length] != body:
                continue
            if any(length % q == 0 and body == body[:q] * (length // q)
                   for q in range(1, length)):
                continue                  # itself a repetition: its shortest body counts
            passes = 2
            while labels[i + passes * length:i + (passes + 1) * length] == body:
                passes += 1
            if best is None or (passes * length, -length) > best:
                best = (passes * length, -length)
        if best is None:
            units.append(Unit(labels[i], (labelled[i][1],)))
            i += 1
            continue
        covered, length = best[0], -best[1]
        units.append(Unit(("loop", tuple(labels[i:i + length])),
                          tuple(s for _, s in labelled[i:i + covered]), covered // length))
        i += covered
    return units


def lcs_length(a: Sequence[Hashable], b: Sequence[Hashable]) -> int:
    """The length of a longest common subsequence, bit-parallel (Hyyrö's formulation of
    Allison and Dix): one pass over ``b`` with ``len(a)``-bit integers, so aligning
    demonstrations of thousands of symbols costs milliseconds per pair."""
    masks: dict[Hashable, int] = {}
    for k, x in enumerate(a):
        masks[x] = masks.get(x, 0) | (1 << k)
    full = (1 << len(a)) - 1
    v = full
    for y in b:
        u = v & masks.get(y, 0)
        v = ((v + u) | (v - u)) & full
    return len(a) - v.bit_count()


def _lcs_pairs(a: Sequence[Hashable], b: Sequence[Hashable]) -> list[tuple[int, int]]:
    """Index pairs of a longest common subsequence (matches first on ties, so the
    result does not depend on anything but the two sequences)."""
    n, m = len(a), len(b)
    table = np.zeros((n + 1, m + 1), dtype=np.int32)
    for i in range(n - 1, -1, -1):
        for j in range(m - 1, -1, -1):
            table[i, j] = (table[i + 1, j + 1] + 1 if a[i] == b[j]
                           else max(table[i + 1, j], table[i, j + 1]))
    pairs = []
    i = j = 0
    while i < n and j < m:
        if a[i] == b[j] and table[i, j] == table[i + 1, j + 1] + 1:
            pairs.append((i, j))
            i, j = i + 1, j + 1
        elif table[i + 1, j] >= table[i, j + 1]:
            i += 1
        else:
            j += 1
    return pairs


def _align_component(component: str, units: list[list[Unit]],
                     clusters: dict[Hashable, np.ndarray]) -> Aligned:
    labels = [[u.label for u in us] for us in units]
    count = len(units)
    distance = np.zeros((count, count))
    pairs: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for a, b in itertools.combinations(range(count), 2):
        distance[a, b] = distance[b, a] = (len(labels[a]) + len(labels[b])
                                           - 2 * lcs_length(labels[a], labels[b]))
    centre = int(np.argmin(distance.sum(axis=1)))        # the first on a tie
    for d in range(count):            # the matches themselves only against the centre
        if d != centre:
            key = (min(centre, d), max(centre, d))
            pairs[key] = _lcs_pairs(labels[key[0]], labels[key[1]])
    # per demonstration: centre position -> its position
    matched: list[dict[int, int]] = []
    for d in range(count):
        if d == centre:
            matched.append({k: k for k in range(len(labels[d]))})
        elif d > centre:
            matched.append(dict(pairs[(centre, d)]))
        else:
            matched.append({c: x for x, c in pairs[(d, centre)]})
    core = [k for k in range(len(labels[centre])) if all(k in m for m in matched)]
    core_units = [[units[d][matched[d][k]] for k in core] for d in range(count)]
    regions: list[list[Alternative]] = []
    for r in range(len(core) + 1):
        taken: dict[tuple[Hashable, ...], list[tuple[int, tuple[Unit, ...]]]] = {}
        for d in range(count):
            lo = matched[d][core[r - 1]] + 1 if r > 0 else 0
            hi = matched[d][core[r]] if r < len(core) else len(units[d])
            path = tuple(units[d][lo:hi])
            taken.setdefault(tuple(u.label for u in path), []).append((d, path))
        alternatives = [Alternative(key, tuple(d for d, _ in who), tuple(p for _, p in who))
                        for key, who in taken.items()]
        # most supported first; a tie goes to the alternative of the earliest demonstration
        alternatives.sort(key=lambda alt: (-len(alt.demos), alt.demos[0]))
        regions.append(alternatives)
    return Aligned(component, centre, core_units, regions, clusters, units)


def align(runs: Sequence[Mapping[str, Sequence[Symbol]]],
          tolerance: Mapping[str, float]) -> dict[str, Aligned]:
    """Align the symbol streams of several demonstrations, component by component (see
    the module docs); ``tolerance`` is the goal tolerance per component."""
    out: dict[str, Aligned] = {}
    for component in runs[0]:
        labelled, clusters = label_moves(runs, component, tolerance[component])
        units = [compress_loops(items) for items in labelled]
        aligned = _align_component(component, units, clusters)
        if lined_up(aligned) < MIN_ALIGNED and any(u.passes > 1 for us in units
                                                   for u in us):
            # a loop may swallow a pass that other demonstrations follow with something
            # else (the keyboard's finger resting instead of holding over the key once):
            # the moves one by one then line up where the loop units do not
            flat = _align_component(component, [[Unit(label, (s,)) for label, s in items]
                                                for items in labelled], clusters)
            if lined_up(flat) > lined_up(aligned):
                aligned = flat
        out[component] = aligned
    return out


MIN_ALIGNED = 0.5
"""At least half of a component's symbols (of the demonstration with the most) must line
up in every demonstration, or the demonstrations are taken to show different tasks."""


def lined_up(aligned: Aligned) -> float:
    """The share of the longest demonstration's units that line up in all of them."""
    longest = max(len(u) for u in aligned.units)
    return len(aligned.core[0]) / longest if longest else 1.0
