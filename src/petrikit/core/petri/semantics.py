"""Firing semantics as free functions: ``enabled``, ``bindings``, ``fire``.

The argument order is always ``(net, marking, transition, ...)``; options are
keyword-only.  Transitions may be given by name or by index.

Plain transitions (no colored arc, no variables) are checked and fired on the
counts vector alone.  A colored transition is enabled in a marking when some
*binding* (values for its variables) lets every input inscription take tokens
that are present and makes its guard true; :func:`bindings` lists them in a
canonical order.

Examples
--------
>>> from petrikit import NetBuilder
>>> b = NetBuilder("fig3_1")
>>> b.place("P0", tokens=1); b.place("P1"); b.transition("T0")
>>> b.arc("P0", "T0"); b.arc("T0", "P1", weight=2)
>>> net = b.build()
>>> enabled(net, net.initial_marking)
array([ True])
>>> fire(net, net.initial_marking, "T0").counts
array([0, 2])
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any, NoReturn

import numpy as np
import numpy.typing as npt

from petrikit.core.petri._compiled import CompiledTransition, _pattern_checks, tables
from petrikit.core.petri.colors import Multiset
from petrikit.core.petri.expr import (
    Const,
    Evaluator,
    Name,
    Node,
    TupleExpr,
    compile_expression,
    format_value_safe,
)
from petrikit.core.petri.marking import MAX_TOKENS, Counts, Marking, checked_count
from petrikit.core.petri.net import Net
from petrikit.errors import (
    ColorError,
    EvaluationError,
    MarkingError,
    NetStructureError,
    NotEnabledError,
)

__all__ = [
    "Binding",
    "bindings",
    "characteristic_vector",
    "enabled",
    "enabled_transitions",
    "fire",
    "fire_binding",
    "fire_sequence",
    "fundamental_equation",
    "is_enabled",
    "iter_bindings",
]

TransitionRef = str | int


class Binding(Mapping[str, Any]):
    """An immutable, hashable assignment of values to a transition's variables."""

    __slots__ = ("_hash", "_items")

    def __init__(self, values: Mapping[str, Any] | Iterable[tuple[str, Any]] = ()) -> None:
        pairs = values.items() if isinstance(values, Mapping) else values
        self._items: tuple[tuple[str, Any], ...] = tuple(sorted(pairs))
        self._hash: int | None = None

    def __getitem__(self, key: str) -> Any:
        for k, v in self._items:
            if k == key:
                return v
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        return (k for k, _ in self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        if self._hash is None:
            self._hash = hash(self._items)
        return self._hash

    def __reduce__(self) -> tuple[Any, ...]:
        return (Binding, (self._items,))

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Binding):
            return self._items == other._items
        if isinstance(other, Mapping):
            return dict(self._items) == dict(other)
        return NotImplemented

    def __repr__(self) -> str:
        return "Binding(" + ", ".join(f"{k}={format_value_safe(v)}" for k, v in self._items) + ")"


EMPTY_BINDING = Binding()


def _as_marking(net: Net, marking: Marking, name: str = "marking") -> Marking:
    if not isinstance(marking, Marking):
        raise MarkingError(f"{name} must be a Marking (see Net.marking()), "
                           f"got {type(marking).__name__}")
    if marking.places is not net.place_names and marking.places != net.place_names:
        raise MarkingError(f"{name} belongs to a net with places {marking.places[:5]}..., "
                           f"not to {net.name!r}")
    return marking


def _as_transition(net: Net, transition: TransitionRef) -> CompiledTransition:
    compiled = net._compiled
    if isinstance(transition, str):
        return compiled[net.transition_index(transition)]
    if isinstance(transition, int | np.integer) and not isinstance(transition, bool):
        if 0 <= transition < len(compiled):
            return compiled[int(transition)]
        raise NetStructureError(f"transition index {transition} is out of range "
                                f"0..{len(compiled) - 1}")
    raise NetStructureError(f"a transition is named by text or index, got {transition!r}")


# --------------------------------------------------------------- per-net tables


_Term = tuple[int, int, Evaluator, Any, Evaluator, frozenset[str], str]


def _matchers(net: Net) -> dict[int, list[_Term]]:
    """Per colored transition, its input terms made ready for binding (filled lazily)."""
    del net
    return {}


