"""``petrikit view``: the net as one self-contained, offline HTML page."""

from __future__ import annotations

import pathlib

import click

from petrikit.cli._app import cli
from petrikit.cli._common import _FILE, _define_option, _load


@cli.command()
@click.argument("file", type=_FILE)
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str), default=None,
              help="Write the page here (default: FILE's name with .html, in this folder).")
@click.option("--no-open", is_flag=True, help="Do not open the page in a browser.")
@click.option("--trace", "trace_file", type=_FILE, default=None,
              help="Step through a firing sequence: petrikit check --json output (its "
                   "deadlock trace), petrikit query --json output (a witness), or a JSON "
                   "list of transition names.")
@click.option("--run", "run_file", type=_FILE, default=None,
              help="Show a TPN run (petrikit play --json output) as a timeline to scrub.")
@click.option("--max-states", type=click.IntRange(min=1), default=20_000, show_default=True,
              help="How many states of the state space the token game covers.")
@_define_option
def view(file: str, output: str | None, no_open: bool, trace_file: str | None,
         run_file: str | None, max_states: int, defines: tuple[str, ...]) -> None:
    """Write FILE as an interactive HTML page: the net with its tokens, a token game
    (click an enabled transition to fire it), a trace to step through, a TPN run to
    scrub.  The page works offline and needs no server; what it shows is petrikit's
    own state space."""
    from petrikit.view.page import read_trace, write_page

    net = _load(file, defines)
    trace, trace_name = (read_trace(trace_file) if trace_file else (None, "trace"))
    run = None
    if run_file is not None:
        from petrikit.profiles.tpn.replay import read_run, replay_run

        run = replay_run(net, read_run(run_file))
    out = pathlib.Path(output or (pathlib.Path(file).stem + ".html"))
    path = write_page(net, out, max_states=max_states, trace=trace, trace_name=trace_name,
                      run=run)
    click.echo(f"{path}: {net.name}, {len(net.places)} places, {len(net.transitions)} "
               "transitions", err=True)
    if not no_open:
        import webbrowser

        webbrowser.open(path.resolve().as_uri())
