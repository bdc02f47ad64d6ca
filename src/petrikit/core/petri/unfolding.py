"""Unfolding: a colored net with finite color sets as the place/transition net it is.

Place ``p`` of color set ``C`` becomes one place ``p[c]`` per member ``c`` of ``C``
(plain places stay as they are), and each binding of a transition's variables that its
guard allows becomes one transition ``t[x=a, y=1]``, with the arcs its inscriptions
give under that binding.  The P/T net then runs on the C kernels: the state space, the
token game and every P/T analysis.  :class:`Unfolding` keeps the name map both ways,
so results read in the colored net's terms (markings as multisets, firings as
transitions with bindings).

Bindings are enumerated variable by variable, each over the members of the color set
its input pattern reads, and the guard's conjuncts are checked as soon as their
variables are bound, so a guard like ``x != y and y == succ(x)`` prunes while the
bindings are made, not after the whole product.  A binding whose input values lie
outside their places' color sets can never be enabled and makes no transition.

>>> from petrikit.dsl import parse_net
>>> net = parse_net('''
... colorset C = enum { a, b }
... place p : C = a ++ b
... place q : C
... transition t when x != b : p(x) -> q(x)
... ''')
>>> u = unfold(net)          # q[b] can never be marked: it is left out
>>> u.net.place_names, u.net.transition_names, u.pruned_places
(('p[a]', 'p[b]', 'q[a]'), ('t[x=a]',), 1)
>>> unfold(net, prune=False).net.place_names
('p[a]', 'p[b]', 'q[a]', 'q[b]')
>>> u.colored_marking(u.net.initial_marking)
Marking({p: {'a': 1, 'b': 1}})
"""

from __future__ import annotations

import bisect
import dataclasses
import gc
import math
import operator
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.core.limits import machine_bytes
from petrikit.core.petri.colorflow import Budget, Flow, possible_colors
from petrikit.core.petri.colors import (
    UNIT,
    ColorSet,
    IntColors,
    Multiset,
    ProductColors,
    sort_key,
)
from petrikit.core.petri.expr import (
    BinOp,
    Const,
    Evaluator,
    Name,
    Node,
    TupleExpr,
    compile_expression,
    format_value,
)
from petrikit.core.petri.marking import MAX_TOKENS, Marking
from petrikit.core.petri.net import Net, Place, Transition, Trigger
from petrikit.core.petri.plain_parts import PlainParts, merge_rows
from petrikit.core.petri.semantics import Binding
from petrikit.core.petri.unfold_vector import VectorBlock, vector_bindings
from petrikit.errors import EvaluationError, UnfoldError

__all__ = ["DEFAULT_MAX_TRANSITIONS", "UnfoldError", "Unfolding", "finite_unfolding",
           "resolve", "unfold"]


DEFAULT_MAX_TRANSITIONS = 500_000
"""The least cap :func:`unfold` puts on its transitions when ``max_transitions=`` is not
given (it is otherwise a memory budget: see :func:`transition_cap`)."""

BYTES_PER_TRANSITION = 2_000
"""An unfolded transition takes some 3 us and a few hundred bytes as rows, and about
2 kB once its objects are asked for (see ``plain_parts``)."""


