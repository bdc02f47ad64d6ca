"""Answering CTL and LTL queries: cheap rewrites first, then growing parts of the space.

For each open formula, in this order:

1. *simplify* (``INITIAL_MARKING``, ``STATE_EQUATION``): the state subformulas
   outside every temporal operator are read at the initial marking, and
   constants folded through the operators (``EF false = false``, ``AX false =
   deadlock`` ...), which often leaves a constant.  When the space proves
   larger than the first part explored, a state subformula inside an operator
   that the state equation proves unreachable (or whose negation it proves
   unreachable) is replaced by false (true): every marking a run passes
   through is reachable.  On nets of more than 1,000 transitions only the LP
   relaxation is solved (an integer program per atom can take the budget).
2. *explore* (``EXPLICIT``, ``CTL_PARTIAL``, ``LTL_SCC``): breadth-first parts
   of the state space of growing size (4,096 states, four times more each
   time up to 262,144, then all the budget allows), each checked three-valued
   (CTL: :mod:`.ctl`) or for an accepting lasso of the product with the negated formula's automaton
   (LTL: :mod:`.lasso`).  A formula is answered as soon as a part decides it;
   the complete space decides every one.

Runs are maximal (:mod:`.ctl`).  The CTL consensus answers of the Model
Checking Contest fix the reading of a dead marking (``EX φ`` is false there);
for LTL an answer is given only when both readings of a finite run (it ends,
or its dead marking repeats forever) agree, so a convention cannot make an
answer wrong.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from petrikit.core.petri.formula import (
    And,
    Const,
    Deadlock,
    Formula,
    Not,
    Or,
    Path,
    Temporal,
    is_state,
    junction,
    negate,
)

if TYPE_CHECKING:
    from petrikit.analysis.query.solve import QueryResult, Solver

__all__ = ["STAGES", "fold", "solve_temporal"]

STAGES = (1 << 12, 1 << 14, 1 << 16, 1 << 18)    # partial spaces tried before the whole
MAX_SETTLED_ATOMS = 40                   # state-equation checks of atoms per formula
MAX_INTEGER_TRANSITIONS = 1_000          # larger nets settle atoms by the LP alone


def fold(f: Formula) -> Formula:
    """Constants folded through the boolean and temporal operators (maximal runs)."""
    if isinstance(f, Not):
        g = fold(f.item)
        if isinstance(g, Const):
            return Const(not g.value)
        return g.item if isinstance(g, Not) else Not(g)
    if isinstance(f, And | Or):
        return junction(type(f), (fold(y) for y in f.items))
    if isinstance(f, Temporal):
        args = tuple(fold(x) for x in f.args)
        if f.op in ("F", "G") and isinstance(args[0], Const):
            return args[0]             # every state has a maximal run: EG true, AF false...
        if f.op == "X" and isinstance(args[0], Const):
            # a dead marking has no successor: EX true is "not dead", AX false "dead"
            if f.path == "E":
                return Not(Deadlock()) if args[0].value else Const(False)
            return Const(True) if args[0].value else Deadlock()
        if f.op == "U":
            a, b = args
            if isinstance(b, Const):
                return b
            if isinstance(a, Const) and not a.value:
                return b
        return Temporal(f.path, f.op, args)
    if isinstance(f, Path):
        args = tuple(fold(x) for x in f.args)
        if f.op in ("F", "G") and isinstance(args[0], Const):
            return args[0]
        if f.op == "X" and isinstance(args[0], Const) and not args[0].value:
            return Const(False)
        if f.op in ("U", "R") and isinstance(args[1], Const):
            return args[1]
        return Path(f.op, args)
    return f


def _at_m0(f: Formula, holds: Any) -> Formula:
    """State subformulas outside every temporal operator, replaced by their value at M0."""
    if is_state(f):
        return Const(bool(holds(f)))
    if isinstance(f, Not):
        return Not(_at_m0(f.item, holds))
    if isinstance(f, And | Or):
        return type(f)(tuple(_at_m0(x, holds) for x in f.items))
    return f


def _settle(f: Formula, settled: Any) -> Formula:
    """State subformulas under temporal operators, replaced where ``settled`` decides."""
    if is_state(f):
        value = settled(f)
        return f if value is None else Const(value)
    if isinstance(f, Not):
        return Not(_settle(f.item, settled))
    if isinstance(f, And | Or):
        return type(f)(tuple(_settle(x, settled) for x in f.items))
    if isinstance(f, Temporal):
        return Temporal(f.path, f.op, tuple(_settle(x, settled) for x in f.args))
    if isinstance(f, Path):
        return Path(f.op, tuple(_settle(x, settled) for x in f.args))
    return f


def _state_parts(f: Formula) -> list[Formula]:
    """The maximal state subformulas of ``f`` below a temporal operator."""
    out: list[Formula] = []

    def walk(g: Formula, under: bool) -> None:
        if is_state(g):
            if under and not isinstance(g, Const) and g not in out:
                out.append(g)
            return
        if isinstance(g, Not):
            walk(g.item, under)
        elif isinstance(g, And | Or):
            for x in g.items:
                walk(x, under)
        elif isinstance(g, Temporal | Path):
            for x in g.args:
                walk(x, True)

    walk(f, False)
    return out


def solve_temporal(solver: Solver, results: list[QueryResult]) -> None:
    """Answer the CTL and LTL queries among ``results`` (see the module's text)."""
    work: dict[int, tuple[Formula, tuple[str, ...]]] = {}
    for r in results:
        f = _at_start(solver, r)
        if not isinstance(f, Const):
            work[id(r)] = (f, ())
    open_ = [r for r in results if id(r) in work]
    if open_:
        _explore(solver, open_, work)


def _plain(solver: Solver) -> bool:
    """Is enabling read off the counts (so state formulas can be evaluated at M0)?"""
    return solver.net.is_plain or solver._oblivious()


def _at_start(solver: Solver, r: QueryResult) -> Formula:
    """The query's formula with its initial-marking parts read; answers ``r`` when that
    decides it (a CTL formula holds at M0; an LTL one on every run)."""
    from petrikit.analysis.query.solve import _holds

    net = solver.net
    f = r.query.formula
    assert f is not None
    if not _plain(solver):
        g = fold(f)
    else:
        g = fold(_at_m0(f, lambda x: _holds(net, net.initial_marking.counts, x)))
    if isinstance(g, Const):
        _answer(r, g.value, ("INITIAL_MARKING",))
    return g


def _settled(solver: Solver, f: Formula) -> Formula:
    """``f`` with the state subformulas under its operators that the state equation
    settles replaced by constants, then folded (``f`` itself when nothing is settled)."""
    from petrikit.analysis.query.solve import _holds
    from petrikit.core.petri.matrices import lp_trusted

    net = solver.net
    if not _plain(solver) or not lp_trusted(net):
        return f
    parts = _state_parts(f)[:MAX_SETTLED_ATOMS]
    cache: dict[Formula, bool | None] = {}
    # the integer program (refined by traps) settles more atoms, but one per atom can
    # take the whole budget on a net of thousands of transitions: there, the LP only
    integer = len(net.transitions) <= MAX_INTEGER_TRANSITIONS

    def settled(x: Formula) -> bool | None:
        if x not in parts or solver.budget.exhausted():
            return None
        if x not in cache:
            cache[x] = None
            if solver._state_equation_refutes(x, integer=integer):
                cache[x] = False
            elif solver._state_equation_refutes(negate(x), integer=integer):
                cache[x] = True
        return cache[x]

    g = fold(_settle(f, settled))
    if g == f:
        return f
    return fold(_at_m0(g, lambda x: _holds(net, net.initial_marking.counts, x)))


def _answer(r: QueryResult, value: bool, techniques: tuple[str, ...]) -> None:
    r.value = value
    r.techniques = techniques


def _explore(solver: Solver, results: list[QueryResult],
             work: dict[int, tuple[Formula, tuple[str, ...]]]) -> None:
    from petrikit.analysis.query.ltl import AutomatonTooLarge, translate
    from petrikit.analysis.query.space import Space, Stopped
    from petrikit.analysis.reachability import reachability_graph

    automata: dict[int, Any] = {}

    def automaton(r: QueryResult) -> bool:
        try:
            automata[id(r)] = translate(Not(work[id(r)][0]), solver.budget)
        except AutomatonTooLarge as err:
            r.note = f"not decided: the automaton of its negation: {err}"
            return False
        return True

    pending = [r for r in results if r.kind == "CTL" or automaton(r)]
    sizes = [*STAGES, None]
    for stage, size in enumerate(sizes):
        if not pending or solver.budget.exhausted():
            break
        if stage == 1:
            # the space is more than a few thousand states: now the state equation is
            # worth its LPs, on the atoms of what is still open
            settling = solver.budget
            solver.budget = settling.slice(0.25)
            try:
                for r in list(pending):
                    f, _ = work[id(r)]
                    g = _settled(solver, f)
                    if g == f:
                        continue
                    if isinstance(g, Const):
                        _answer(r, g.value, ("STATE_EQUATION",))
                        pending.remove(r)
                        continue
                    work[id(r)] = (g, ("STATE_EQUATION",))
                    if r.kind == "LTL" and not automaton(r):
                        pending.remove(r)
            finally:
                solver.budget = settling
            if not pending:
                break
        last = size is None
        if last and any(r.kind == "CTL" for r in pending):
            # before the whole explicit space: the CTL fixpoints on decision diagrams
            _on_diagrams(solver, pending, work)
            if not pending:
                break
        # the checks after the last exploration cannot be interrupted: leave them time
        budget = solver.budget.slice(0.25) if last else solver.budget.slice(0.3)
        graph = reachability_graph(solver.net, max_states=size, edges=True, parents=False,
                                   budget=budget)
        space = Space.of(solver.net, graph, solver.budget)
        tag = "EXPLICIT" if space.complete else None
        for r in list(pending):
            if solver.budget.exhausted():
                break
            f, before = work[id(r)]
            try:
                done = _check(r, f, before, space, tag, automata)
            except Stopped:
                break
            if done:
                pending.remove(r)
        if space.complete:
            break


def _on_diagrams(solver: Solver, pending: list[QueryResult],
                 work: dict[int, tuple[Formula, tuple[str, ...]]]) -> None:
    """The pending CTL queries answered by the symbolic fixpoints on the reachable set
    (:meth:`~petrikit.analysis.symbolic.SymbolicSpace.ctl`), when the net suits the
    decision diagrams; each answered one leaves ``pending``."""
    from petrikit.analysis.symbolic import SymbolicError, SymbolicStopped

    space = solver.symbolic()
    if space is None:
        return
    for r in [r for r in pending if r.kind == "CTL"]:
        if solver.budget.exhausted():
            return
        f, before = work[id(r)]
        try:
            value = space.holds_initially(f)
        except (SymbolicStopped, SymbolicError):
            return
        _answer(r, value, (*before, "DECISION_DIAGRAMS"))
        pending.remove(r)


def _check(r: QueryResult, f: Formula, before: tuple[str, ...], space: Any,
           tag: str | None, automata: dict[int, Any]) -> bool:
    """Try one formula on one space; True when it is answered (or cannot be)."""
    from petrikit.analysis.query.ctl import explain, label
    from petrikit.analysis.query.lasso import find_lasso

    if r.kind == "CTL":
        sure, maybe = label(f, space)
        if not (sure[0] or not maybe[0]):
            return False
        value = bool(sure[0])
        _answer(r, value, (*before, tag or "CTL_PARTIAL"))
        _attach(r, explain(f, space, value))
        return True
    aut = automata[id(r)]
    ends = find_lasso(aut, space)
    # the other reading of a finite run (its dead marking repeats) must agree
    stutters = find_lasso(aut, space, stutter=True) if space.dead.any() else ends
    if ends is not None and stutters is not None:
        _answer(r, False, (*before, "LTL_SCC" if tag else "LTL_PARTIAL"))
        _attach(r, ends.explained(space))
        return True
    if space.complete and ends is None and stutters is None:
        _answer(r, True, (*before, "LTL_SCC"))
        return True
    if space.complete:
        r.note = ("not decided: the formula holds on the runs that end in a dead "
                  "marking under one reading of a finite run and not the other")
        return True
    return False


def _attach(r: QueryResult, how: Any) -> None:
    if how is None:
        return
    r.witness = how.prefix
    r.cycle = how.cycle
    r.ends_dead = how.dead
