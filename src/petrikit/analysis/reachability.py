"""Reachability graphs: every marking reachable from M0 and the firings between them.

Place/transition nets take a fast path: a C kernel explores breadth first
over markings packed into 64-bit words (a bit field per place, as wide as the
place's bound needs; a field that overflows is widened and the exploration
starts again), with a hash table of state indices and, on request, the edges
in compressed rows.  Colored nets are explored in Python over canonical
markings, with one edge per binding.

Time and events are abstracted away: timed and synchronized transitions are
treated as if they could fire whenever enabled, and priorities are ignored.
This interleaving semantics contains every behaviour of the runner, so a
bound or the absence of a deadlock proved here holds for the runner too,
while a deadlock found here may be one that time or priorities avoid.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> net = parse_net("place a = 2\\nplace b\\ntransition t : a -> b\\ntransition u : b -> a")
>>> g = reachability_graph(net)
>>> g.complete, g.n_states, g.n_edges
(True, 3, 4)
>>> g.counts().tolist()
[[2, 0], [1, 1], [0, 2]]
>>> g.max_tokens_in_place, g.max_tokens_per_marking
(2, 2)
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from petrikit.analysis.budget import Budget
from petrikit.core.petri import kernels
from petrikit.core.petri.marking import MAX_TOKENS, Marking
from petrikit.core.petri.net import Net
from petrikit.core.petri.semantics import Binding, fire_binding, iter_bindings
from petrikit.errors import AnalysisError, TokenOverflowError

# the C kernel; without it the pure-Python explorer below is used (see core kernels.py)
_statespace: Any = kernels.load("state space")

__all__ = ["DEFAULT_MAX_STATES", "AnalysisError", "ReachabilityGraph", "reachability_graph"]

# the kernel numbers states in 32 bits; memory (Budget.max_memory) is the practical limit
DEFAULT_MAX_STATES = 1_000_000_000
MAX_JOBS = 1024                 # the kernel's own ceiling on threads
Progress = Callable[[int, int], object]
# a state formula compiled for the kernel's guided stubborn sets (query.guided)
GoalTables = tuple[npt.NDArray[np.int64], ...]
Reason = Literal["complete", "max_states", "interrupted", "timeout", "memory", "budget", "goal",
                 "unreduced"]
if _statespace is not None:   # the kernel's status codes, by name (defined in C)
    _STATUS: dict[int, Reason] = {_statespace.COMPLETE: "complete",
                                  _statespace.LIMIT: "max_states",
                                  _statespace.INTERRUPTED: "interrupted",
                                  _statespace.BUDGET: "budget",
                                  _statespace.MEMORY: "memory",
                                  _statespace.GOAL: "goal",
                                  _statespace.UNREDUCED: "unreduced"}
_CHECK_EVERY = 1 << 13          # states between two check-ins of the kernel


@dataclass
class _Layout:
    """Where each place's bit field lives in the packed key."""

    word: npt.NDArray[np.int64]
    shift: npt.NDArray[np.int64]
    width: list[int]
    n_words: int

    @property
    def maximum(self) -> npt.NDArray[np.int64]:
        return np.array([(1 << w) - 1 for w in self.width], dtype=np.uint64).view(np.int64)

    @classmethod
    def pack(cls, widths: list[int]) -> _Layout:
        word, shift = [], []
        w, used = 0, 0
        for width in widths:
            if used + width > 63:  # a one-word key keeps its top bit free (no key is ~0)
                w, used = w + 1, 0
            word.append(w)
            shift.append(used)
            used += width
        return cls(np.array(word, dtype=np.int64), np.array(shift, dtype=np.int64),
                   list(widths), w + 1 if widths else 1)

    def columns(self, keys: npt.NDArray[np.uint64],
                places: npt.NDArray[np.int64] | None = None) -> npt.NDArray[np.int64]:
        """The token counts of ``places`` (default all) in packed ``keys`` (one row a
        state), one column per place: one pass over the rows, however many places."""
        chosen = np.arange(len(self.width)) if places is None else places
        rows = keys[:, self.word[chosen]]
        return ((rows >> self.shift[chosen].astype(np.uint64)) & self._masks[chosen]
                ).astype(np.int64)

    @cached_property
    def _masks(self) -> npt.NDArray[np.uint64]:
        """Per place, the mask of its field's width (fields are at most 63 bits)."""
        width = np.array(self.width, dtype=np.uint64)
        return (np.uint64(1) << width) - np.uint64(1)

    def encode(self, counts: Sequence[int]) -> npt.NDArray[np.uint64]:
        key = [0] * self.n_words
        for p, c in enumerate(counts):
            key[int(self.word[p])] |= int(c) << int(self.shift[p])
        return np.array(key, dtype=np.uint64)


