"""Task Petri nets: ``learn``, ``play`` and ``demo keyboard``."""

from __future__ import annotations

import contextlib
import math
import pathlib
from typing import Any

import click

from petrikit.cli._app import cli
from petrikit.cli._common import (
    _FILE,
    Finding,
    Finite,
    _define_option,
    _key_values,
    _load,
    _policy,
    _signal_events_file,
)
from petrikit.cli._render import console, echo_json
from petrikit.io.atomic import write_text


@cli.command()
@click.argument("demos", nargs=-1, required=True,
                type=click.Path(path_type=str))   # a ROS 2 bag is a directory
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str), default=None,
              help="Write the learned net here (DSL); default: print it.")
@click.option("--segmenter", default=None, metavar="NAME",
              help="Segmenter plugin for every component (default: the one for the kind "
                   "of demonstration: velocity, midi-notes for MIDI).")
@click.option("--option", "options", multiple=True, metavar="KEY=VALUE",
              help="An option of the segmenter, or of the demonstration's reader (a MIDI "
                   "file's groups) (repeatable).")
@click.option("--tolerance", type=float, default=0.05, show_default=True,
              help="How close goals and durations must be for symbols to count as equal "
                   "when folding loops.")
@click.option("--goal-tolerance", "goal_tolerances", multiple=True, metavar="[COMPONENT=]X",
              help="Several demonstrations: goals closer than X are one symbol, for every "
                   "component or one (repeatable; default: read off each component's "
                   "goals, between their scatter and the distances between distinct "
                   "goals; the merge report says which and why).")
@click.option("--min-support", type=Finite(0, 1), default=0.25, show_default=True,
              help="Several demonstrations: drop branches taken by fewer than this "
                   "fraction of them.")
@click.option("--observe", "observe", multiple=True,
              metavar="'EVENT(FIELD): COMPONENT.DIM = EXPR'",
              help="Make goals follow an observation: the net waits for EVENT at its "
                   "start and computes COMPONENT's DIM goals from EXPR (the demonstrated "
                   "value is DIM), e.g. 'keyboard_offset(dx): arm.x = x + dx' "
                   "(repeatable).")
@click.option("--loop-exit", "loop_exits", multiple=True, metavar="[COMPONENT=]EVENT",
              help="Repeat the loops (of COMPONENT) until EVENT instead of the "
                   "demonstrated number of times (repeatable).")
@click.option("--branch-event", "branch_events", multiple=True, metavar="BRANCH=EVENT",
              help="Several demonstrations: take the branch BRANCH (its name in the merge "
                   "report, e.g. arm:2.1) when EVENT has occurred, else the main path "
                   "(repeatable).")
@click.option("--dmp", is_flag=True,
              help="Also learn each move's shape as a Dynamic Movement Primitive (stored "
                   "in the place's annotations; sim and keyboard-physics run it).")
@click.option("--component", "bag_components", multiple=True,
              metavar="NAME=TOPIC:FIELD,...",
              help="For a ROS bag: a component, its topic and message fields (repeatable).")
@click.option("--rate", type=float, default=None, help="For a ROS bag: the common clock's "
              "samples per second (default: the fastest topic's rate).")
@click.option("--fold-timeout", type=Finite(min=0), default=60.0,  # FOLD_SECONDS
              show_default=True, metavar="SECONDS",
              help="Stop folding loops after this long and keep the folds made so far "
                   "(each fold is checked by playing the net; 0: fold nothing).")
@click.option("--json", "as_json", is_flag=True,
              help="A JSON summary (places, symbols per component, the output file, the "
                   "merge report, and the net's text when there is no -o) instead of the "
                   "net's text.")
