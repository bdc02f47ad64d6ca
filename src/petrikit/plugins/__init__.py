"""Entry-point plugins: segmenters, executors and conflict policies, through pluggy.

>>> from petrikit.plugins import policy, resolve_policy
>>> policy("random", seed=7)
RandomPolicy(seed=7)
>>> type(resolve_policy("loop-first")).__name__
'LoopFirstPolicy'
>>> resolve_policy(seed=3)
RandomPolicy(seed=3)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from petrikit.errors import PluginError
from petrikit.plugins.hookspecs import hookimpl, hookspec
from petrikit.plugins.interfaces import Completion, Executor, ExecutorProtocol, Segmenter
from petrikit.plugins.manager import Registry, get_plugin_manager, registry, reset_registry

if TYPE_CHECKING:
    from petrikit.core.petri.conflict import ConflictPolicy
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
    "resolve_policy",
    "segmenter",
]


def policy(name: str, **options: Any) -> Any:
    """A conflict policy by name, e.g. ``policy("random", seed=1)``."""
    return registry().create("conflict-policy", name, options)


def resolve_policy(policy: Any = None, options: Mapping[str, Any] | None = None, *,
                   seed: int | None = None) -> ConflictPolicy:
    """The one way a policy is chosen, for the command line, the TPN controller and you.

    ``policy`` is a name (looked up among the plugins, built-in or installed, and built
    with ``options``), an object with ``choose()`` (used as it is), or ``None``: the
    default, priority then definition order, or seeded random choice with ``seed``.
    ``seed`` also seeds a named policy that takes one.

    Raises
    ------
    UnknownPluginError
        No policy has that name.
    PluginError
        Bad options, a seed for a policy that takes none, options for an object.
    """
    from petrikit.core.petri.conflict import PriorityPolicy, RandomPolicy

    values = dict(options or {})
    if policy is None:
        if values:
            raise PluginError("policy options go with a policy given by name")
        return RandomPolicy(seed) if seed is not None else PriorityPolicy()
    if not isinstance(policy, str):
        if values or seed is not None:
            raise PluginError("options and a seed go with a policy given by name; "
                              f"{type(policy).__name__} is already built")
        if not callable(getattr(policy, "choose", None)):
            raise PluginError(f"{policy!r} is not a conflict policy: it has no choose()")
        return policy  # type: ignore[no-any-return]
    reg = registry()
    if seed is not None:
        if "seed" not in reg.get("conflict-policy", policy).spec.options.model_fields:
            raise PluginError(f"policy {policy!r} takes no seed")
        values.setdefault("seed", seed)
    return reg.create("conflict-policy", policy, values)  # type: ignore[no-any-return]


def executor(name: str, **options: Any) -> Any:
    """An executor by name, with its options validated."""
    return registry().create("executor", name, options)


def segmenter(name: str, **options: Any) -> Any:
    """A segmenter by name, with its options validated."""
    return registry().create("segmenter", name, options)
