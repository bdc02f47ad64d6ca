"""Hook specifications: what a petrikit plugin may implement.

A plugin is a module (or object) with functions decorated by
:data:`hookimpl`, registered under the ``petrikit`` entry-point group::

    # pyproject.toml of your package
    [project.entry-points.petrikit]
    my-executors = "my_package.plugin"

Each registration hook returns an iterable of spec records; the plugin
manager checks that no two plugins use the same name.
"""

from __future__ import annotations

from collections.abc import Iterable

import pluggy

from petrikit.plugins.specs import ConflictPolicySpec, ExecutorSpec, SegmenterSpec

__all__ = ["hookimpl", "hookspec"]

PROJECT = "petrikit"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def petrikit_segmenters() -> Iterable[SegmenterSpec]:  # type: ignore[empty-body]
    """Offer segmenters: trajectories of one component -> symbol streams.

    Called once, when the plugin manager is built (the first time a
    segmenter, executor or policy is looked up by name).  Every plugin's
    answer is collected.

    Returns
    -------
    Iterable[SegmenterSpec]
        One record per segmenter.

    Examples
    --------
    ::

        @hookimpl
        def petrikit_segmenters():
            return [SegmenterSpec("threshold", ThresholdSegmenter, ThresholdOptions,
                                  "splits a trajectory where the speed crosses a threshold")]

    .. versionadded:: 0.1
    """


@hookspec
def petrikit_executors() -> Iterable[ExecutorSpec]:  # type: ignore[empty-body]
    """Offer executors: execution symbols -> commands to a robot, a port, a bus.

    Called once, when the plugin manager is built.  Every plugin's answer is
    collected.  The factory receives the validated options and returns an
    :class:`~petrikit.plugins.interfaces.Executor`.

    Returns
    -------
    Iterable[ExecutorSpec]
        One record per executor.

    Examples
    --------
    ::

        @hookimpl
        def petrikit_executors():
            return [ExecutorSpec("jsonl", JsonlExecutor, JsonlOptions,
                                 "writes every command as a JSON line")]

    .. versionadded:: 0.1
    """


@hookspec
def petrikit_conflict_policies() -> Iterable[ConflictPolicySpec]:  # type: ignore[empty-body]
    """Offer conflict policies: which ready transition fires first.

    Called once, when the plugin manager is built.  Every plugin's answer is
    collected.  The factory receives the validated options and returns an
    object with ``choose(net, marking, candidates, time) -> int``.

    Returns
    -------
    Iterable[ConflictPolicySpec]
        One record per policy.

    Examples
    --------
    ::

        @hookimpl
        def petrikit_conflict_policies():
            return [ConflictPolicySpec("last", lambda options: LastDefined(), NoOptions,
                                       "the candidate defined last")]

    .. versionadded:: 0.1
    """