def learn(demos: tuple[str, ...], output: str | None, segmenter: str | None,
          options: tuple[str, ...], tolerance: float, goal_tolerances: tuple[str, ...],
          min_support: float, observe: tuple[str, ...], loop_exits: tuple[str, ...],
          branch_events: tuple[str, ...], dmp: bool, bag_components: tuple[str, ...],
          rate: float | None, fold_timeout: float, as_json: bool) -> None:
    """Learn a task Petri net from one or more demonstrations of the same task: CSV files
    (time, <component>.<dim>, ...), MIDI performances (.mid, one component per key) or
    ROS bags (with --component NAME=TOPIC:FIELDS).  Several demonstrations are merged
    into one net: aligned symbols become one place with mean parameters, the rest
    become branches with their support (docs/merging.md)."""
    from petrikit.dsl import print_net
    from petrikit.io import DEMONSTRATIONS, demo_kind

    name = pathlib.Path(demos[0]).stem.replace("-", "_") or "task"
    kinds = {demo_kind(d) if not bag_components else "bag" for d in demos}
    if len(kinds) > 1:
        raise click.BadParameter("the demonstrations are of different kinds ("
                                 + ", ".join(sorted(kinds)) + "): give files of one kind",
                                 param_hint="DEMOS")
    seg_options = _key_values(options)
    kind = DEMONSTRATIONS.get(kinds.pop())
    # the reader's own options (a MIDI file's groups) go to the reader, the rest to the
    # segmenter; a bag's components and rate have options of their own
    read_options: dict[str, Any] = {k: seg_options.pop(k) for k in kind.options
                                    if k in seg_options}
    if kind.name == "bag":
        read_options.update(components=bag_components, rate=rate)
    if dmp and kind.name == "midi":
        raise click.BadParameter("a MIDI performance has no trajectories to learn shapes "
                                 "from", param_hint="--dmp")
    import warnings

    from petrikit.profiles.tpn.construct import FoldingStopped, fold_time_limit

    if rate is not None and not (math.isfinite(rate) and rate > 0):
        raise click.BadParameter(f"{rate!r}: give a sampling rate above 0 (samples per "
                                 "second)", param_hint="--rate")
    if not (math.isfinite(tolerance) and tolerance >= 0):
        raise click.BadParameter(f"{tolerance!r}: give a tolerance of 0 or more",
                                 param_hint="--tolerance")
    report: dict[str, Any] | None = None
    rules = {"observe": observe, "loop_exits": loop_exits, "branch_events": branch_events}
    with warnings.catch_warnings(record=True) as caught, fold_time_limit(fold_timeout):
        warnings.simplefilter("always", FoldingStopped)
        from petrikit.io import load_demo

        loaded = [load_demo(d, kind=kind.name, **read_options) for d in demos]
        learning: dict[str, Any] = {"segmenter": segmenter or kind.segmenter,
                                    "options": seg_options, "name": name,
                                    "tolerance": tolerance, "dmp": dmp, **rules}
        if len(demos) == 1:
            from petrikit.profiles.tpn.learn import learn as learn_net

            net = learn_net(loaded[0], **learning)
        else:
            from petrikit.profiles.tpn.merge import learn_many

            merged = learn_many(loaded, goal_tolerance=_goal_tolerance(goal_tolerances),
                                min_support=min_support, sources=list(demos), **learning)
            net, report = merged.net, merged.report
    for w in caught:
        if issubclass(w.category, FoldingStopped):
            click.echo(f"petrikit: note: {w.message}", err=True)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if len(demos) > 1 and not as_json:
        for line in merged.lines():
            click.echo(line, err=True)
    text = print_net(net)
    if output is not None:
        write_text(output, text)
    symbols: dict[str, int] = {}
    for p in net.places:
        info = dict(p.annotations)
        if info.get("kind") == "ordinary":
            symbols[str(info.get("component"))] = symbols.get(str(info.get("component")), 0) + 1
    if as_json:
        echo_json({"net": net.name, "places": len(net.places),
                   "transitions": len(net.transitions), "symbols": symbols,
                   "output": output, "merge": report, "text": None if output else text})
    elif output is None:
        click.echo(text, nl=False)
    else:
        click.echo(f"{output}: {len(net.places)} places ({sum(symbols.values())} symbols), "
                   f"{len(net.transitions)} transitions", err=True)


def _goal_tolerance(given: tuple[str, ...]) -> float | dict[str, float] | None:
    """``--goal-tolerance 0.01`` for all, ``--goal-tolerance arm=0.01`` for one."""
    if not given:
        return None
    every: float | None = None
    per: dict[str, float] = {}
    for item in given:
        component, eq, raw = item.rpartition("=")
        try:
            value = float(raw)
        except ValueError:
            raise click.BadParameter(f"{item!r}: give a number, or COMPONENT=NUMBER",
                                     param_hint="--goal-tolerance") from None
        if not (math.isfinite(value) and value > 0):
            raise click.BadParameter(f"{item!r}: the tolerance must be a positive number",
                                     param_hint="--goal-tolerance")
        if eq:
            per[component] = value
        else:
            every = value
    if every is None:
        return per
    return {"*": every, **per} if per else every


@cli.command()
@click.argument("file", type=_FILE)
@click.option("--executor", "executor_name", default="sim", show_default=True, metavar="NAME",
              help="The executor plugin that carries out the symbols (see 'petrikit plugins'): "
                   "sim, midi, can, replay or an installed one.")
