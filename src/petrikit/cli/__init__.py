"""The ``petrikit`` command: one module per command group.

``_app`` holds the group and :func:`main`; ``run``, ``task``, ``formats``, ``analysis``
and ``plugins`` add their commands to it; ``_render`` shows results and ``_common``
holds what the commands share.
"""

from petrikit.cli import analysis, formats, plugins, run, task
from petrikit.cli._app import cli, main

__all__ = ["cli", "main"]

del analysis, formats, plugins, run, task
