"""The ``petrikit`` command.

Exit codes: 0 done, 1 a finding (a ``--require`` or a query that failed),
2 bad input or usage, 3 incomplete (a budget, ``--max-states``, SIGINT or SIGTERM
stopped an analysis before it decided everything; the report is still printed).
Errors are one-line messages (DSL errors add the source line and a caret),
never tracebacks.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import pathlib
import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Self

import click

from petrikit.errors import PetriError
from petrikit.io.jsonout import jsonable, marking_json

if TYPE_CHECKING:
    from petrikit.core.petri.marking import Marking
    from petrikit.core.petri.net import Net
    from petrikit.core.petri.runner import Firing, Runner
    from petrikit.core.petri.sync import Event

__all__ = ["main"]


class Finding(Exception):
    """A check that failed: exit code 1, with a message."""


class Incomplete(Exception):
    """An analysis that stopped before it decided everything: exit code 3."""


EXIT_CODES = """Exit codes: 0 done, 1 a --require or query failed, 2 bad input,
3 incomplete (budget, --max-states, SIGINT or SIGTERM; the report is still printed)."""


def _budget_options(f: Callable[..., Any]) -> Callable[..., Any]:
    f = click.option("--max-memory", default=None, metavar="SIZE",
                     help="Stop analysing when the process holds this much memory, e.g. 4G "
                          "(default: 80% of the machine's memory).")(f)
    return click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=None,
                        metavar="SECONDS", help="Stop analysing after this long; what was "
                                                "decided is still reported.")(f)


def _make_budget(timeout: float | None, max_memory: str | None,
                 max_states: int | None) -> Any:
    from petrikit.analysis.budget import Budget, parse_size

    if max_memory is None:
        memory: int | None = _default_memory()
    else:
        try:
            memory = parse_size(max_memory)
        except ValueError as err:
            raise click.BadParameter(str(err), param_hint="--max-memory") from None
    return Budget(timeout=timeout, max_memory=memory, max_states=max_states)


def _default_memory() -> int | None:
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") * 0.8)
    except (ValueError, OSError):  # pragma: no cover - not POSIX
        return None


class _Signals:
    """While an analysis runs, SIGINT and SIGTERM cancel its budget instead of killing
    the process, so the report of what was decided is still printed."""

    def __init__(self, budget: Any) -> None:
        self.budget = budget
        self.saved: dict[int, Any] = {}

    def __enter__(self) -> Self:
        import signal

        def stop(signum: int, frame: Any) -> None:
            del frame
            self.budget.cancel(signal.Signals(signum).name)

        for sig in (signal.SIGINT, signal.SIGTERM):
            with contextlib.suppress(ValueError):   # not the main thread: leave it be
                self.saved[sig] = signal.signal(sig, stop)
        return self

    def __exit__(self, *exc: object) -> None:
        import signal

        for sig, handler in self.saved.items():
            signal.signal(sig, handler)


def _marking_text(marking: Marking) -> str:
    parts = []
    for name, value in marking.to_dict(skip_empty=True).items():
        if isinstance(value, dict):
            inner = " ".join(f"{n}'{v}" for v, n in value.items())
            parts.append(f"{name}[{inner}]")
        else:
            parts.append(f"{name}={value}")
    return " ".join(parts) or "(empty)"


def _payload_text(payload: Any) -> str:
    return ", ".join(f"{k}={v}" for k, v in payload.items())


def _defines(values: tuple[str, ...]) -> dict[str, Any]:
    from petrikit.dsl import parse_define

    out: dict[str, Any] = {}
    for text in values:
        name, value = parse_define(text)
        out[name] = value
    return out


def _load(file: str, defines: tuple[str, ...]) -> Net:
    from petrikit.io import load

    return load(file, defines=_defines(defines))


def _define_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("-D", "defines", multiple=True, metavar="NAME=VALUE",
                        help="Set a net parameter (repeatable), e.g. -D N=7.")(f)


_FILE = click.Path(dir_okay=False, path_type=str)


@click.group(invoke_without_command=True, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="petrikit", prog_name="petrikit")
@click.pass_context
def cli(ctx: click.Context) -> None:
    """petrikit: non-autonomous colored Petri nets.

    Run without a command, it plays the bundled example (``petrikit example``).
    """
    if ctx.invoked_subcommand is None:
        ctx.invoke(example)


# ---------------------------------------------------------------- running


def _trace(runner: Runner, as_json: bool, firings: list[Firing], dropped: list[Event],
           title: str) -> None:
    if as_json:
        for f in firings:
            click.echo(json.dumps({"kind": "firing", "time": f.time, "transition": f.transition,
                                   "binding": jsonable(dict(f.binding)),
                                   "event": f.event.name if f.event else None,
                                   "marking": marking_json(f.marking)}))
        for e in dropped:
            click.echo(json.dumps({"kind": "dropped", "time": e.time, "event": e.name,
                                   "payload": jsonable(dict(e.payload))}))
        return
    from rich.console import Console
    from rich.table import Table

    console = Console()
    console.print(title)
    table = Table("time (s)", "transition", "binding", "event", "marking after")
    for f in firings:
        table.add_row(f"{f.time:.3f}", f.transition,
                      ", ".join(f"{k}={v}" for k, v in f.binding.items()),
                      f.event.name if f.event else "", _marking_text(f.marking))
    console.print(table)
    for e in dropped:
        console.print(f"dropped at t={e.time:g}s: event {e.name}({_payload_text(e.payload)}): "
                      "no enabled transition took it")


@cli.command()
@click.option("--json", "as_json", is_flag=True, help="One JSON object per line instead of a table.")
@click.option("--until", type=float, default=30.0, show_default=True,
              help="Run the example up to this time (seconds).")
@click.option("--tick", type=float, default=None,
              help="Run at a fixed rate with this step (seconds) instead of event-driven.")
def example(as_json: bool, until: float, tick: float | None) -> None:
    """Run the bundled mixing-plant net (thesis Figure 3.4) against its sensor events."""
    from petrikit.core.petri.runner import Runner
    from petrikit.demos.plant import PLANT_EVENTS, plant_net

    net = plant_net()
    runner = Runner(net, mode="tick", tick=tick) if tick else Runner(net)
    firings: list[Firing] = []
    runner.observe(firings.append)
    for t, name, payload in PLANT_EVENTS:
        runner.signal(name, at=t, **payload)
    runner.advance_to(until)
    title = (f"[bold]{net.name}[/]: {len(net.places)} places, {len(net.transitions)} "
             "transitions; sensor events at "
             + ", ".join(f"t={t:g}s ({p['celsius']} °C)" for t, _, p in PLANT_EVENTS))
    _trace(runner, as_json, firings, runner.dropped_events, title)
    if not as_json:
        click.echo(f"at t={runner.time:g}s: {_marking_text(runner.marking)}")


@cli.command()
@click.argument("file", type=_FILE)
@click.option("--until", type=float, default=None,
              help="Run up to this time in seconds (default: until nothing can happen).")
@click.option("--events", "events_file", type=_FILE, default=None,
              help="External events, one JSON object per line: "
                   '{"time": 5.0, "event": "press", "payload": {...}}.')
@click.option("--seed", type=int, default=None,
              help="Resolve conflicts at random with this seed (default: priority, then "
                   "definition order); with --policy, the seed of a seeded policy.")
@click.option("--policy", "policy_name", default=None, metavar="NAME",
              help="Conflict policy by name (see 'petrikit plugins').")
@click.option("--policy-option", "policy_options", multiple=True, metavar="KEY=VALUE",
              help="An option of the policy (repeatable).")
@click.option("--executor", "executor_name", default=None, metavar="NAME",
              help="Send the commands of transitions annotated 'command' to this executor.")
@click.option("--option", "executor_options", multiple=True, metavar="KEY=VALUE",
              help="An option of the executor (repeatable), checked by its options model.")
@click.option("--max-firings", type=click.IntRange(min=0), default=100_000, show_default=True,
              help="Stop after this many firings.")
@click.option("--tick", type=float, default=None,
              help="Fixed-rate mode with this step in seconds (default: exact event-driven).")
@click.option("--latch", is_flag=True,
              help="Keep events no transition takes until one does (default: drop them).")
@click.option("--json", "as_json", is_flag=True,
              help="JSON lines (kind: firing, dropped, end) instead of a table.")
@_define_option
def run(file: str, until: float | None, events_file: str | None, seed: int | None,
        policy_name: str | None, policy_options: tuple[str, ...], executor_name: str | None,
        executor_options: tuple[str, ...], max_firings: int, tick: float | None, latch: bool,
        as_json: bool, defines: tuple[str, ...]) -> None:
    """Run a net (.pn or .pnml) with the runner and show every firing."""
    from petrikit.core.petri.runner import Runner
    from petrikit.errors import RunnerError

    net = _load(file, defines)
    policy = _policy(policy_name, policy_options, seed)
    executor = None
    if executor_name is not None:
        from petrikit.plugins import registry

        executor = registry().create("executor", executor_name, _key_values(executor_options))
    elif executor_options:
        raise click.UsageError("--option goes with --executor")
    if until is not None and not math.isfinite(until):
        raise click.BadParameter("must be a finite time", param_hint="--until")
    runner = (Runner(net, policy=policy, mode="tick", tick=tick,
                     events="latch" if latch else "drop") if tick
              else Runner(net, policy=policy, events="latch" if latch else "drop"))
    if events_file is not None:
        from petrikit.schema.events import read_events

        for number, record in enumerate(read_events(events_file), start=1):
            try:
                runner.signal(record.event, at=record.time, **record.payload)
            except RunnerError as err:
                raise RunnerError(f"{events_file}: event {number}: {err}") from None
    firings: list[Firing] = []
    runner.observe(firings.append)
    bridge = None
    if executor is not None:
        from petrikit.plugins.bridge import CommandBridge

        bridge = CommandBridge(runner, executor)
    try:
        result = runner.run(until=until, max_firings=max_firings)
    finally:
        if executor is not None:
            executor.close()
    title = (f"[bold]{net.name}[/]: {len(net.places)} places, {len(net.transitions)} "
             f"transitions")
    _trace(runner, as_json, firings, runner.dropped_events, title)
    reasons = {"dead": "nothing can happen any more", "until": "reached the time limit",
               "max_firings": "used up --max-firings"}
    if bridge is not None:
        for c in bridge.completions:
            line = {"kind": "completion", "id": c.id, "status": c.status, "detail": c.detail}
            if as_json:
                click.echo(json.dumps(line))
            elif c.status != "done":
                click.echo(f"command {c.id} {c.status}: {c.detail}")
        if not as_json:
            click.echo(f"{len(bridge.sent)} command(s) sent to {executor_name}, "
                       f"{len(bridge.completions)} reported back")
    if as_json:
        click.echo(json.dumps({"kind": "end", "time": runner.time, "fired": result.fired,
                               "reason": result.reason,
                               "marking": marking_json(runner.marking)}))
    else:
        click.echo(f"stopped at t={runner.time:g}s after {result.fired} firing(s): "
                   f"{reasons[result.reason]}; marking {_marking_text(runner.marking)}")


def _key_values(items: tuple[str, ...]) -> dict[str, Any]:
    """KEY=VALUE pairs; values are JSON lists or objects, expression literals
    (3, 0.5, true, "x"), or text."""
    from petrikit.dsl import parse_define

    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip().isidentifier():
            raise click.BadParameter(f"{item!r}: write KEY=VALUE", param_hint="--option")
        if raw.strip()[:1] in ("[", "{"):
            try:
                out[key.strip()] = json.loads(raw)
            except json.JSONDecodeError as err:
                raise click.BadParameter(f"{item!r}: the value is not JSON: {err.msg}",
                                         param_hint="--option") from None
            continue
        name, value = parse_define(item)
        out[name] = value
    return out


def _policy(name: str | None, options: tuple[str, ...], seed: int | None) -> Any:
    from petrikit.core.petri.conflict import PriorityPolicy, RandomPolicy

    if name is None:
        if options:
            raise click.UsageError("--policy-option goes with --policy")
        return RandomPolicy(seed) if seed is not None else PriorityPolicy()
    from petrikit.plugins import registry

    values = _key_values(options)
    reg = registry()
    if seed is not None:
        if "seed" not in reg.get("conflict-policy", name).spec.options.model_fields:
            raise click.UsageError(f"policy {name!r} takes no seed")
        values.setdefault("seed", seed)
    return reg.create("conflict-policy", name, values)


@cli.command()
@click.option("--json", "as_json", is_flag=True, help="A JSON object instead of a table.")
def plugins(as_json: bool) -> None:
    """List every segmenter, executor and conflict policy, and where it comes from."""
    from petrikit.plugins import registry
    from petrikit.plugins.specs import Kind

    reg = registry()
    rows: list[dict[str, Any]] = []
    kinds: tuple[Kind, ...] = ("segmenter", "executor", "conflict-policy")
    for kind in kinds:
        for entry in reg.entries(kind):
            spec = entry.spec
            rows.append({"kind": kind, "name": spec.name, "description": spec.description,
                         "plugin": entry.origin.plugin,
                         "distribution": entry.origin.distribution,
                         "version": entry.origin.version,
                         "options": {k: {"type": str(f.annotation),
                                         "default": None if f.is_required() else f.default,
                                         "required": f.is_required()}
                                     for k, f in spec.options.model_fields.items()}})
    failures = [{"entry_point": f.entry_point, "value": f.value, "error": f.error}
                for f in reg.failures]
    if as_json:
        click.echo(json.dumps({"plugins": rows, "failed": failures}, default=str))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table("kind", "name", "description", "from")
    for r in rows:
        table.add_row(r["kind"], r["name"], r["description"],
                      f"{r['distribution']} {r['version']}".strip())
    console = Console()
    console.print(table)
    for f in failures:
        console.print(f"[red]failed to load[/] plugin {f['entry_point']} ({f['value']}): "
                      f"{f['error']}")


# ---------------------------------------------------------------- task Petri nets


@cli.command()
@click.argument("demo", type=click.Path(path_type=str))   # a ROS 2 bag is a directory
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str), default=None,
              help="Write the learned net here (DSL); default: print it.")
@click.option("--segmenter", default="velocity", show_default=True, metavar="NAME",
              help="Segmenter plugin for every component.")
@click.option("--option", "options", multiple=True, metavar="KEY=VALUE",
              help="An option of the segmenter (repeatable).")
@click.option("--tolerance", type=float, default=0.05, show_default=True,
              help="How close goals and durations must be for symbols to count as equal "
                   "when folding loops.")
@click.option("--component", "bag_components", multiple=True,
              metavar="NAME=TOPIC:FIELD,...",
              help="For a ROS bag: a component, its topic and message fields (repeatable).")
@click.option("--rate", type=float, default=None, help="For a ROS bag: the common clock's "
              "samples per second (default: the fastest topic's rate).")
def learn(demo: str, output: str | None, segmenter: str, options: tuple[str, ...],
          tolerance: float, bag_components: tuple[str, ...], rate: float | None) -> None:
    """Learn a task Petri net from a demonstration: a CSV file (time, <component>.<dim>,
    ...), a MIDI performance (.mid, one component per key) or a ROS bag (with
    --component NAME=TOPIC:FIELDS)."""
    from petrikit.dsl import print_net
    from petrikit.io.demo import load_csv
    from petrikit.profiles.tpn.learn import learn as learn_net

    name = pathlib.Path(demo).stem.replace("-", "_") or "task"
    is_bag = pathlib.Path(demo).suffix.lower() in (".bag", ".mcap", ".db3") or (
        pathlib.Path(demo).is_dir() and (pathlib.Path(demo) / "metadata.yaml").exists())
    if is_bag or bag_components:
        from petrikit.io.bag import load_bag, parse_component_spec

        specs = [parse_component_spec(c) for c in bag_components]
        recording = load_bag(demo, {n: (t, f) for n, t, f in specs}, rate=rate)
        net = learn_net(recording, segmenter=segmenter, options=_key_values(options),
                        name=name, tolerance=tolerance)
    elif pathlib.Path(demo).suffix.lower() in (".mid", ".midi"):
        from petrikit.profiles.tpn.learn import learn_midi

        net = learn_midi(demo, options=_key_values(options), name=name, tolerance=tolerance)
    else:
        net = learn_net(load_csv(demo), segmenter=segmenter, options=_key_values(options),
                        name=name, tolerance=tolerance)
    # (the learned net is written below)
    text = print_net(net)
    if output is None:
        click.echo(text, nl=False)
        return
    pathlib.Path(output).write_text(text, encoding="utf-8")
    moves = sum(1 for p in net.places if dict(p.annotations).get("kind") == "ordinary")
    click.echo(f"{output}: {len(net.places)} places ({moves} symbols), "
               f"{len(net.transitions)} transitions", err=True)


@cli.command()
@click.argument("file", type=_FILE)
@click.option("--executor", "executor_name", default="sim", show_default=True, metavar="NAME")
@click.option("--option", "executor_options", multiple=True, metavar="KEY=VALUE",
              help="An option of the executor (repeatable).")
@click.option("--speed", type=click.FloatRange(min=0, min_open=True), default=1.0,
              show_default=True, help="2 plays twice as fast (time seed 0.5).")
@click.option("--tick", type=float, default=None,
              help="Fixed-rate controller with this step (s), e.g. 0.00333 for 300 Hz.")
@click.option("--realtime", is_flag=True,
              help="Follow the wall clock and report the dispatch jitter (mean, p99, max).")
@click.option("--compensate", is_flag=True,
              help="Make up measured execution delays on the following symbols.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object per execution symbol.")
@_define_option
def play(file: str, executor_name: str, executor_options: tuple[str, ...], speed: float,
         tick: float | None, realtime: bool, compensate: bool, as_json: bool,
         defines: tuple[str, ...]) -> None:
    """Play a task Petri net through an executor until the task is over."""
    from petrikit.plugins import registry
    from petrikit.profiles.tpn.controller import TPNController

    net = _load(file, defines)
    values = _key_values(executor_options)
    if realtime and executor_name == "sim":
        values.setdefault("realtime", True)
    executor = registry().create("executor", executor_name, values)
    try:
        controller = TPNController(net, executor, seed=1.0 / speed,
                                   mode="tick" if tick else "exact", tick=tick,
                                   realtime=realtime, compensate=compensate)
        report = controller.run()
    finally:
        executor.close()
    jitter = controller.jitter_stats()
    if as_json:
        for d in report.dispatched:
            click.echo(json.dumps(d.to_dict()))
        click.echo(json.dumps({"kind": "end", "time": report.time, "finished": report.finished,
                               "failed_components": report.failed_components,
                               "not_executed": report.skipped, "jitter": jitter}))
    else:
        from rich.console import Console
        from rich.table import Table

        table = Table("id", "component", "primitive", "goal", "start (s)", "duration (s)",
                      "status")
        for d in report.dispatched:
            s = d.symbol
            table.add_row(str(s.id), s.component, s.primitive,
                          ", ".join(f"{g:g}" for g in s.goal), f"{d.start:.3f}",
                          f"{s.duration:.3f}", d.status)
        Console().print(table)
        click.echo(report.summary())
        if jitter is not None:
            click.echo(f"dispatch jitter over {int(jitter['count'])} symbols: mean "
                       f"{jitter['mean_ms']:.3f} ms, p99 {jitter['p99_ms']:.3f} ms, max "
                       f"{jitter['max_ms']:.3f} ms")
    if not report.ok:
        raise Finding("the task was not carried out completely: " + report.summary())


@cli.group()
def demo() -> None:
    """Bundled demonstrations."""


@demo.command("keyboard")
@click.option("--speeds", default="1,2,3", show_default=True,
              help="Comma-separated speeds (2 = twice as fast).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=str),
              default="keyboard-demo", show_default=True,
              help="Directory for the MIDI files, the learned net, report.json and plots.")
@click.option("--seed", type=int, default=5, show_default=True)
@click.option("--json", "as_json", is_flag=True, help="Print report.json instead of a table.")
def demo_keyboard(speeds: str, out_dir: str, seed: int, as_json: bool) -> None:
    """The thesis's keyboard experiment: demonstrate, learn, reproduce at several speeds."""
    from petrikit.demos.keyboard import run_demo

    try:
        chosen = [float(s) for s in speeds.split(",") if s.strip()]
    except ValueError:
        raise click.BadParameter(f"{speeds!r}: give numbers like 1,2,3",
                                 param_hint="--speeds") from None
    if not chosen or any(s <= 0 for s in chosen):
        raise click.BadParameter("speeds must be positive numbers", param_hint="--speeds")
    from rich.console import Console

    err = Console(stderr=True)
    with err.status("keyboard demo") as status:
        report = run_demo(speeds=chosen, seed=seed, out=out_dir,
                          progress=lambda text: status.update(f"keyboard demo: {text}"))
    if as_json:
        click.echo(json.dumps(report))
        return
    from rich.table import Table

    table = Table("method", "speed", "notes", "ETE mean (ms)", "ETE std", "IETE mean (ms)",
                  "IETE std", "mean |IETE|", title="Keyboard reproduction (cf. thesis Table 5.1)")
    for r in report["runs"]:
        table.add_row(r["method"], f"x{r['speed']:g}", f"{r['notes']}"
                      + ("" if r["in_order"] else " (wrong)"),
                      f"{r['ete_mean']:.1f}", f"{r['ete_std']:.1f}", f"{r['iete_mean']:.1f}",
                      f"{r['iete_std']:.1f}", f"{r['iete_abs_mean']:.1f}")
    console = Console()
    console.print(table)
    net = report["net"]
    console.print(f"learned task net: {net['places']} places, {net['transitions']} "
                  f"transitions; written to {out_dir}/ with MIDI files, report.json, "
                  "ete.png, iete.png")


