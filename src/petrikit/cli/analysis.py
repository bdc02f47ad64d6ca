"""Analysis: ``check``, ``reach``, ``query`` and ``mcc``."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import click

from petrikit.cli._app import cli
from petrikit.cli._common import (
    _FILE,
    Finding,
    Finite,
    Incomplete,
    _budget_options,
    _define_option,
    _jobs_option,
    _load,
    _make_budget,
    _Signals,
    exit_codes,
)
from petrikit.cli._render import _print_check, _print_query_results, _Progress, echo_json
from petrikit.io.atomic import write_text

if TYPE_CHECKING:
    from petrikit.core.petri.net import Net


_REQUIRABLE = ("bounded", "safe", "deadlock-free", "quasi-live", "live", "reversible")


def _requirements(text: str | None) -> list[str]:
    if not text:
        return []
    wanted = [w.strip() for w in text.split(",") if w.strip()]
    unknown = [w for w in wanted if w not in _REQUIRABLE]
    if unknown:
        raise click.BadParameter(f"unknown property {unknown[0]!r}; choose from "
                                 f"{', '.join(_REQUIRABLE)}", param_hint="--require")
    return wanted



@cli.command(epilog=exit_codes("a --require property not shown"))
@click.argument("file", type=_FILE)
@click.option("--json", "as_json", is_flag=True, help="One JSON object (see docs/analysis.md).")
@click.option("--max-states", type=click.IntRange(min=1), default=None,
              help="Explore at most this many states (default: no limit but memory).")
@_budget_options
@_jobs_option
@click.option("--require", "require", default=None, metavar="PROPS",
              help="Exit 1 unless these hold, e.g. bounded,safe,deadlock-free,live "
                   "(also quasi-live, reversible); only these are analysed.")
@_define_option
def check(file: str, as_json: bool, max_states: int | None, timeout: float | None,
          max_memory: str | None, jobs: int | None, require: str | None,
          defines: tuple[str, ...]) -> None:
    """Analyse a net: boundedness with witnesses, deadlocks, liveness, invariants,
    and the queries written in the file."""
    from petrikit.analysis.report import check as run_check

    wanted = _requirements(require)
    net = _load(file, defines)
    budget = _make_budget(timeout, max_memory, max_states, jobs)
    progress = _Progress(not as_json and sys.stderr.isatty())
    with _Signals(budget):
        try:
            report = run_check(net, budget=budget, progress=progress,
                               wanted=wanted or None,
                               on_bounds=None if as_json else
                               lambda bounds: progress.say_later(_bounds_line(bounds)))
            queries = _file_queries(net, budget)
        finally:
            progress.close()
    data = report.to_json()
    if queries is not None:
        data["queries"] = [r.to_json() for r in queries]
        data["complete"] = data["complete"] and all(r.value is not None for r in queries)
    if as_json:
        echo_json(data)
    else:
        _print_check(report, data)
        if queries:
            _print_query_results(queries)
    failed = [w for w in wanted if data[w.replace("-", "_")] is False]
    failed_queries = [r for r in queries or [] if r.value is False and r.kind != "bound"]
    if failed or failed_queries:
        from petrikit.analysis.report import yes_no

        shown = ", ".join(f"{w} ({yes_no(data[w.replace('-', '_')])})" for w in failed)
        shown_q = ", ".join(r.name for r in failed_queries)
        raise Finding("; ".join(x for x in (
            shown and f"required propert{'y' if len(failed) == 1 else 'ies'} not shown: "
                      f"{shown}",
            shown_q and f"queries false: {shown_q}") if x))
    undecided = [w for w in wanted if data[w.replace("-", "_")] is None]
    if not data["complete"] or undecided:
        raise Incomplete(f"incomplete ({data['stopped'] or 'not decided'}): "
                         + (", ".join(undecided) + " not decided" if undecided else
                            "some answers are unknown"))


def _bounds_line(bounds: Any) -> str:
    """The boundedness verdict, said while the state space for the other properties is
    explored (when that takes more than a second)."""
    from petrikit.analysis.report import yes_no

    how = ", ".join(bounds.methods) or "the methods above"
    return (f"petrikit: bounded: {yes_no(bounds.bounded)} ({how}, {bounds.seconds:.1f} s); "
            "exploring for the other properties")


def _file_queries(net: Net, budget: Any) -> list[Any] | None:
    """The queries a .pn file carries (``query`` blocks), answered."""
    from petrikit.analysis.query import net_queries, run_queries

    found = net_queries(net)
    if not found:
        return None
    return run_queries(net, found, budget=budget)




def _cluster_options(what: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """``--cluster`` (its help says what it does for the command) and ``--workers``,
    which ``reach`` and ``query`` share."""
    def wrap(f: Callable[..., Any]) -> Callable[..., Any]:
        f = click.option("--workers", type=click.IntRange(min=1, max=4096), default=None,
                         metavar="N", help="With --cluster: partitions, one worker each "
                         "(default: the cluster's CPUs).")(f)
        return click.option("--cluster", default=None, metavar="ray[://HOST:PORT]",
                            help=what)(f)
    return wrap


def _refuse_with(option: str, flags: tuple[tuple[str, Any], ...]) -> None:
    """A usage error for the first of ``flags`` (``(name, value)``) given with
    ``option``."""
    for flag, given in flags:
        if given:
            raise click.UsageError(f"{flag} does not go with {option}")


@cli.command(epilog=exit_codes())
@click.argument("file", type=_FILE)
@click.option("--json", "as_json", is_flag=True, help="Print the state_space object as JSON.")
@click.option("--no-edges", is_flag=True, help="Keep states only: the cheapest way to count.")
@click.option("--max-states", type=click.IntRange(min=1), default=None,
              help="Explore at most this many states (default: no limit but memory).")
@_budget_options
@click.option("--dot", "dot_file", type=click.Path(dir_okay=False, path_type=str), default=None,
              help="Write the reachability graph as DOT to this file.")
@click.option("--symmetry", "use_symmetry", is_flag=True,
              help="For a colored net that uses a sort symmetrically: store one marking per "
                   "class of markings that differ by a renaming of its colors, and count "
                   "the whole space from the classes' sizes.")
@click.option("--symbolic", is_flag=True,
              help="Count on decision diagrams built by saturation instead of storing every "
                   "marking: for bounded nets whose state space does not fit in memory "
                   "(docs/symbolic.md).")
@click.option("--jobs", type=click.IntRange(min=1, max=1024), default=None, metavar="N",
              help="Threads that explore (default: every core). The counts are the same "
                   "for any N; the states' numbering depends on N.")
@_cluster_options("Explore on a Ray cluster, the states partitioned between its workers: "
                  "'ray' starts one on this machine, 'ray://HOST:PORT' joins one (needs "
                  "petrikit[cluster]; docs/cluster.md).")
@_define_option
def reach(file: str, as_json: bool, no_edges: bool, max_states: int | None,
          timeout: float | None, max_memory: str | None, dot_file: str | None,
          use_symmetry: bool, symbolic: bool, jobs: int | None, cluster: str | None,
          workers: int | None, defines: tuple[str, ...]) -> None:
    """Explore the reachability graph and report its size."""
    from petrikit.analysis.portfolio import available_cores
    from petrikit.analysis.reachability import reachability_graph
    from petrikit.analysis.report import state_space_summary

    if workers is not None and cluster is None:
        raise click.UsageError("--workers goes with --cluster")
    if cluster is not None:
        _refuse_with("--cluster", (("--dot", dot_file), ("--symmetry", use_symmetry),
                                   ("--max-states", max_states), ("--jobs", jobs),
                                   ("--symbolic", symbolic)))
        _reach_cluster(_load(file, defines), cluster, workers, as_json,
                       _make_budget(timeout, max_memory, None))
        return
    if symbolic:
        _refuse_with("--symbolic", (("--dot", dot_file), ("--symmetry", use_symmetry),
                                    ("--max-states", max_states), ("--jobs", jobs)))
        _reach_symbolic(_load(file, defines), as_json, _make_budget(timeout, max_memory, None))
        return
    if dot_file and no_edges:
        raise click.UsageError("--dot needs the edges; drop --no-edges")
    if dot_file and use_symmetry:
        raise click.UsageError("--dot draws every marking; drop --symmetry")
    from petrikit.analysis.unfolding import finite_unfolding

    net = _load(file, defines)
    budget = _make_budget(timeout, max_memory, max_states)
    progress = _Progress(not as_json and sys.stderr.isatty())
    with _Signals(budget):
        # an infinite state space has no end to explore to: a pump (cheap to look for)
        # proves it, and then only the first states are explored
        pump = _a_pump(net, budget)
        if pump is not None and budget.max_states is None:
            from petrikit.analysis.report import COLORED_UNBOUNDED_BUDGET, UNBOUNDED_BUDGET

            budget.max_states = UNBOUNDED_BUDGET if net.is_plain else \
                COLORED_UNBOUNDED_BUDGET
        if pump is not None and not as_json:
            click.echo(f"petrikit: {net.name} is unbounded, so its state space is "
                       f"infinite: {_pump_text(pump)}; exploring the first "
                       f"{budget.max_states:,} states only", err=True)
        # a colored net with finite color sets is explored as its unfolding, on the kernel
        unfolding = finite_unfolding(net, budget=budget)
        sym = _symmetry_of(unfolding, net) if use_symmetry else None
        try:
            graph = reachability_graph(unfolding.net if unfolding else net,
                                       edges=not no_edges, parents=False,
                                       progress=progress, budget=budget, symmetry=sym,
                                       jobs=jobs or available_cores())
        finally:
            progress.close()
    summary = state_space_summary(graph, unfolding)
    if sym is not None:
        _count_classes(summary, graph, sym)
    if pump is not None:
        summary["unbounded"] = pump.to_dict()
    if dot_file:
        from petrikit.io.dot import graph_to_dot

        write_text(dot_file, graph_to_dot(graph))
    if as_json:
        echo_json(summary)
    else:
        flag = "complete" if graph.complete else f"incomplete ({graph.reason})"
        rate = graph.n_states / graph.seconds if graph.seconds else 0.0
        most = "at most" if graph.complete else "the explored states hold up to"
        classes = f" in {graph.n_states:,} classes ({sym.kind} symmetry of {sym.sort})" \
            if sym is not None else ""
        click.echo(f"{net.name}: {summary['states']:,} states, {summary['edges']:,} edges"
                   f"{classes}, {flag}, "
                   f"{graph.seconds:.3f} s ({rate:,.0f} {'classes' if sym else 'states'}/s); "
                   f"{most} "
                   f"{summary['max_tokens_in_place']} tokens in a place, "
                   f"{graph.max_tokens_per_marking} in a marking; engine: "
                   f"{summary['engine']}")
    if pump is not None:
        raise Incomplete(f"the state space is infinite (place {pump.place} is unbounded); "
                         f"{graph.n_states:,} states explored")
    if not graph.complete:
        raise Incomplete(f"the state space is incomplete ({graph.reason})")


def _reach_cluster(net: Net, cluster: str, workers: int | None, as_json: bool,
                   budget: Any) -> None:
    """``reach --cluster``: the counts from a distributed exploration."""
    from petrikit.analysis.distributed import explore_distributed
    from petrikit.analysis.unfolding import finite_unfolding

    progress = _Progress(not as_json and sys.stderr.isatty())
    with _Signals(budget):
        unfolding = finite_unfolding(net, budget=budget)
        try:
            space = explore_distributed(unfolding.net if unfolding else net, cluster=cluster,
                                        workers=workers, parents=False, budget=budget,
                                        progress=progress)
        finally:
            progress.close()
    if as_json:
        data = space.to_dict()
        data["net"] = net.name
        echo_json(data)
    else:
        flag = "complete" if space.complete else f"incomplete ({space.reason})"
        shares = ", ".join(f"{w['states']:,}" for w in space.workers)
        click.echo(f"{net.name}: {space.states:,} states, {space.edges:,} edges, {flag}, "
                   f"{space.seconds:.3f} s, {space.levels} levels; at most "
                   f"{space.max_tokens_in_place} tokens in a place, "
                   f"{space.max_tokens_per_marking} in a marking; engine: {space.engine}, "
                   f"states per worker: {shares}")
        for note in space.notes:
            click.echo(f"petrikit: {note}", err=True)
    if not space.complete:
        raise Incomplete(f"the state space is incomplete ({space.reason})")


def _query_cluster(net: Net, asked: list[Any], cluster: str, workers: int | None,
                   budget: Any) -> list[Any]:
    """``query --cluster``: each EF or AG question by one distributed exploration,
    with the formula (or its negation) as the goal."""
    from petrikit.analysis.distributed import explore_distributed
    from petrikit.analysis.query.solve import QueryResult
    from petrikit.core.petri.formula import negate

    for q in asked:
        if q.kind not in ("EF", "AG"):
            raise click.UsageError(f"--cluster answers EF and AG questions of state "
                                   f"formulas; {q.text!r} is a {q.kind} question")
    results = []
    for q in asked:
        goal = q.formula if q.kind == "EF" else negate(q.formula)
        space = explore_distributed(net, cluster=cluster, workers=workers, goal=goal,
                                    budget=budget)
        reached = space.goal_reached
        value = None if reached is None else reached if q.kind == "EF" else not reached
        note = "" if value is not None else f"the exploration is incomplete ({space.reason})"
        results.append(QueryResult(q, value, (f"distributed exploration, {space.engine}",),
                                   witness=space.goal_trace if reached else None, note=note,
                                   seconds=space.seconds))
    return results


def _reach_symbolic(net: Net, as_json: bool, budget: Any) -> None:
    """``reach --symbolic``: the state space's counts from its decision diagram."""
    from petrikit.analysis.symbolic import symbolic_space
    from petrikit.analysis.unfolding import finite_unfolding

    unfolding = finite_unfolding(net, budget=budget)
    with _Signals(budget):
        space = symbolic_space(unfolding.net if unfolding else net, budget=budget)
        summary = space.summary()
    if unfolding is not None:
        from petrikit.analysis.report import through_unfolding

        summary["engine"] = through_unfolding(unfolding, summary["engine"])
    if as_json:
        echo_json(summary)
    elif space.complete:
        click.echo(f"{net.name}: {summary['states']:,} states, {summary['edges']:,} edges, "
                   f"complete, {summary['seconds']:.3f} s; at most "
                   f"{summary['max_tokens_in_place']} tokens in a place, "
                   f"{summary['max_tokens_per_marking']} in a marking; engine: "
                   f"{summary['engine']}")
    if not space.complete:
        raise Incomplete(f"the decision diagram is unfinished ({space.reason}) after "
                         f"{summary['nodes']:,} nodes")


