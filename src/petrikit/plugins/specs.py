"""The typed records that registration hooks return.

A plugin offers a segmenter, an executor or a conflict policy by returning a
spec: its ``name`` (how users ask for it), a ``factory`` that builds one from
validated options, the pydantic ``options`` model that validates them, and a
one-line ``description``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict

__all__ = ["ConflictPolicySpec", "ExecutorSpec", "Kind", "NoOptions", "PluginOptions",
           "SegmenterSpec", "Spec"]

Kind = Literal["segmenter", "executor", "conflict-policy"]


class PluginOptions(BaseModel):
    """Base of plugin option models: unknown options are errors, values are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class NoOptions(PluginOptions):
    """For plugins that take no options."""


@dataclass(frozen=True)
class Spec:
    name: str
    factory: Callable[[Any], Any]
    options: type[PluginOptions] = NoOptions
    description: str = ""

    kind: Kind = "segmenter"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip() or self.name != \
                self.name.strip():
            raise TypeError(f"a plugin name must be non-empty text, got {self.name!r}")
        if not callable(self.factory):
            raise TypeError(f"plugin {self.name!r}: factory must be callable")
        if not (isinstance(self.options, type) and issubclass(self.options, BaseModel)):
            raise TypeError(f"plugin {self.name!r}: options must be a pydantic model class")


@dataclass(frozen=True)
class SegmenterSpec(Spec):
    """``factory(options) -> Segmenter``."""

    kind: Kind = "segmenter"


@dataclass(frozen=True)
class ExecutorSpec(Spec):
    """``factory(options) -> Executor``."""

    kind: Kind = "executor"


@dataclass(frozen=True)
class ConflictPolicySpec(Spec):
    """``factory(options) -> ConflictPolicy``."""

    kind: Kind = "conflict-policy"
