"""Interchange: every file petrikit reads or writes.

Nets: the DSL (``.pn``), PNML (ISO/IEC 15909-2, :mod:`.pnml`, symmetric nets in
:mod:`.symmetric`), Graphviz DOT and pictures (:mod:`.dot`), networkx graphs
(:mod:`.networkx`).  Demonstrations: CSV (:mod:`.demo`), MIDI (:mod:`.midi`), ROS bags
and MCAP (:mod:`.bag`).  The contest's property files (:mod:`.properties`).  Which is
which is decided in :mod:`.formats`, by suffix or content, and open to plugins; every
XML file is parsed by :mod:`.xml`, the one hardened reader.
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping
from typing import Any

from petrikit.core.petri.net import Net
from petrikit.errors import InterchangeError
from petrikit.io.demo import Demonstration
from petrikit.io.formats import DEMONSTRATIONS, NET_FORMATS
from petrikit.io.properties import load_properties, parse_properties

__all__ = ["DEMONSTRATIONS", "DEMO_KINDS", "FORMATS", "NET_FORMATS", "demo_kind", "load",
           "load_demo", "load_properties", "parse_properties", "save", "to_networkx"]

def __getattr__(name: str) -> Any:
    # FORMATS and DEMO_KINDS name the installed formats too, so they are made when first
    # asked for: reading the entry points costs an import of petrikit.io nothing
    if name == "FORMATS":
        return tuple(NET_FORMATS.names())
    if name == "DEMO_KINDS":
        return tuple(DEMONSTRATIONS.names())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def demo_kind(path: str | pathlib.Path) -> str:
    """What a demonstration file is, from its name or its contents: ``bag`` (a ROS 1
    ``.bag``, an MCAP file, or a ROS 2 bag directory with ``metadata.yaml``), ``midi``,
    ``csv``, or an installed kind (:data:`~.formats.DEMONSTRATIONS`).

    >>> demo_kind("take1.mid"), demo_kind("take1.csv"), demo_kind("run.mcap")
    ('midi', 'csv', 'bag')
    """
    kind = DEMONSTRATIONS.for_path(path)
    if kind is None:
        raise InterchangeError(f"{path}: not a demonstration petrikit reads (a directory "
                               "without a ROS 2 bag's metadata.yaml)")
    return kind.name


def load_demo(path: str | pathlib.Path, *, kind: str | None = None,
              **options: Any) -> Demonstration:
    """Read a demonstration of the kind its name or contents say (or ``kind``), with the
    kind's own options (a bag's ``components`` and ``rate``, a MIDI file's ``groups``)."""
    found = DEMONSTRATIONS.get(kind or demo_kind(path))
    unknown = sorted(k for k, v in options.items() if v is not None and k not in found.options)
    if unknown:
        raise InterchangeError(f"{path}: a {found.name} demonstration takes no option "
                               f"{unknown[0]!r}" + (f" (it takes {', '.join(found.options)})"
                                                    if found.options else ""))
    return found.read(pathlib.Path(path), options)


def load(path: str | pathlib.Path, *, defines: Mapping[str, Any] | None = None,
         prefer: str | None = None, format: str | None = None) -> Net:
    """Read a net in the format its suffix or contents say (or ``format``): ``.pn``, a
    ``.pnml``, or an installed format.  ``defines`` apply to ``.pn``;
    ``prefer="toolspecific"``: see :func:`petrikit.io.pnml.loads_pnml`."""
    p = pathlib.Path(path)
    fmt = NET_FORMATS.get(format) if format else NET_FORMATS.for_path(p)
    if fmt is None or fmt.read is None:
        readable = ", ".join(f.name for f in NET_FORMATS if f.read is not None)
        what = f"{fmt.name} files are written only" if fmt is not None else (
            f"unknown file type {p.suffix.lower()!r}")
        raise InterchangeError(f"{p}: {what}; petrikit reads {readable}")
    return fmt.read(p, {"defines": defines, "prefer": prefer})


def save(net: Net, path: str | pathlib.Path, *, to: str | None = None) -> None:
    """Write ``net`` as ``to`` (default: from the extension): pn, pnml, dot, svg, png,
    graphml, gexf or an installed format."""
    p = pathlib.Path(path)
    fmt = NET_FORMATS.get(to.lower()) if to else NET_FORMATS.for_path(p)
    if fmt is None or not fmt.writes:
        writable = ", ".join(f.name for f in NET_FORMATS if f.writes)
        raise InterchangeError(f"cannot write {(to or p.suffix.lstrip('.'))!r}; choose one "
                               f"of {writable}")
    fmt.save(net, p)


def to_networkx(obj: Any, *, flat: bool = False) -> Any:
    """A net as a bipartite networkx ``DiGraph``, a reachability graph as a
    ``MultiDiGraph`` with transition labels and markings; ``flat=True`` for GraphML and
    GEXF (:mod:`petrikit.io.networkx`)."""
    from petrikit.io.networkx import to_networkx as convert

    return convert(obj, flat=flat)
