"""Which file is what: the registries of net formats and demonstration kinds.

Every file petrikit reads or writes is chosen here, by name, by suffix, or by what the
file holds (its first bytes, or a directory's contents), never by an if-chain at the
door that reads it.  :func:`petrikit.io.load`, :func:`petrikit.io.save`, ``petrikit
convert`` and ``petrikit learn`` all look formats up in :data:`NET_FORMATS` and
:data:`DEMONSTRATIONS`.

A package adds its own format the way it adds an executor, with an entry point, in the
group ``petrikit.net_formats`` (a :class:`NetFormat`) or ``petrikit.demonstrations``
(a :class:`DemonstrationKind`)::

    [project.entry-points."petrikit.net_formats"]
    tina = "petrikit_tina:FORMAT"

They are read when a registry is first asked.  One that cannot be loaded, or that is
not a format, is reported (:attr:`Registry.failures`, and a warning in the log), and
the others still load; a name that is taken is refused, built-ins first.

>>> NET_FORMATS.names()       # svg: the view's drawing, registered by its entry point
['pn', 'pnml', 'dot', 'png', 'graphml', 'gexf', 'svg']
>>> NET_FORMATS.for_path("model.PNML").name, DEMONSTRATIONS.for_path("take.mid").name
('pnml', 'midi')
"""

from __future__ import annotations

import logging
import pathlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from importlib import metadata
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from petrikit.errors import InterchangeError

if TYPE_CHECKING:
    from petrikit.core.petri.net import Net
    from petrikit.io.demo import Demonstration

__all__ = ["DEMONSTRATIONS", "NET_FORMATS", "DemonstrationKind", "LoadFailure", "NetFormat",
           "Registry"]

log = logging.getLogger("petrikit.io")

SNIFF_BYTES = 512
"""How much of a file the content tests see."""


@dataclass(frozen=True)
class NetFormat:
    """A file format for nets.  ``read(path, options)`` gets the loader's keyword options
    (``defines`` for the DSL, ``prefer`` for PNML: a format refuses those it does not
    take); ``dumps(net)`` is a text format's text, ``write(net, path)`` writes a file
    (by default the text, atomically).  ``sniff(head)`` says from the file's first
    bytes whether it is of this format, for a file whose suffix says nothing."""

    name: str
    suffixes: tuple[str, ...]
    description: str
    read: Callable[[pathlib.Path, Mapping[str, Any]], Net] | None = None
    write: Callable[[Net, pathlib.Path], None] | None = None
    sniff: Callable[[bytes], bool] | None = None
    dumps: Callable[[Net], str] | None = None

    def save(self, net: Net, path: pathlib.Path) -> None:
        """Write ``net`` to ``path`` in this format."""
        if self.write is not None:
            self.write(net, path)
        elif self.dumps is not None:
            from petrikit.io.atomic import write_text

            write_text(path, self.dumps(net))
        else:
            raise InterchangeError(f"the {self.name} format is read only; it writes no file")

    @property
    def writes(self) -> bool:
        return self.write is not None or self.dumps is not None


@dataclass(frozen=True)
class DemonstrationKind:
    """A kind of demonstration file.  ``read(path, options)`` makes a
    :class:`~petrikit.io.demo.Demonstration` (options are the kind's own: a bag's
    components, a MIDI file's key groups); ``segmenter`` is the segmenter that suits it
    when the user names none; ``is_folder`` recognises a kind stored as a directory."""

    name: str
    suffixes: tuple[str, ...]
    description: str
    read: Callable[[pathlib.Path, Mapping[str, Any]], Demonstration]
    segmenter: str = "velocity"
    options: tuple[str, ...] = ()
    is_folder: Callable[[pathlib.Path], bool] | None = None
    sniff: Callable[[bytes], bool] | None = None


T = TypeVar("T", NetFormat, DemonstrationKind)


@dataclass(frozen=True)
class LoadFailure:
    """An entry point that could not be loaded (of a format here, or of any plugin)."""

    entry_point: str
    value: str
    error: str