@dataclass
class ReachabilityGraph:
    """The explored state space.

    States are numbered in breadth-first order from the initial marking (0),
    so state ``i`` is at least as far from M0 as every state before it.
    ``complete`` is False when the exploration stopped early (``reason`` says
    why: ``max_states``, ``timeout``, ``memory``, or ``interrupted`` by Ctrl-C,
    a signal or a cancelled budget); then only the first ``expanded`` states
    have all their edges.  ``n_edges`` counts firings: one per state
    and enabled transition (per binding, for colored nets).
    """

    net: Net
    complete: bool
    reason: Reason
    n_states: int
    n_edges: int
    expanded: int
    seconds: float
    fired: npt.NDArray[np.bool_]                     # transitions that occur on some edge
    dead: npt.NDArray[np.int64]                      # states with no enabled transition
    offsets: npt.NDArray[np.int64] | None = None     # CSR: edges of state i are offsets[i]:[i+1]
    targets: npt.NDArray[np.int64] | None = None
    labels: npt.NDArray[np.int64] | None = None      # transition index of each edge
    parents: npt.NDArray[np.int64] | None = None     # BFS parent (-1 for M0)
    via: npt.NDArray[np.int64] | None = None         # transition from the parent
    edge_bindings: list[Binding] | None = None       # colored nets: binding of each edge
    _keys: npt.NDArray[np.uint64] | None = None
    _layout: _Layout | None = None
    _markings: list[Marking] | None = None
    _parent_binding: list[Binding | None] | None = None
    engine: str = "packed C kernel"          # or "python" (colored nets, or no compiler)
    stubborn: bool = False    # only stubborn successors: every deadlock, not every state
    guided: bool = False      # ... of one goal: the goal is reached, not every deadlock
    symmetry: Any = None      # a Symmetry: the states are the least of their classes
    _stats: dict[str, int] = field(default_factory=dict)
    _place_max: npt.NDArray[np.int64] | None = None    # kept by the kernel as it explores
    _place_min: npt.NDArray[np.int64] | None = None

    # ------------------------------------------------------------ states

    def counts(self, start: int = 0, stop: int | None = None) -> npt.NDArray[np.int64]:
        """Token counts of states ``start:stop``, one row per state (``int64``)."""
        stop = self.n_states if stop is None else min(stop, self.n_states)
        if self._markings is not None:
            rows = [m.counts for m in self._markings[start:stop]]
            return np.array(rows, dtype=np.int64).reshape(len(rows), len(self.net.places))
        return self.columns(np.arange(len(self.net.places), dtype=np.int64), start, stop)

    def marking(self, index: int) -> Marking:
        """The marking of state ``index``."""
        if not 0 <= index < self.n_states:
            raise IndexError(f"state {index} is out of range 0..{self.n_states - 1}")
        if self._markings is not None:
            return self._markings[index]
        counts = self.counts(index, index + 1)[0]
        counts.flags.writeable = False
        return Marking._trusted(self.net.place_names, counts, None)

    def index_of(self, marking: Marking) -> int | None:
        """The state number of ``marking``, or None when it was not reached."""
        if self._markings is not None:
            if "index" not in self._stats:
                self._index = {m: i for i, m in enumerate(self._markings)}
                self._stats["index"] = 1
            return self._index.get(marking)
        assert self._keys is not None
        assert self._layout is not None
        if any(c > (1 << w) - 1 for c, w in zip(marking.counts.tolist(), self._layout.width,
                                                 strict=True)):
            return None
        key = self._layout.encode(marking.counts.tolist())
        matches = np.flatnonzero((self._keys == key).all(axis=1))
        return int(matches[0]) if len(matches) else None

    def column(self, place: int, start: int = 0, stop: int | None = None
               ) -> npt.NDArray[np.int64]:
        """Token counts of one place (by index) in states ``start:stop``."""
        return self.columns([place], start, stop)[:, 0]

    def columns(self, places: Sequence[int] | npt.NDArray[np.int64], start: int = 0,
                stop: int | None = None
                ) -> npt.NDArray[np.int64]:
        """Token counts of some places (by index) in states ``start:stop``, one column
        per place: one pass over the states' rows, however many places."""
        stop = self.n_states if stop is None else min(stop, self.n_states)
        chosen = np.asarray(places, dtype=np.int64)
        if self._markings is not None:
            return self.counts(start, stop)[:, chosen]
        assert self._keys is not None
        assert self._layout is not None
        return self._layout.columns(self._keys[start:stop], chosen)

    def _bound_stats(self) -> None:
        if "max_place" in self._stats and "max_total" in self._stats:
            return
        n_p = len(self.net.places)
        known = self._place_max is not None and self._place_min is not None
        best_place = np.zeros(n_p, dtype=np.int64)
        least = np.full(n_p, np.iinfo(np.int64).max, dtype=np.int64)
        if self._place_max is not None and self._place_min is not None:
            best_place, least = self._place_max, self._place_min      # kept by the kernel
        best_total = self._stats.get("max_total")
        if not known or best_total is None:    # read the states, a chunk at a time
            best_total = 0
            chunk = 1 << 20
            for start in range(0, self.n_states, chunk):
                block = self.counts(start, start + chunk)
                if len(block):
                    if not known:
                        best_place = np.maximum(best_place, block.max(axis=0))
                        least = np.minimum(least, block.min(axis=0))
                    best_total = max(best_total, _most_tokens(block))
        self._place_max = best_place
        self._place_min = least
        self._stats["max_place"] = int(best_place.max()) if len(best_place) else 0
        self._stats["max_total"] = int(best_total)

    @property
    def place_minima(self) -> npt.NDArray[np.int64]:
        """Per place, the fewest tokens it holds in an explored state."""
        self._bound_stats()
        assert self._place_min is not None
        return self._place_min

    @property
    def place_maxima(self) -> npt.NDArray[np.int64]:
        """Per place, the most tokens it holds in an explored state."""
        self._bound_stats()
        assert self._place_max is not None
        return self._place_max

    @property
    def max_tokens_in_place(self) -> int:
        self._bound_stats()
        return self._stats["max_place"]

    @property
    def max_tokens_per_marking(self) -> int:
        self._bound_stats()
        return self._stats["max_total"]

    # ------------------------------------------------------------ edges

    def has_edges(self) -> bool:
        return self.offsets is not None

    def _need_edges(self) -> None:
        if self.offsets is None:
            raise AnalysisError("this graph was explored without edges (edges=False)")

    def successors(self, index: int) -> list[tuple[str, int]]:
        """``(transition name, target state)`` for every firing from state ``index``."""
        self._need_edges()
        assert self.offsets is not None
        assert self.targets is not None
        assert self.labels is not None
        names = self.net.transition_names
        lo, hi = int(self.offsets[index]), int(self.offsets[index + 1])
        return [(names[int(t)], int(j)) for t, j in
                zip(self.labels[lo:hi].tolist(), self.targets[lo:hi].tolist(), strict=True)]

    def adjacency(self) -> Any:
        """The graph as a scipy sparse CSR matrix (states x states, 1 per edge)."""
        import scipy.sparse as sp

        self._need_edges()
        assert self.offsets is not None
        assert self.targets is not None
        data = np.ones(len(self.targets), dtype=np.int8)
        return sp.csr_array((data, self.targets, self.offsets),
                            shape=(self.n_states, self.n_states))

    def trace_to(self, index: int) -> list[str]:
        """A shortest firing sequence (transition names) from M0 to state ``index``."""
        if self.parents is None or self.via is None:
            raise AnalysisError("this graph was explored without parents (parents=False)")
        names = self.net.transition_names
        out: list[str] = []
        i = index
        while i > 0:
            out.append(names[int(self.via[i])])
            i = int(self.parents[i])
        return out[::-1]

    def trace_bindings_to(self, index: int) -> list[tuple[str, Binding | None]]:
        """Like :meth:`trace_to`, with the binding of each firing (colored nets)."""
        names = self.trace_to(index)
        if self.edge_bindings is None:
            return [(n, None) for n in names]
        assert self.parents is not None
        assert self._parent_binding is not None
        path = []
        i = index
        while i > 0:
            path.append(i)
            i = int(self.parents[i])
        out: list[tuple[str, Binding | None]] = []
        for name, state in zip(names, path[::-1], strict=True):
            out.append((name, self._parent_binding[state]))
        return out

    def _repr_svg_(self) -> str:
        """The state space as a picture in a notebook, a summary when large
        (petrikit.view.svg)."""
        from petrikit.view.svg import graph_svg

        return graph_svg(self)

    def __repr__(self) -> str:
        flag = "complete" if self.complete else f"incomplete ({self.reason})"
        return (f"<ReachabilityGraph of {self.net.name!r}: {self.n_states:,} states, "
                f"{self.n_edges:,} edges, {flag}>")