# --------------------------------------------------------------- enabled


def enabled(net: Net, marking: Marking) -> npt.NDArray[np.bool_]:
    """Which transitions are enabled in ``marking`` (a boolean array in transition order).

    The check on input counts is vectorized over all transitions; colored
    transitions that pass it are then checked for a binding.  A transition
    synchronized on an event whose guard reads the event's fields counts as
    enabled when its input arcs can bind: the guard is checked when the event
    arrives.
    """
    marking = _as_marking(net, marking)
    tb = net.derived(tables)
    ok = marking.counts[tb.in_place] >= tb.in_weight
    bad = np.bincount(tb.in_owner[~ok], minlength=len(net.transitions))
    if len(tb.inh_place):
        held = marking.counts[tb.inh_place] >= tb.inh_weight
        bad += np.bincount(tb.inh_owner[held], minlength=len(net.transitions))
    result: npt.NDArray[np.bool_] = (bad == 0) & ~tb.never
    for t in tb.colored:
        if result[t]:
            result[t] = _first_binding(net, marking, net._compiled[t], None) is not None
    return result


def enabled_transitions(net: Net, marking: Marking) -> tuple[str, ...]:
    """Names of the enabled transitions, in definition order."""
    names = net.transition_names
    return tuple(names[i] for i in np.flatnonzero(enabled(net, marking)))


def is_enabled(net: Net, marking: Marking, transition: TransitionRef,
               binding: Mapping[str, Any] | None = None) -> bool:
    """Whether ``transition`` (with ``binding``, if given) may fire in ``marking``."""
    marking = _as_marking(net, marking)
    ct = _as_transition(net, transition)
    if ct.plain:
        return _plain_enabled(ct, marking.counts)
    if binding is None:
        return _first_binding(net, marking, ct, None) is not None
    return any(_extends(b, binding) for b in _iter_bindings(net, marking, ct, None))


def _plain_enabled(ct: CompiledTransition, counts: npt.NDArray[np.int64]) -> bool:
    if ct.guard_constant is False or ct.inhibited(counts):
        return False
    return all(counts[p] >= w for p, w in ct.inputs_plain)


# --------------------------------------------------------------- bindings

_Matcher = Any  # (value, env) -> env | None


def _make_matcher(pattern: Node, constants: Mapping[str, Any]) -> _Matcher:
    """A function that matches a token value against ``pattern``, extending ``env``."""
    if isinstance(pattern, Name) and pattern.id not in constants:
        name = pattern.id

        def bind(value: Any, env: dict[str, Any]) -> dict[str, Any] | None:
            if name in env:
                return env if env[name] == value and type(env[name]) is type(value) else None
            out = dict(env)
            out[name] = value
            return out

        return bind
    if isinstance(pattern, TupleExpr):
        parts = [_make_matcher(p, constants) for p in pattern.items]
        size = len(parts)

        def destructure(value: Any, env: dict[str, Any]) -> dict[str, Any] | None:
            if not isinstance(value, tuple) or len(value) != size:
                return None
            out: dict[str, Any] | None = env
            for part, v in zip(parts, value, strict=True):
                out = part(v, out)
                if out is None:
                    return None
            return out

        return destructure
    evaluator = compile_expression(pattern, constants)
    if isinstance(pattern, (Const, Name)):
        fixed = evaluator({})

        def equal_const(value: Any, env: dict[str, Any]) -> dict[str, Any] | None:
            return env if value == fixed and type(value) is type(fixed) else None

        return equal_const

    def equal(value: Any, env: dict[str, Any]) -> dict[str, Any] | None:
        want = evaluator(env)
        return env if value == want and type(value) is type(want) else None

    return equal


def _terms(net: Net, ct: CompiledTransition) -> list[_Term]:
    """Input terms of a colored transition: binders first, then plain expressions.

    Each is ``(place, weight, count, matcher, value_of)``: a binder term has a
    matcher that binds variables from a token; every term has ``value_of``,
    which gives the token value under a full binding.
    """
    memo = net.derived(_matchers)
    found = memo.get(ct.index)
    if found is not None:
        return found
    constants = net._constants
    binders: list[tuple[_Term, set[str]]] = []
    exprs: list[_Term] = []
    for p, weight, terms, arc in ct.inputs_colored:
        for term in terms:
            # the pattern read as an expression gives the token value once all is bound
            value_of = compile_expression(term.pattern, constants)
            if term.binds or isinstance(term.pattern, TupleExpr):
                needs = {n for item in _pattern_checks(term.pattern, constants)
                         for n in item.free_names() if n not in constants}
                binders.append(((p, weight, term.count, _make_matcher(term.pattern, constants),
                                 value_of, frozenset(term.binds), arc), needs - set(term.binds)))
            else:
                exprs.append((p, weight, term.count, None, value_of, frozenset(), arc))
    found = _binders_in_order(binders, set(ct.fields)) + exprs
    memo[ct.index] = found
    return found