def _symmetry_of(unfolding: Any, net: Net) -> Any:
    """The symmetry ``reach --symmetry`` uses, or None (said on stderr)."""
    from petrikit.analysis.symmetry import find_symmetry

    sym = find_symmetry(unfolding) if unfolding is not None else None
    if sym is None:
        click.echo(f"petrikit: {net.name} uses no sort symmetrically (or is not a finite "
                   "colored net): every marking is explored", err=True)
    return sym


def _count_classes(summary: dict[str, Any], graph: Any, sym: Any) -> None:
    """The whole space's counts from the quotient's (when it is complete; else its own
    counts stay)."""
    from petrikit.analysis.symmetry import whole_space

    summary["classes"] = graph.n_states
    summary["symmetry"] = {"sort": sym.sort, "kind": sym.kind, "colors": len(sym.blocks)}
    if graph.complete:
        summary["states"], summary["edges"] = whole_space(sym, graph)


def _a_pump(net: Net, budget: Any) -> Any:
    """A replayed pumping sequence, if a short search finds one.  A few thousand
    markings, depth first, and no LP: a bounded net (most nets) pays milliseconds and
    no scipy import, and the pumps of unbounded nets are short."""
    from petrikit.analysis.pumping import find_pumps

    if net.has_inhibitors:
        return None
    if net.is_plain:
        from petrikit.analysis.invariants import positive_invariant
        from petrikit.core.petri.matrices import steps

        # no firing adds to the token total (as in Kanban), or a positive P-invariant
        # holds: the net is bounded, and no pump exists to look for (the gains are
        # exact integers)
        gains = steps(net).gains()
        if not len(gains) or max(gains) <= 0 or positive_invariant(net) is not None:
            return None
    found = find_pumps(net, budget=budget.slice(0.1, at_most=5.0), max_nodes=3_000,
                       first=True)
    return next(iter(found.values()), None)