# ---------------------------------------------------------------- exploration


def _most_tokens(block: npt.NDArray[np.int64]) -> int:
    """The largest row sum of ``block``, exact: int64 sums wrap past 2**63 - 1."""
    approx = block.sum(axis=1, dtype=np.float64)
    safe = approx < 2.0**62
    best = int(block[safe].sum(axis=1).max()) if safe.any() else 0
    for row in block[~safe]:
        best = max(best, sum(row.tolist()))
    return best


def _initial_widths(net: Net, bounds: list[int | None] | None) -> list[int]:
    """Field widths to start with: a known bound's, else room for twice M0 (at least 2 bits).

    A field that proves too narrow is widened and the exploration restarted; narrow
    fields keep more nets in one-word keys, the kernel's fastest case.
    """
    m0 = net.initial_marking.counts.tolist()
    widths = []
    for p, count in enumerate(m0):
        bound = bounds[p] if bounds is not None else None
        if bound is not None:
            widths.append(max(1, max(bound, count).bit_length()))
        else:
            widths.append(max(2, (2 * count + 1).bit_length()))
    # a field holds at most 63 bits (2**63 - 1 tokens, the most a count may be)
    return [min(63, w) for w in widths]


def _check_bounds(net: Net, bounds: list[int | None]) -> None:
    if len(bounds) != len(net.places):
        raise AnalysisError(f"bounds= needs one entry per place ({len(net.places)}), "
                            f"got {len(bounds)}")
    for name, bound in zip(net.place_names, bounds, strict=True):
        if bound is None:
            continue
        if isinstance(bound, bool) or not isinstance(bound, int | np.integer) \
                or not 0 <= bound <= MAX_TOKENS:
            raise AnalysisError(f"bounds=: place {name!r} has bound {bound!r}; a bound is "
                                "None or a whole number from 0 to 2**63 - 1")


