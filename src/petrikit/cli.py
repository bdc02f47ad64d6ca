"""The ``petrikit`` command.

Exit codes: 0 success, 1 a finding (a check that failed), 2 bad input or usage.
Errors are one-line messages, never tracebacks.
"""

from __future__ import annotations

import json
import sys
from typing import Any

import click

from petrikit.errors import PetriError

__all__ = ["main"]


def _jsonable(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    return value


def _marking_json(marking: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, value in marking.to_dict(skip_empty=True).items():
        if isinstance(value, dict):
            out[name] = [[_jsonable(v), n] for v, n in value.items()]
        else:
            out[name] = value
    return out


@click.group(invoke_without_command=True, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="petrikit", prog_name="petrikit")
@click.pass_context
def cli(ctx: click.Context) -> None:
    """petrikit: non-autonomous colored Petri nets.

    Run without a command, it plays the bundled example (``petrikit example``).
    """
    if ctx.invoked_subcommand is None:
        ctx.invoke(example)


@cli.command()
@click.option("--json", "as_json", is_flag=True, help="One JSON object per line instead of a table.")
@click.option("--until", type=float, default=30.0, show_default=True,
              help="Run the example up to this time (seconds).")
@click.option("--tick", type=float, default=None,
              help="Run at a fixed rate with this step (seconds) instead of event-driven.")
def example(as_json: bool, until: float, tick: float | None) -> None:
    """Run the bundled mixing-plant net (thesis Figure 3.4) against its sensor events."""
    from petrikit.core.petri.runner import Firing, Runner
    from petrikit.demos.plant import PLANT_EVENTS, plant_net

    net = plant_net()
    runner = Runner(net, mode="tick", tick=tick) if tick else Runner(net)
    firings: list[Firing] = []
    runner.observe(firings.append)
    for t, name, payload in PLANT_EVENTS:
        runner.signal(name, at=t, **payload)
    runner.advance_to(until)
    if as_json:
        for f in firings:
            click.echo(json.dumps({"time": f.time, "transition": f.transition,
                                   "binding": _jsonable(dict(f.binding)),
                                   "event": f.event.name if f.event else None,
                                   "marking": _marking_json(f.marking)}))
        for e in runner.dropped_events:
            click.echo(json.dumps({"time": e.time, "dropped_event": e.name,
                                   "payload": _jsonable(dict(e.payload))}))
        return
    from rich.console import Console
    from rich.table import Table

    console = Console()
    console.print(f"[bold]{net.name}[/]: {len(net.places)} places, {len(net.transitions)} "
                  f"transitions; sensor events at "
                  + ", ".join(f"t={t:g}s ({p['celsius']} °C)" for t, _, p in PLANT_EVENTS))
    table = Table("time (s)", "transition", "binding", "event", "marking after")
    for f in firings:
        table.add_row(f"{f.time:.3f}", f.transition,
                      ", ".join(f"{k}={v}" for k, v in f.binding.items()),
                      f.event.name if f.event else "", _marking_text(f.marking))
    console.print(table)
    for e in runner.dropped_events:
        console.print(f"dropped at t={e.time:g}s: event {e.name}({_payload_text(e.payload)}): "
                      "no enabled transition took it (the guard wanted a hotter reading)")
    console.print(f"at t={runner.time:g}s: {_marking_text(runner.marking)}")


def _payload_text(payload: Any) -> str:
    return ", ".join(f"{k}={v}" for k, v in payload.items())


def _marking_text(marking: Any) -> str:
    parts = []
    for name, value in marking.to_dict(skip_empty=True).items():
        if isinstance(value, dict):
            inner = " ".join(f"{n}'{v}" for v, n in value.items())
            parts.append(f"{name}[{inner}]")
        else:
            parts.append(f"{name}={value}")
    return " ".join(parts) or "(empty)"


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI, turning petrikit errors into exit code 2."""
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
    except PetriError as err:
        click.echo(f"petrikit: error: {err}", err=True)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