def _pump_text(w: Any) -> str:
    gain = w.after.get(w.place, 0) - w.before.get(w.place, 0)
    return (f"fire [{' '.join(w.prefix) or 'nothing'}] from M0, then each round of "
            f"[{' '.join(w.pump)}] adds {gain} token(s) to {w.place}")


_NO_REDUCE_HELP = ("Analyse the net as it is, without the structural reductions made "
                   "for the question (see petrikit reduce).")
_NO_STUBBORN_HELP = ("Explore every interleaving, without stubborn sets (partial-order "
                     "reduction, used for deadlock questions).")


@cli.command("query", epilog=exit_codes("a query answered FALSE", max_states=False))
@click.argument("file", type=_FILE)
@click.argument("queries", nargs=-1)
@click.option("--json", "as_json", is_flag=True, help="One JSON object per query, one per line.")
@_budget_options
@_jobs_option
@click.option("--no-reduce", "no_reduce", is_flag=True, help=_NO_REDUCE_HELP)
@click.option("--no-stubborn", "no_stubborn", is_flag=True, help=_NO_STUBBORN_HELP)
@_cluster_options("Answer EF and AG questions of state formulas by exploring on a Ray "
                  "cluster (docs/cluster.md), with a shortest witness.")
@_define_option
def query_cmd(file: str, queries: tuple[str, ...], as_json: bool, timeout: float | None,
              max_memory: str | None, jobs: int | None, no_reduce: bool, no_stubborn: bool,
              cluster: str | None, workers: int | None, defines: tuple[str, ...]) -> None:
    """Ask questions of a net: 'EF (p >= 2 and fireable(t))', 'AG not deadlock',
    'bound(p, q)', CTL such as 'AG EF home' or 'A[p U q]', LTL such as
    'A G (pressed -> F released)'.  Without QUERIES, the file's own query
    declarations are asked.  FALSE answers come with a counterexample (a lasso
    for runs that loop).  The language is in docs/analysis.md."""
    from petrikit.analysis.query import parse_query, run_queries
    from petrikit.analysis.unfolding import finite_unfolding

    net = _load(file, defines)
    texts = [(f"query {i + 1}", "", text) for i, text in enumerate(queries)] or \
        [(f"query {name}", name, text) for name, text in net.queries]
    if not texts:
        raise click.UsageError(f"{file} declares no query; give one, e.g. 'EF deadlock'")
    budget = _make_budget(timeout, max_memory, None, jobs)
    with _Signals(budget):
        # a colored net with finite color sets is answered on its unfolding (C kernel)
        unfolding = finite_unfolding(net, budget=budget)
        target = unfolding.net if unfolding is not None else net
        asked = [parse_query(text, target, name=name, where=where, unfolding=unfolding)
                 for where, name, text in texts]
        if cluster is not None:
            results = _query_cluster(target, asked, cluster, workers, budget)
        else:
            if workers is not None:
                raise click.UsageError("--workers goes with --cluster")
            results = run_queries(target, asked, budget=budget, reduce=not no_reduce,
                                  por=not no_stubborn)
    for r in results:
        echo_json(r.to_json()) if as_json else click.echo(r.text())
    if any(r.value is False for r in results):
        raise Finding(f"{sum(r.value is False for r in results)} of {len(results)} "
                      "queries answered FALSE")
    if any(r.value is None for r in results):
        raise Incomplete(f"{sum(r.value is None for r in results)} of {len(results)} "
                         "queries not decided")


