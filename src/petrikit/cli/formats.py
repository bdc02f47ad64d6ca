"""Formats: ``fmt`` and ``convert``."""

from __future__ import annotations

import pathlib

import click

from petrikit.cli._app import cli
from petrikit.cli._common import _FILE, Finding, _define_option, _load
from petrikit.core.petri.net import Net
from petrikit.io.atomic import write_text


@cli.command()
@click.argument("file", type=_FILE)
@click.option("--check", is_flag=True,
              help="Exit 1 if FILE is not in canonical form (nothing is written).")
@click.option("--write", is_flag=True, help="Rewrite FILE in canonical form.")
@click.option("--expand", is_flag=True,
              help="Print the net itself instead: loops expanded, parameters (and -D) "
                   "given their values, comments dropped.")
@_define_option
def fmt(file: str, check: bool, write: bool, expand: bool, defines: tuple[str, ...]) -> None:
    """Print a net file in canonical form.

    The canonical form is the source rewritten one statement a line, with canonical
    spacing and two-space indentation, keeping its loops, parameters, comments and
    paragraphs; a line over 88 columns breaks after a transition's ':' and before
    'with'. It parses to the same statements. --expand prints the net itself, as
    fmt does for a file of another format (PNML, say).
    """
    source = pathlib.Path(file).suffix.lower() == ".pn"
    if expand or not source:          # a PNML file (say) has no source: print its net
        if check or write:
            if not source:
                raise click.UsageError("--check and --write work on .pn files")
            raise click.UsageError("--expand prints the net; --check and --write work on "
                                   "the source")
        from petrikit.dsl import print_net

        click.echo(print_net(_load(file, defines)), nl=False)
        return
    from petrikit.dsl import read_source
    from petrikit.dsl.source import format_source

    path = pathlib.Path(file)
    if defines:
        raise click.UsageError("-D gives parameters values, which only --expand uses")
    current = read_source(path)
    text = format_source(current, filename=str(path))
    if check:
        if current != text:
            raise Finding(f"{file} is not in canonical form (petrikit fmt --write {file})")
        return
    if write:
        if current != text:
            write_text(path, text)
        return
    click.echo(text, nl=False)


def _finite(net: Net) -> bool:
    return all(p.color.values() is not None for p in net.places)


@cli.command()
@click.argument("file", type=_FILE)
@click.option("--to", "to", required=True, metavar="FORMAT",
              help="Output format: pn, pnml, dot, svg, png, graphml, gexf, or an installed one "
                   "(petrikit plugins lists them).")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str), default=None,
              help="Output file (default: standard output for text formats).")
@click.option("--unfold", is_flag=True,
              help="Write the P/T unfolding of a colored net with finite color sets "
                   "(place p[c] per color, one transition per binding).")
@click.option("--max-transitions", type=click.IntRange(min=1), default=None,
              help="With --unfold: stop with an error past this many transitions "
                   "(default: as many as a quarter of this machine's memory holds, at "
                   "about 2 kB each).")
@_define_option
def convert(file: str, to: str, output: str | None, unfold: bool,
            max_transitions: int | None, defines: tuple[str, ...]) -> None:
    """Convert a net between the DSL, PNML, DOT, and (with Graphviz) SVG or PNG."""
    from petrikit.errors import InterchangeError
    from petrikit.io import NET_FORMATS, save

    try:
        fmt = NET_FORMATS.get(to.lower())
    except InterchangeError as err:
        raise click.BadParameter(str(err), param_hint="--to") from None
    if not fmt.writes:
        raise click.BadParameter(f"the {fmt.name} format is read only", param_hint="--to")
    to = fmt.name
    net = _load(file, defines)
    if unfold:
        from petrikit.analysis.unfolding import unfold as unfold_net

        net = unfold_net(net, max_transitions=max_transitions).net
    elif max_transitions is not None:
        raise click.UsageError("--max-transitions goes with --unfold")
    if to == "pnml":
        from petrikit.io.pnml import symmetric_reason

        reason = symmetric_reason(net)
        if reason is not None:
            click.echo(f"note: the PNML has no symmetric-net part, since {reason}; other "
                       "tools see no net, petrikit reads it whole"
                       + (" (--unfold writes a P/T net any tool reads)"
                          if _finite(net) else ""), err=True)
    if output is None:
        if fmt.dumps is None:
            raise click.UsageError(f"--to {to} needs -o OUT")
        click.echo(fmt.dumps(net), nl=False)
        return
    save(net, output, to=to)

