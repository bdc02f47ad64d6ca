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
>>> u = unfold(net)
>>> u.net.place_names, u.net.transition_names
(('p[a]', 'p[b]', 'q[a]', 'q[b]'), ('t[x=a]',))
>>> u.colored_marking(u.net.initial_marking)
Marking({p: {'a': 1, 'b': 1}})
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Protocol

from petrikit.core.petri.colors import UNIT, ColorSet, Multiset, ProductColors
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
from petrikit.core.petri.net import Arc, Net, Place, Transition, Trigger
from petrikit.core.petri.semantics import Binding
from petrikit.errors import EvaluationError, ExpressionError, NetStructureError, PetriError

__all__ = ["DEFAULT_MAX_TRANSITIONS", "UnfoldError", "Unfolding", "colored_place_maxima",
           "finite_unfolding", "resolve", "unfold"]

class Budget(Protocol):
    """What the unfolding asks of a budget (``petrikit.analysis.Budget`` is one)."""

    def exhausted(self) -> str | None: ...


DEFAULT_MAX_TRANSITIONS = 2_000_000
"""Unfolded transitions beyond which :func:`unfold` stops (``max_transitions=``)."""


class UnfoldError(PetriError):
    """A colored net cannot be unfolded: an infinite color set, event fields, a binding
    that produces a token outside its color set, or more transitions than allowed."""


@dataclass(frozen=True)
class Unfolding:
    """A colored net, its unfolding, and the name map between them."""

    colored: Net
    net: Net
    places: tuple[tuple[int, Any], ...]        # per unfolded place: (colored place, value)
    transitions: tuple[tuple[int, Binding], ...]  # per unfolded transition: (colored, binding)

    def places_of(self, place: str) -> list[int]:
        """The unfolded places of a colored place, in color order."""
        return list(self._groups[0][self.colored.place_index(place)])

    def transitions_of(self, transition: str) -> list[int]:
        """The unfolded transitions of a colored transition (one per binding)."""
        return list(self._groups[1][self.colored.transition_index(transition)])

    @cached_property
    def _groups(self) -> tuple[list[list[int]], list[list[int]]]:
        """Per colored place and per colored transition, its unfolded ones (built once:
        the MCC's examinations and every query name ask for them)."""
        places: list[list[int]] = [[] for _ in self.colored.places]
        for i, (p, _v) in enumerate(self.places):
            places[p].append(i)
        transitions: list[list[int]] = [[] for _ in self.colored.transitions]
        for i, (t, _b) in enumerate(self.transitions):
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
        t, binding = self.transitions[transition]
        return self.colored.transitions[t].name, binding


def unfold(net: Net, *, max_transitions: int = DEFAULT_MAX_TRANSITIONS,
           budget: Budget | None = None) -> Unfolding:
    """The place/transition net of a colored net with finite color sets (module docs).

    Raises
    ------
    UnfoldError
        A colored place with an infinite color set, a transition bound by event
        fields, a token outside its color set, more than ``max_transitions``, or the
        ``budget`` (polled every 4,096 transitions) spent.
    """
    places = _unfold_places(net)
    index = {key: i for i, key in enumerate(places)}
    names = [_place_name(net, p, v) for p, v in places]
    new_places = []
    for (p, value), name in zip(places, names, strict=True):
        initial = net.initial_marking[net.places[p].name]
        count = initial.count(value) if isinstance(initial, Multiset) else initial
        new_places.append(Place(name, UNIT, count))
    # built straight from its parts (the net is correct by construction: names are
    # made unique and weights are whole numbers), which is several times faster than
    # checking every call through a NetBuilder
    transitions: list[Transition] = []
    arcs: list[Arc] = []
    made: list[tuple[int, Binding]] = []
    taken = set(names)
    for ct in net.compiled:
        t = net.transitions[ct.index]
        inhibitors = _unfolded_inhibitors(net, ct.inhibitors, index, names)
        for binding, inputs, outputs, delay in _bindings(net, ct.index):
            if len(made) >= max_transitions:
                raise UnfoldError(f"the unfolding of {net.name!r} has more than "
                                  f"{max_transitions:,} transitions (max_transitions=)")
            if budget is not None and not len(made) & 4095 and budget.exhausted():
                raise UnfoldError(f"the unfolding of {net.name!r} stopped after "
                                  f"{len(made):,} transitions: {budget.exhausted()}")
            name = _transition_name(t.name, binding)
            if name in taken:
                raise UnfoldError(f"the unfolding of {net.name!r} would name two elements "
                                  f"{name!r}")
            taken.add(name)
            trigger = t.trigger if delay is None else Trigger("after", Const(delay))
            transitions.append(Transition(name, None, trigger, t.priority, t.annotations))
            for kind, side in (("input", inputs), ("output", outputs)):
                for key, w in side.items():
                    if w > MAX_TOKENS:
                        raise UnfoldError(f"transition {name!r}: weight {w} is more than "
                                          "2**63 - 1")
                    arcs.append(Arc(names[index[key]], name, kind, w))  # type: ignore[arg-type]
            arcs.extend(Arc(place, name, "inhibitor", w) for place, w in inhibitors)
            made.append((ct.index, binding))
    try:
        unfolded = Net._make(f"{net.name}_unfolded", tuple(new_places), tuple(transitions),
                             tuple(arcs), {}, {})
    except (NetStructureError, ExpressionError) as err:  # pragma: no cover - by construction
        raise UnfoldError(f"cannot build the unfolding of {net.name!r}: {err}") from None
    return Unfolding(net, unfolded, tuple(places), tuple(made))