@cli.command("mcc", epilog=exit_codes(max_states=False))
@click.argument("directory", default=".", type=click.Path(file_okay=False, path_type=str))
@click.option("--examination", default=None, metavar="NAME",
              help="StateSpace, UpperBounds, ReachabilityCardinality, ReachabilityFireability, "
                   "ReachabilityDeadlock, OneSafe, StableMarking, QuasiLiveness, Liveness "
                   "(default: $BK_EXAMINATION, else all of them).")
@click.option("--timeout", type=Finite(min=0, min_open=True), default=None,
              metavar="SECONDS", help="Time for each examination (default: "
                                      "$BK_TIME_CONFINEMENT, else none).")
@click.option("--max-memory", default=None, metavar="SIZE",
              help="Stop when the process holds this much memory (default: 80% of RAM).")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object per examination instead of the contest's lines.")
@_jobs_option
@click.option("--no-reduce", "no_reduce", is_flag=True, help=_NO_REDUCE_HELP)
@click.option("--no-stubborn", "no_stubborn", is_flag=True, help=_NO_STUBBORN_HELP)
def mcc_cmd(directory: str, examination: str | None, timeout: float | None,
            max_memory: str | None, as_json: bool, jobs: int | None, no_reduce: bool,
            no_stubborn: bool) -> None:
    """Run Model Checking Contest examinations on DIRECTORY (model.pnml and the property
    files), printing the contest's FORMULA / STATE_SPACE / CANNOT_COMPUTE lines."""
    from petrikit import mcc

    exams = [examination or os.environ.get("BK_EXAMINATION") or ""]
    if not exams[0]:
        exams = list(mcc.EXAMINATIONS)
    seconds = mcc.working_seconds(timeout)
    incomplete = False
    for exam in exams:
        budget = _make_budget(seconds, max_memory, None, jobs)
        with _Signals(budget):
            outcome = mcc.run(directory, exam, budget=budget, reduce=not no_reduce,
                              por=not no_stubborn)
        if as_json:
            echo_json(outcome.to_json())
        else:
            for line in outcome.lines:
                click.echo(line)
        if outcome.note and not as_json:
            click.echo(f"petrikit: {exam}: {outcome.note}", err=True)
        incomplete = incomplete or not outcome.complete
        if budget.cancelled:
            break
    if incomplete:
        raise Incomplete("some answers were not decided")



