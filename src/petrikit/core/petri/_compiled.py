"""What the semantics needs of each transition, computed once when a net is built.

:func:`compile_transition` splits a transition's arcs into plain and colored
inputs and outputs, turns input inscriptions into binding terms, compiles
guards, delays and output inscriptions, and checks that every variable they
use is bound by an input arc or an event field.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from petrikit.core.petri.expr import (
    Const,
    Copies,
    Evaluator,
    MSum,
    Name,
    Node,
    TupleExpr,
    compile_expression,
)
from petrikit.errors import NetStructureError

if TYPE_CHECKING:
    from petrikit.core.petri.net import Arc, Net

__all__ = ["CompiledTransition", "InputTerm", "compile_transition"]


@dataclass(frozen=True, slots=True)
class InputTerm:
    """One term ``count'pattern`` of an input inscription, ready for binding."""

    count: Evaluator
    pattern: Node                 # a Name, a TupleExpr of patterns, or any expression
    binds: tuple[str, ...]        # variables this term can bind


@dataclass(frozen=True, slots=True)
class CompiledTransition:
    """What the semantics needs of one transition, computed once at build time."""

    index: int
    name: str
    plain: bool                              # no colored arc, no variables
    inputs_plain: tuple[tuple[int, int], ...]    # (place, weight) for plain input places
    inputs_colored: tuple[tuple[int, int, tuple[InputTerm, ...], str], ...]
    outputs_plain: tuple[tuple[int, int], ...]
    outputs_colored: tuple[tuple[int, int, Evaluator, str], ...]
    guard: Evaluator | None
    guard_constant: bool | None              # a guard with no variables, decided once
    delay: Evaluator | None
    variables: tuple[str, ...]
    fields: tuple[str, ...]
    change: tuple[tuple[int, int], ...] = ()  # (place, net change) of plain arcs, non-zero only


def _pattern_binds(node: Node, constants: Mapping[str, Any]) -> tuple[str, ...] | None:
    """Variables a pattern binds, or None when the node is an expression, not a pattern."""
    if isinstance(node, Name):
        return () if node.id in constants else (node.id,)
    if isinstance(node, TupleExpr):
        out: list[str] = []
        for item in node.items:
            sub = _pattern_binds(item, constants)
            if sub is None:
                if item.free_names() - set(constants):
                    return None
                continue
            out.extend(sub)
        return tuple(out)
    if isinstance(node, Const):
        return ()
    return None


def _input_terms(node: Node, constants: Mapping[str, Any]) -> list[tuple[Node, Node]]:
    if isinstance(node, MSum):
        return [pair for t in node.terms for pair in _input_terms(t, constants)]
    if isinstance(node, Copies):
        return [(node.count, node.value)]
    return [(Const(1), node)]


def compile_transition(net: Net, index: int, arcs: list[Arc]) -> CompiledTransition:
    t = net.transitions[index]
    constants = net._constants
    pidx = net._place_index
    in_plain: list[tuple[int, int]] = []
    in_colored: list[tuple[int, int, tuple[InputTerm, ...], str]] = []
    out_plain: list[tuple[int, int]] = []
    out_colored: list[tuple[int, int, Evaluator, str]] = []
    bound: list[str] = list(t.trigger.fields)
    deferred: list[tuple[str, Node]] = []   # (where, node) checked once all binders are known

    for a in arcs:
        if a.kind != "input":
            continue
        p = pidx[a.place]
        where = f"transition {t.name!r}, {a}"
        if a.inscription is None:
            in_plain.append((p, a.weight))
            continue
        terms = []
        for count_node, pattern in _input_terms(a.inscription, constants):
            binds = _pattern_binds(pattern, constants)
            deferred.append((where, count_node))
            if binds is None:
                deferred.append((where, pattern))
                binds = ()
            else:
                # parts of a tuple pattern that are expressions still need their variables
                for name in binds:
                    if name not in bound:
                        bound.append(name)
            terms.append(InputTerm(compile_expression(count_node, constants), pattern, binds))
        in_colored.append((p, a.weight, tuple(terms), where))
    for a in arcs:
        if a.kind != "output":
            continue
        p = pidx[a.place]
        where = f"transition {t.name!r}, {a}"
        if a.inscription is None:
            out_plain.append((p, a.weight))
            continue
        deferred.append((where, a.inscription))
        out_colored.append((p, a.weight, compile_expression(a.inscription, constants), where))
    guard = delay = None
    guard_constant: bool | None = None
    if t.guard is not None:
        deferred.append((f"transition {t.name!r} guard", t.guard))
        guard = compile_expression(t.guard, constants)
        if not (t.guard.free_names() - set(constants)):
            value = guard({})
            if not isinstance(value, bool):
                raise NetStructureError(f"transition {t.name!r}: guard {t.guard} is "
                                        f"{value!r}, not true or false", element=t.name)
            guard_constant = value
    if t.trigger.delay is not None:
        deferred.append((f"transition {t.name!r} delay", t.trigger.delay))
        delay = compile_expression(t.trigger.delay, constants)
    known = set(bound) | set(constants)
    for where, node in deferred:
        missing = sorted(node.free_names() - known)
        if missing:
            names = ", ".join(repr(m) for m in missing)
            raise NetStructureError(
                f"{where}: variable {names} is bound by no input arc"
                + (" or event field" if t.trigger.kind == "on" else "")
                + (f"; known constants: {', '.join(sorted(constants))}" if constants else ""),
                element=t.name)
    plain = not in_colored and not out_colored and not bound and (
        t.guard is None or guard_constant is not None)
    net_change: dict[int, int] = {}
    for p, w in in_plain:
        net_change[p] = net_change.get(p, 0) - w
    for p, w in out_plain:
        net_change[p] = net_change.get(p, 0) + w
    return CompiledTransition(
        change=tuple(sorted((p, d) for p, d in net_change.items() if d)),
        index=index, name=t.name, plain=plain,
        inputs_plain=tuple(in_plain), inputs_colored=tuple(in_colored),
        outputs_plain=tuple(out_plain), outputs_colored=tuple(out_colored),
        guard=guard, guard_constant=guard_constant, delay=delay,
        variables=tuple(bound), fields=t.trigger.fields)