def _tables(net: Net, layout: _Layout) -> dict[str, npt.NDArray[np.int64]]:
    """The kernel's tables for one packed layout: the net's plain inputs (from the shared
    tables), the gains per transition (for the overflow test) and each transition's
    change as one addition per key word it changes (a negative change wraps to
    subtraction), kept sparse: a net of many places has many words, of which a
    transition changes a few."""
    shared = net.tables
    n = len(shared.d_ptr) - 1
    owner = np.repeat(np.arange(n, dtype=np.int64), np.diff(shared.d_ptr))
    place, change = shared.d_place, shared.d_val
    gains = change > 0
    up_ptr = np.searchsorted(owner[gains], np.arange(n + 1)).astype(np.int64)
    # a field's change, shifted into its word; a negative one wraps to subtraction, and
    # the changes of the fields one word holds add up modulo 2**64
    words = layout.word[place]
    add = change.astype(np.uint64) << layout.shift[place].astype(np.uint64)
    key = owner * layout.n_words + words        # ascending: places are, within a row
    first = np.ones(len(key), dtype=bool)
    first[1:] = key[1:] != key[:-1]
    starts = np.flatnonzero(first)
    sums = np.add.reduceat(add, starts) if len(starts) else add[:0]
    kept = starts[sums != 0]
    return {"in_ptr": shared.in_ptr, "in_place": shared.plain_place,
            "in_w": shared.plain_weight,
            "up_ptr": up_ptr, "up_place": place[gains], "up_val": change[gains],
            "d_ptr": np.searchsorted(owner[kept], np.arange(n + 1)).astype(np.int64),
            "d_word": words[kept].astype(np.int64),
            "d_add": np.ascontiguousarray(sums[sums != 0]).view(np.int64),
            "h_ptr": shared.inh_ptr, "h_place": shared.inh_place, "h_w": shared.inh_weight}