def _binders_in_order(binders: list[tuple[_Term, set[str]]], bound: set[str]
                      ) -> list[_Term]:
    """Binders whose tuple patterns compare items with expressions (``(pred(i), y)``)
    go after the binders of those expressions' variables; otherwise as written."""
    pending = list(binders)
    out: list[_Term] = []
    while pending:
        for k, (term, needs) in enumerate(pending):
            if needs <= bound:
                out.append(term)
                bound |= term[5]
                del pending[k]
                break
        else:                      # a cycle, or variables only a guard names: as written
            out.extend(term for term, _needs in pending)
            break
    return out


def iter_bindings(net: Net, marking: Marking, transition: int) -> Iterator[Binding]:
    """The enabling bindings of transition number ``transition`` in canonical order, for
    the analyses' inner loops: no argument checks, and an event's fields left unbound
    (as before the event arrives).  Plain transitions yield one empty binding."""
    return _iter_bindings(net, marking, net._compiled[transition], None)


def fire_binding(net: Net, marking: Marking, transition: int, binding: Binding) -> Marking:
    """Fire a binding that :func:`iter_bindings` gave: the marking after, unchecked."""
    return _fire_colored(net, marking, net._compiled[transition], binding)


def _iter_bindings(net: Net, marking: Marking, ct: CompiledTransition,
                   payload: Mapping[str, Any] | None,
                   given: Mapping[str, Any] | None = None) -> Iterator[Binding]:
    """Enabling bindings in canonical order; ``given`` fixes some variables up front."""
    if ct.guard_constant is False:
        return
    counts = marking.counts
    if ct.inhibited(counts):
        return
    for p, w in ct.inputs_plain:
        if counts[p] < w:
            return
    env: dict[str, Any] = dict(given) if given else {}
    check_guard = ct.guard is not None and ct.guard_constant is None
    if ct.fields:
        if payload is None:
            # enabling up to the event: fields unknown, guard decided when it arrives
            check_guard = check_guard and not _guard_reads_fields(net, ct)
        else:
            env.update({f: payload[f] for f in ct.fields})
    yield from _BindingSearch(net, marking, ct, check_guard).search(0, env)


