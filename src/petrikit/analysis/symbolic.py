"""State spaces as decision diagrams, built by saturation: counts past memory.

The explicit kernel stores every marking; this engine stores *sets* of markings as
multi-valued decision diagrams (one level per place, one child per token count) and
builds the reachable set by saturation (Ciardo et al.), in the C kernel
``_mdd.c``.  A regular net of 10^20 markings often takes a few thousand nodes.

It needs a bound for every place (the state equation's, :func:`state_equation_bounds`):
a net without one is refused with the place named, and left to the other engines.
The places are ordered by FORCE (:func:`force_order`), which puts the places one
transition touches near one another, so that each transition acts on few levels.

Examples
--------
>>> from petrikit.dsl import parse_net
>>> net = parse_net('''
... place idle = 3
... place busy
... transition start : idle -> busy
... transition stop  : busy -> idle''')
>>> space = symbolic_space(net)
>>> space.states, space.edges, space.max_tokens_in_place, space.max_tokens_per_marking
(4, 6, 3, 3)
>>> space.satisfies(Le(Linear.of({1: 1}, -2)))      # some marking has busy <= 2
True
>>> space.count(space.dead())                       # no dead marking
0
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.analysis.budget import Budget
from petrikit.core.petri.formula import (
    And,
    Const,
    Deadlock,
    Fireable,
    Formula,
    Le,
    Linear,
    Not,
    Or,
    Temporal,
    is_state,
)
from petrikit.core.petri.net import Net
from petrikit.errors import PetriError

__all__ = ["MAX_LOCAL", "SymbolicError", "SymbolicSpace", "SymbolicStopped", "force_order",
           "names_order", "symbolic_space"]

MAX_LOCAL = 1 << 20
"""The most tokens the engine lets one place hold (a node has one child per count)."""

BYTES_PER_NODE = 64
"""What one node costs with its share of the tables, to turn a memory budget into nodes."""

MAX_CACHE = 1 << 25
"""The most entries (24 bytes each) the operation cache grows to; a quarter of a
memory budget at most."""

_STACK = 512 << 20     # the saturation recurses once or twice per level


class SymbolicError(PetriError):
    """The symbolic engine cannot take this net (the message says why)."""


@dataclass
class SymbolicSpace:
    """The reachable markings of ``net`` as one diagram (``root``), when ``complete``.

    ``order[k]`` is the place at level ``k + 1`` (level 1 is the bottom).  When not
    complete, ``reason`` says why (``timeout``, ``memory``, ``interrupted``, or
    ``unbounded: ...``) and no count is given.
    """

    net: Net
    order: list[int]
    complete: bool
    reason: str
    seconds: float
    root: int = 0
    forest: Any = None
    budget: Budget | None = None
    _free: list[int] = field(default_factory=list)     # transitions that touch no place
    _memo: dict[str, Any] = field(default_factory=dict)

    # ---------------------------------------------------------------- counts

    @property
    def nodes(self) -> int:
        """Nodes in the forest (every diagram made so far)."""
        return int(self.forest.nodes) if self.forest is not None else 0

    @property
    def states(self) -> int | None:
        return self.count(self.root) if self.complete else None

    def count(self, node: int) -> int:
        """How many markings the diagram ``node`` holds (an exact integer)."""
        if node <= 1:
            return node
        return int(self._tables().counts(node)[node])

    @property
    def edges(self) -> int | None:
        """Firings in the reachability graph: over the markings, how many transitions
        each enables (the contest's TRANSITIONS)."""
        if not self.complete:
            return None
        if "edges" not in self._memo:
            from collections import Counter

            tables = self._tables()
            total = self.count(self.root) * len(self._free)
            # a transition's enabling depends on its input and inhibitor arcs alone:
            # each distinct condition is counted once, for all the transitions it fits
            ptr, lev, pre, _post, inh = self._events
            shared = Counter(tuple((int(lev[x]), int(pre[x]), int(inh[x]))
                                   for x in range(ptr[e], ptr[e + 1]) if pre[x] or inh[x])
                             for e in range(len(ptr) - 1))
            for conditions, times in shared.items():
                total += times * tables.enabled_count(self.root, conditions)
            self._memo["edges"] = int(total)
        return int(self._memo["edges"])

    @property
    def max_tokens_in_place(self) -> int | None:
        bounds = self.place_bounds()
        return max(bounds, default=0) if bounds is not None else None

    @property
    def max_tokens_per_marking(self) -> int | None:
        if not self.complete:
            return None
        return self._tables().max_sum(self.root)

    def place_bounds(self) -> list[int] | None:
        """Per place (net order), the most tokens it holds in a reachable marking."""
        if not self.complete:
            return None
        by_level = self._tables().max_per_level(self.root)
        out = [0] * len(self.net.places)
        for k, p in enumerate(self.order):
            out[p] = int(by_level[k + 1])
        return out

    def summary(self) -> dict[str, Any]:
        """The JSON summary, with the keys of the explicit engine's (``reach --json``)."""
        return {"complete": self.complete, "reason": self.reason, "states": self.states,
                "edges": self.edges, "max_tokens_in_place": self.max_tokens_in_place,
                "max_tokens_per_marking": self.max_tokens_per_marking,
                "seconds": round(self.seconds, 6), "nodes": self.nodes,
                "engine": f"decision diagrams ({len(self.order):,} levels, saturation)"}

    # ---------------------------------------------------------------- sets

    def dead(self) -> int:
        """The diagram of the reachable markings that enable no transition."""
        if self._free:
            return 0
        node = self.root
        for e in range(len(self._events[0]) - 1):
            if node == 0:
                break
            node = self._call("disabled", node, e)
        return node

    def enabling(self, transition: int) -> int:
        """The reachable markings that enable ``transition``."""
        if transition in self._free:
            return self.root
        return self._call("enabled", self.root, self._event_of[transition])

    def satisfying(self, formula: Formula) -> int:
        """The diagram of the reachable markings where the state formula holds."""
        if isinstance(formula, Const):
            return self.root if formula.value else 0
        if isinstance(formula, Le):
            return self._linear(formula.expr)
        if isinstance(formula, Fireable):
            node = 0
            for t in formula.transitions:
                node = self._call("union", node, self.enabling(t))
            return node
        if isinstance(formula, Deadlock):
            return self.dead()
        if isinstance(formula, Not):
            return self._call("minus", self.root, self.satisfying(formula.item))
        if isinstance(formula, And):
            node = self.root
            for item in formula.items:
                node = self._call("intersect", node, self.satisfying(item))
            return node
        if isinstance(formula, Or):
            node = 0
            for item in formula.items:
                node = self._call("union", node, self.satisfying(item))
            return node
        raise SymbolicError(f"not a state formula: {type(formula).__name__}")

    def satisfies(self, formula: Formula) -> bool:
        """Whether some reachable marking satisfies ``formula`` (EF)."""
        return self.satisfying(formula) != 0

    def extremes(self, terms: dict[int, int]) -> tuple[int, int]:
        """The least and the most of ``sum(coef * M(place))`` (``terms``: place index ->
        coefficient) over the reachable markings."""
        weights = [0] * (len(self.order) + 1)
        for k, p in enumerate(self.order):
            weights[k + 1] = int(terms.get(p, 0))
        return self._tables().extremes(self.root, weights)

    def reaching(self, node: int) -> int:
        """The reachable markings from which a marking of ``node`` can be reached (a
        backward fixpoint inside the reachable set)."""
        return self._call("backward", self._call("intersect", node, self.root), self.root)

    def live(self, transitions: Sequence[int]) -> bool:
        """Whether some transition of ``transitions`` can be made enabled again from
        every reachable marking (``AG EF fireable``): the markings that reach one
        enabling it are all of them."""
        enabling = 0
        for t in transitions:
            enabling = self._call("union", enabling, self.enabling(t))
        return enabling != 0 and self.reaching(enabling) == self.root

    def ctl(self, formula: Formula) -> int:
        """The reachable markings where the CTL state formula holds, on maximal runs as
        :mod:`petrikit.analysis.query.ctl` defines them (``EX`` is false in a dead
        marking; ``EG φ`` holds on a φ run that goes on forever or ends dead)."""
        memo: dict[Formula, int] = self._memo.setdefault("ctl", {})
        if formula not in memo:
            memo[formula] = self._ctl(formula)
        return memo[formula]

    def holds_initially(self, formula: Formula) -> bool:
        """Whether the initial marking satisfies the CTL state formula."""
        assert self._initial is not None
        return bool(self.forest.contains(self.ctl(formula), self._initial))

    def _ctl(self, f: Formula) -> int:
        if is_state(f):
            return self.satisfying(f)
        if isinstance(f, Not):
            return self._call("minus", self.root, self.ctl(f.item))
        if isinstance(f, And):
            node = self.root
            for item in f.items:
                node = self._call("intersect", node, self.ctl(item))
            return node
        if isinstance(f, Or):
            node = 0
            for item in f.items:
                node = self._call("union", node, self.ctl(item))
            return node
        if not isinstance(f, Temporal):
            raise SymbolicError(f"not a CTL state formula: {type(f).__name__}")
        args = [self.ctl(a) for a in f.args]
        everything = self.root

        def minus(a: int) -> int:
            return self._call("minus", everything, a)

        if f.op == "X":
            if f.path == "E":
                return self._ex(args[0], everything)
            return minus(self._ex(minus(args[0]), everything))
        if f.op == "F":
            if f.path == "E":
                return self._call("backward", args[0], everything)
            return minus(self._eg(minus(args[0])))
        if f.op == "G":
            if f.path == "E":
                return self._eg(args[0])
            return minus(self._call("backward", minus(args[0]), everything))
        phi, psi = args            # U
        if f.path == "E":
            return self._call("backward", psi, self._call("union", phi, psi))
        not_phi, not_psi = minus(phi), minus(psi)
        bad = self._call("intersect", not_phi, not_psi)
        until = self._call("backward", bad, self._call("union", not_psi, bad))
        return minus(self._call("union", until, self._eg(not_psi)))

    def _ex(self, z: int, within: int) -> int:
        """The markings of ``within`` with a successor in ``z`` (a transition that
        touches no place leads every marking to itself)."""
        some = self._call("ex", z, within)
        return self._call("union", some, self._call("intersect", z, within)) \
            if self._free else some

    def _eg(self, phi: int) -> int:
        """EG φ: the greatest Z inside φ whose markings have a successor in Z or are
        dead."""
        dead = self._call("intersect", self.dead(), phi)
        z = phi
        while True:
            step = self._call("intersect", phi, self._call("union", self._ex(z, phi), dead))
            if step == z:
                return z
            z = step

    def marking_in(self, node: int) -> dict[str, int] | None:
        """One marking of the diagram ``node`` (the fewest tokens level by level)."""
        counts = self.forest.pick(node) if self.complete else None
        if counts is None:
            return None
        out = {}
        for k, value in enumerate(reversed(counts)):
            if value:
                out[self.net.places[self.order[k]].name] = int(value)
        return out

    def contains(self, marking: Sequence[int]) -> bool:
        """Whether the marking (token count per place, net order) is reachable."""
        levels = np.zeros(len(self.order) + 1, dtype=np.int32)
        for k, p in enumerate(self.order):
            levels[k + 1] = int(marking[p])
        return bool(self.forest.contains(self.root, levels))

    def trace_to(self, node: int) -> list[str] | None:
        """The names of a shortest firing sequence from the initial marking to a
        marking of ``node``, found by breadth-first images (kept one layer each) and
        walked back; None when ``node`` holds no reachable marking or the budget ran out."""
        if not self.complete or self._call("intersect", node, self.root) == 0:
            return None
        layers = [self._initial_node()]
        seen = layers[0]
        while self._call("intersect", layers[-1], node) == 0:
            frontier = 0
            for e in range(len(self._events[0]) - 1):
                frontier = self._call("union", frontier, self._call("image", layers[-1], e))
            frontier = self._call("minus", frontier, seen)
            if frontier == 0:
                return None
            seen = self._call("union", seen, frontier)
            layers.append(frontier)
        # walk back: a marking of the last layer, and a predecessor in each layer before
        target = self._call("intersect", layers[-1], node)
        names: list[str] = []
        for depth in range(len(layers) - 1, 0, -1):
            point = self._singleton(target)
            for e in range(len(self._events[0]) - 1):
                before = self._call("intersect", self._call("preimage", point, e),
                                    layers[depth - 1])
                if before:
                    names.append(self.net.transitions[self._transition_of[e]].name)
                    target = before
                    break
            else:     # pragma: no cover - every marking of a layer has a predecessor
                raise AssertionError("a breadth-first layer without a predecessor")
        return names[::-1]

    # ---------------------------------------------------------------- plumbing

    _events: tuple[npt.NDArray[np.int32], ...] = ()
    _event_of: dict[int, int] = field(default_factory=dict)
    _transition_of: list[int] = field(default_factory=list)
    _initial: npt.NDArray[np.int32] | None = None
    _reached: int = 0          # a stopped build: the level it was saturating

    def _call(self, op: str, *args: Any) -> int:
        check = _checker(self.budget)
        status, node, _ = _run(getattr(self.forest, op), *args, check)
        if status != 0:
            raise SymbolicStopped(_STATUS.get(status, "budget"))
        return int(node)

    def _linear(self, expr: Linear) -> int:
        weights = np.zeros(len(self.order) + 1, dtype=np.int64)
        level_of = {p: k + 1 for k, p in enumerate(self.order)}
        for p, c in expr.terms:
            weights[level_of[p]] = c
        return self._call("linear", self.root, weights.tobytes(), -expr.constant)

    def _initial_node(self) -> int:
        assert self._initial is not None
        return self._singleton_of(self._initial)

    def _singleton(self, node: int) -> int:
        counts = self.forest.pick(node)
        return self._singleton_of(np.array([0, *reversed(counts)], dtype=np.int32))

    def _singleton_of(self, levels: npt.NDArray[np.int32]) -> int:
        weights = np.zeros(len(self.order) + 1, dtype=np.int64)
        node = self.root
        for k in range(1, len(self.order) + 1):      # root ∩ {m(level k) == value}
            weights[:] = 0
            weights[k] = 1
            node = self._call("linear", node, weights.tobytes(), int(levels[k]))
            weights[k] = -1
            node = self._call("linear", node, weights.tobytes(), -int(levels[k]))
        return node

    def _tables(self) -> _Tables:
        if "tables" not in self._memo or self._memo["tables"].made != self.forest.nodes:
            self._memo["tables"] = _Tables(self.forest)
        tables: _Tables = self._memo["tables"]
        return tables


class SymbolicStopped(PetriError):
    """An operation on a diagram ran out of budget (the message says which)."""


_STATUS = {1: "budget", 2: "memory", 3: "unbounded", 4: "interrupted", 5: "error"}


class _Checker:
    """The kernel's callback: stop when the budget is spent or Ctrl-C was pressed."""

    def __init__(self, budget: Budget | None) -> None:
        self.budget = budget
        self.interrupted = False

    def __call__(self, nodes: int) -> bool:
        del nodes
        return self.interrupted or (self.budget is not None and
                                    self.budget.exhausted() is not None)


def _checker(budget: Budget | None) -> _Checker:
    return _Checker(budget)


def _run(fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)`` on a thread with a deep stack (the diagrams recurse level by level),
    the calling thread waiting in short joins so that it still takes signals: Ctrl-C
    (KeyboardInterrupt here) tells the kernel to stop, through the callback (the last
    argument), and the kernel's answer, status INTERRUPTED, is returned."""
    box: dict[str, Any] = {}
    done = threading.Event()      # not Thread.is_alive: a join that Ctrl-C interrupts
                                  # can leave it False while the thread still runs

    def target() -> None:
        try:
            box["value"] = fn(*args)
        except BaseException as err:  # noqa: BLE001 - handed to the caller
            box["error"] = err
        finally:
            done.set()

    old = threading.stack_size(_STACK)
    try:
        worker = threading.Thread(target=target, name="petrikit-mdd", daemon=True)
        worker.start()
    finally:
        threading.stack_size(old)
    check = args[-1] if args and isinstance(args[-1], _Checker) else None
    while not done.is_set():
        try:
            done.wait(0.05)
        except KeyboardInterrupt:
            if check is None:
                raise
            check.interrupted = True
    worker.join()
    if "error" in box:
        raise box["error"]
    if check is not None and check.interrupted and box["value"][0] == 1:
        return (4, *box["value"][1:])
    return box["value"]


class _Tables:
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

    def counts(self, root: int) -> dict[int, Any]:
        """Markings under each node of ``root``'s diagram, exact (Python integers where
        int64 would not hold them)."""
        by_level, edges = self.reachable(root)
        exact = self._wide(root)
        below_count = np.ones(1, dtype=object if exact else np.int64)    # the terminal
        below_ids = np.array([1], dtype=np.int64)
        out: dict[int, Any] = {}
        for lv in range(1, len(by_level)):
            child, _value, parent, _ = edges[lv]
            got = below_count[np.searchsorted(below_ids, child)]
            total = np.zeros(len(by_level[lv]), dtype=got.dtype)
            np.add.at(total, parent, got)
            below_ids, below_count = by_level[lv], total
        out[root] = below_count[0]
        return out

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


# ------------------------------------------------------------------------ order


def _touched(net: Net) -> list[dict[int, list[int]]]:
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
    touched = _touched(net)
    rows = [t for t, entry in enumerate(touched) for _ in entry]
    cols = [p for entry in touched for p in entry]
    if n <= 2 or not rows:
        return list(range(n))
    inc = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(touched), n))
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