# ---------------------------------------------------------------- formats


@cli.command()
@click.argument("file", type=_FILE)
@click.option("--check", is_flag=True,
              help="Exit 1 if FILE is not in canonical form (nothing is written).")
@click.option("--write", is_flag=True, help="Rewrite FILE in canonical form.")
@_define_option
def fmt(file: str, check: bool, write: bool, defines: tuple[str, ...]) -> None:
    """Print a net in canonical DSL form.

    The canonical form is the net itself: loops are expanded, parameters take
    their values, comments are dropped.
    """
    from petrikit.dsl import print_net

    net = _load(file, defines)
    text = print_net(net)
    if check or write:
        path = pathlib.Path(file)
        if path.suffix.lower() != ".pn":
            raise click.UsageError("--check and --write work on .pn files")
        current = path.read_text(encoding="utf-8")
        if check:
            if current != text:
                raise Finding(f"{file} is not in canonical form (petrikit fmt --write {file})")
            return
        if current != text:
            path.write_text(text, encoding="utf-8")
        return
    click.echo(text, nl=False)


@cli.command()
@click.argument("file", type=_FILE)
@click.option("--to", "to", type=click.Choice(["pn", "pnml", "dot", "svg", "png"]),
              required=True, help="Output format.")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str), default=None,
              help="Output file (default: standard output for text formats).")
