"""A petrikit plugin: the ``jsonl`` executor and the ``alphabetical`` conflict policy.

petrikit finds this module through the ``petrikit`` entry point in
``pyproject.toml`` and calls the ``@hookimpl`` functions below once.
"""

from __future__ import annotations

import json
import pathlib

from pydantic import Field

from petrikit.plugins import (
    ConflictPolicySpec,
    Executor,
    ExecutorSpec,
    NoOptions,
    PluginOptions,
    hookimpl,
)


class JsonlOptions(PluginOptions):
    """Options of the jsonl executor (validated by pydantic before the factory runs)."""

    path: str = Field(description="file the commands are written to, one JSON object a line")
    append: bool = Field(False, description="append instead of starting a new file")


class JsonlExecutor(Executor):
    """Writes each execution symbol as a JSON line and reports it done at once."""

    def __init__(self, options: JsonlOptions) -> None:
        super().__init__()
        # kept open across start() calls, closed in _close()
        self._file = pathlib.Path(options.path).open(  # noqa: SIM115
            "a" if options.append else "w", encoding="utf-8")

    def _start(self, symbol):  # called with the lock held, once per symbol
        self._file.write(json.dumps(symbol.to_dict()) + "\n")
        self._file.flush()
        self._done(symbol)

    def _close(self):
        self._file.close()


class Alphabetical:
    """Fire the candidate whose transition name sorts first."""

    def choose(self, net, marking, candidates, time):
        return min(range(len(candidates)), key=lambda i: candidates[i].name)


@hookimpl
def petrikit_executors():
    return [ExecutorSpec("jsonl", JsonlExecutor, JsonlOptions,
                         "writes every command as a JSON line (example plugin)")]


@hookimpl
def petrikit_conflict_policies():
    return [ConflictPolicySpec("alphabetical", lambda options: Alphabetical(), NoOptions,
                               "the candidate whose name sorts first (example plugin)")]
