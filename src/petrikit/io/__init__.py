"""Interchange: PNML (ISO/IEC 15909-2) and Graphviz DOT.

Loading and saving by file extension: ``.pn`` (the DSL), ``.pnml``.
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping
from typing import Any

from petrikit.core.petri.net import Net
from petrikit.errors import InterchangeError
from petrikit.io.atomic import write_text
from petrikit.io.properties import load_properties, parse_properties

__all__ = ["DEMO_KINDS", "FORMATS", "demo_kind", "load", "load_properties", "parse_properties",
           "save", "to_networkx"]

FORMATS = ("pn", "pnml", "dot", "svg", "png")

DEMO_KINDS = ("bag", "midi", "csv")


def demo_kind(path: str | pathlib.Path) -> str:
    """What a demonstration file is, from its name: ``bag`` (a ROS 1 ``.bag``, an MCAP
    file, or a ROS 2 bag directory with ``metadata.yaml``), ``midi`` or ``csv``.

    >>> demo_kind("take1.mid"), demo_kind("take1.csv"), demo_kind("run.mcap")
    ('midi', 'csv', 'bag')
    """
    p = pathlib.Path(path)
    suffix = p.suffix.lower()
    if suffix in (".bag", ".mcap", ".db3") or (p.is_dir() and (p / "metadata.yaml").exists()):
        return "bag"
    if suffix in (".mid", ".midi"):
        return "midi"
    return "csv"


def load(path: str | pathlib.Path, *, defines: Mapping[str, Any] | None = None,
         prefer: str | None = None) -> Net:
    """Read a net from a ``.pn`` or ``.pnml`` file (``defines`` apply to ``.pn``;
    ``prefer="toolspecific"``: see :func:`petrikit.io.pnml.loads_pnml`)."""
    p = pathlib.Path(path)
    suffix = p.suffix.lower()
    if suffix == ".pnml":
        if defines:
            raise InterchangeError(f"{p}: -D parameters apply to .pn files, not to PNML")
        from petrikit.io.pnml import load_pnml

        return load_pnml(p, prefer=prefer)
    if suffix in (".pn", ""):
        from petrikit.dsl import load_net

        return load_net(p, defines=defines)
    raise InterchangeError(f"{p}: unknown file type {suffix!r}; petrikit reads .pn and .pnml")


def save(net: Net, path: str | pathlib.Path, *, to: str | None = None) -> None:
    """Write ``net`` as ``to`` (default: from the extension): pn, pnml, dot, svg or png."""
    p = pathlib.Path(path)
    fmt = (to or p.suffix.lstrip(".")).lower()
    if fmt == "pn":
        from petrikit.dsl import print_net

        write_text(p, print_net(net))
    elif fmt == "pnml":
        from petrikit.io.pnml import save_pnml

        save_pnml(net, p)
    elif fmt == "dot":
        from petrikit.io.dot import to_dot

        write_text(p, to_dot(net))
    elif fmt in ("svg", "png"):
        from petrikit.io.dot import render

        render(net, p, fmt=fmt)
    else:
        raise InterchangeError(f"cannot write {fmt!r}; choose one of {', '.join(FORMATS)}")


def to_networkx(obj: Any) -> Any:
    """A net as a bipartite networkx ``DiGraph``, a reachability graph as a
    ``MultiDiGraph`` with transition labels and markings (:mod:`petrikit.io.networkx`)."""
    from petrikit.io.networkx import to_networkx as convert

    return convert(obj)
