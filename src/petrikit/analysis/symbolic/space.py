"""A reachable set as a decision diagram, and what is asked of it: counts, sets of
markings, state formulas, CTL fixpoints, traces.  Built by
:func:`petrikit.analysis.symbolic.symbolic_space`."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.analysis.budget import Budget
from petrikit.analysis.symbolic.tables import Tables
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

__all__ = ["SymbolicError", "SymbolicSpace", "SymbolicStopped"]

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
        return self._tables().count(node)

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

    def initial_marking(self) -> int:
        """The diagram of the initial marking alone."""
        return self._initial_node()

    def reversible(self) -> bool:
        """Whether the initial marking can be reached again from every reachable one."""
        return self.reaching(self._initial_node()) == self.root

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
        held = {self.order[k]: int(v) for k, v in enumerate(reversed(counts)) if v}
        return {self.net.places[p].name: held[p] for p in sorted(held)}

    def contains(self, marking: Sequence[int]) -> bool:
        """Whether the marking (token count per place, net order) is reachable."""
        levels = np.zeros(len(self.order) + 1, dtype=np.int32)
        for k, p in enumerate(self.order):
            levels[k + 1] = int(marking[p])
        return bool(self.forest.contains(self.root, levels))

    def trace_end(self, node: int) -> int:
        """The one marking (a diagram) the last :meth:`trace_to` ended in, else one
        marking of ``node``."""
        end = self._memo.get("trace_end")
        return int(end) if end else self._singleton(node)

    def trace_within(self, node: int, budget: Budget | None) -> list[str] | None:
        """:meth:`trace_to` under ``budget`` (a share of the caller's: the breadth-first
        layers of an irregular space can cost more than the whole reachable set); None
        when it runs out."""
        kept = self.budget
        self.budget = budget
        try:
            return self.trace_to(node)
        except SymbolicStopped:
            return None
        finally:
            self.budget = kept

    def trace_to(self, node: int) -> list[str] | None:
        """The names of a shortest firing sequence from the initial marking to a
        marking of ``node``, found by breadth-first images (kept one layer each) and
        walked back; None when ``node`` holds no reachable marking or the budget ran out."""
        if not self.complete or self._call("intersect", node, self.root) == 0:
            return None
        layers = [self._initial_node()]
        seen = layers[0]
        while self._call("intersect", layers[-1], node) == 0:
            frontier = self._call("minus", self._call("post", layers[-1]), seen)
            if frontier == 0:
                return None
            seen = self._call("union", seen, frontier)
            layers.append(frontier)
        # walk back: a marking of the last layer, and a predecessor in each layer before
        target = self._singleton(self._call("intersect", layers[-1], node))
        self._memo["trace_end"] = target
        names: list[str] = []
        for depth in range(len(layers) - 1, 0, -1):
            status, before, (event, _) = _run(self.forest.predecessor, self._singleton(target),
                                              layers[depth - 1], _checker(self.budget))
            if status != 0:
                raise SymbolicStopped(_STATUS.get(status, "budget"))
            if event < 0:     # pragma: no cover - every marking of a layer has a predecessor
                raise AssertionError("a breadth-first layer without a predecessor")
            names.append(self.net.transitions[self._transition_of[event]].name)
            target = int(before)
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
        """The diagram of the one marking ``levels`` (count per level), if reachable."""
        status, node, _ = self.forest.single(np.ascontiguousarray(levels, dtype=np.int32))
        if status != 0:
            raise SymbolicStopped(_STATUS.get(status, "budget"))
        return self._call("intersect", int(node), self.root)

    def _tables(self) -> Tables:
        if "tables" not in self._memo or self._memo["tables"].made != self.forest.nodes:
            self._memo["tables"] = Tables(self.forest)
        tables: Tables = self._memo["tables"]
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