@_define_option
def convert(file: str, to: str, output: str | None, defines: tuple[str, ...]) -> None:
    """Convert a net between the DSL, PNML, DOT, and (with Graphviz) SVG or PNG."""
    from petrikit.io import save

    net = _load(file, defines)
    if output is None:
        if to in ("svg", "png"):
            raise click.UsageError(f"--to {to} needs -o OUT")
        if to == "pn":
            from petrikit.dsl import print_net

            text = print_net(net)
        elif to == "pnml":
            from petrikit.io.pnml import dumps_pnml

            text = dumps_pnml(net)
        else:
            from petrikit.io.dot import to_dot

            text = to_dot(net)
        click.echo(text, nl=False)
        return
    save(net, output, to=to)


# ---------------------------------------------------------------- analysis


class _Progress:
    """A rich progress line (states, rate, memory) shown once a run passes a second."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.started = time.perf_counter()
        self.display: Any = None
        self.task: Any = None

    def __call__(self, states: int, edges: int) -> None:
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.started
        if self.display is None:
            if elapsed < 1.0:
                return
            from rich.console import Console
            from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

            # refreshed from the callback only: no display thread competing with the kernel
            self.display = Progress(SpinnerColumn(), TextColumn("{task.description}"),
                                    TimeElapsedColumn(), console=Console(stderr=True),
                                    transient=True, auto_refresh=False)
            self.display.start()
            self.task = self.display.add_task("exploring")
        rate = states / elapsed if elapsed > 0 else 0.0
        self.display.update(self.task, description=(
            f"exploring: {states:,} states, {edges:,} edges, {rate:,.0f} states/s, "
            f"{_memory_mb():,.0f} MB"))
        self.display.refresh()

    def close(self) -> None:
        if self.display is not None:
            self.display.stop()


def _memory_mb() -> float:
    from petrikit.analysis.budget import rss_bytes

    rss = rss_bytes()
    if not rss:  # pragma: no cover - not Linux: the peak is the best there is
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return rss / 2**20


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


def _yes_no(value: bool | None) -> str:
    return "not decided" if value is None else ("yes" if value else "no")


@cli.command(epilog=EXIT_CODES)
@click.argument("file", type=_FILE)
@click.option("--json", "as_json", is_flag=True, help="One JSON object (see docs/analysis.md).")
@click.option("--max-states", type=click.IntRange(min=1), default=None,
              help="Explore at most this many states (default: no limit but memory).")
@_budget_options
@click.option("--require", "require", default=None, metavar="PROPS",
              help="Exit 1 unless these hold, e.g. bounded,safe,deadlock-free,live "
                   "(also quasi-live, reversible); only these are analysed.")
@_define_option
def check(file: str, as_json: bool, max_states: int | None, timeout: float | None,
          max_memory: str | None, require: str | None, defines: tuple[str, ...]) -> None:
    """Analyse a net: boundedness with witnesses, deadlocks, liveness, invariants,
    and the queries written in the file."""
    from petrikit.analysis.report import check as run_check

    wanted = _requirements(require)
    net = _load(file, defines)
    budget = _make_budget(timeout, max_memory, max_states)
    progress = _Progress(not as_json and sys.stderr.isatty())
    with _Signals(budget):
        try:
            report = run_check(net, budget=budget, progress=progress,
                               wanted=wanted or None)
            queries = _file_queries(net, budget)
        finally:
            progress.close()
    data = report.to_json()
    if queries is not None:
        data["queries"] = [r.to_json() for r in queries]
        data["complete"] = data["complete"] and all(r.value is not None for r in queries)
    if as_json:
        click.echo(json.dumps(data))
    else:
        _print_check(report, data)
        if queries:
            _print_query_results(queries)
    failed = [w for w in wanted if data[w.replace("-", "_")] is False]
    failed_queries = [r for r in queries or [] if r.value is False and r.kind != "bound"]
    if failed or failed_queries:
        shown = ", ".join(f"{w} ({_yes_no(data[w.replace('-', '_')])})" for w in failed)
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


def _file_queries(net: Net, budget: Any) -> list[Any] | None:
    """The queries a .pn file carries (``query`` blocks), answered."""
    from petrikit.analysis.query import net_queries, run_queries

    found = net_queries(net)
    if not found:
        return None
    return run_queries(net, found, budget=budget)


def _print_query_results(results: list[Any]) -> None:
    for r in results:
        click.echo(r.text())


def _print_check(report: Any, data: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = Console()
    net = report.net
    console.print(f"[bold]{net.name}[/]: {len(net.places)} places, {len(net.transitions)} "
                  f"transitions, {len(net.arcs)} arcs")
    space = data["state_space"]
    if space is not None:
        flag = "complete" if space["complete"] else f"incomplete ({space['reason']})"
        most = "at most" if space["complete"] else "the explored states hold up to"
        console.print(f"state space: {space['states']:,} states, {space['edges']:,} edges, "
                      f"{flag}, {space['seconds']:.2f} s; {most} "
                      f"{space['max_tokens_in_place']} tokens in a place, "
                      f"{space['max_tokens_per_marking']} in a marking")
    table = Table("place", "bound", "how it is known")
    for p in report.bounds.places:
        bound = "unbounded" if p.decided and p.bound is None else (
            "?" if p.bound is None else str(p.bound) + ("" if p.exact else " (at most)"))
        table.add_row(escape(p.place), bound, p.method)
    console.print(table)
    for p in report.bounds.places:
        if p.witness is not None:
            w = p.witness
            console.print(escape(
                f"witness that {p.place} is unbounded: fire "
                f"[{' '.join(w.prefix) or 'nothing'}] from M0, then repeat "
                f"[{' '.join(w.pump)}]: each round adds "
                f"{w.after.get(p.place, 0) - w.before.get(p.place, 0)} token(s)"))
    lines = [("bounded", data["bounded"]), ("safe", data["safe"]),
             ("deadlock-free", data["deadlock_free"]), ("quasi-live", data["quasi_live"]),
             ("live", data["live"]), ("reversible", data["reversible"])]
    console.print("  ".join(f"{name}: {_yes_no(v)}" for name, v in lines))
    if data["deadlock"]:
        d = data["deadlock"]
        console.print(escape(f"deadlock ({d['count']} in all), shortest trace: "
                             f"{' '.join(d['trace']) or '(M0 itself)'} -> {d['marking']}"))
    if data["not_live"]:
        console.print(escape(f"not live: {', '.join(data['not_live'][:10])}"
                             + (" ..." if len(data["not_live"]) > 10 else "")))
    if data["dead_transitions"]:
        console.print(escape(f"never fire: {', '.join(data['dead_transitions'][:10])}"))
    inv = data["invariants"]
    if inv.get("p") is not None:
        console.print(f"invariants: {inv['p']} minimal P-invariants (cover every place: "
                      f"{_yes_no(inv['p_covered'])}), {inv['t']} minimal T-invariants "
                      f"(cover every transition: {_yes_no(inv['t_covered'])})")


@cli.command(epilog=EXIT_CODES)
@click.argument("file", type=_FILE)
@click.option("--json", "as_json", is_flag=True, help="Print the state_space object as JSON.")
@click.option("--no-edges", is_flag=True, help="Keep states only: the cheapest way to count.")
@click.option("--max-states", type=click.IntRange(min=1), default=None,
              help="Explore at most this many states (default: no limit but memory).")
@_budget_options
@click.option("--dot", "dot_file", type=click.Path(dir_okay=False, path_type=str), default=None,
              help="Write the reachability graph as DOT to this file.")
@_define_option
def reach(file: str, as_json: bool, no_edges: bool, max_states: int | None,
          timeout: float | None, max_memory: str | None, dot_file: str | None,
          defines: tuple[str, ...]) -> None:
    """Explore the reachability graph and report its size."""
    from petrikit.analysis.reachability import reachability_graph
    from petrikit.analysis.report import state_space_summary

    if dot_file and no_edges:
        raise click.UsageError("--dot needs the edges; drop --no-edges")
    net = _load(file, defines)
    budget = _make_budget(timeout, max_memory, max_states)
    progress = _Progress(not as_json and sys.stderr.isatty())
    with _Signals(budget):
        try:
            graph = reachability_graph(net, edges=not no_edges, parents=False,
                                       progress=progress, budget=budget)
        finally:
            progress.close()
    summary = state_space_summary(graph)
    if dot_file:
        from petrikit.io.dot import graph_to_dot

        pathlib.Path(dot_file).write_text(graph_to_dot(graph), encoding="utf-8")
    if as_json:
        click.echo(json.dumps(summary))
    else:
        flag = "complete" if graph.complete else f"incomplete ({graph.reason})"
        rate = graph.n_states / graph.seconds if graph.seconds else 0.0
        most = "at most" if graph.complete else "the explored states hold up to"
        click.echo(f"{net.name}: {graph.n_states:,} states, {graph.n_edges:,} edges, {flag}, "
                   f"{graph.seconds:.3f} s ({rate:,.0f} states/s); {most} "
                   f"{graph.max_tokens_in_place} tokens in a place, "
                   f"{graph.max_tokens_per_marking} in a marking")
    if not graph.complete:
        raise Incomplete(f"the state space is incomplete ({graph.reason})")


@cli.command("query", epilog=EXIT_CODES)
@click.argument("file", type=_FILE)
@click.argument("queries", nargs=-1)
@click.option("--json", "as_json", is_flag=True, help="One JSON object per query, one per line.")
@_budget_options
@_define_option
def query_cmd(file: str, queries: tuple[str, ...], as_json: bool, timeout: float | None,
              max_memory: str | None, defines: tuple[str, ...]) -> None:
    """Ask questions of a net: 'EF (p >= 2 and fireable(t))', 'AG not deadlock',
    'bound(p, q)'.  Without QUERIES, the file's own query declarations are asked.
    The language is in docs/analysis.md."""
    from petrikit.analysis.query import net_queries, parse_query, run_queries

    net = _load(file, defines)
    asked = [parse_query(text, net, where=f"query {i + 1}") for i, text in enumerate(queries)]
    if not asked:
        asked = net_queries(net)
        if not asked:
            raise click.UsageError(f"{file} declares no query; give one, e.g. "
                                   "'EF deadlock'")
    budget = _make_budget(timeout, max_memory, None)
    with _Signals(budget):
        results = run_queries(net, asked, budget=budget)
    for r in results:
        click.echo(json.dumps(r.to_json()) if as_json else r.text())
    if any(r.value is False for r in results):
        raise Finding(f"{sum(r.value is False for r in results)} of {len(results)} "
                      "queries answered FALSE")
    if any(r.value is None for r in results):
        raise Incomplete(f"{sum(r.value is None for r in results)} of {len(results)} "
                         "queries not decided")


@cli.command("mcc", epilog=EXIT_CODES)
@click.argument("directory", default=".", type=click.Path(file_okay=False, path_type=str))
@click.option("--examination", default=None, metavar="NAME",
              help="StateSpace, UpperBounds, ReachabilityCardinality, ReachabilityFireability, "
                   "ReachabilityDeadlock, OneSafe, StableMarking, QuasiLiveness, Liveness "
                   "(default: $BK_EXAMINATION, else all of them).")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=None,
              metavar="SECONDS", help="Time for each examination (default: "
                                      "$BK_TIME_CONFINEMENT, else none).")
@click.option("--max-memory", default=None, metavar="SIZE",
              help="Stop when the process holds this much memory (default: 80% of RAM).")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object per examination instead of the contest's lines.")
def mcc_cmd(directory: str, examination: str | None, timeout: float | None,
            max_memory: str | None, as_json: bool) -> None:
    """Run Model Checking Contest examinations on DIRECTORY (model.pnml and the property
    files), printing the contest's FORMULA / STATE_SPACE / CANNOT_COMPUTE lines."""
    from petrikit.analysis import mcc

    exams = [examination or os.environ.get("BK_EXAMINATION") or ""]
    if not exams[0]:
        exams = list(mcc.EXAMINATIONS)
    seconds = mcc.working_seconds(timeout)
    incomplete = False
    for exam in exams:
        budget = _make_budget(seconds, max_memory, None)
        with _Signals(budget):
            outcome = mcc.run(directory, exam, budget=budget)
        if as_json:
            click.echo(json.dumps(outcome.to_json()))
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


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI, turning errors into messages and exit codes."""
    try:
        cli.main(args=argv, prog_name="petrikit", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        return 2
    except click.ClickException as err:
        err.show()
        return 2 if err.exit_code != 0 else 0
    except click.exceptions.Exit as err:
        return int(err.exit_code)
    except Finding as err:
        click.echo(f"petrikit: {err}", err=True)
        return 1
    except Incomplete as err:
        click.echo(f"petrikit: {err}", err=True)
        return 3
    except PetriError as err:
        click.echo(f"petrikit: error: {err}", err=True)
        return 2
    except OSError as err:     # a file that cannot be written or read, a full disk ...
        where = f": {err.filename}" if getattr(err, "filename", None) else ""
        click.echo(f"petrikit: error: {err.strerror or err}{where}", err=True)
        return 2
    except KeyboardInterrupt:
        click.echo("interrupted", err=True)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