@click.option("--option", "executor_options", multiple=True, metavar="KEY=VALUE",
              help="An option of the executor (repeatable).")
@click.option("--speed", type=Finite(min=0, min_open=True), default=1.0,
              show_default=True, help="2 plays twice as fast (time seed 0.5).")
@click.option("--tick", type=Finite(min=0, min_open=True), default=None,
              help="Fixed-rate controller with this step (s), e.g. 0.00333 for 300 Hz.")
@click.option("--realtime", is_flag=True,
              help="Follow the wall clock and report the dispatch jitter (mean, p99, max).")
@click.option("--compensate", is_flag=True,
              help="Make up measured execution delays on the following symbols.")
@click.option("--policy", "policy_name", default="loop-first", show_default=True,
              metavar="NAME", help="How conflicts are resolved: loop-first, first (the most "
              "supported branch of a merged net), weighted (at random by support, with "
              "--seed), or any policy in 'petrikit plugins'.")
@click.option("--seed", type=int, default=None, help="The seed of a seeded policy.")
@click.option("--event", "events", multiple=True, metavar="'NAME [FIELD=VALUE ...] [@TIME]'",
              help="An external event, e.g. an observation: 'keyboard_offset dx=0.0235' "
                   "(at the start, or at @TIME seconds; repeatable).")
@click.option("--events", "events_file", type=_FILE, default=None,
              help="External events, one JSON object per line: "
                   '{"time": 0.0, "event": "keyboard_offset", "payload": {"dx": 0.0235}}.')
@click.option("--view", "live", is_flag=True,
              help="Serve petrikit view's page on 127.0.0.1 and stream the controller's "
                   "state to it while the task plays (in real time).")
@click.option("--view-port", type=click.IntRange(0, 65535), default=0, show_default=True,
              help="The live view's port (0: a free one).")
@click.option("--view-linger", type=Finite(min=0), default=30.0, show_default=True,
              help="Keep the live view up this many seconds after the task (Ctrl-C ends it "
                   "sooner).")
@click.option("--json", "as_json", is_flag=True, help="One JSON object per execution symbol.")
@_define_option
def play(file: str, executor_name: str, executor_options: tuple[str, ...], speed: float,
         tick: float | None, realtime: bool, compensate: bool, policy_name: str,
         seed: int | None, events: tuple[str, ...], events_file: str | None, live: bool,
         view_port: int, view_linger: float, as_json: bool, defines: tuple[str, ...]) -> None:
    """Play a task Petri net through an executor until the task is over."""
    from petrikit.plugins import registry
    from petrikit.profiles.tpn.controller import TPNController

    net = _load(file, defines)
    values = _key_values(executor_options)
    if live and not realtime:
        click.echo("petrikit: the live view follows the task in real time (--realtime)",
                   err=True)
        realtime = True
    if realtime and executor_name == "sim":
        values.setdefault("realtime", True)
    executor = registry().create("executor", executor_name, values)
    if getattr(executor, "wall_clock", False) and not realtime:
        # its completions come from the world: simulated time would time them all out
        click.echo(f"petrikit: the {executor_name} executor works in the real world, so the "
                   "task is played in real time (--realtime)", err=True)
        realtime = True
    try:
        controller = TPNController(net, executor, seed=1.0 / speed,
                                   mode="tick" if tick else "exact", tick=tick,
                                   realtime=realtime, compensate=compensate,
                                   policy=_policy(policy_name, (), seed))
        _signal_events(controller, events, events_file)
        server = _live_view(net, controller, view_port) if live else None
        try:
            report = controller.run()
        finally:
            if server is not None:
                _end_live_view(server, controller, view_linger)
    finally:
        executor.close()
    waiting = _waiting_observations(controller)
    if waiting:
        raise Finding("the task did not start: the net waits for the observation "
                      f"event(s) {', '.join(w.split()[0] for w in waiting)}; give them "
                      "with --event, e.g. " + " ".join(f"--event '{w}'" for w in waiting))
    jitter = controller.jitter_stats()
    if as_json:
        for d in report.dispatched:
            echo_json(d.to_dict())
        echo_json({"kind": "end", "time": report.time, "finished": report.finished,
                               "failed_components": report.failed_components,
                               "not_executed": report.skipped, "jitter": jitter,
                               "below_capability": report.below_capability,
                               "notes": report.notes})
    else:
        from rich.table import Table

        table = Table("id", "component", "primitive", "goal", "start (s)", "duration (s)",
                      "status")
        for d in report.dispatched:
            s = d.symbol
            table.add_row(str(s.id), s.component, s.primitive,
                          ", ".join(f"{g:g}" for g in s.goal), f"{d.start:.3f}",
                          f"{s.duration:.3f}", d.status)
        console().print(table)
        click.echo(report.summary())
        for note in report.notes:           # a plugin's capability that made no sense
            click.echo(f"note: {note}", err=True)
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
@click.option("--seed", type=int, default=5, show_default=True,
              help="Seed of the simulated teacher's timing noise and the executors' latency.")