def _unfolded_inhibitors(net: Net, inhibitors: tuple[tuple[int, int], ...],
                         index: dict[tuple[int, Any], int], names: list[str]
                         ) -> list[tuple[str, int]]:
    """An inhibitor arc from a plain place stays; from a colored place, "empty" is every
    color empty, while a threshold above 1 on the sum of colors has no P/T arc."""
    out: list[tuple[str, int]] = []
    for p, w in inhibitors:
        keys = [key for key in index if key[0] == p]
        if len(keys) > 1 and w > 1:
            raise UnfoldError(f"the inhibitor arc of weight {w} from colored place "
                              f"{net.places[p].name!r} limits the sum over its colors, which "
                              "no place/transition arc can say")
        out.extend((names[index[key]], w) for key in keys)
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
    try:
        return unfold(net, budget=budget)
    except UnfoldError:
        return None


def colored_place_maxima(unfolding: Unfolding, counts: Iterator[Any]) -> list[int]:
    """Per colored place, the most tokens (summed over its colors) in the given blocks
    of unfolded counts (rows are markings)."""
    groups = [unfolding.places_of(p) for p in unfolding.colored.place_names]
    best = [0] * len(groups)
    for block in counts:
        if len(block):
            for k, g in enumerate(groups):
                if g:
                    best[k] = max(best[k], int(block[:, g].sum(axis=1).max()))
    return best


# ---------------------------------------------------------------- places


def _unfold_places(net: Net) -> list[tuple[int, Any]]:
    out: list[tuple[int, Any]] = []
    for i, place in enumerate(net.places):
        if place.is_plain:
            out.append((i, None))
            continue
        members = place.color.values()
        if members is None:
            raise UnfoldError(f"place {place.name!r} has the infinite color set "
                              f"{place.color.describe()}: only finite color sets unfold")
        out.extend((i, v) for v in members)
    return out


def _place_name(net: Net, p: int, value: Any) -> str:
    place = net.places[p]
    if place.is_plain:
        return place.name
    return f"{place.name}[{_show(value)}]"


def _show(value: Any) -> str:
    if isinstance(value, str) and value.isidentifier():
        return value                       # enum members read as they are written
    if isinstance(value, tuple):
        return ", ".join(_show(v) for v in value)
    return format_value(value)


def _transition_name(name: str, binding: Binding) -> str:
    if not binding:
        return name
    return f"{name}[{', '.join(f'{k}={_show(v)}' for k, v in binding.items())}]"


# ---------------------------------------------------------------- bindings


Arcs = dict[tuple[int, Any], int]


