"""How results are shown: text for markings and payloads, firing tables, the progress
line, the check report."""

from __future__ import annotations

import json
import math
import time
from typing import TYPE_CHECKING, Any

import click

from petrikit.core.petri.jsonout import jsonable, marking_json, marking_text

if TYPE_CHECKING:
    from petrikit.core.petri.runner import Firing
    from petrikit.core.petri.sync import Event


def console(stderr: bool = False) -> Any:
    """A rich console.  Piped or redirected, it does not cut tables at 80 columns (names
    like replay-high and replay-low must stay apart): it is as wide as the content."""
    import sys

    from rich.console import Console

    stream = sys.stderr if stderr else sys.stdout
    wide = None if stream.isatty() else 250
    return Console(stderr=stderr, width=wide)


def echo_json(obj: Any, default: Any = None) -> None:
    """One JSON document on one line.  NaN and the infinities are not JSON: they are
    written as null (a reader would refuse the line otherwise)."""
    click.echo(json.dumps(_finite(obj), allow_nan=False, default=default))


def _finite(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def _payload_text(payload: Any) -> str:
    return ", ".join(f"{k}={v}" for k, v in payload.items())



def firing_json(f: Firing) -> dict[str, Any]:
    return {"kind": "firing", "time": f.time, "transition": f.transition,
            "binding": jsonable(dict(f.binding)), "event": f.event.name if f.event else None,
            "marking": marking_json(f.marking)}


def dropped_json(e: Event) -> dict[str, Any]:
    return {"kind": "dropped", "time": e.time, "event": e.name,
            "payload": jsonable(dict(e.payload))}


def _trace(firings: list[Firing], dropped: tuple[Event, ...] | list[Event],
           title: str, net: Any = None) -> None:
    """The firings as a table (the JSON form is streamed: firing_json, dropped_json)."""
    from rich.table import Table

    out = console()
    out.print(title)
    table = Table("time (s)", "transition", "binding", "event", "marking after")
    for f in firings:
        table.add_row(f"{f.time:.3f}", f.transition,
                      ", ".join(f"{k}={v}" for k, v in f.binding.items()),
                      f.event.name if f.event else "", marking_text(f.marking, net=net))
    out.print(table)
    for e in dropped:
        out.print(f"dropped at t={e.time:g}s: event {e.name}({_payload_text(e.payload)}): "
                      "no enabled transition took it")


class _Progress:
    """A rich progress line (states, rate, memory) shown once a run passes a second."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.started = time.perf_counter()
        self.display: Any = None
        self.task: Any = None
        self.note: str | None = None        # said once the exploration passes a second

    def say_later(self, note: str) -> None:
        """A line for stderr if what follows takes long (an answer already proved)."""
        self.note = note

    def __call__(self, states: int, edges: int) -> None:
        elapsed = time.perf_counter() - self.started
        if self.note is not None and elapsed >= 1.0:
            click.echo(self.note, err=True)
            self.note = None
        if not self.enabled:
            return
        if self.display is None:
            if elapsed < 1.0:
                return
            from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

            # refreshed from the callback only: no display thread competing with the
            # kernel; the elapsed time first, so that a narrow terminal cuts the text's
            # end (the memory), not the clock
            self.display = Progress(SpinnerColumn(), TimeElapsedColumn(),
                                    TextColumn("{task.description}"),
                                    console=console(stderr=True), transient=True,
                                    auto_refresh=False)
            self.display.start()
            self.task = self.display.add_task("exploring")
        self.display.update(self.task, description=progress_text(states, edges, elapsed,
                                                                 _memory_mb()))
        self.display.refresh()

    def close(self) -> None:
        if self.display is not None:
            self.display.stop()


def progress_text(states: int, edges: int, elapsed: float, memory_mb: float | None) -> str:
    """The exploration's progress in at most 60 characters (80 columns less the spinner
    and the clock), whatever the counts.

    >>> progress_text(123_456_789, 1_234_567_890, 60.0, 20_480.0)
    '123,456,789 states, 1,234,567,890 edges, 2.1M/s, 20,480 MB'
    """
    rate = states / elapsed if elapsed > 0 else 0.0
    speed = f"{rate / 1e6:.1f}M/s" if rate >= 1e6 else f"{rate / 1e3:.0f}k/s"
    held = "" if memory_mb is None else f", {memory_mb:,.0f} MB"
    return f"{states:,} states, {edges:,} edges, {speed}{held}"


def _memory_mb() -> float | None:
    from petrikit.core.limits import resident_bytes

    rss = resident_bytes()
    return None if rss is None else rss / 2**20



def _print_query_results(results: list[Any]) -> None:
    for r in results:
        click.echo(r.text())


def _print_check(report: Any, data: dict[str, Any]) -> None:
    from rich.markup import escape
    from rich.table import Table

    out = console()
    lines = report.summary(data)
    head = 2 if data["state_space"] is not None else 1
    out.print(f"[bold]{escape(report.net.name)}[/]" + escape(lines[0][len(report.net.name):]))
    for line in lines[1:head]:
        out.print(escape(line))
    table = Table("place", "bound", "how it is known")
    for row in report.bound_rows():
        table.add_row(*(escape(x) for x in row))
    out.print(table)
    for line in lines[head:]:
        out.print(escape(line))