class _BindingSearch:
    """Depth-first over a transition's input terms: a term with a free variable tries
    every distinct token value of its place, a term whose variables are bound takes
    its tokens; the tokens taken are held back from later terms, and each complete
    binding that passes the guard is yielded once."""

    def __init__(self, net: Net, marking: Marking, ct: CompiledTransition,
                 check_guard: bool) -> None:
        self.ct = ct
        self.check_guard = check_guard
        self.terms = _terms(net, ct)
        colored = marking.colored
        self.pools: dict[int, dict[Any, int]] = {}     # place -> value -> tokens left
        for p, *_rest in self.terms:
            if p not in self.pools:
                ms = colored[p]
                self.pools[p] = dict(ms.items()) if ms is not None else {}
        self.seen: set[Binding] = set()

    def search(self, i: int, env: dict[str, Any]) -> Iterator[Binding]:
        if i == len(self.terms):
            if self.ct.chosen:
                yield from self._choose(0, env)
                return
            b = self._new_binding(env)
            if b is not None:
                yield b
            return
        _p, _weight, _count, matcher, _value, binds, _arc = self.terms[i]
        if matcher is not None and not binds <= env.keys():
            yield from self._bind_free(i, env)
        else:
            yield from self._take_bound(i, env)

    def _choose(self, k: int, env: dict[str, Any]) -> Iterator[Binding]:
        """The chosen variables (bound by no input arc): every value of each."""
        if k == len(self.ct.chosen):
            b = self._new_binding(env)
            if b is not None:
                yield b
            return
        var, values = self.ct.chosen[k]
        if var in env:                    # fixed up front (a given binding)
            if env[var] in values:
                yield from self._choose(k + 1, env)
            return
        for value in values:
            yield from self._choose(k + 1, {**env, var: value})

    def _new_binding(self, env: dict[str, Any]) -> Binding | None:
        """The complete binding ``env``, when the guard accepts it and it is new."""
        if not self._accepted(env):
            return None
        b = Binding(env)
        if b in self.seen:
            return None
        self.seen.add(b)
        return b

    def _bind_free(self, i: int, env: dict[str, Any]) -> Iterator[Binding]:
        """Some variable of the term is free: try every distinct token value."""
        p, weight, count, matcher, _value, _binds, arc = self.terms[i]
        pool = self.pools[p]
        assert matcher is not None
        for value in list(pool):
            have = pool[value]
            env2 = matcher(value, env)
            if env2 is None:
                continue
            n = _count_of(count, weight, env2, arc)
            if have < n:
                continue
            pool[value] = have - n
            yield from self.search(i + 1, env2)
            pool[value] = have

    def _take_bound(self, i: int, env: dict[str, Any]) -> Iterator[Binding]:
        """Every variable of the term is bound: take its tokens if the place has them."""
        p, weight, count, _matcher, value_of, _binds, arc = self.terms[i]
        pool = self.pools[p]
        try:
            value = value_of(env)
        except EvaluationError as err:
            raise EvaluationError(f"{arc}: {err}; binding {Binding(env)!r}") from None
        n = _count_of(count, weight, env, arc)
        need = [(v, k * n) for v, k in value.items()] if isinstance(value, Multiset) \
            else [(value, n)]
        if not all(pool.get(v, 0) >= k for v, k in _merge(need)):
            return
        saved = [(v, pool.get(v, 0)) for v, _ in need]
        for v, k in need:
            pool[v] = pool.get(v, 0) - k
        yield from self.search(i + 1, env)
        for v, have in saved:
            pool[v] = have

    def _accepted(self, env: dict[str, Any]) -> bool:
        if not self.check_guard:
            return True
        guard = self.ct.guard
        assert guard is not None
        where = f"transition {self.ct.name!r}"
        try:
            ok = guard(env)
        except EvaluationError as err:
            raise EvaluationError(f"{where} guard: {err}; binding {Binding(env)!r}") from None
        if not isinstance(ok, bool):
            raise EvaluationError(f"{where}: guard gave {format_value_safe(ok)}, not "
                                  f"true or false; binding {Binding(env)!r}")
        return ok


def _count_of(evaluator: Evaluator, weight: int, env: dict[str, Any], arc: str) -> int:
    try:
        n = evaluator(env)
    except EvaluationError as err:
        raise EvaluationError(f"{arc}: {err}; binding {Binding(env)!r}") from None
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise EvaluationError(f"{arc}: a multiset count must be a whole number >= 0, "
                              f"got {n!r}; binding {Binding(env)!r}")
    return n * weight


def _merge(need: list[tuple[Any, int]]) -> list[tuple[Any, int]]:
    merged: dict[Any, int] = {}
    for v, k in need:
        merged[v] = merged.get(v, 0) + k
    return list(merged.items())


def _guard_reads_fields(net: Net, ct: CompiledTransition) -> bool:
    guard = net.transitions[ct.index].guard
    return guard is not None and bool(guard.free_names() & set(ct.fields))


def _first_binding(net: Net, marking: Marking, ct: CompiledTransition,
                   payload: Mapping[str, Any] | None) -> Binding | None:
    return next(_iter_bindings(net, marking, ct, payload), None)


def bindings(net: Net, marking: Marking, transition: TransitionRef, *,
             payload: Mapping[str, Any] | None = None) -> list[Binding]:
    """Every binding that enables ``transition`` in ``marking``.

    Variables are bound from the tokens of the input places (in definition
    order of the arcs, values in canonical order) and from the event
    ``payload`` of a synchronized transition; the guard is then checked.  A
    plain transition has one empty binding when it is enabled.

    Raises
    ------
    EvaluationError
        When a guard or inscription fails; the message names the transition
        and the binding.
    """
    marking = _as_marking(net, marking)
    ct = _as_transition(net, transition)
    if payload is not None:
        missing = [f for f in ct.fields if f not in payload]
        if missing:
            raise NotEnabledError(f"transition {ct.name!r}: event payload lacks field(s) "
                                  f"{', '.join(missing)}")
    if ct.plain:
        return [EMPTY_BINDING] if _plain_enabled(ct, marking.counts) else []
    return list(_iter_bindings(net, marking, ct, payload))