@click.option("--world", type=click.Choice(["physics", "kinematic"]), default="physics",
              show_default=True,
              help="physics: the robot and keyboard on MuJoCo, delays from dynamics; "
                   "kinematic: the fast model with the thesis's measured delays.")
@click.option("--keyboard-offset", "offset", type=float, default=0.0, show_default=True,
              help="Shift the keyboard sideways by this many keys (physics world): the "
                   "learned net, played blindly, then plays wrong notes.")

@click.option("--observe", is_flag=True,
              help="Also play a net that observes the keyboard's offset at its start "
                   "(keyboard_offset(dx): arm.x = x + dx) and so plays the right notes "
                   "(physics world).")
@click.option("--json", "as_json", is_flag=True, help="Print report.json instead of a table.")
def demo_keyboard(speeds: str, out_dir: str, seed: int, world: str, offset: float,
                  observe: bool, as_json: bool) -> None:
    """The thesis's keyboard experiment: demonstrate, learn, reproduce at several speeds."""
    from petrikit.demos.keyboard import run_demo

    try:
        chosen = [float(s) for s in speeds.split(",") if s.strip()]
    except ValueError:
        raise click.BadParameter(f"{speeds!r}: give numbers like 1,2,3",
                                 param_hint="--speeds") from None
    from petrikit.demos.keyboard import SPEEDS

    if not chosen or not all(SPEEDS[0] <= s <= SPEEDS[1] for s in chosen):
        raise click.BadParameter(f"speeds are numbers from {SPEEDS[0]:g} to {SPEEDS[1]:g}, "
                                 "e.g. 1,2,3", param_hint="--speeds")

    if observe and world != "physics":
        raise click.BadParameter("observing the keyboard needs the physics world "
                                 "(--world physics)", param_hint="--observe")
    if offset and world != "physics":
        raise click.BadParameter("the keyboard moves only in the physics world "
                                 "(--world physics)", param_hint="--keyboard-offset")
    if not math.isfinite(offset) or abs(offset) > 4:
        raise click.BadParameter(f"{offset!r}: a shift of at most 4 keys either way",
                                 param_hint="--keyboard-offset")
    from petrikit.extras import require

    # said before any work: the demo is the robot extra's (the kinematic model needs all
    # of it but the physics engine)
    for module in ("movement_primitives", "matplotlib", "mido") + (
            ("mujoco",) if world == "physics" else ()):
        require(module, extra="robot", purpose=f"petrikit demo keyboard --world {world}")
    err = console(stderr=True)
    with err.status("keyboard demo") as status:
        def say(text: str) -> None:
            status.update(f"keyboard demo: {text}")

        if world == "physics":
            from petrikit.demos.keyboard_physics import run_physics_demo

            report = run_physics_demo(speeds=chosen, seed=seed, out=out_dir,
                                      keyboard_offset=offset, observe=observe,
                                      progress=say)
        else:
            report = run_demo(speeds=chosen, seed=seed, out=out_dir, progress=say)
    if as_json:
        echo_json(report)
        return
    out = console()
    out.print(_runs_table(report["runs"]))
    out.print(_table_5_1(report["table_5_1"]))
    for r in report["runs"]:
        if r.get("delays"):
            shown = ", ".join(f"{c} {1000 * d['mean']:.1f} ± {1000 * d['std']:.1f}"
                              for c, d in r["delays"].items())
            out.print(f"execution delay (ms), {r['method']} x{r['speed']:g}: {shown}")
        wrong = r.get("wrong_notes")
        how = ("observing the offset" if r["method"] == "tpn-observed"
               else "played blindly")
        if wrong:
            out.print(f"{r['method']} x{r['speed']:g} {how} on the shifted keyboard: "
                      f"{len(wrong)} wrong notes, first: note {wrong[0]['note']} "
                      f"{wrong[0]['played']} instead of {wrong[0]['expected']}")
        elif report.get("keyboard_offset"):
            out.print(f"{r['method']} x{r['speed']:g} {how} on the shifted keyboard: "
                      "every note right")
    net = report["net"]
    out.print(f"learned task net: {net['places']} places, {net['transitions']} "
                  f"transitions; written to {out_dir}/ with MIDI files, report.json, "
                  "ete.png, iete.png")