def reachability_graph(net: Net, *, max_states: int | None = None, edges: bool = True,
                       parents: bool = True, progress: Progress | None = None,
                       bounds: list[int | None] | None = None,
                       budget: Budget | None = None, stubborn: bool = False,
                       goal: GoalTables | None = None, symmetry: Any = None,
                       jobs: int | None = None) -> ReachabilityGraph:
    """Explore every marking reachable from ``net.initial_marking``.

    Parameters
    ----------
    max_states:
        Stop (``complete=False``, ``reason="max_states"``) rather than exceed this
        (default: the budget's ``max_states``, else :data:`DEFAULT_MAX_STATES`).
    edges:
        Keep the edges (needed for liveness, reversibility, ``successors``);
        without them only states are kept, the cheapest way to count.
    parents:
        Keep each state's BFS parent, for shortest traces (``trace_to``).
    progress:
        Called now and then as ``progress(states, edges)``; raising
        ``KeyboardInterrupt`` in it (or pressing Ctrl-C) stops the
        exploration and returns what was found (``reason="interrupted"``).
    bounds:
        Known upper bounds per place (``None`` where unknown), to size the
        packed fields; fields without one start narrow and are widened on demand.
    budget:
        A :class:`~petrikit.analysis.budget.Budget`: its deadline, memory ceiling
        and state count stop the exploration (``reason`` says which), checked
        every few thousand states.
    stubborn:
        Fire only a stubborn set's enabled transitions in each state (partial-order
        reduction, :func:`stubborn_applies`): the graph holds every reachable dead
        marking, with a firing sequence to it, but not every reachable marking, so it
        answers deadlock questions only (``graph.stubborn`` says so).  Ignored (the
        whole space is explored) where it does not apply.
    goal:
        With ``stubborn``: the stubborn sets are guided by this state formula
        (:func:`petrikit.analysis.query.guided.goal_tables` compiles one).  The graph
        then reaches a marking where it holds exactly when the net does, and stops
        there (``reason="goal"``); it answers that one question only
        (``graph.guided``).  Where the first few thousand states' sets keep nearly
        every enabled transition, it stops early (``reason="unreduced"``).
    symmetry:
        A :class:`~petrikit.analysis.symmetry.Symmetry` of ``net`` (an unfolding):
        only the least marking of each class is stored, so the graph is the quotient
        (``graph.symmetry``; :func:`~petrikit.analysis.symmetry.class_sizes` counts
        what each state stands for).  Its traces are firings up to a renaming.
        Not with ``stubborn``.
    jobs:
        Threads of the C kernel (default 1: a portfolio's workers already take the
        cores, ``Budget.jobs`` is how many of them run).  With more
        than one, the hash table is split between the threads and the states are
        expanded a level at a time: the states, the edges, the bound statistics and
        the length of every shortest trace are those of one thread, but the states
        are numbered in another (breadth-first) order, which depends on ``jobs``
        only.  Stubborn sets stay on one thread; so do colored nets explored
        without unfolding.

    Raises
    ------
    AnalysisError
        For transitions whose outputs depend on event payloads.
    """
    if max_states is None:
        max_states = budget.max_states if budget is not None and budget.max_states else \
            DEFAULT_MAX_STATES
    elif budget is not None and budget.max_states:
        max_states = min(max_states, budget.max_states)
    if isinstance(max_states, bool) or not isinstance(max_states, int) or max_states < 1:
        raise AnalysisError(f"max_states must be a whole number >= 1, got {max_states!r}")
    if bounds is not None:
        _check_bounds(net, bounds)
    if jobs is None:
        jobs = 1
    if isinstance(jobs, bool) or not isinstance(jobs, int) or not 1 <= jobs <= MAX_JOBS:
        raise AnalysisError(f"jobs must be a whole number from 1 to {MAX_JOBS}, got {jobs!r}")
    check_in = _check_in(progress, budget)
    if net.is_plain and _statespace is not None:
        graph = _explore_packed(net, max_states=min(max_states, 0xFFFFFFF0), edges=edges,
                                parents=parents, check_in=check_in, bounds=bounds,
                                memory_left=_memory_left(budget),
                                stubborn=stubborn and not stubborn_applies(net),
                                goal=goal, symmetry=symmetry, jobs=jobs)
    else:
        if net.is_plain:
            kernels.warn_missing("state space")
        graph = _explore_objects(net, max_states=max_states, edges=edges, parents=parents,
                                 check_in=check_in)
    if graph.reason == "budget" and budget is not None:
        # the reason the check-in stopped on (memory may be below the ceiling again
        # once the kernel's buffers are handed over)
        graph.reason = getattr(check_in, "reason", None) or _budget_reason(budget)
    return graph


def stubborn_applies(net: Net) -> str:
    """Why stubborn sets cannot be used on ``net`` ('' when they can): they are built
    here for place/transition nets without inhibitor arcs or priorities."""
    if not net.is_plain:
        return "a colored net"
    if net.has_inhibitors:
        return "inhibitor arcs"
    if len(set(net.priorities)) > 1:
        return "priorities"
    return ""