class Registry(Generic[T]):
    """Formats by name, in registration order: the built-ins, then the entry points."""

    def __init__(self, group: str, kind: type[T], builtins: Callable[[], list[T]],
                 default: str | None = None, default_for_any_suffix: bool = False,
                 what: str = "format") -> None:
        self.what = what
        self.group = group
        self.kind: type[T] = kind
        self._builtins: Callable[[], list[T]] = builtins
        self.default = default
        self.default_for_any_suffix = default_for_any_suffix
        self._items: dict[str, T] | None = None
        self.failures: list[LoadFailure] = []
        self.origins: dict[str, tuple[str, str]] = {}     # name -> distribution, version

    def _loaded(self) -> dict[str, T]:
        if self._items is None:
            items: dict[str, T] = {}
            try:
                own = ("petrikit", metadata.version("petrikit"))
            except metadata.PackageNotFoundError:   # pragma: no cover - a bare source tree
                own = ("petrikit", "")
            for item in self._builtins():
                items[item.name] = item
                self.origins[item.name] = own
            self._items = items
            self._entry_points(items)
        return self._items

    def _entry_points(self, items: dict[str, T]) -> None:
        for ep in sorted(metadata.entry_points(group=self.group), key=lambda e: e.name):
            try:
                value = ep.load()
                found = list(value) if isinstance(value, list | tuple) else [value]
                for item in found:
                    if not isinstance(item, self.kind):
                        raise TypeError(f"{item!r} is not a {self.kind.__name__}")
                    if item.name in items:
                        raise ValueError(f"the name {item.name!r} is taken")
            except (Exception, SystemExit) as err:  # noqa: BLE001 - reported; the rest load
                failure = LoadFailure(ep.name, ep.value, f"{type(err).__name__}: {err}")
                self.failures.append(failure)
                log.warning("%s entry point %r (%s) not loaded: %s", self.group, ep.name,
                            ep.value, failure.error)
                continue
            dist = ep.dist
            for item in found:
                items[item.name] = item
                self.origins[item.name] = ((dist.name, dist.version) if dist is not None
                                           else (ep.value, ""))

    def add(self, item: T) -> None:
        """Register ``item`` (for programs and tests; packages use the entry point)."""
        items = self._loaded()
        if item.name in items:
            raise InterchangeError(f"a {self.what} named {item.name!r} is already "
                                   "registered")
        items[item.name] = item
        self.origins[item.name] = ("(registered)", "")

    def remove(self, name: str) -> None:
        self._loaded().pop(name, None)
        self.origins.pop(name, None)

    def names(self) -> list[str]:
        return list(self._loaded())

    def __iter__(self) -> Iterator[T]:
        return iter(list(self._loaded().values()))

    def get(self, name: str) -> T:
        try:
            return self._loaded()[name]
        except KeyError:
            raise InterchangeError(f"unknown {self.what} {name!r}; choose one of "
                                   f"{', '.join(self.names())}") from None

    def for_path(self, path: str | pathlib.Path) -> T | None:
        """The format of ``path``: by its suffix, else (a directory, or a file whose
        suffix no format claims) by its contents, else the registry's default (for a
        file without a suffix, or any file where the registry says so); None when
        nothing claims it."""
        p = pathlib.Path(path)
        suffix = p.suffix.lower()
        items = list(self._loaded().values())
        if suffix:
            for item in items:
                if suffix in item.suffixes:
                    return item
        if p.is_dir():
            for item in items:
                folder = getattr(item, "is_folder", None)
                if folder is not None and folder(p):
                    return item
            return None
        head = _head(p)
        if head:
            for item in items:
                if item.sniff is not None and item.sniff(head):
                    return item
        if self.default is not None and (not suffix or self.default_for_any_suffix):
            return self._loaded().get(self.default)
        return None


def _head(path: pathlib.Path) -> bytes | None:
    try:
        with open(path, "rb") as f:
            return f.read(SNIFF_BYTES)
    except OSError:
        return None


def _is_xml(head: bytes) -> bool:
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    return text.startswith((b"<?xml", b"<pnml"))


def _read_pn(path: pathlib.Path, options: Mapping[str, Any]) -> Net:
    from petrikit.dsl import load_net

    _only(path, options, ("defines",))
    return load_net(path, defines=options.get("defines"))


def _read_pnml(path: pathlib.Path, options: Mapping[str, Any]) -> Net:
    from petrikit.io.pnml import load_pnml

    if options.get("defines"):
        raise InterchangeError(f"{path}: -D parameters apply to .pn files, not to PNML")
    _only(path, options, ("prefer",))
    return load_pnml(path, prefer=options.get("prefer"))


