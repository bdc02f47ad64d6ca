"""What every command shares: exit-code exceptions, budgets and signals, loading a net,
KEY=VALUE options and the policy lookup."""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Self

import click

if TYPE_CHECKING:
    from petrikit.core.petri.net import Net

class Finding(Exception):
    """A check that failed: exit code 1, with a message."""


class Incomplete(Exception):
    """An analysis that stopped before it decided everything: exit code 3."""


def exit_codes(finding: str | None = None, *, max_states: bool = True) -> str:
    """A command's exit codes, naming what exit 1 means where the command has one, and
    --max-states where it has that option."""
    one = f" 1 {finding}," if finding else ""
    states = " --max-states," if max_states else ""
    return (f"Exit codes: 0 done,{one} 2 bad input, 3 incomplete (a budget,{states} SIGINT "
            "or SIGTERM; the report is still printed).")


class Finite(click.FloatRange):
    """A float range that also refuses nan and infinities (which every comparison lets
    through: nan is neither below nor above a bound)."""

    name = "finite float range"

    def convert(self, value: Any, param: click.Parameter | None,
                ctx: click.Context | None) -> Any:
        import math

        out = super().convert(value, param, ctx)
        if not math.isfinite(out):
            self.fail(f"{value!r} is not a finite number.", param, ctx)
        return out


JOBS_HELP = ("Worker processes that race on each question (default: every core; 1: one "
             "technique after another, in this process).")


def _jobs_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--jobs", type=click.IntRange(min=1), default=None, metavar="N",
                        help=JOBS_HELP)(f)


def _budget_options(f: Callable[..., Any]) -> Callable[..., Any]:
    f = click.option("--max-memory", default=None, metavar="SIZE",
                     help="Stop analysing when the process holds this much memory, e.g. 4G "
                          "(default: 80% of the machine's memory).")(f)
    return click.option("--timeout", type=Finite(min=0, min_open=True), default=None,
                        metavar="SECONDS", help="Stop analysing after this long; what was "
                                                "decided is still reported.")(f)


def _make_budget(timeout: float | None, max_memory: str | None,
                 max_states: int | None, jobs: int | None = None) -> Any:
    from petrikit.analysis.budget import Budget, parse_size

    if max_memory is None:
        memory: int | None = _default_memory()
    else:
        try:
            memory = parse_size(max_memory)
            return Budget(timeout=timeout, max_memory=memory, max_states=max_states, jobs=jobs)
        except ValueError as err:      # not a size, or a platform that cannot keep it
            raise click.BadParameter(str(err), param_hint="--max-memory") from None
    return Budget(timeout=timeout, max_memory=memory, max_states=max_states, jobs=jobs)


def _default_memory() -> int | None:
    """Four fifths of the machine, where the platform tells both that and what this
    process holds (without the second the budget could not be kept)."""
    from petrikit.core.limits import machine_bytes, resident_bytes

    machine = machine_bytes()
    if machine is None or resident_bytes() is None:
        return None
    return int(machine * 0.8)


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


def _defines(values: tuple[str, ...]) -> dict[str, Any]:
    from petrikit.dsl import parse_define

    out: dict[str, Any] = {}
    for text in values:
        name, value = parse_define(text)
        out[name] = value
    return out


def _load(file: str, defines: tuple[str, ...]) -> Net:
    from petrikit.io import load

    ctx = click.get_current_context(silent=True)
    prefer = ctx.meta.get("petrikit.prefer") if ctx is not None else None
    return load(file, defines=_defines(defines), prefer=prefer)


def _define_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("-D", "defines", multiple=True, metavar="NAME=VALUE",
                        help="Set a net parameter (repeatable), e.g. -D N=7.")(f)


_FILE = click.Path(dir_okay=False, path_type=str)


def _key_values(items: tuple[str, ...], option: str = "--option") -> dict[str, Any]:
    """KEY=VALUE pairs.  A value is JSON when it starts with ``[`` or ``{``, a list
    when it has commas (``components=arm,finger``), else an expression literal
    (3, 0.5, true, "x") or text."""
    from petrikit.dsl import parse_define
    from petrikit.schema.jsonin import JSONInputError, loads_json

    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise click.BadParameter(f"{item!r}: write KEY=VALUE", param_hint=option)
        if raw.strip()[:1] in ("[", "{"):
            try:
                out[key] = loads_json(raw)
            except JSONInputError as err:
                raise click.BadParameter(f"{key}: the value is not JSON: {err}",
                                         param_hint=option) from None
        elif "," in raw and not raw.strip().startswith('"'):
            out[key] = [parse_define(f"{key}={part.strip()}")[1] for part in raw.split(",")]
        else:
            out[key] = parse_define(item)[1]
    return out


def _policy(name: str | None, options: tuple[str, ...], seed: int | None) -> Any:
    from petrikit.plugins import resolve_policy

    if name is None and options:
        raise click.UsageError("--policy-option goes with --policy")
    return resolve_policy(name, _key_values(options, "--policy-option"), seed=seed)


def _signal_events_file(target: Any, path: str) -> None:
    """Every event of an events file (``petrikit.schema.events``) into ``target`` (a
    runner or a TPN controller); an error names the file and the event's number."""
    from petrikit.errors import RunnerError
    from petrikit.schema.events import read_events

    for number, record in enumerate(read_events(path), start=1):
        try:
            target.signal(record.event, at=record.time, **record.payload)
        except RunnerError as err:
            raise RunnerError(f"{path}: event {number}: {err}") from None
