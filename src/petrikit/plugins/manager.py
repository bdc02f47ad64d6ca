"""The plugin manager: built-ins and third-party plugins through the same hooks.

:func:`get_plugin_manager` builds a fresh manager: it adds the hook
specifications, registers petrikit's own plugin modules, then loads every
entry point of the ``petrikit`` group.  A plugin that fails to import is
reported (which entry point, which exception) and skipped while the others
load; ``PETRIKIT_STRICT_PLUGINS=1`` makes that an error instead, and
``PETRIKIT_DISABLE_PLUGINS=name,other`` skips entry points by name.

Nothing is loaded when ``petrikit`` is imported: :func:`registry` builds the
default manager on first use and caches it.

Examples
--------
>>> reg = Registry(get_plugin_manager(entry_points=False))
>>> sorted(reg.names("conflict-policy"))
['fifo', 'first', 'loop-first', 'priority', 'random', 'weighted']
>>> reg.create("conflict-policy", "random", {"seed": 3})
RandomPolicy(seed=3)
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import metadata
from typing import Any

import pluggy
from pydantic import ValidationError

from petrikit.errors import DuplicatePluginError, PluginError, UnknownPluginError
from petrikit.io.formats import LoadFailure
from petrikit.plugins import hookspecs
from petrikit.plugins.specs import Kind, Spec

__all__ = [
    "BUILTIN_MODULES",
    "LoadFailure",
    "Origin",
    "Registered",
    "Registry",
    "get_plugin_manager",
    "registry",
    "reset_registry",
]

log = logging.getLogger("petrikit.plugins")

BUILTIN_MODULES = (
    "petrikit.plugins.conflict",
    "petrikit.plugins.executors",
    "petrikit.plugins.segmenters",
)
STRICT = "PETRIKIT_STRICT_PLUGINS"
DISABLE = "PETRIKIT_DISABLE_PLUGINS"
_HOOK_OF: dict[Kind, str] = {
    "segmenter": "petrikit_segmenters",
    "executor": "petrikit_executors",
    "conflict-policy": "petrikit_conflict_policies",
}


@dataclass(frozen=True)
class Origin:
    """Where a plugin came from: the plugin (entry point) name, distribution, version."""

    plugin: str
    distribution: str
    version: str

    def __str__(self) -> str:
        return f"{self.plugin} ({self.distribution} {self.version})"


@dataclass(frozen=True)
class Registered:
    spec: Spec
    origin: Origin


def _own_version() -> str:
    try:
        return metadata.version("petrikit")
    except metadata.PackageNotFoundError:  # pragma: no cover - source tree
        return "0+unknown"


def get_plugin_manager(*, entry_points: bool = True,
                       plugins: Iterable[Any] = ()) -> pluggy.PluginManager:
    """A new manager with the specs, the built-ins, the entry points and ``plugins``."""
    import importlib

    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    pm.petrikit_origins = {}  # type: ignore[attr-defined]
    pm.petrikit_failures = []  # type: ignore[attr-defined]
    version = _own_version()
    for name in BUILTIN_MODULES:
        module = importlib.import_module(name)
        pm.register(module, name=name)
        pm.petrikit_origins[name] = Origin(name, "petrikit", version)  # type: ignore[attr-defined]
    if entry_points:
        _load_entry_points(pm)
    for plugin in plugins:
        name = getattr(plugin, "__name__", None) or type(plugin).__name__
        pm.register(plugin, name=name)
        pm.petrikit_origins[name] = Origin(name, "(registered)", "")  # type: ignore[attr-defined]
    _drop_unknown_hooks(pm)
    return pm


def _drop_unknown_hooks(pm: pluggy.PluginManager) -> None:
    """A plugin implementing a hook that does not exist (a typo, an older petrikit) is
    unregistered and reported, so that the other plugins still load."""
    strict = os.environ.get(STRICT, "") not in ("", "0")
    while True:
        try:
            pm.check_pending()
            return
        except pluggy.PluginValidationError as err:
            name = pm.get_name(err.plugin) or repr(err.plugin)
            if strict or name in BUILTIN_MODULES:
                raise PluginError(f"plugin {name!r}: {err}") from None
            pm.unregister(err.plugin)
            pm.petrikit_origins.pop(name, None)  # type: ignore[attr-defined]
            _report(pm, LoadFailure(name, getattr(err.plugin, "__name__", name), str(err)))


def _load_entry_points(pm: pluggy.PluginManager) -> None:
    strict = os.environ.get(STRICT, "") not in ("", "0")
    disabled = {n.strip() for n in os.environ.get(DISABLE, "").split(",") if n.strip()}
    for ep in sorted(metadata.entry_points(group=hookspecs.PROJECT), key=lambda e: e.name):
        if ep.name in disabled:
            log.info("petrikit plugin %r is disabled by %s", ep.name, DISABLE)
            continue
        if pm.get_plugin(ep.name) is not None:
            continue
        dist = getattr(ep, "dist", None)
        origin = Origin(ep.name, dist.name if dist else "?", dist.version if dist else "?")
        try:
            plugin = ep.load()
            pm.register(plugin, name=ep.name)
        except (Exception, SystemExit) as err:  # noqa: BLE001 - its sys.exit must not end us
            if strict:
                raise PluginError(f"plugin {ep.name!r} ({ep.value}) from {origin.distribution} "
                                  f"failed to load: {type(err).__name__}: {err}") from None
            _report(pm, LoadFailure(ep.name, ep.value, f"{type(err).__name__}: {err}"))
            continue
        pm.petrikit_origins[ep.name] = origin  # type: ignore[attr-defined]


def _report(pm: pluggy.PluginManager, failure: LoadFailure) -> None:
    pm.petrikit_failures.append(failure)  # type: ignore[attr-defined]
    log.warning("petrikit plugin %r (%s) is skipped: %s (set %s=1 to make this an error)",
                failure.entry_point, failure.value, failure.error, STRICT)


class Registry:
    """Name -> spec for each kind, collected from every plugin of a manager.

    Raises
    ------
    DuplicatePluginError
        When two plugins offer the same name for the same kind; both origins
        are named.
    """

    def __init__(self, pm: pluggy.PluginManager) -> None:
        self.pm = pm
        self.failures: list[LoadFailure] = list(getattr(pm, "petrikit_failures", []))
        self._by_kind: dict[Kind, dict[str, Registered]] = {k: {} for k in _HOOK_OF}
        origins: Mapping[str, Origin] = getattr(pm, "petrikit_origins", {})
        strict = os.environ.get(STRICT, "") not in ("", "0")
        for kind, hook_name in _HOOK_OF.items():
            hook = getattr(pm.hook, hook_name)
            for impl in hook.get_hookimpls():
                plugin_name = pm.get_name(impl.plugin) or "?"
                origin = origins.get(plugin_name, Origin(plugin_name, "?", "?"))
                try:
                    specs = list(impl.function() or [])
                    bad = [x for x in specs if not isinstance(x, Spec) or x.kind != kind]
                    if bad:
                        raise PluginError(f"{hook_name}() must return {kind} specs, "
                                          f"got {bad[0]!r}")
                except (Exception, SystemExit) as err:  # noqa: BLE001 - skips one plugin
                    problem = (str(err) if isinstance(err, PluginError) else
                               f"{hook_name}() raised {type(err).__name__}: {err}")
                    if strict or plugin_name in BUILTIN_MODULES:
                        raise PluginError(f"plugin {origin}: {problem}") from None
                    self.failures.append(LoadFailure(plugin_name, str(origin), problem))
                    log.warning("petrikit plugin %s is skipped: %s", origin, problem)
                    continue
                for spec in specs:
                    known = self._by_kind[kind].get(spec.name)
                    if known is not None:
                        raise DuplicatePluginError(
                            f"two plugins offer the {kind} {spec.name!r}: {known.origin} and "
                            f"{origin}")
                    self._by_kind[kind][spec.name] = Registered(spec, origin)

    def names(self, kind: Kind) -> list[str]:
        return sorted(self._by_kind[kind])

    def entries(self, kind: Kind) -> list[Registered]:
        return [self._by_kind[kind][n] for n in self.names(kind)]

    def get(self, kind: Kind, name: str) -> Registered:
        found = self._by_kind[kind].get(name)
        if found is None:
            choices = ", ".join(self.names(kind)) or "none"
            raise UnknownPluginError(f"no {kind} named {name!r}; choose one of: {choices}")
        return found

    def options(self, kind: Kind, name: str, values: Mapping[str, Any] | None = None) -> Any:
        """Validate ``values`` with the plugin's options model."""
        spec = self.get(kind, name).spec
        try:
            return spec.options.model_validate(dict(values or {}))
        except ValidationError as err:
            problems = "; ".join(f"{'.'.join(str(x) for x in e['loc']) or 'options'}: "
                                 f"{e['msg']}" for e in err.errors())
            raise PluginError(f"{kind} {name!r}: bad options: {problems}") from None

    def create(self, kind: Kind, name: str, values: Mapping[str, Any] | None = None) -> Any:
        """Build the named plugin from validated options."""
        options = self.options(kind, name, values)
        spec = self.get(kind, name).spec
        try:
            return spec.factory(options)
        except PluginError:
            raise
        except Exception as err:
            raise PluginError(f"{kind} {name!r} could not be created: "
                              f"{type(err).__name__}: {err}") from err


_REGISTRY: Registry | None = None


def registry() -> Registry:
    """The registry of the default manager (built once, on first use)."""
    global _REGISTRY
    if _REGISTRY is None:
        _REGISTRY = Registry(get_plugin_manager())
    return _REGISTRY


def reset_registry() -> None:
    """Forget the cached registry (after installing plugins, or in tests)."""
    global _REGISTRY
    _REGISTRY = None