def _only(path: pathlib.Path, options: Mapping[str, Any], taken: tuple[str, ...]) -> None:
    extra = sorted(k for k, v in options.items() if v and k not in taken)
    if extra:
        raise InterchangeError(f"{path}: {', '.join(extra)} do not apply to this format")


def _dumps_pn(net: Net) -> str:
    from petrikit.dsl import print_net

    return print_net(net)


def _dumps_pnml(net: Net) -> str:
    from petrikit.io.pnml import dumps_pnml

    return dumps_pnml(net)


def _dumps_dot(net: Net) -> str:
    from petrikit.io.dot import to_dot

    return to_dot(net)


def _rendered(fmt: str) -> Callable[[Net, pathlib.Path], None]:
    def write(net: Net, path: pathlib.Path) -> None:
        from petrikit.io.dot import render

        render(net, path, fmt=fmt)

    return write


def _networkx(fmt: str) -> Callable[[Net, pathlib.Path], None]:
    def write(net: Net, path: pathlib.Path) -> None:
        from petrikit.io.networkx import write_graph

        write_graph(net, path, fmt=fmt)

    return write


def _net_formats() -> list[NetFormat]:
    return [
        NetFormat("pn", (".pn",), "petrikit's text DSL", _read_pn, dumps=_dumps_pn),
        NetFormat("pnml", (".pnml",), "PNML (ISO/IEC 15909-2): P/T and symmetric nets",
                  _read_pnml, sniff=_is_xml, dumps=_dumps_pnml),
        NetFormat("dot", (".dot", ".gv"), "Graphviz DOT (written only)", dumps=_dumps_dot),
        NetFormat("png", (".png",), "PNG through Graphviz (written only)", None,
                  _rendered("png")),
        NetFormat("graphml", (".graphml",), "GraphML, for yEd, Gephi, Cytoscape (written "
                  "only)", None, _networkx("graphml")),
        NetFormat("gexf", (".gexf",), "GEXF, for Gephi (written only)", None,
                  _networkx("gexf")),
    ]


def _read_csv(path: pathlib.Path, options: Mapping[str, Any]) -> Demonstration:
    from petrikit.io.demo import load_csv

    return load_csv(path)


def _read_bag(path: pathlib.Path, options: Mapping[str, Any]) -> Demonstration:
    from petrikit.io.bag import load_bag, parse_component_spec

    specs = [parse_component_spec(c) for c in options.get("components", ())]
    return load_bag(path, {n: (t, f) for n, t, f in specs}, rate=options.get("rate"))


def _read_midi(path: pathlib.Path, options: Mapping[str, Any]) -> Demonstration:
    from petrikit.io.midi import load_midi

    return load_midi(path, groups=options.get("groups"))


def _ros2_folder(path: pathlib.Path) -> bool:
    return (path / "metadata.yaml").exists()


def _demonstration_kinds() -> list[DemonstrationKind]:
    return [
        DemonstrationKind("csv", (".csv",), "a CSV table: time, <component>.<dimension>, ...",
                          _read_csv),
        DemonstrationKind("midi", (".mid", ".midi"), "a MIDI performance: one component "
                          "per key, or per group of keys (option groups)", _read_midi,
                          segmenter="midi-notes", options=("groups",),
                          sniff=lambda head: head.startswith(b"MThd")),
        DemonstrationKind("bag", (".bag", ".mcap", ".db3"), "a ROS 1 or 2 bag or an MCAP "
                          "file, with --component NAME=TOPIC:FIELDS", _read_bag,
                          options=("components", "rate"), is_folder=_ros2_folder),
    ]


NET_FORMATS: Registry[NetFormat] = Registry("petrikit.net_formats", NetFormat, _net_formats,
                                            default="pn", what="net format")
"""Net formats, by name: pn, pnml, dot, png, graphml, gexf, then installed ones (svg, the
view's drawing, is one: ``io`` does not import the view)."""

DEMONSTRATIONS: Registry[DemonstrationKind] = Registry(
    "petrikit.demonstrations", DemonstrationKind, _demonstration_kinds, default="csv",
    default_for_any_suffix=True, what="demonstration kind")
"""Demonstration kinds, by name: csv, midi, bag, then installed ones."""