def _stubborn_tables(net: Net) -> dict[str, npt.NDArray[np.int64]]:
    """Per place, the transitions taking from it and those adding to it (CSR)."""
    shared = net.tables
    n_p, n_t = len(net.places), len(shared.in_ptr) - 1

    def by_place(place: Any, owner: Any) -> tuple[Any, Any]:
        order = np.lexsort((owner, place))
        ptr = np.searchsorted(place[order], np.arange(n_p + 1)).astype(np.int64)
        return ptr, np.ascontiguousarray(owner[order], dtype=np.int64)

    in_owner = np.repeat(np.arange(n_t, dtype=np.int64), np.diff(shared.in_ptr))
    c_ptr, c_tr = by_place(np.asarray(shared.plain_place, dtype=np.int64), in_owner)
    d_owner = np.repeat(np.arange(n_t, dtype=np.int64), np.diff(shared.d_ptr))
    up = np.asarray(shared.d_val) > 0
    i_ptr, i_tr = by_place(np.asarray(shared.d_place, dtype=np.int64)[up], d_owner[up])
    return {"stub_c_ptr": c_ptr, "stub_c_tr": c_tr, "stub_i_ptr": i_ptr, "stub_i_tr": i_tr}


def _memory_left(budget: Budget | None) -> Callable[[], int]:
    """Bytes the kernel may hold at its peak, asked at each run: the ceiling less what
    the process holds now, less a margin for making the graph of what it returns."""
    from petrikit.core.limits import resident_bytes

    def left() -> int:
        if budget is None or budget.max_memory is None:
            return 0
        cap = int(budget.max_memory)
        return max(1, int(cap * 0.97) - (resident_bytes() or 0) - (8 << 20))

    return left


def _run_kernel(net: Net, widths: list[int], *, max_states: int, edges: bool, parents: bool,
                check_in: Callable[[int, int], bool],
                memory_left: Callable[[], int] | None = None, stubborn: bool = False,
                goal: GoalTables | None = None, symmetry: Any = None, jobs: int = 1
                ) -> tuple[_Layout, dict[str, Any]]:
    if symmetry is not None:
        widths = _alike(widths, symmetry)
    layout = _Layout.pack(widths)
    tables: dict[str, Any] = dict(_tables(net, layout))
    if stubborn:
        tables |= net.derived(_stubborn_tables)
        if goal is not None:
            tables["goal"] = goal
    if symmetry is not None:
        blocks = np.ascontiguousarray(symmetry.blocks, dtype=np.int64)
        tables["symmetry"] = (1 if symmetry.kind == "permute" else 2, blocks.shape[0],
                              blocks.shape[1], blocks.ravel())
    initial = layout.encode(net.initial_marking.counts.tolist()).view(np.int64)
    out = _statespace.explore(
        n_words=layout.n_words, field_word=layout.word, field_shift=layout.shift,
        field_max=layout.maximum, initial=initial, max_states=max_states,
        keep_edges=edges, keep_parents=parents,
        progress=check_in, progress_every=_check_every(net),
        max_bytes=memory_left() if memory_left is not None else 0, threads=jobs, **tables)
    if out["status"] == _statespace.NOMEMORY:  # pragma: no cover - it raises MemoryError
        raise MemoryError("state space exploration ran out of memory")
    return layout, out


def _alike(widths: list[int], symmetry: Any) -> list[int]:
    """Field widths equal down each column of the symmetry's blocks (a count moves
    between the places of a column when a marking is made the least of its class)."""
    out = list(widths)
    for column in np.asarray(symmetry.blocks).T.tolist():
        column = [p for p in column if 0 <= p < len(out)]   # (the kernel names the rest)
        w = max((out[p] for p in column), default=0)
        for p in column:
            out[p] = w
    return out


