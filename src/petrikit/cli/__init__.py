"""The ``petrikit`` command: one module per command group.

``_app`` holds the group and :func:`main`; ``run``, ``task``, ``formats``, ``analysis``,
``plugins`` and ``view`` add their commands to it; ``_render`` shows results and ``_common``
holds what the commands share.
"""

import click

from petrikit.cli import analysis, formats, plugins, run, task, view
from petrikit.cli._app import cli, main

__all__ = ["EXAMPLES", "cli", "main"]

del analysis, formats, plugins, run, task, view

EXAMPLES: dict[str, list[str]] = {
    # each runs from a checkout (the test suite runs every one of them)
    "check": ["petrikit check examples/philosophers.pn",
              "petrikit check examples/kanban.pn -D N=3 --require bounded,live --json"],
    "reach": ["petrikit reach examples/kanban.pn -D N=4 --no-edges --timeout 60"],
    "query": ["petrikit query examples/fig3_3.pn 'EF P4 >= 1' 'AG not deadlock'"],
    "mcc": ["petrikit mcc tests/data/mcc/Dekker-PT-010 --examination ReachabilityDeadlock"],
    "reduce": [("petrikit reduce tests/data/mcc/Railroad-PT-005/model.pnml --for deadlock "
                "-o railroad-reduced.pnml")],
    "fmt": ["petrikit fmt examples/fig3_5.pn", "petrikit fmt --check examples/fig3_3.pn"],
    "convert": ["petrikit convert examples/fig3_3.pn --to pnml -o fig3_3.pnml",
                "petrikit convert examples/fig3_5.pn --unfold --to pn"],
    "plugins": ["petrikit plugins --json"],
    "example": ["petrikit example --json"],
    "run": ["petrikit run examples/controller.pn --events examples/controller.events.jsonl"],
    "learn": ["petrikit learn examples/reach_and_tap.csv -o task.pn",
              "petrikit learn take.mid --option groups='{\"hand\": [60, 62]}' --json",
              ("petrikit learn examples/ornament/take1.csv examples/ornament/take2.csv "
              "examples/ornament/take3.csv --dmp -o merged.pn"),
              ("petrikit learn examples/reach_and_tap.csv --observe 'target(dx): arm.x = x + dx'"
              " -o seeing.pn")],
    "play": ["petrikit play task.pn --speed 2",
             "petrikit play task.pn --executor can --option components=arm,finger",
             "petrikit play merged.pn --policy weighted --seed 1",
             "petrikit play seeing.pn --event 'target dx=0.1'"],
    "view": ["petrikit view examples/fig3_3.pn -o fig3_3.html --no-open",
             "petrikit view examples/philosophers.pn --max-states 1000 --no-open"],
    "demo keyboard": ["petrikit demo keyboard --speeds 1,2 --out keyboard-demo"],
}


def _with_examples() -> None:
    for name, lines in EXAMPLES.items():
        command: click.Command = cli
        for part in name.split():
            assert isinstance(command, click.Group)
            command = command.commands[part]
        text = "\b\nExamples:\n" + "\n".join(f"  {line}" for line in lines)
        if command.epilog and command.epilog.startswith("Exit codes"):
            text += "\n\n" + command.epilog
        command.epilog = text


_with_examples()
