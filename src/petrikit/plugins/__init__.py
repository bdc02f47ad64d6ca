"""Entry-point plugins: segmenters, executors and conflict policies, through pluggy.

>>> from petrikit.plugins import policy
>>> policy("random", seed=7)
RandomPolicy(seed=7)
"""

from __future__ import annotations

from typing import Any

from petrikit.plugins.hookspecs import hookimpl, hookspec
from petrikit.plugins.interfaces import Completion, Executor, ExecutorProtocol, Segmenter
from petrikit.plugins.manager import Registry, get_plugin_manager, registry, reset_registry
from petrikit.plugins.specs import (
    ConflictPolicySpec,
    ExecutorSpec,
    NoOptions,
    PluginOptions,
    SegmenterSpec,
)

__all__ = [
    "Completion",
    "ConflictPolicySpec",
    "Executor",
    "ExecutorProtocol",
    "ExecutorSpec",
    "NoOptions",
    "PluginOptions",
    "Registry",
    "Segmenter",
    "SegmenterSpec",
    "executor",
    "get_plugin_manager",
    "hookimpl",
    "hookspec",
    "policy",
    "registry",
    "reset_registry",
    "segmenter",
]


def policy(name: str, **options: Any) -> Any:
    """A conflict policy by name, e.g. ``policy("random", seed=1)``."""
    return registry().create("conflict-policy", name, options)


def executor(name: str, **options: Any) -> Any:
    """An executor by name, with its options validated."""
    return registry().create("executor", name, options)


def segmenter(name: str, **options: Any) -> Any:
    """A segmenter by name, with its options validated."""
    return registry().create("segmenter", name, options)