def _check_every(net: Net) -> int:
    """States between two check-ins: about four million arc tests, at most 8,192 states,
    so that a large net still looks at its budget many times a second."""
    tables = net.tables
    work = len(tables.in_place) + len(tables.d_place) + len(tables.d_ptr)
    return max(1, min(_CHECK_EVERY, (1 << 22) // work))


def _observed(out: dict[str, Any]) -> npt.NDArray[np.int64]:
    """Per place, the most tokens in the states a kernel run stored."""
    return np.frombuffer(out["place_max"], dtype=np.int64)


def _widened(net: Net, widths: list[int], layout: _Layout, out: dict[str, Any]) -> list[int]:
    """After an overflow: double the overflowing field, and widen every field that the
    explored states already fill to its maximum (it is likely to overflow next)."""
    p = int(out["overflow_place"])
    if widths[p] >= 63:
        raise TokenOverflowError(f"place {net.place_names[p]!r} would hold more than 2**63 - 1 "
                                 "tokens in a reachable marking")
    seen = _observed(out)
    top = layout.maximum
    new = list(widths)
    for q in range(len(new)):
        if seen[q] >= top[q] and q != p:
            new[q] = min(63, new[q] + 1)
    new[p] = min(63, widths[p] * 2)
    return new


def _pilot_memo(net: Net) -> dict[str, list[int]]:
    """Per net: the pilot exploration's field widths, once measured."""
    del net
    return {}


def _pilot_widths(net: Net, check_in: Callable[[int, int], bool]) -> list[int]:
    """Size the fields from a short exploration: the counts its states reach, exactly.

    Exact widths keep most nets in one-word keys; a count beyond them later only
    costs a restart with that field (and every full one) widened.
    """
    widths = [max(4, w) for w in _initial_widths(net, None)]
    _, out = _widening(net, widths, max_states=_PILOT_STATES, edges=False, parents=False,
                       check_in=check_in)
    return [max(1, int(c).bit_length()) for c in _observed(out).tolist()]


def _widening(net: Net, widths: list[int], *, max_states: int, edges: bool, parents: bool,
              check_in: Callable[[int, int], bool],
              memory_left: Callable[[], int] | None = None, stubborn: bool = False,
              goal: GoalTables | None = None, symmetry: Any = None, jobs: int = 1
              ) -> tuple[_Layout, dict[str, Any]]:
    """Run the kernel, widening fields and starting again until no count overflows."""
    while True:
        layout, out = _run_kernel(net, widths, max_states=max_states, edges=edges,
                                  parents=parents, check_in=check_in, memory_left=memory_left,
                                  stubborn=stubborn, goal=goal, symmetry=symmetry, jobs=jobs)
        if out["status"] != _statespace.OVERFLOW:
            return layout, out
        widths = _widened(net, widths, layout, out)
        if check_in(0, 0):                        # the budget may be spent by now
            out["status"] = _statespace.BUDGET
            return layout, out


def _budget_reason(budget: Budget, why: str | None = None) -> Reason:
    """The graph's reason for ``why`` (by default, why ``budget`` is spent now)."""
    why = why or budget.exhausted() or "budget"
    if why in ("timeout", "memory"):
        return why  # type: ignore[return-value]
    return "interrupted"


def _check_in(progress: Progress | None, budget: Budget | None) -> Callable[[int, int], bool]:
    """The kernel's check-in: report progress, and say whether the budget is spent."""
    def check_in(states: int, edges: int) -> bool:
        if progress is not None:
            progress(states, edges)
        why = budget.exhausted() if budget is not None else None
        if why is not None:
            check_in.reason = _budget_reason(budget, why)  # type: ignore[attr-defined, arg-type]
        return why is not None

    return check_in


_PILOT_STATES = 1 << 15


def _explore_packed(net: Net, *, max_states: int, edges: bool, parents: bool,
                    check_in: Callable[[int, int], bool],
                    bounds: list[int | None] | None,
                    memory_left: Callable[[], int] | None = None,
                    stubborn: bool = False, goal: GoalTables | None = None,
                    symmetry: Any = None, jobs: int = 1) -> ReachabilityGraph:
    started = time.perf_counter()
    if bounds is None and len(net.places):
        # the pilot's widths are a starting guess (a count past them only widens and
        # restarts), so one pilot serves every exploration of the net
        memo = net.derived(_pilot_memo)
        if "widths" not in memo:
            memo["widths"] = _pilot_widths(net, check_in)
        widths = list(memo["widths"])
    else:
        widths = _initial_widths(net, bounds)
    layout, out = _widening(net, widths, max_states=max_states, edges=edges, parents=parents,
                            check_in=check_in, memory_left=memory_left, stubborn=stubborn,
                            goal=goal if stubborn else None,
                            symmetry=None if stubborn else symmetry, jobs=jobs)
    n = int(out["states"])
    keys = np.frombuffer(out["keys"], dtype=np.uint64).reshape(n, layout.n_words)

    def arr(name: str, dtype: Any) -> npt.NDArray[np.int64] | None:
        buf = out[name]
        return None if buf is None else np.frombuffer(buf, dtype=dtype)

    reason = _STATUS[int(out["status"])]
    place_max = _observed(out)
    stats = {"max_place": int(place_max.max()) if len(net.places) else 0}
    if not out["total_wrapped"]:    # else a sum passed 2**64: _bound_stats sums exactly
        stats["max_total"] = int(out["max_total"])
    parents_arr = arr("parents", np.uint32)
    par = None
    if parents_arr is not None:
        par = parents_arr.astype(np.int64)
        par[0] = -1
    return ReachabilityGraph(
        net=net, complete=reason == "complete", reason=reason, n_states=n,
        n_edges=int(out["edges"]), expanded=int(out["expanded"]),
        seconds=time.perf_counter() - started,
        fired=np.frombuffer(out["fired"], dtype=np.uint8).astype(bool),
        dead=np.frombuffer(out["dead"], dtype=np.uint32).astype(np.int64),
        offsets=arr("offsets", np.int64), targets=arr("targets", np.uint32),
        labels=arr("labels", np.uint32), parents=par, via=arr("via", np.uint32),
        _keys=keys, _layout=layout, _stats=stats, stubborn=stubborn,
        guided=stubborn and goal is not None, symmetry=None if stubborn else symmetry,
        _place_max=place_max, _place_min=np.frombuffer(out["place_min"], dtype=np.int64))


def _explore_objects(net: Net, *, max_states: int, edges: bool, parents: bool,
                     check_in: Callable[[int, int], bool]) -> ReachabilityGraph:
    """Breadth-first search over Marking objects (colored nets, or no C kernel)."""
    for ct in net.compiled:
        if ct.fields:
            raise AnalysisError(
                f"transition {ct.name!r} binds the event fields {', '.join(ct.fields)}: its "
                "firings depend on payload values, which the state space cannot enumerate")
    started = time.perf_counter()
    m0 = net.initial_marking
    markings = [m0]
    index = {m0: 0}
    offsets: list[int] = []
    targets: list[int] = []
    labels: list[int] = []
    bindings_of: list[Binding] = []
    par: list[int] = [-1]
    via: list[int] = [-1]
    parent_binding: list[Binding | None] = [None]
    fired = np.zeros(len(net.transitions), dtype=bool)
    dead: list[int] = []
    n_edges = 0
    reason: Reason = "complete"
    expanded = 0
    next_report = 1 << 10
    compiled = net.compiled
    try:
        for s in range(max_states + 1):
            if s >= len(markings):
                break
            if s >= next_report:
                next_report += 1 << 10
                if check_in(len(markings), n_edges):
                    reason = "budget"
                    break
            m = markings[s]
            offsets.append(n_edges)
            any_enabled = False
            stop = False
            for ct in compiled:
                for b in iter_bindings(net, m, ct.index):
                    any_enabled = True
                    m2 = fire_binding(net, m, ct.index, b)
                    j = index.get(m2)
                    if j is None:
                        if len(markings) >= max_states:
                            reason = "max_states"
                            stop = True
                            break
                        j = len(markings)
                        index[m2] = j
                        markings.append(m2)
                        par.append(s)
                        via.append(ct.index)
                        parent_binding.append(b)
                    fired[ct.index] = True
                    if edges:
                        targets.append(j)
                        labels.append(ct.index)
                        bindings_of.append(b)
                    n_edges += 1
                if stop:
                    break
            if stop:
                break
            if not any_enabled:
                dead.append(s)
            expanded = s + 1
    except KeyboardInterrupt:
        reason = "interrupted"
    if len(offsets) > expanded:
        # a state left half expanded keeps none of its edges (else the row before it
        # would end where its edges end, and gain them)
        n_edges = offsets[expanded]
        del targets[n_edges:], labels[n_edges:], bindings_of[n_edges:]
    n = len(markings)
    offsets = offsets[:expanded] + [n_edges] * (n - expanded + 1)
    return ReachabilityGraph(
        net=net, complete=reason == "complete", reason=reason, n_states=n, n_edges=n_edges,
        expanded=expanded, seconds=time.perf_counter() - started, fired=fired,
        dead=np.array(dead, dtype=np.int64),
        offsets=np.array(offsets, dtype=np.int64) if edges else None,
        targets=np.array(targets, dtype=np.int64) if edges else None,
        labels=np.array(labels, dtype=np.int64) if edges else None,
        parents=np.array(par, dtype=np.int64) if parents else None,
        via=np.array(via, dtype=np.int64) if parents else None,
        edge_bindings=bindings_of if edges else None, _markings=markings,
        _parent_binding=parent_binding, engine="python")