def _bindings(net: Net, index: int) -> Iterator[tuple[Binding, Arcs, Arcs, float | None]]:
    """Each binding of transition ``index`` its guard allows, with its input and output
    arcs (unfolded place key -> weight) and, for a timed transition, its delay."""
    ct = net.compiled[index]
    t = net.transitions[index]
    if ct.fields:
        raise UnfoldError(f"transition {t.name!r} binds the event fields "
                          f"{', '.join(ct.fields)}: their values come from outside the net")
    domains = _domains(net, index)
    order = [v for v in ct.variables if v in domains]
    missing = [v for v in ct.variables if v not in domains]
    if missing:
        raise UnfoldError(f"transition {t.name!r}: no input pattern reads variable "
                          f"{missing[0]!r} from a finite color set")
    checks = _guard_steps(net, t.guard, order)
    constants = net.derived(_net_constants)

    def search(i: int, env: dict[str, Any]) -> Iterator[dict[str, Any]]:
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
    terms = _input_terms(net, index)
    for env in search(0, {}):
        arcs = _arcs(net, index, env, terms)
        if arcs is None:
            continue
        delay = None
        if delay_of is not None and ct.variables:
            delay = float(delay_of(env))
        yield Binding(env), arcs[0], arcs[1], delay


def _net_constants(net: Net) -> dict[str, Any]:
    return dict(net.constants)


def _domains(net: Net, index: int) -> dict[str, tuple[Any, ...]]:
    """Each variable's values: the members of the color set its input pattern reads."""
    ct = net.compiled[index]
    out: dict[str, tuple[Any, ...]] = {}
    for p, _weight, terms, _where in ct.inputs_colored:
        color = net.places[p].color
        for term in terms:
            _pattern_domains(term.pattern, color, out)
    return out


def _pattern_domains(pattern: Node, color: ColorSet, out: dict[str, tuple[Any, ...]]) -> None:
    if isinstance(pattern, Name):
        values = color.values()
        if values is not None and pattern.id not in out:
            out[pattern.id] = values
    elif isinstance(pattern, TupleExpr) and isinstance(color, ProductColors) \
            and len(pattern.items) == len(color.components):
        for item, component in zip(pattern.items, color.components, strict=True):
            _pattern_domains(item, component, out)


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
class _Terms:
    """A transition's colored input terms, compiled once: (place, color, count, value)."""

    inputs: tuple[tuple[int, ColorSet, Evaluator, Evaluator, int, str], ...]


def _input_terms(net: Net, index: int) -> _Terms:
    ct = net.compiled[index]
    constants = net.derived(_net_constants)
    return _Terms(tuple(
        (p, net.places[p].color, term.count, compile_expression(term.pattern, constants),
         weight, where)
        for p, weight, terms, where in ct.inputs_colored for term in terms))


def _arcs(net: Net, index: int, env: dict[str, Any], terms: _Terms
          ) -> tuple[Arcs, Arcs] | None:
    """The unfolded arcs of one binding; None when an input value is not in its color
    set (the binding can never be enabled)."""
    ct = net.compiled[index]
    t = net.transitions[index].name
    inputs: Arcs = {}
    outputs: Arcs = {}
    for p, w in ct.inputs_plain:
        inputs[(p, None)] = inputs.get((p, None), 0) + w
    for p, color, count, value_of, weight, where in terms.inputs:
        try:
            n = count(env) * weight
            value = value_of(env)
        except EvaluationError as err:
            raise UnfoldError(f"{where}: {err}; binding {Binding(env)!r}") from None
        for v, k in _pairs(value, n):
            if not color.contains(v):
                return None
            key = (p, color.normalize(v))
            inputs[key] = inputs.get(key, 0) + k
    for p, w in ct.outputs_plain:
        outputs[(p, None)] = outputs.get((p, None), 0) + w
    for p, weight, evaluator, where in ct.outputs_colored:
        color = net.places[p].color
        try:
            value = evaluator(env)
        except EvaluationError as err:
            raise UnfoldError(f"{where}: {err}; binding {Binding(env)!r}") from None
        for v, k in _pairs(value, weight):
            if not color.contains(v):   # the message is made only when it is needed
                raise UnfoldError(f"transition {t!r} with {Binding(env)!r}: token {v!r} is "
                                  f"not in color set {color.describe()} of place "
                                  f"{net.places[p].name!r}")
            key = (p, color.normalize(v))
            outputs[key] = outputs.get(key, 0) + k
    inputs = {k: w for k, w in inputs.items() if w}
    outputs = {k: w for k, w in outputs.items() if w}
    return inputs, outputs


def _pairs(value: Any, n: int) -> list[tuple[Any, int]]:
    if isinstance(value, Multiset):
        return [(v, k * n) for v, k in value.items()]
    return [(value, n)]