def _extends(full: Binding, partial: Mapping[str, Any]) -> bool:
    return all(k in full and full[k] == v and type(full[k]) is type(v)
               for k, v in partial.items())


# --------------------------------------------------------------- firing


def fire(net: Net, marking: Marking, transition: TransitionRef,
         binding: Mapping[str, Any] | None = None, *,
         payload: Mapping[str, Any] | None = None) -> Marking:
    """Fire ``transition`` and return the new marking; the input is not changed.

    For a colored transition give the ``binding`` (it may be partial when the
    rest follows); with no binding the transition must have exactly one.

    Raises
    ------
    NotEnabledError
        The transition (or binding) is not enabled in ``marking``.
    ColorError
        An output token is not in its place's color set.
    """
    marking = _as_marking(net, marking)
    ct = _as_transition(net, transition)
    if ct.plain:
        counts = marking.counts
        if ct.guard_constant is False:
            raise NotEnabledError(f"transition {ct.name!r} has a guard that is always false")
        for p, w in ct.inputs_plain:
            if counts[p] < w:
                raise NotEnabledError(
                    f"transition {ct.name!r} is not enabled: place {net.place_names[p]!r} has "
                    f"{counts[p]} token(s), the arc needs {w}")
        for p, w in ct.inhibitors:
            if counts[p] >= w:
                raise NotEnabledError(
                    f"transition {ct.name!r} is not enabled: place {net.place_names[p]!r} has "
                    f"{counts[p]} token(s), its inhibitor arc allows fewer than {w}")
        tb = net.derived(tables)
        for p, most in tb.gain_limits[ct.index]:
            if counts[p] > most:
                _overflowed(net, ct, counts, *tb.delta[ct.index])
        idx, delta = tb.delta[ct.index]
        new = counts.copy()
        new[idx] += delta
        new.flags.writeable = False
        return Marking._trusted(marking.places, new, marking._colored)
    return _fire_colored(net, marking, ct, _choose_binding(net, marking, ct, binding, payload))


def _choose_binding(net: Net, marking: Marking, ct: CompiledTransition,
                    binding: Mapping[str, Any] | None,
                    payload: Mapping[str, Any] | None) -> Binding:
    env: dict[str, Any] = dict(binding or {})
    if payload is not None:
        env.update({f: payload[f] for f in ct.fields if f in payload})
    pl = {f: env[f] for f in ct.fields if f in env} if ct.fields else None
    if ct.fields and (pl is None or len(pl) != len(ct.fields)):
        missing = [f for f in ct.fields if f not in env]
        raise NotEnabledError(f"transition {ct.name!r} needs the event field(s) "
                              f"{', '.join(missing)} in the binding or payload")
    unknown = sorted(set(env) - set(ct.variables))
    if unknown:
        raise NotEnabledError(f"transition {ct.name!r} has no variable(s) "
                              f"{', '.join(unknown)}; its variables: "
                              f"{', '.join(ct.variables) or 'none'}")
    matches = [b for b in _iter_bindings(net, marking, ct, pl, env) if _extends(b, env)]
    if not matches:
        given = f" with {Binding(env)!r}" if env else ""
        raise NotEnabledError(f"transition {ct.name!r} is not enabled{given} in {marking!r}")
    if len(matches) > 1:
        shown = ", ".join(repr(b) for b in matches[:5])
        raise NotEnabledError(f"transition {ct.name!r} has {len(matches)} bindings here "
                              f"({shown}{', ...' if len(matches) > 5 else ''}); "
                              "pass binding= to choose one")
    return matches[0]