@cli.command("reduce", epilog=exit_codes(max_states=False))
@click.argument("file", type=_FILE)
@click.option("--for", "question", type=click.Choice(["reachability", "deadlock", "ctl", "ltl"]),
              default="reachability", show_default=True,
              help="The class of questions the reduced net must still answer.")
@click.option("--keep", default="", metavar="NAMES",
              help="Places and transitions your questions name (comma-separated): never "
                   "removed (a transition only when it can never fire).")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str), default=None,
              help="Write the reduced net here (.pn or .pnml; without it, only the report).")
@click.option("--json", "as_json", is_flag=True, help="The report as one JSON object.")
@_define_option
def reduce_cmd(file: str, question: str, keep: str, output: str | None, as_json: bool,
               defines: tuple[str, ...]) -> None:
    """Shrink a net by structural reductions that keep the answers to one class of
    questions (dead transitions, constant, unread and parallel places, duplicate
    transitions; for reachability also transitions that change nothing; for
    reachability and deadlock also chains fused by agglomeration), and say what each
    rule removed.  See docs/analysis.md, "Structural reductions"."""
    from petrikit.analysis.reduction import reduce
    from petrikit.io import save

    net = _load(file, defines)
    names = [n.strip() for n in keep.split(",") if n.strip()]
    unknown = [n for n in names if n not in net.place_names and n not in net.transition_names]
    if unknown:
        raise click.BadParameter(f"{unknown[0]!r} is neither a place nor a transition of "
                                 f"{net.name!r}", param_hint="--keep")
    r = reduce(net, question,  # type: ignore[arg-type]
               keep_places=[n for n in names if n in net.place_names],
               keep_transitions=[n for n in names if n in net.transition_names])
    if output is not None:
        if not output.endswith((".pn", ".pnml")):
            raise click.BadParameter("write the reduced net as .pn or .pnml", param_hint="-o")
        save(r.net, output)
    if as_json:
        echo_json(r.to_json() | {"output": output})
        return
    click.echo(f"{net.name}: {len(net.places)} places -> {len(r.net.places)}, "
               f"{len(net.transitions)} transitions -> {len(r.net.transitions)} "
               f"(for {question})")
    click.echo(f"  {r.summary()}")
    if output is not None:
        click.echo(f"  written to {output}")