def transition_cap(budget: Budget | None) -> int:
    """The most transitions an unfolding may make without ``max_transitions=``: the
    budget's memory ceiling, else a quarter of this machine's memory, at
    :data:`BYTES_PER_TRANSITION` each (never fewer than DEFAULT_MAX_TRANSITIONS)."""
    ceiling = getattr(budget, "max_memory", None)
    if ceiling is None:
        machine = machine_bytes()
        ceiling = (DEFAULT_MAX_TRANSITIONS * BYTES_PER_TRANSITION if machine is None
                   else machine // 4)
    return max(DEFAULT_MAX_TRANSITIONS, int(ceiling) // BYTES_PER_TRANSITION)


@dataclass(frozen=True, eq=False)
class Unfolding:
    """A colored net, its unfolding, and the name map between them."""

    colored: Net
    net: Net
    places: tuple[tuple[int, Any], ...]        # per unfolded place: (colored place, value)
    origin: npt.NDArray[np.int64]              # per unfolded transition: the colored one
    # (first unfolded transition, the bindings from there): a Binding is made when asked
    # for, since most analyses never ask
    _found: tuple[tuple[int, VectorBlock | list[Binding]], ...] = \
        dataclasses.field(repr=False, default=())
    # candidate bindings left out because an input color can never be there
    # (:mod:`petrikit.core.petri.colorflow`); None: that analysis did not run
    pruned: int | None = None
    pruned_places: int | None = None          # colors left out the same way

    def binding(self, transition: int) -> Binding:
        """The binding that unfolded transition ``transition`` stands for."""
        if not 0 <= transition < len(self.origin):
            raise IndexError(f"the unfolding has no transition {transition}")
        k = bisect.bisect_right(self._starts, transition) - 1
        first, found = self._found[k]
        if isinstance(found, list):
            return found[transition - first]
        return found.binding(transition - first)

    @cached_property
    def _starts(self) -> list[int]:
        return [first for first, _ in self._found]

    @cached_property
    def transitions(self) -> tuple[tuple[int, Binding], ...]:
        """Per unfolded transition: (colored transition, binding)."""
        return tuple((t, self.binding(i)) for i, t in enumerate(self.origin.tolist()))

    def places_of(self, place: str) -> list[int]:
        """The unfolded places of a colored place, in color order."""
        return list(self._groups[0][self.colored.place_index(place)])

    def transitions_of(self, transition: str) -> list[int]:
        """The unfolded transitions of a colored transition (one per binding)."""
        return list(self._groups[1][self.colored.transition_index(transition)])

    @property
    def place_groups(self) -> list[list[int]]:
        """Per colored place, in definition order, its unfolded places (do not change)."""
        return self._groups[0]

    @property
    def transition_groups(self) -> list[list[int]]:
        """Per colored transition, in definition order, its unfolded ones (do not change)."""
        return self._groups[1]

    @cached_property
    def _groups(self) -> tuple[list[list[int]], list[list[int]]]:
        """Per colored place and per colored transition, its unfolded ones (built once:
        the MCC's examinations and every query name ask for them)."""
        places: list[list[int]] = [[] for _ in self.colored.places]
        for i, (p, _v) in enumerate(self.places):
            places[p].append(i)
        transitions: list[list[int]] = [[] for _ in self.colored.transitions]
        for i, t in enumerate(self.origin.tolist()):
            transitions[t].append(i)
        return places, transitions

    def colored_marking(self, marking: Marking | Any) -> Marking:
        """A marking of the unfolding (or its counts) as a marking of the colored net."""
        counts = marking.counts if isinstance(marking, Marking) else marking
        plain = [0] * len(self.colored.places)
        values: dict[int, dict[Any, int]] = {}
        for (p, value), n in zip(self.places, list(counts), strict=True):
            if not n:
                continue
            if self.colored.places[p].is_plain:
                plain[p] += int(n)
            else:
                values.setdefault(p, {})[value] = int(n)
        return self.colored.marking({
            place.name: (values.get(i, {}) if not place.is_plain else plain[i])
            for i, place in enumerate(self.colored.places)})

    def colored_firing(self, transition: int) -> tuple[str, Binding]:
        """An unfolded transition as the colored transition and binding it stands for."""
        return (self.colored.transitions[int(self.origin[transition])].name,
                self.binding(transition))


MAX_PLACES = 2_000_000
"""Unfolded places beyond which :func:`unfold` stops before listing any: a place per
color of every colored place."""

MAX_TRIES_PER_TRANSITION = 100
MIN_TRIES = 10_000_000
"""The binding search tries at most this many bindings per allowed transition (and at
least MIN_TRIES in all) before it gives up."""


def unfold(net: Net, *, max_transitions: int | None = None,
           budget: Budget | None = None, prune: bool = True) -> Unfolding:
    """The place/transition net of a colored net with finite color sets (module docs).

    With ``prune`` (the default), only the bindings whose input colors can ever be
    there are listed (:mod:`petrikit.core.petri.colorflow`): the reachable markings
    and firings are those of the whole unfolding, and ``Unfolding.pruned`` says how
    many candidate bindings were left out.  ``prune=False`` lists every binding the
    guards allow.

    Raises
    ------
    UnfoldError
        A colored place with an infinite color set, a transition bound by event
        fields, a token outside its color set, more than ``max_transitions``
        (default: as many as the memory allows, :func:`transition_cap`), or the
        ``budget`` (polled every 4,096 transitions) spent.
    """
    # hundreds of thousands of small acyclic objects: the cycle collector would scan the
    # growing heap again and again for nothing (a third of the time)
    collecting = gc.isenabled()
    gc.disable()
    try:
        most = max_transitions if max_transitions is not None else transition_cap(budget)
        return _unfold(net, most, budget, prune)
    finally:
        if collecting:
            gc.enable()


def _unfold(net: Net, max_transitions: int, budget: Budget | None, prune: bool) -> Unfolding:
    _finite(net)
    flow = _flow(net, budget, max_transitions) if prune and not net.is_plain else None
    places, names, counts, dropped = _unfold_places(net, flow)
    index = {key: i for i, key in enumerate(places)}
    new_places = [Place(name, UNIT, count) for name, count in zip(names, counts, strict=True)]
    made = _Made(net, max_transitions, budget)
    locate = _Locate(net, index)
    pruned = 0
    for ct in net.compiled:
        if flow is not None and any(not flow.colors[p] for p, _w in ct.inputs_plain):
            continue                    # a plain input place that is never marked
        inhibitors = _unfolded_inhibitors(net, ct.inhibitors, index)
        # a binding that takes a color no firing can put there finds no unfolded place
        # for it, and is left out like one outside the color set
        for found in _bindings(net, ct.index, index, locate, made, flow):
            if isinstance(found, VectorBlock):
                made.block(ct.index, found, inhibitors)
            else:
                made.row(ct.index, *found, inhibitors)
        if flow is not None:
            pruned += _narrowed(net, ct.index, flow)
    parts = made.parts()
    _named_once(net, names, parts.names)
    unfolded = Net.from_rows(f"{net.name}_unfolded", tuple(new_places), parts)
    return Unfolding(net, unfolded, tuple(places), made.origin(), tuple(made.found),
                     pruned=None if flow is None else pruned,
                     pruned_places=None if flow is None else dropped)


QUICK_FLOW_STEPS = 20_000
"""Bindings the colors' fixed point may try before an unfolding that can be made whole
is made whole instead: the fixed point costs about 12 us a binding in Python, the
whole unfolding about 3 us a transition, so where most bindings can fire, pruning
would only slow it down."""


def _flow(net: Net, budget: Budget | None, most: int) -> Flow | None:
    """The possible colors, or None to unfold everything: a quick fixed point first;
    if it does not finish, the whole unfolding when it is small enough to make (no
    more colors than MAX_PLACES, candidate bindings within ``most``), else the fixed
    point again with its full allowance (the only way such a net unfolds at all)."""
    quick = possible_colors(net, budget, max_steps=QUICK_FLOW_STEPS)
    if quick is not None:
        return quick
    colors = sum(p.color.cardinality() or 0 for p in net.places if not p.is_plain)
    candidates = 0
    for ct in net.compiled:
        product = math.prod(_sizes(net, ct.index).values())
        candidates += product * math.prod(len(values) for _var, values in ct.chosen)
    if colors <= MAX_PLACES and candidates <= most:
        return None
    return possible_colors(net, budget)


def _narrowed(net: Net, index: int, flow: Flow) -> int:
    """Candidate bindings the possible colors took out of the variables' domains (the
    product of the domains' sizes before, less the product after)."""
    sizes = _sizes(net, index)
    after = _domains(net, index, flow)
    return math.prod(sizes.values()) - math.prod(len(after.get(v, ())) for v in sizes)


def _sizes(net: Net, index: int) -> dict[str, int]:
    """Each input-bound variable's number of values, without listing them."""
    return {var: size for var, color in variable_colors(net, index).items()
            if (size := color.cardinality()) is not None}


def variable_colors(net: Net, index: int) -> dict[str, ColorSet]:
    """The color set each variable of transition ``index`` takes its values from, as
    the first input pattern that reads it says (a tuple's component for a variable
    inside a tuple); chosen variables (``Transition.chooses``) are not included."""
    out: dict[str, ColorSet] = {}

    def visit(pattern: Node, color: ColorSet) -> None:
        if isinstance(pattern, Name):
            out.setdefault(pattern.id, color)
        elif isinstance(pattern, TupleExpr) and isinstance(color, ProductColors) \
                and len(pattern.items) == len(color.components):
            for item, component in zip(pattern.items, color.components, strict=True):
                visit(item, component)

    for p, _weight, terms, _where in net.compiled[index].inputs_colored:
        for term in terms:
            visit(term.pattern, net.places[p].color)
    return out


def _named_once(net: Net, places: list[str], transitions: tuple[str, ...]) -> None:
    if len(set(places).union(transitions)) == len(places) + len(transitions):
        return
    seen: set[str] = set()
    for name in (*places, *transitions):
        if name in seen:
            raise UnfoldError(f"the unfolding of {net.name!r} would name two elements "
                              f"{name!r}")
        seen.add(name)


class _Made:
    """The unfolded transitions as they are found: compressed-row entries, names, kinds
    and, per colored transition, where its bindings are kept (a Binding is made when
    asked for)."""

    def __init__(self, net: Net, most: int, budget: Budget | None) -> None:
        self.net, self.most, self.budget = net, most, budget
        self.count = 0
        self.steps = 0
        self.names: list[str] = []
        self.kind_of: list[Any] = []                   # int arrays and ints
        self.kinds: list[Transition] = []
        self.kind_at: dict[tuple[int, float | None], int] = {}
        self.entries: dict[str, list[tuple[Any, Any, Any]]] = {
            "input": [], "output": [], "inhibitor": []}
        self.loose: dict[str, tuple[list[int], list[int], list[int]]] = {
            kind: ([], [], []) for kind in self.entries}
        # (first unfolded transition, its bindings): a block, or bindings one by one
        self.found: list[tuple[int, VectorBlock | list[Binding]]] = []
        self.origins: list[tuple[int, int]] = []       # (colored transition, how many)
        self.labels: dict[int, dict[tuple[str, Any], str]] = {}

    def tried(self) -> None:
        """One more step of the binding search: a guard that rejects almost every
        binding makes no transitions, so the budget is polled here too, and the search
        is bounded whatever the budget (a few seconds of work per million steps)."""
        self.steps += 1
        if self.steps & 2047:
            return
        if self.steps > max(self.most * MAX_TRIES_PER_TRANSITION, MIN_TRIES):
            raise UnfoldError(f"the unfolding of {self.net.name!r} tried {self.steps:,} "
                              "bindings; the guards reject nearly all of them (the colored "
                              "engine explores from the marking instead)")
        if self.budget is not None:
            spent = self.budget.exhausted()
            if spent:
                raise UnfoldError(f"the unfolding of {self.net.name!r} stopped after trying "
                                  f"{self.steps:,} bindings: {spent}")

    def _grow(self, n: int) -> int:
        first = self.count
        if first + n > self.most:
            raise UnfoldError(f"the unfolding of {self.net.name!r} has more than "
                              f"{self.most:,} transitions (max_transitions=; about "
                              f"{self.most * BYTES_PER_TRANSITION / 2**30:.1f} GiB)")
        if self.budget is not None and (n > 4096 or not first & 4095 or
                                        (first + n) >> 12 != first >> 12):
            spent = self.budget.exhausted()
            if spent:
                raise UnfoldError(f"the unfolding of {self.net.name!r} stopped after "
                                  f"{first:,} transitions: {spent}")
        self.count += n
        return first

    def _kind(self, t: int, delay: float | None) -> int:
        k = self.kind_at.get((t, delay))
        if k is None:
            colored = self.net.transitions[t]
            trigger = colored.trigger if delay is None else Trigger("after", Const(delay))
            k = self.kind_at[t, delay] = len(self.kinds)
            self.kinds.append(Transition(colored.name, None, trigger, colored.priority,
                                         colored.annotations))
        return k

    def _origin(self, t: int, n: int) -> None:
        if self.origins and self.origins[-1][0] == t:
            self.origins[-1] = (t, self.origins[-1][1] + n)
        else:
            self.origins.append((t, n))

    def block(self, t: int, block: VectorBlock, inhibitors: list[tuple[int, int]]) -> None:
        n = len(block)
        first = self._grow(n)
        owner = np.arange(first, first + n, dtype=np.int64)

        def every(p: int) -> npt.NDArray[np.int64]:
            return np.full(n, p, dtype=np.int64)

        for kind, columns in (("input", block.inputs), ("output", block.outputs),
                              ("inhibitor", [(every(p), w) for p, w in inhibitors])):
            self.entries[kind].extend((owner, places, every(w)) for places, w in columns)
        self.names.extend(block.names(self.net.transitions[t].name, _show))
        self.kind_of.append(np.full(n, self._kind(t, None), dtype=np.int64))
        self.found.append((first, block))
        self._origin(t, n)

    def row(self, t: int, binding: Binding, inputs: dict[int, int], outputs: dict[int, int],
            delay: float | None, inhibitors: list[tuple[int, int]]) -> None:
        first = self._grow(1)
        name = _transition_name(self.net.transitions[t].name, binding,
                                self.labels.setdefault(t, {}))
        for kind, arcs in (("input", inputs.items()), ("output", outputs.items()),
                           ("inhibitor", inhibitors)):
            owner, place, weight = self.loose[kind]
            for p, w in arcs:
                if w > MAX_TOKENS:
                    _too_heavy(name, w)
                owner.append(first)
                place.append(p)
                weight.append(w)
        self.names.append(name)
        self.kind_of.append(self._kind(t, delay))
        last = self.found[-1][1] if self.found else None
        if isinstance(last, list):
            last.append(binding)
        else:
            self.found.append((first, [binding]))
        self._origin(t, 1)

    def parts(self) -> PlainParts:
        n = self.count
        rows: list[npt.NDArray[np.int64]] = []
        for kind in ("input", "output", "inhibitor"):
            chunks = [*self.entries[kind], tuple(np.array(xs, dtype=np.int64)
                                                 for xs in self.loose[kind])]
            rows.extend(merge_rows(n, *(np.concatenate([c[i] for c in chunks])
                                        for i in range(3))))
        kind_of = np.concatenate([np.atleast_1d(np.asarray(k, dtype=np.int64))
                                  for k in self.kind_of]) if self.kind_of else \
            np.zeros(0, dtype=np.int64)
        return PlainParts(tuple(self.names), kind_of, tuple(self.kinds), *rows)

    def origin(self) -> npt.NDArray[np.int64]:
        return np.repeat(np.array([t for t, _ in self.origins], dtype=np.int64),
                         [n for _, n in self.origins])


def _too_heavy(name: str, weight: int) -> None:
    raise UnfoldError(f"transition {name!r}: weight {weight} is more than 2**63 - 1")


def _unfolded_inhibitors(net: Net, inhibitors: tuple[tuple[int, int], ...],
                         index: dict[tuple[int, Any], int]) -> list[tuple[int, int]]:
    """(unfolded place, weight): an inhibitor arc from a plain place stays; from a
    colored place, "empty" is every color empty, while a threshold above 1 on the sum
    of colors has no P/T arc."""
    out: list[tuple[int, int]] = []
    for p, w in inhibitors:
        keys = [key for key in index if key[0] == p]
        if len(keys) > 1 and w > 1:
            raise UnfoldError(f"the inhibitor arc of weight {w} from colored place "
                              f"{net.places[p].name!r} limits the sum over its colors, which "
                              "no place/transition arc can say")
        out.extend((index[key], w) for key in keys)
    return out


def resolve(net: Net, unfolding: Unfolding | None, kind: str, name: str) -> list[int] | None:
    """What a name in a query or property file stands for in the analysed ``net``: its
    index, or, for a colored net answered on its ``unfolding``, all of its unfolded
    places or transitions.  None when there is no such place or transition."""
    named = unfolding.colored if unfolding is not None else net
    if kind == "place":
        if not named.has_place(name):
            return None
        return unfolding.places_of(name) if unfolding is not None else [net.place_index(name)]
    if not named.has_transition(name):
        return None
    return unfolding.transitions_of(name) if unfolding is not None else \
        [net.transition_index(name)]


def finite_unfolding(net: Net, *, budget: Budget | None = None) -> Unfolding | None:
    """The unfolding of a colored net when it has one (finite color sets, no event
    fields, within the budget); None for a plain net or when the colored engine must
    run (it then meets, at the same firing, any error the unfolding found)."""
    if net.is_plain:
        return None
    # a third of the time: when the unfolding cannot be made, the colored engine still
    # needs time to explore from the marking
    full: Any = budget          # the analysis Budget has slice() and remaining() too
    share = full.slice(1 / 3) if full is not None and hasattr(full, "slice") and \
        full.remaining() is not None else budget
    try:
        return unfold(net, budget=share)
    except UnfoldError:
        return None


# ---------------------------------------------------------------- places


def _finite(net: Net) -> None:
    for place in net.places:
        if not place.is_plain and place.color.cardinality() is None:
            raise UnfoldError(f"place {place.name!r} has the infinite color set "
                              f"{place.color.describe()}: only finite color sets unfold")


def _unfold_places(net: Net, flow: Flow | None = None
                   ) -> tuple[list[tuple[int, Any]], list[str], list[int], int]:
    """Per unfolded place: (colored place, value), its name and its initial tokens; and
    how many colors ``flow`` left out (those no firing can put there)."""
    keys: list[tuple[int, Any]] = []
    names: list[str] = []
    counts: list[int] = []
    m0 = net.initial_marking
    total = 0
    for i, place in enumerate(net.places):
        size = 1 if place.is_plain else place.color.cardinality()
        assert size is not None             # _finite refused infinite sets
        if flow is not None and not place.is_plain:
            size = len(flow.colors[i])
        total += size
        if total > MAX_PLACES:
            raise UnfoldError(f"the unfolding of {net.name!r} would have more than "
                              f"{MAX_PLACES:,} places (place {place.name!r} has "
                              f"{size:,} colors)")
    dropped = 0
    for i, place in enumerate(net.places):
        if place.is_plain:
            keys.append((i, None))
            names.append(place.name)
            counts.append(int(m0.counts[i]))
            continue
        if flow is not None:
            # the colors that can be there, in the color set's order, without listing
            # the set (a range of 10**9 integers of which a few are ever used)
            members = tuple(sorted(flow.colors[i], key=sort_key))
            dropped += (place.color.cardinality() or 0) - len(members)
        else:
            listed = place.color.values()
            assert listed is not None       # _finite refused infinite sets
            members = listed
        keys.extend((i, v) for v in members)
        names.extend([f"{place.name}[{_show(v)}]" for v in members])
        held = m0.colored[i]
        tokens = held.as_dict() if held is not None else {}
        counts.extend([tokens.get(v, 0) for v in members])
    return keys, names, counts, dropped


def _show(value: Any) -> str:
    kind = type(value)
    if kind is int:
        return str(value)                  # (format_value's own first case, made short)
    if kind is str and value.isidentifier():
        return str(value)                  # enum members read as they are written
    if kind is tuple:
        return ", ".join(map(_show, value))
    return format_value(value)


def _transition_name(name: str, binding: Binding,
                     labels: dict[tuple[str, Any], str] | None = None) -> str:
    """``t[x=a, y=1]``; ``labels`` keeps each ``x=a`` once made (names are most of what
    an unfolding of many bindings spends outside the binding search).  One ``labels``
    per transition: there each variable has one color set, so ``True`` and ``1`` (one
    dict key) never meet."""
    if not binding:
        return name
    if labels is None:
        labels = {}
    parts = []
    for item in binding._items:             # (the Mapping view looks keys up one by one)
        label = labels.get(item)
        if label is None:
            label = labels[item] = f"{item[0]}={_show(item[1])}"
        parts.append(label)
    return f"{name}[{', '.join(parts)}]"


# ---------------------------------------------------------------- bindings


def _bindings(net: Net, index: int, places: dict[tuple[int, Any], int], locate: _Locate,
              made: _Made | None = None, flow: Flow | None = None) -> Iterator[VectorBlock |
                            tuple[Binding, dict[int, int], dict[int, int], float | None]]:
    """Each binding of transition ``index`` its guard allows, with its input and output
    arcs (unfolded place -> weight) and, for a timed transition, its delay; or all of
    them at once, as a block the numpy search made."""
    ct = net.compiled[index]
    t = net.transitions[index]
    if ct.fields:
        raise UnfoldError(f"transition {t.name!r} binds the event fields "
                          f"{', '.join(ct.fields)}: their values come from outside the net")
    domains = _domains(net, index, flow)
    order = [v for v in ct.variables if v in domains]
    missing = [v for v in ct.variables if v not in domains]
    if missing:
        raise UnfoldError(f"transition {t.name!r}: no input pattern reads variable "
                          f"{missing[0]!r} from a finite color set")
    checks = _guard_steps(net, t.guard, order)
    constants = net.derived(_net_constants)

    def search(i: int, env: dict[str, Any]) -> Iterator[dict[str, Any]]:
        if made is not None:
            made.tried()
        for check in checks[i]:
            try:
                ok = check(env)
            except EvaluationError as err:
                raise UnfoldError(f"transition {t.name!r} guard: {err}") from None
            if ok is not True:
                return
        if i == len(order):
            yield env
            return
        var = order[i]
        for value in domains[var]:
            yield from search(i + 1, {**env, var: value})

    delay_of = compile_expression(t.trigger.delay, constants) \
        if t.trigger.kind == "after" and t.trigger.delay is not None else None
    terms = _input_terms(net, index, places)
    if delay_of is None:        # most transitions: the whole search at once, in numpy
        found = vector_bindings(net, index, net.arcs_of(index), order, domains, locate.find)
        if found is not None:
            block = _with_plain_arcs(found, terms)
            # weights that could add up past 2**63 - 1: the search below says where
            if all(sum(w for _, w in side) <= MAX_TOKENS
                   for side in (block.inputs, block.outputs)):
                yield block
                return
    for env in search(0, {}):
        arcs = _arcs(net, index, env, terms, locate)
        if arcs is None:
            continue
        delay = None
        if delay_of is not None and ct.variables:
            delay = float(delay_of(env))
        yield Binding(env), arcs[0], arcs[1], delay


def _with_plain_arcs(block: VectorBlock, terms: _Terms) -> VectorBlock:
    n = len(block)
    return dataclasses.replace(
        block,
        inputs=[*block.inputs, *((np.full(n, p, dtype=np.int64), w) for p, w in terms.plain_in)],
        outputs=[*block.outputs,
                 *((np.full(n, p, dtype=np.int64), w) for p, w in terms.plain_out)])


def _net_constants(net: Net) -> dict[str, Any]:
    return dict(net.constants)


def _domains(net: Net, index: int, flow: Flow | None = None) -> dict[str, tuple[Any, ...]]:
    """Each variable's values: the members of the color set its input pattern reads
    (with ``flow``, only those that can be there)."""
    ct = net.compiled[index]
    out: dict[str, tuple[Any, ...]] = {}
    for p, _weight, terms, _where in ct.inputs_colored:
        color = net.places[p].color
        size = color.cardinality() if flow is None else len(flow.colors[p])
        if size is not None and size > MAX_PLACES:
            raise UnfoldError(f"transition {net.transitions[index].name!r} reads "
                              f"{color.describe()}, of {size:,} colors: too many to unfold")
        for term in terms:
            _pattern_domains(term.pattern, color, out,
                             None if flow is None else flow.colors[p])
    for var, values in ct.chosen:
        out[var] = values
    return out


def _pattern_domains(pattern: Node, color: ColorSet, out: dict[str, tuple[Any, ...]],
                     seen: Iterable[Any] | None = None) -> None:
    """The domain of each variable in ``pattern`` (a place of ``color``); with ``seen``,
    the colors that can be there, only the values they have in the variable's spot."""
    if isinstance(pattern, Name):
        if pattern.id in out:
            return
        values = color.values() if seen is None else \
            tuple(sorted(set(seen), key=sort_key))     # the set's order, never listed
        if values is not None:
            out[pattern.id] = values
    elif isinstance(pattern, TupleExpr) and isinstance(color, ProductColors) \
            and len(pattern.items) == len(color.components):
        spots: list[set[Any] | None] = [None] * len(pattern.items)
        if seen is not None:
            spots = [set() for _ in pattern.items]
            for value in seen:
                for k, part in enumerate(value):
                    spots[k].add(part)       # type: ignore[union-attr]
        for item, component, spot in zip(pattern.items, color.components, spots,
                                         strict=True):
            _pattern_domains(item, component, out, spot)


def _conjuncts(node: Node | None) -> list[Node]:
    if node is None:
        return []
    if isinstance(node, BinOp) and node.op == "and":
        return _conjuncts(node.left) + _conjuncts(node.right)
    return [node]


def _guard_steps(net: Net, guard: Node | None, order: list[str]) -> list[list[Evaluator]]:
    """Per depth of the search, the guard conjuncts whose variables are all bound there."""
    constants = net.derived(_net_constants)
    steps: list[list[Evaluator]] = [[] for _ in range(len(order) + 1)]
    position = {v: i + 1 for i, v in enumerate(order)}
    for part in _conjuncts(guard):
        needed = [position[n] for n in part.free_names() if n in position]
        steps[max(needed, default=0)].append(compile_expression(part, constants))
    return steps


@dataclass(frozen=True)
class _Side:
    """One colored arc term of a transition, ready for every binding: the place, how many
    (a whole number, or an evaluator when it depends on the binding), and the value."""

    place: int
    count: int | Evaluator
    value: Evaluator
    where: str


@dataclass(frozen=True)
class _Terms:
    """A transition's colored terms and plain arcs, compiled once."""

    inputs: tuple[_Side, ...]
    outputs: tuple[_Side, ...]
    plain_in: tuple[tuple[int, int], ...]       # (unfolded place, weight)
    plain_out: tuple[tuple[int, int], ...]


def _getter(node: Node, constants: dict[str, Any]) -> Evaluator:
    """An evaluator, as a plain item lookup when the node is a variable or a tuple of
    variables (most inscriptions are): several times cheaper than the general one."""
    if isinstance(node, Name) and node.id not in constants:
        return operator.itemgetter(node.id)
    if isinstance(node, TupleExpr) and len(node.items) > 1:
        names = [i.id for i in node.items if isinstance(i, Name) and i.id not in constants]
        if len(names) == len(node.items):
            return operator.itemgetter(*names)
    return compile_expression(node, constants)


def _input_terms(net: Net, index: int, places: dict[tuple[int, Any], int]) -> _Terms:
    from petrikit.core.petri._compiled import _input_terms as split

    ct = net.compiled[index]
    t = net.transitions[index]
    constants = net.derived(_net_constants)
    inputs, outputs = [], []
    for a in net.arcs_of(index):
        if a.inscription is None or a.kind == "inhibitor":
            continue
        p = net.place_index(a.place)
        where = f"transition {t.name!r}, {a}"
        if a.kind == "output":
            outputs.append(_Side(p, a.weight, _getter(a.inscription, constants), where))
            continue
        for count, pattern in split(a.inscription, constants):
            n: int | Evaluator = count.value * a.weight if isinstance(count, Const) and \
                type(count.value) is int else compile_expression(count, constants)
            if not isinstance(n, int):
                weight = a.weight
                n = (lambda env, c=n, w=weight: c(env) * w)
            inputs.append(_Side(p, n, _getter(pattern, constants), where))
    return _Terms(tuple(inputs), tuple(outputs),
                  tuple((places[p, None], w) for p, w in ct.inputs_plain),
                  tuple((places[p, None], w) for p, w in ct.outputs_plain))


class _Locate:
    """Where a token value of a colored place is in the unfolding.  A dict lookup, checked
    against the value's exact types (``True == 1`` and ``1.0 == 1`` as dict keys), with
    the color set's own test for anything else."""

    def __init__(self, net: Net, places: dict[tuple[int, Any], int]) -> None:
        self.net = net
        self.places = places
        self.lut: dict[int, dict[Any, int]] = {}
        self.spec: dict[int, Callable[[Any], bool]] = {}
        for (p, value), k in places.items():
            if value is not None or not net.places[p].is_plain:
                self.lut.setdefault(p, {})[value] = k
        for p, place in enumerate(net.places):
            if not place.is_plain:
                self.spec[p] = _type_spec(place.color)

    def find(self, p: int, v: Any) -> int | None:
        """The unfolded place, or None for a value outside the color set (or one the
        pruned unfolding left out: no firing can put it there)."""
        k = self.lut.get(p, {}).get(v)
        if k is not None and self.spec[p](v):
            return k
        color = self.net.places[p].color
        if not color.contains(v):
            return None
        return self.places.get((p, color.normalize(v)))


def _sample(color: ColorSet) -> Any:
    """One value of a finite color set, without listing it (it may have 10**9)."""
    if isinstance(color, ProductColors):
        return tuple(_sample(c) for c in color.components)
    if isinstance(color, IntColors):
        return color.low
    values = color.values()
    return values[0] if values else None


def _type_spec(color: ColorSet) -> Callable[[Any], bool]:
    """A test that a value has exactly the types of the color set's values."""
    sample = _sample(color)
    if isinstance(sample, tuple):
        types = tuple(type(x) for x in sample)
        if any(t is tuple for t in types):
            return lambda v: False              # nested products: the color set decides
        if len(types) == 2:
            t0, t1 = types
            return lambda v: type(v) is tuple and len(v) == 2 and type(v[0]) is t0 \
                and type(v[1]) is t1
        return lambda v: type(v) is tuple and len(v) == len(types) and all(
            type(x) is t for x, t in zip(v, types, strict=True))
    kind = type(sample)
    return lambda v: type(v) is kind


def _arcs(net: Net, index: int, env: dict[str, Any], terms: _Terms, locate: _Locate
          ) -> tuple[dict[int, int], dict[int, int]] | None:
    """The unfolded arcs of one binding (unfolded place -> weight); None when an input
    value is not in its color set (the binding can never be enabled)."""
    inputs: dict[int, int] = dict(terms.plain_in)
    outputs: dict[int, int] = dict(terms.plain_out)
    find = locate.find
    for side in terms.inputs:
        try:
            n = side.count if type(side.count) is int else side.count(env)  # type: ignore[operator]
            value = side.value(env)
        except EvaluationError as err:
            raise UnfoldError(f"{side.where}: {err}; binding {Binding(env)!r}") from None
        for v, c in _pairs(value, n):
            k = find(side.place, v)
            if k is None:
                return None
            inputs[k] = inputs.get(k, 0) + c
    for side in terms.outputs:
        try:
            value = side.value(env)
        except EvaluationError as err:
            raise UnfoldError(f"{side.where}: {err}; binding {Binding(env)!r}") from None
        for v, c in _pairs(value, side.count):  # type: ignore[arg-type]
            k = find(side.place, v)
            if k is None:                   # the message is made only when it is needed
                place = net.places[side.place]
                raise UnfoldError(f"transition {net.transitions[index].name!r} with "
                                  f"{Binding(env)!r}: token {v!r} is not in color set "
                                  f"{place.color.describe()} of place {place.name!r}")
            outputs[k] = outputs.get(k, 0) + c
    if len(inputs) > 1 or len(outputs) > 1 or 0 in inputs.values() or 0 in outputs.values():
        inputs = {k: w for k, w in inputs.items() if w}
        outputs = {k: w for k, w in outputs.items() if w}
    return inputs, outputs


def _pairs(value: Any, n: int) -> list[tuple[Any, int]]:
    if isinstance(value, Multiset):
        return [(v, k * n) for v, k in value.items()]
    return [(value, n)]