def _consume(net: Net, marking: Marking, ct: CompiledTransition,
             binding: Binding) -> Marking:
    """The intermediate marking: ``marking`` less the inputs of an enabled binding."""
    env = dict(binding)
    counts = marking.counts.copy()
    colored = list(marking.colored)
    for p, w in ct.inputs_plain:
        counts[p] -= w
    for p, weight, count, _matcher, value_of, _binds, _arc in _terms(net, ct):
        n = count(env) * weight
        v = value_of(env)
        taken = v.scale(n) if isinstance(v, Multiset) else Multiset(((v, n),))
        ms = colored[p]
        assert ms is not None
        colored[p] = ms - taken
        counts[p] -= taken.size
    counts.flags.writeable = False
    return Marking._trusted(marking.places, counts, tuple(colored))


def _fire_colored(net: Net, marking: Marking, ct: CompiledTransition,
                  binding: Binding) -> Marking:
    """Fire an enabled binding (already checked)."""
    return _produce(net, _consume(net, marking, ct, binding), ct, binding)


def _produce(net: Net, intermediate: Marking, ct: CompiledTransition,
             binding: Binding) -> Marking:
    """Add the outputs of ``binding`` to an intermediate marking."""
    env = dict(binding)
    counts = intermediate.counts.copy()
    colored = list(intermediate.colored)
    for p, w in ct.outputs_plain:
        total = int(counts[p]) + w
        if total > MAX_TOKENS:      # the message is made only when it is needed
            checked_count(total, f"firing {ct.name!r}: place {net.place_names[p]!r}")
        counts[p] = total
    places = net.places
    for p, weight, evaluator, arc in ct.outputs_colored:
        try:
            v = evaluator(env)
        except EvaluationError as err:
            raise EvaluationError(f"{arc}: {err}; binding {binding!r}") from None
        produced = v if isinstance(v, Multiset) else Multiset(((v, 1),))
        color = places[p].color
        try:
            produced = Multiset(tuple((color.check(val, f"{arc}"), k * weight)
                                      for val, k in produced.items()))
        except ColorError as err:
            raise ColorError(f"{err}; binding {binding!r}") from None
        ms = colored[p]
        assert ms is not None
        colored[p] = ms + produced
        total = int(counts[p]) + produced.size
        if total > MAX_TOKENS:
            checked_count(total, f"firing {ct.name!r}: place {places[p].name!r}")
        counts[p] = total
    counts.flags.writeable = False
    return Marking._trusted(intermediate.places, counts, tuple(colored))


def _overflowed(net: Net, ct: CompiledTransition, counts: Counts, idx: npt.NDArray[np.intp],
                delta: npt.NDArray[np.int64]) -> NoReturn:
    for p, d in zip(idx.tolist(), delta.tolist(), strict=True):
        checked_count(int(counts[p]) + d, f"firing {ct.name!r}: place {net.place_names[p]!r}")
    raise AssertionError("unreachable: a count wrapped without passing 2**63 - 1")


def fire_sequence(net: Net, marking: Marking,
                  sequence: Iterable[TransitionRef | tuple[TransitionRef, Mapping[str, Any]]]
                  ) -> Marking:
    """Fire transitions one after another; items are names, indices or ``(t, binding)``."""
    m = marking
    for step in sequence:
        if isinstance(step, tuple):
            t, b = step
            m = fire(net, m, t, b)
        else:
            m = fire(net, m, step)
    return m


def characteristic_vector(net: Net, sequence: Sequence[TransitionRef]) -> npt.NDArray[np.int64]:
    """How many times each transition occurs in ``sequence`` (the vector ``s`` of eq. 3.2)."""
    s = np.zeros(len(net.transitions), dtype=np.int64)
    for t in sequence:
        s[_as_transition(net, t).index] += 1
    return s


def fundamental_equation(net: Net, marking: Marking,
                         firing_counts: npt.ArrayLike) -> npt.NDArray[np.int64]:
    """``M + W s``: the counts reached by any firing sequence with characteristic vector ``s``.

    Exact for nets whose arcs each move ``weight`` tokens (:attr:`Net.counts_exact`).
    """
    marking = _as_marking(net, marking)
    s = np.asarray(firing_counts, dtype=np.int64)
    if s.shape != (len(net.transitions),):
        raise MarkingError(f"firing_counts needs {len(net.transitions)} entries, got shape "
                           f"{s.shape}")
    if not net.counts_exact:
        raise NetStructureError(f"net {net.name!r} has multiset inscriptions, so token counts "
                                "do not follow M + W s")
    result: npt.NDArray[np.int64] = marking.counts + net.incidence @ s
    return result
