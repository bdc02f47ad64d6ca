"""Running nets: ``example`` and ``run``."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import click

from petrikit.cli._app import cli
from petrikit.cli._common import (
    _FILE,
    Finite,
    _define_option,
    _key_values,
    _load,
    _policy,
    _signal_events_file,
)
from petrikit.cli._render import _trace, dropped_json, echo_json, firing_json
from petrikit.core.petri.jsonout import marking_json, marking_text

if TYPE_CHECKING:
    from petrikit.core.petri.runner import Firing, Runner, RunResult


@cli.command()
@click.option("--json", "as_json", is_flag=True, help="One JSON object per line instead of a table.")
@click.option("--until", type=float, default=30.0, show_default=True,
              help="Run the example up to this time (seconds).")
@click.option("--tick", type=Finite(min=0, min_open=True), default=None,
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
    if as_json:
        for f in firings:
            echo_json(firing_json(f))
        for e in runner.dropped_events:
            echo_json(dropped_json(e))
    else:
        _trace(firings, runner.dropped_events, title, runner.net)
        click.echo(f"at t={runner.time:g}s: {marking_text(runner.marking, net=runner.net)}")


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
@click.option("--tick", type=Finite(min=0, min_open=True), default=None,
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
        _signal_events_file(runner, events_file)
    bridge = None
    if executor is not None:
        from petrikit.plugins.bridge import CommandBridge

        bridge = CommandBridge(runner, executor)
    title = (f"[bold]{net.name}[/]: {len(net.places)} places, {len(net.transitions)} "
             f"transitions")
    firings: list[Firing] = []
    try:
        if as_json:     # streamed as they happen: memory does not grow with the run
            runner.observe(lambda f: echo_json(firing_json(f)),
                           on_drop=lambda e: echo_json(dropped_json(e)))
            result = runner.run(until=until, max_firings=max_firings)
        else:
            result = _run_for_table(runner, firings, until, max_firings)
    finally:
        if executor is not None:
            executor.close()
        if not as_json:
            _trace(firings, runner.dropped_events, title, runner.net)
    if not as_json and result.fired > len(firings):
        click.echo(f"(the table shows the first {len(firings):,} firings; --json streams "
                   "them all)")
    reasons = {"dead": "nothing can happen any more", "until": "reached the time limit",
               "max_firings": "used up --max-firings"}
    if bridge is not None:
        for c in bridge.completions:
            line = {"kind": "completion", "id": c.id, "status": c.status, "detail": c.detail}
            if as_json:
                echo_json(line)
            elif c.status != "done":
                click.echo(f"command {c.id} {c.status}: {c.detail}")
        if not as_json:
            click.echo(f"{len(bridge.sent)} command(s) sent to {executor_name}, "
                       f"{len(bridge.completions)} reported back")
    if as_json:
        echo_json({"kind": "end", "time": runner.time, "fired": result.fired,
                   "reason": result.reason, "marking": marking_json(runner.marking)})
    else:
        click.echo(f"stopped at t={runner.time:g}s after {result.fired} firing(s): "
                   f"{reasons[result.reason]}; marking {marking_text(runner.marking, net=runner.net)}")



TABLE_ROWS = 1000
"""Firings a table shows; the rest of a long run goes on at full speed, unobserved."""


def _run_for_table(runner: Runner, firings: list[Firing], until: float | None,
                   max_firings: int) -> RunResult:
    from petrikit.core.petri.runner import RunResult

    collect = firings.append
    runner.observe(collect)
    first = runner.run(until=until, max_firings=min(max_firings, TABLE_ROWS))
    runner.unobserve(collect)
    if first.reason != "max_firings" or max_firings <= TABLE_ROWS:
        return first
    rest = runner.run(until=until, max_firings=max_firings - first.fired)
    return RunResult(first.fired + rest.fired, rest.time, rest.reason, None)
