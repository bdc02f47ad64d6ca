"""The ``petrikit`` command group and its entry point.

Exit codes: 0 done, 1 a finding (a ``--require`` or a query that failed),
2 bad input or usage, 3 incomplete (a budget, ``--max-states``, SIGINT or SIGTERM
stopped an analysis before it decided everything; the report is still printed).
Errors are one-line messages (DSL errors add the source line and a caret),
never tracebacks.
"""

from __future__ import annotations

import click

from petrikit.cli._common import Finding, Incomplete
from petrikit.errors import PetriError


@click.group(invoke_without_command=True, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True,
              callback=lambda ctx, _param, value: _version(ctx) if value else None,
              help="Show the version and the engines (C kernels or Python) and exit.")
@click.option("--prefer", type=click.Choice(["toolspecific"]), default=None,
              help="Read a petrikit PNML file from its <toolspecific> part even when another "
                   "tool edited the P/T part (by default such a file is refused).")
@click.pass_context
def cli(ctx: click.Context, prefer: str | None) -> None:
    """petrikit: non-autonomous colored Petri nets.

    Run without a command, it plays the bundled example (petrikit example).
    Every command has its own --help with an example.
    """
    ctx.meta["petrikit.prefer"] = prefer
    if ctx.invoked_subcommand is None:
        ctx.invoke(cli.commands["example"])


def _version(ctx: click.Context) -> None:
    from petrikit import __version__
    from petrikit.core.petri.kernels import engines

    click.echo(f"petrikit {__version__}")
    for what, engine in engines().items():
        click.echo(f"  {what}: {engine}")
    ctx.exit()


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI, turning errors into messages and exit codes."""
    import sys

    from petrikit.core.limits import DEEP_FRAMES

    # formulas and terms nest up to 2,000 deep (the documented limit of the readers);
    # the analyses walk them by recursion
    sys.setrecursionlimit(max(sys.getrecursionlimit(), DEEP_FRAMES))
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