# ------------------------------------------------------------------------ build


ORDERS = ("force", "names", "definition")
"""The orders ``order="auto"`` tries, in turn: no one order suits every net (FORCE
takes Philosophers(10) in 328 nodes where the names' order needs 58,945, and
SharedMemory(15) in 344,118 where the names' order needs 25,064)."""

CEILINGS = (1 << 17, 1 << 20, 1 << 23)
"""The node ceilings of the rounds of ``order="auto"`` before the last, unlimited one."""


def symbolic_space(net: Net, *, budget: Budget | None = None,
                   order: str | Sequence[int] = "auto") -> SymbolicSpace:
    """Build the reachable set of a place/transition ``net`` by saturation.

    ``order`` (bottom level first): ``"auto"`` (default) tries the orders of
    :data:`ORDERS` in rounds of growing node ceilings (:data:`CEILINGS`, then the
    budget's), so that the order that suits the net finishes at about the cost of
    running it alone; ``"force"`` (:func:`force_order`), ``"names"``
    (:func:`names_order`), ``"definition"``, or a permutation of the place indices.
    The result is ``complete=False`` with the ``reason`` when the budget (deadline,
    memory: nodes at :data:`BYTES_PER_NODE` each, Ctrl-C) stops it.  A net with a place
    the state equation does not bound is refused (:class:`SymbolicError`), as is a
    colored net.
    """
    started = time.perf_counter()
    if not net.is_plain:
        raise SymbolicError("the symbolic engine takes place/transition nets; unfold a "
                            "colored net first (petrikit.analysis.unfolding.unfold)")
    _kernel()
    n = len(net.places)
    if n == 0:
        raise SymbolicError("the net has no place")
    m0 = [int(x) for x in net.initial_marking.counts.tolist()]
    _require_bounds(net, m0, budget)
    max_nodes = (1 << 31) - 2
    if budget is not None and budget.max_memory is not None:
        max_nodes = max(1024, min(max_nodes, int(budget.max_memory) // BYTES_PER_NODE))
    touched = _touched(net)
    if not isinstance(order, str):
        levels = [int(p) for p in order]
        if sorted(levels) != list(range(n)):
            raise SymbolicError("order must name every place index once")
        attempts = [(levels, max_nodes)]
    elif order in ORDERS:
        attempts = [(_named_order(net, order), max_nodes)]
    elif order == "auto":
        return _auto(net, touched, m0, budget, max_nodes, started)
    else:
        raise SymbolicError(f"no order {order!r}: use auto, {', '.join(ORDERS)} or a "
                            "permutation of the place indices")
    levels, ceiling = attempts[0]
    space = _attempt(net, levels, touched, m0, budget, ceiling)
    space.seconds = time.perf_counter() - started
    return space


def _auto(net: Net, touched: list[dict[int, list[int]]], m0: list[int],
          budget: Budget | None, max_nodes: int, started: float) -> SymbolicSpace:
    """``order="auto"``: the orders of :data:`ORDERS` in rounds of growing node ceilings;
    after each round the orders are tried by how far up the levels each came before its
    ceiling stopped it (the furthest first; ties keep :data:`ORDERS`' order); in the
    last round, with the budget's ceiling, the first to run has the rest of the budget."""
    candidates: list[list[int]] = []
    for name in ORDERS:
        levels = _named_order(net, name)
        if levels not in candidates:
            candidates.append(levels)
    space: SymbolicSpace | None = None
    for ceiling in [c for c in CEILINGS if c < max_nodes] + [max_nodes]:
        progress = []
        for k, levels in enumerate(candidates):
            space = _attempt(net, levels, touched, m0, budget, ceiling)
            if space.complete or space.reason != "memory" or ceiling == max_nodes:
                space.forest.limit(max_nodes)     # what is asked of it next has the budget's
                space.seconds = time.perf_counter() - started
                return space
            progress.append((-space._reached, k))
        candidates = [candidates[k] for _, k in sorted(progress)]
    raise AssertionError("unreachable")      # pragma: no cover


def _named_order(net: Net, name: str) -> list[int]:
    if name == "force":
        return force_order(net)
    if name == "names":
        return names_order(net)
    return list(range(len(net.places)))


def names_order(net: Net) -> list[int]:
    """The places sorted by the numbers in their names, then in definition order: the
    places of one process, cell or color (``Active[pId3]``, ``Pm3``, ``Think_3``)
    side by side, as a parameterized model's author numbered them."""
    import re

    def key(p: int) -> tuple[tuple[int, ...], int]:
        return tuple(int(x) for x in re.findall(r"\d+", net.places[p].name)[:4]), p

    return sorted(range(len(net.places)), key=key)


def _attempt(net: Net, levels: list[int], touched: list[dict[int, list[int]]],
             m0: list[int], budget: Budget | None, max_nodes: int) -> SymbolicSpace:
    """One saturation with the places in ``levels`` order and at most ``max_nodes``."""
    _mdd = _kernel()
    n = len(net.places)
    level_of = {p: k + 1 for k, p in enumerate(levels)}
    ptr, lev, pre, post, inh = [0], [], [], [], []
    free: list[int] = []
    event_of: dict[int, int] = {}
    transition_of: list[int] = []
    for t, entry in enumerate(touched):
        if not entry:
            free.append(t)
            continue
        event_of[t] = len(transition_of)
        transition_of.append(t)
        for p in sorted(entry, key=lambda q: -level_of[q]):
            lev.append(level_of[p])
            pre.append(entry[p][0])
            post.append(entry[p][1])
            inh.append(entry[p][2])
        ptr.append(len(lev))
    # the bounds only decide that the engine may start: it finds each place's counts
    # as it goes, and a count past MAX_LOCAL stops it (status UNBOUNDED), so a bound
    # that floating point got wrong could cost an answer, never falsify one
    cap = np.full(n + 1, MAX_LOCAL, dtype=np.int32)
    max_cache = MAX_CACHE
    if budget is not None and budget.max_memory is not None:
        max_cache = max(1 << 16, min(max_cache, int(budget.max_memory) // (4 * 24)))
    arr = [np.asarray(x, dtype=np.int32) for x in (ptr, lev, pre, post, inh)]
    forest = _mdd.Forest(cap, *arr, max_nodes, max_cache)
    initial = np.array([0, *(m0[p] for p in levels)], dtype=np.int32)
    if budget is not None and budget.exhausted() is not None:
        status, root, (bad_level, bad_value) = 1, 0, (0, 0)
    else:
        status, root, (bad_level, bad_value) = _run(forest.generate, initial,
                                                    _checker(budget))
    space = SymbolicSpace(net, levels, status == 0, "complete", 0.0, max(root, 0), forest,
                          budget)
    space._events = tuple(arr)
    space._free = free
    space._event_of = event_of
    space._transition_of = transition_of
    space._initial = initial
    space._reached = bad_level
    if status != 0:
        space.reason = _STATUS.get(status, "budget")
        if space.reason == "budget" and budget is not None:
            space.reason = budget.exhausted() or "budget"
        if status == 3:
            place = net.places[levels[bad_level - 1]].name
            space.reason = (f"place {place!r} would hold {bad_value:,} tokens, past the "
                            f"engine's {MAX_LOCAL:,}")
    return space


def _require_bounds(net: Net, m0: list[int], budget: Budget | None) -> None:
    """Refuse a net with a place that neither a positive weighting of the places
    (structural boundedness) nor the state equation bounds, or whose bound is past
    :data:`MAX_LOCAL`: saturation would never end on it."""
    from petrikit.analysis.structural import state_equation_bounds, structural_boundedness

    found = structural_boundedness(net, budget)
    bounds: Sequence[int | None] = found.bounds if found.bounded and found.bounds is not None \
        else state_equation_bounds(net, budget=budget)
    for p, b in enumerate(bounds):
        if b is None:
            raise SymbolicError(f"place {net.places[p].name!r} has no bound from the state "
                                "equation: the net may be unbounded, and this engine needs "
                                "every place bounded")
        if max(b, m0[p]) > MAX_LOCAL:
            raise SymbolicError(f"place {net.places[p].name!r} may hold {b:,} tokens, more "
                                f"than this engine's {MAX_LOCAL:,}")


def _kernel() -> Any:
    try:
        from petrikit.analysis import _mdd  # type: ignore[attr-defined]
    except ImportError as err:      # pragma: no cover - the wheels ship the kernel
        raise SymbolicError("the symbolic engine's C kernel (petrikit.analysis._mdd) is "
                            "not built: run `python setup.py build_ext --inplace`") from err
    return _mdd