def _runs_table(runs: list[dict[str, Any]]) -> Any:
    """One row per reproduction run: its timing errors."""
    from rich.table import Column, Table

    # the method names are never cut (at 80 columns rich cut both replays to "replay-…"):
    # the numbers' headers wrap instead
    widest = max((len(r["method"]) for r in runs), default=6)
    table = Table(Column("method", no_wrap=True, min_width=widest), "speed", "notes",
                  "ETE mean (ms)", "ETE std", "IETE mean (ms)", "IETE std", "mean |IETE|",
                  title="Keyboard reproduction (cf. thesis Table 5.1)")
    for r in runs:
        table.add_row(r["method"], f"x{r['speed']:g}", f"{r['notes']}"
                      + ("" if r["in_order"] else " (wrong)"),
                      f"{r['ete_mean']:.1f}", f"{r['ete_std']:.1f}", f"{r['iete_mean']:.1f}",
                      f"{r['iete_std']:.1f}", f"{r['iete_abs_mean']:.1f}")
    return table


def _table_5_1(laid_out: dict[str, Any]) -> Any:
    """The report's ``table_5_1``, one row per run: ours, and the thesis's in brackets."""
    from rich.table import Table

    names = list(laid_out["rows"])
    table = Table("run", *names, title="As the thesis's Table 5.1 (ms): ours (thesis's)")
    for c, column in enumerate(laid_out["columns"]):
        cells = []
        for name in names:
            ours, theirs = laid_out["rows"][name][c], laid_out["thesis"][name][c]
            cell = "-" if ours is None else f"{ours:.1f}"
            cells.append(cell if theirs is None else f"{cell} ({theirs:g})")
        table.add_row(column, *cells)
    return table


def _signal_events(controller: Any, events: tuple[str, ...], events_file: str | None) -> None:
    """``--event`` and ``--events`` into the controller; errors name the event."""
    from petrikit.errors import RunnerError

    for text in events:
        words = text.split()
        if not words:
            raise click.BadParameter("an empty event", param_hint="--event")
        name, at, fields = words[0], None, []
        for word in words[1:]:
            if word.startswith("@"):
                try:
                    at = float(word[1:])
                except ValueError:
                    raise click.BadParameter(f"{text!r}: {word!r} is not a time",
                                             param_hint="--event") from None
            else:
                fields.append(word)
        for word in fields:
            if "=" not in word:
                raise click.BadParameter(f"{text!r}: {word!r} is not FIELD=VALUE",
                                         param_hint="--event")
        payload = _key_values(tuple(fields), "--event")
        try:
            controller.signal(name, at=at, **payload)
        except RunnerError as err:
            raise click.BadParameter(f"{text!r}: {err}", param_hint="--event") from None
    if events_file is not None:
        _signal_events_file(controller, events_file)


def _waiting_observations(controller: Any) -> list[str]:
    """Observation events (profiles.tpn.observe) the net still waits for at the end."""
    net, marking = controller.net, controller.runner.marking
    out = []
    for t in net.transitions:
        event = t.annotation("observe")
        if event is None:
            continue
        inputs = [a.place for a in net.arcs if a.transition == t.name and a.kind == "input"]
        if all(marking[p] for p in inputs):
            out.append(" ".join([str(event), *(f"{f}=VALUE" for f in t.trigger.fields)]))
    return out


def _live_view(net: Any, controller: Any, port: int) -> Any:
    """Serve the page and publish a frame at every firing (petrikit.view.live)."""
    from petrikit.view.live import LiveView
    from petrikit.view.page import page_html, page_model

    model = page_model(net, max_states=2000)
    model["live"] = True
    try:
        server = LiveView(page_html(model), port=port)
    except OSError as err:
        raise click.BadParameter(f"cannot serve on 127.0.0.1:{port}: {err.strerror or err}",
                                 param_hint="--view-port") from None

    controller.runner.observe(lambda f: server.publish_state(f.time, f.marking,
                                                             controller.dispatched))
    click.echo(f"petrikit: live view at {server.url}", err=True)
    return server


def _end_live_view(server: Any, controller: Any, linger: float) -> None:
    import time

    server.publish_state(controller.report().time, controller.runner.marking,
                         controller.dispatched, end=True)
    server.finish()
    with contextlib.suppress(KeyboardInterrupt):
        time.sleep(linger)
    server.close()
