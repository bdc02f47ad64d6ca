"""PNML (ISO/IEC 15909-2) for place/transition nets, hardened against hostile XML.

Import reads names, initial markings and arc weights, across any number of
(nested) pages with reference places and transitions, as the Model Checking
Contest publishes its ``model.pnml`` files; symmetric nets go to
:mod:`petrikit.io.symmetric`.  Export puts petrikit's whole net (colors,
inscriptions, guards, triggers, priorities, annotations) in
``<toolspecific tool="petrikit">`` as DSL text, so petrikit -> PNML -> petrikit
loses nothing.  A plain net also gets its P/T part, which every PNML tool reads; a
colored net gets none (a skeleton of arc weights would not say what inscriptions do,
and would mislead other readers).  A file whose P/T part another tool edited is
refused rather than read from the stale ``<toolspecific>`` copy.

XML is parsed by :mod:`petrikit.io.xml`, the one hardened reader: any DTD is refused,
which stops entity expansion ("billion laughs") and external entities before they
start.  A plain
P/T file is first offered to :mod:`petrikit.io.pnml_fast` (expat with the DTD
refused, and a C scanner where it is built), which reads the contest's models ten
times faster and hands back anything it is not sure of.
"""

from __future__ import annotations

import pathlib
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from petrikit.core.limits import read_capped, recursion_room
from petrikit.core.petri.net import Net, NetBuilder
from petrikit.errors import DSLError, InterchangeError, MissingFileError, NetStructureError
from petrikit.io.atomic import write_text
from petrikit.io.symmetric import SYMMETRIC_TYPES
from petrikit.io.symmetric_write import SYMMETRIC_NET, Inexpressible, symmetric_part
from petrikit.io.xml import child, children, local, parse, text_of

__all__ = ["PNML_NS", "dumps_pnml", "load_pnml", "loads_pnml", "save_pnml", "symmetric_reason"]

PNML_NS = "http://www.pnml.org/version-2009/grammar/pnml"
PTNET = "http://www.pnml.org/version-2009/grammar/ptnet"
TOOL = "petrikit"
TOOL_VERSION = "1"


def _whole(text: str | None, what: str, default: int) -> int:
    if text is None or text == "":
        return default
    if not text.isascii() or not text.isdigit():    # int() would take "1_000" and "٣"
        shown = repr(text) if len(text) <= 40 else f"{text[:40]!r}... ({len(text)} characters)"
        raise InterchangeError(f"{what}: expected a whole number, got {shown}")
    if len(text.lstrip("0")) > 19:
        raise InterchangeError(f"{what}: a {len(text)}-digit number is more than 2**63 - 1, "
                               "the most tokens a place can hold")
    return int(text)


def _marking(elem: ET.Element | None, what: str) -> int:
    """A P/T place's initial marking: ``<text>`` as the standard writes it, or SNAKES'
    default ``<multiset>`` of black tokens (``<item><value><token/></value>
    <multiplicity>n</multiplicity></item>``, or ``<multiset/>`` for none); any other
    structure (colored tokens, a high-level term) is refused, not read as zero."""
    if elem is not None and text_of(elem) is None:
        given = [c for c in elem if local(c.tag) not in ("graphics", "toolspecific")]
        if len(given) == 1 and local(given[0].tag) == "multiset":
            black = _black_tokens(given[0], what)
            if black is not None:
                return black
    return _structured(elem, what, 0)


def _black_tokens(multiset: ET.Element, what: str) -> int | None:
    """The number of black tokens in SNAKES' ``<multiset>``, or None when it holds
    anything else (the caller refuses it by name)."""
    total = 0
    for item in multiset:
        value, count = child(item, "value"), child(item, "multiplicity")
        if local(item.tag) != "item" or value is None or len(item) != 2 or \
                [local(c.tag) for c in value] != ["token"]:
            return None
        total += _whole((count.text or "").strip() if count is not None else None,
                        f"{what} (multiplicity)", 1)
    if total > 2**63 - 1:
        raise InterchangeError(f"{what}: {total} tokens is more than 2**63 - 1")
    return total


def _structured(elem: ET.Element | None, what: str, default: int) -> int:
    """The whole number in a label's ``<text>``, or ``default`` without the label; a label
    holding only structure (SNAKES' ``<value>`` and ``<variable>`` inscriptions, a
    ``<multiset>`` marking) says something about colors that no number does, and is
    refused by its element's name."""
    if elem is None:
        return default
    text = text_of(elem)
    if text is None:
        given = [c for c in elem if local(c.tag) not in ("graphics", "toolspecific")]
        if given:
            raise InterchangeError(f"{what}: given as <{local(given[0].tag)}> without "
                                   "<text>; petrikit reads the number in <text> (colored "
                                   "nets: as symmetric nets)")
        return default
    return _whole(text, what, default)


def loads_pnml(data: str | bytes, *, source: str = "<pnml>", ids: bool = False,
               prefer: str | None = None) -> Net:
    """Read a PNML document (text or bytes).

    Places and transitions are named by their PNML ``<name>`` where every one has
    a distinct name, else by their ids; ``ids=True`` always uses the ids (the Model
    Checking Contest's property files refer to ids).

    Raises
    ------
    InterchangeError
        Malformed or hostile XML, no net, a colored net without petrikit's
        tool-specific part, arcs that are not place/transition, bad numbers, and a
        file whose P/T part another tool edited so that it no longer matches
        petrikit's ``<toolspecific>`` part (``prefer="toolspecific"`` reads the
        latter anyway).
    """
    with recursion_room():
        try:
            return _loads_pnml(data, source=source, ids=ids, prefer=prefer)
        except RecursionError:
            raise InterchangeError(f"{source}: a term or page is nested too deeply to "
                                   "read") from None


def _loads_pnml(data: str | bytes, *, source: str, ids: bool,
                prefer: str | None) -> Net:
    from petrikit.io.pnml_fast import read_plain

    plain = read_plain(data, ids)       # the common case in one pass, else None
    if plain is not None:
        return plain
    doc = parse(data, source=source, max_depth=None)     # pages are walked without recursion
    root = doc.root
    if local(root.tag) != "pnml":
        raise InterchangeError(f"{source}: the root element is <{local(root.tag)}>, not <pnml>")
    nets = children(root, "net")
    if not nets:
        raise InterchangeError(f"{source}: the PNML document holds no <net>")
    if len(nets) > 1:
        raise InterchangeError(f"{source}: the document holds {len(nets)} nets; petrikit reads "
                               "one net per file")
    net_elem = nets[0]
    for tool in children(net_elem, "toolspecific"):
        if tool.get("tool") == TOOL:
            net = _from_toolspecific(tool, source)
            if prefer != "toolspecific":
                origin = _same_skeleton(net, net_elem, source)
                if origin is not None:      # the symmetric part's ids, names and labels
                    return net.with_origin(origin)
            return net
    net_type = net_elem.get("type", PTNET)
    from petrikit.io.symmetric import from_symmetric

    if net_type.rstrip("/").endswith(SYMMETRIC_TYPES):
        return from_symmetric(net_elem, source, doc.positions)
    if not net_type.rstrip("/").endswith(("ptnet", "PTNet", "pnmlcoremodel")):
        raise InterchangeError(f"{source}: net type {net_type!r} is not a place/transition net; "
                               "petrikit reads P/T nets, symmetric nets and its own PNML")
    return _from_pt(net_elem, source, ids)


def _same_skeleton(net: Net, net_elem: ET.Element, source: str) -> Mapping[str, Any] | None:
    """Refuse a file whose P/T part says something else than petrikit's own part: another
    tool edited it (a token added, a place removed), and silently reading the stale copy
    would analyse a net nobody has any more.  petrikit writes the places in order, so
    the i-th place of the P/T part is the i-th of the net.  A symmetric part's ids,
    names and labels are returned, to be kept (:attr:`Net.origin`)."""
    fix = ('(remove the <toolspecific tool="petrikit"> element to read the edited net, '
           "or read it with --prefer toolspecific, prefer='toolspecific' in Python)")
    if net_elem.get("type", PTNET).rstrip("/").endswith(SYMMETRIC_TYPES):
        return _same_symmetric(net, net_elem, source, fix)
    places = _collect(net_elem, source).places
    if not _is_pt(net):        # a colored net gets a symmetric part or none
        if places:
            raise InterchangeError(f"{source}: the file has a P/T part beside petrikit's "
                                   f"colored net, which petrikit does not write {fix}")
        return None
    if len(places) != len(net.places):
        raise InterchangeError(f"{source}: the P/T part has {len(places)} places and "
                               f"petrikit's <toolspecific> part {len(net.places)}: the file "
                               f"was edited by another tool {fix}")
    counts = net.initial_marking.counts.tolist()
    for (ident, label, tokens), place, have in zip(places, net.places, counts, strict=True):
        if label not in (None, place.name) or tokens != have:
            raise InterchangeError(
                f"{source}: place {ident!r} holds {tokens} token(s) in the P/T part and "
                f"{have} in petrikit's <toolspecific> part (as {place.name!r}): the file was "
                f"edited by another tool {fix}")
    return None


def _is_pt(net: Net) -> bool:
    """Whether the P/T part says everything about the tokens (no colored place at all)."""
    return net.is_plain and all(p.is_plain for p in net.places)


def _same_symmetric(net: Net, net_elem: ET.Element, source: str, fix: str
                    ) -> Mapping[str, Any] | None:
    from petrikit.io.symmetric import from_symmetric

    if _is_pt(net):
        raise InterchangeError(f"{source}: the file has a symmetric-net part beside "
                               f"petrikit's plain net, which petrikit does not write {fix}")
    other = from_symmetric(net_elem, source)
    if len(other.places) != len(net.places):    # (transitions may be split: see writer)
        raise InterchangeError(
            f"{source}: the symmetric-net part has {len(other.places)} places and "
            f"petrikit's <toolspecific> part {len(net.places)}: the file was edited by "
            f"another tool {fix}")
    for theirs, ours in zip(other.places, net.places, strict=True):
        if theirs.initial != ours.initial:
            raise InterchangeError(
                f"{source}: place {theirs.name!r} holds {theirs.initial} in the symmetric-net "
                f"part and {ours.initial} in petrikit's <toolspecific> part (as "
                f"{ours.name!r}): the file was edited by another tool {fix}")
    return other.origin


def _from_toolspecific(tool: ET.Element, source: str) -> Net:
    from petrikit.dsl import parse_net

    dsl = child(tool, "dsl")
    if dsl is None or not (dsl.text or "").strip():
        raise InterchangeError(f"{source}: the petrikit <toolspecific> part has no <dsl> text")
    try:
        return parse_net(dsl.text or "", filename=f"{source} (toolspecific)")
    except DSLError as err:
        raise InterchangeError(f"{source}: petrikit part does not parse: {err}") from None


@dataclass
class _Parts:
    """The P/T elements of a PNML net, in document order, before names are chosen."""

    places: list[tuple[str, str | None, int]] = field(default_factory=list)  # id, name, tokens
    transitions: list[tuple[str, str | None]] = field(default_factory=list)
    # id, source, target, weight, kind ("normal" or "inhibitor")
    arcs: list[tuple[str, str, str, int, str]] = field(default_factory=list)
    refs: dict[str, str] = field(default_factory=dict)       # reference id -> what it names
    seen: set[str] = field(default_factory=set)


_IDENTIFIED = ("place", "transition", "arc", "referencePlace", "referenceTransition", "page")


def _from_pt(net_elem: ET.Element, source: str, ids: bool = False) -> Net:
    parts = _collect(net_elem, source)
    name_of = _names(parts, ids)
    net_name = text_of(child(net_elem, "name")) or net_elem.get("id") or "pnml"
    finals = _final_markings(net_elem, source, {p for p, _, _ in parts.places})
    try:
        return _build(parts, name_of, net_name, source, finals)
    except NetStructureError as err:
        raise InterchangeError(f"{source}: {err}") from None


def _final_markings(net_elem: ET.Element, source: str, place_ids: set[str]
                    ) -> list[dict[str, int]]:
    """PM4Py's final markings (``<finalmarkings><marking><place idref="p"><text>1``):
    each becomes the net's query ``final_marking`` (``EF`` every place holds what it
    says, the others nothing), which ``petrikit check`` answers."""
    out = []
    for finals in children(net_elem, "finalmarkings"):
        for marking in children(finals, "marking"):
            tokens: dict[str, int] = {}
            for place in children(marking, "place"):
                ident = place.get("idref", "")
                if ident not in place_ids:
                    raise InterchangeError(f"{source}: the final marking names {ident!r}, "
                                           "which is not a place")
                tokens[ident] = _whole(text_of(place), f"final marking of {ident!r}", 0)
            out.append(tokens)
    return out


def _collect(net_elem: ET.Element, source: str) -> _Parts:
    """Walk the pages (with a stack, so that deep nesting cannot exhaust recursion)."""
    parts = _Parts()
    stack = [iter(net_elem)]
    while stack:
        elem = next(stack[-1], None)
        if elem is None:
            stack.pop()
            continue
        kind = local(elem.tag)
        if kind not in _IDENTIFIED:
            continue
        ident = elem.get("id")
        if not ident:
            raise InterchangeError(f"{source}: a <{kind}> has no id")
        if ident in parts.seen:
            raise InterchangeError(f"{source}: the id {ident!r} is used twice (ids are unique "
                                   "in a PNML document)")
        parts.seen.add(ident)
        if kind == "page":
            stack.append(iter(elem))
        elif kind == "place":
            tokens = _marking(child(elem, "initialMarking"),
                              f"{source}: initial marking of place {ident!r}")
            parts.places.append((ident, text_of(child(elem, "name")), tokens))
        elif kind == "transition":
            for label in ("guard", "condition"):       # SNAKES writes <guard>
                if child(elem, label) is not None:
                    raise InterchangeError(
                        f"{source}: transition {ident!r} has a <{label}>, which a "
                        "place/transition net does not; petrikit reads colored nets as "
                        "symmetric nets (ISO/IEC 15909-2)")
            parts.transitions.append((ident, text_of(child(elem, "name"))))
        elif kind == "arc":
            parts.arcs.append(_arc(elem, ident, source))
        else:
            ref = elem.get("ref")
            if not ref:
                raise InterchangeError(f"{source}: {kind} {ident!r} has no ref")
            parts.refs[ident] = ref
    return parts


def _arc(elem: ET.Element, ident: str, source: str) -> tuple[str, str, str, int, str]:
    src, dst = elem.get("source"), elem.get("target")
    if not src or not dst:
        raise InterchangeError(f"{source}: arc {ident!r} lacks a source or target")
    arc_type = child(elem, "type")                         # PIPE and TAPAAL: <type value>
    kinds = {(arc_type.get("value") or "normal") if arc_type is not None else "normal",
             text_of(child(elem, "arctype")) or "normal"}  # PM4Py: <arctype><text>
    kinds = {k.strip().lower() or "normal" for k in kinds}
    kind = next(iter(kinds - {"normal"}), "normal") if len(kinds - {"normal"}) <= 1 else ""
    if kind not in ("normal", "inhibitor"):
        shown = kind or " and ".join(sorted(kinds - {"normal"}))
        raise InterchangeError(f"{source}: arc {ident!r} is of type {shown!r}; petrikit reads "
                               "normal and inhibitor arcs (reset arcs are not supported)")
    inscription = child(elem, "inscription")
    weight = _structured(inscription, f"{source}: weight of arc {ident!r}", 1)
    return ident, src, dst, weight, kind


def _names(parts: _Parts, ids: bool) -> dict[str, str]:
    """petrikit names: the PNML names where all are present and distinct, else the ids."""
    labels = [n for _, n, _ in parts.places] + [n for _, n in parts.transitions]
    use_names = not ids and all(labels) and len(set(labels)) == len(labels)
    return {ident: label if use_names and label else ident
            for ident, label in [(i, n) for i, n, _ in parts.places] + parts.transitions}


def _build(parts: _Parts, name_of: dict[str, str], net_name: str, source: str,
           finals: Sequence[dict[str, int]] = ()) -> Net:
    def target(ident: str) -> str:
        seen = set()
        while ident in parts.refs:
            if ident in seen:
                raise InterchangeError(f"{source}: reference {ident!r} refers to itself")
            seen.add(ident)
            ident = parts.refs[ident]
        return ident

    place_ids = {p for p, _, _ in parts.places}
    b = NetBuilder(net_name)
    for ident, _, tokens in parts.places:
        b.place(name_of[ident], tokens=tokens)
    for ident, _ in parts.transitions:
        b.transition(name_of[ident])
    weights: dict[tuple[str, str], int] = {}
    inhibitors: dict[tuple[str, str], int] = {}
    for ident, s, d, w, kind in parts.arcs:
        src, dst = target(s), target(d)
        for end in (src, dst):
            if end not in name_of:
                raise InterchangeError(f"{source}: arc {ident!r} refers to {end!r}, which is "
                                       "neither a place nor a transition")
        if (src in place_ids) == (dst in place_ids):
            kind = "places" if src in place_ids else "transitions"
            raise InterchangeError(f"{source}: arc {ident!r} joins two {kind}")
        if kind == "inhibitor":
            if src not in place_ids:
                raise InterchangeError(f"{source}: inhibitor arc {ident!r} goes from a "
                                       "transition; an inhibitor arc goes from a place")
            if (src, dst) in inhibitors:    # two thresholds: the lower one holds back
                w = min(w, inhibitors[src, dst])
            inhibitors[src, dst] = w
            continue
        weights[src, dst] = weights.get((src, dst), 0) + w   # parallel arcs add up
    for (src, dst), w in weights.items():
        b.arc(name_of[src], name_of[dst], weight=w)
    for (src, dst), w in inhibitors.items():
        b.inhibitor(name_of[src], name_of[dst], weight=w)
    for k, final in enumerate(finals):
        held = " and ".join(f'"{name_of[p]}" == {final.get(p, 0)}' for p, _, _ in parts.places)
        b.query("final_marking" if k == 0 else f"final_marking_{k + 1}", f"EF ({held})")
    return b.build()


def load_pnml(path: str | pathlib.Path, *, ids: bool = False,
              prefer: str | None = None) -> Net:
    """Read a PNML file (``ids``, ``prefer``: see :func:`loads_pnml`)."""
    p = pathlib.Path(path)
    try:
        data = read_capped(p, MAX_BYTES)
        if data is None:
            raise InterchangeError(f"{p} is larger than {MAX_BYTES >> 20} MB; not read")
    except FileNotFoundError:
        raise MissingFileError(p, "PNML file") from None
    except OSError as err:
        raise InterchangeError(f"cannot read {p}: {err.strerror or err}") from None
    return loads_pnml(data, source=str(p), ids=ids, prefer=prefer)


MAX_BYTES = 1 << 30
"""The largest PNML file read: the contest's largest models are a few hundred MB."""

_BAD_ID = re.compile(r"[^A-Za-z0-9_.-]")
_NCNAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]*")


def _ids(names: list[str], prefix: str, taken: set[str]) -> list[str]:
    """XML ids (NCNames) derived from names, unique within the document."""
    out = []
    for name in names:
        base = _BAD_ID.sub("_", name) or prefix
        if not (base[0].isalpha() or base[0] == "_"):
            base = f"{prefix}_{base}"
        ident, k = base, 1
        while ident in taken:
            k += 1
            ident = f"{base}_{k}"
        taken.add(ident)
        out.append(ident)
    return out


def _label(parent: ET.Element, tag: str, text: str) -> None:
    ET.SubElement(ET.SubElement(parent, tag), "text").text = text


def dumps_pnml(net: Net) -> str:
    """The PNML document of ``net``: its standard part (P/T for a plain net, symmetric for
    a colored one the standard can express, none otherwise; see
    :func:`symmetric_reason`) and petrikit's lossless ``<toolspecific>`` part."""
    from petrikit.dsl import print_net

    ET.register_namespace("", PNML_NS)
    q = f"{{{PNML_NS}}}"
    root = ET.Element(f"{q}pnml")
    taken: set[str] = set()
    # a net read from a symmetric net keeps that file's net and page ids and name
    origin = net.origin or {}
    kept_id, kept_name, kept_page = (origin.get("net") or (None, None, None)) \
        if origin.get("format") == "symmetricnet" and not _is_pt(net) else (None, None, None)
    net_id = kept_id if kept_id and _NCNAME.fullmatch(kept_id) else _ids([net.name], "net",
                                                                            taken)[0]
    taken.add(net_id)
    net_elem = ET.SubElement(root, f"{q}net", {"id": net_id, "type": PTNET})
    _label(net_elem, f"{q}name", kept_name or net.name)
    page_id = kept_page if kept_page and _NCNAME.fullmatch(kept_page) and \
        kept_page not in taken else _ids(["page0"], "page", taken)[0]
    taken.add(page_id)
    if _is_pt(net):
        _pt_part(net, ET.SubElement(net_elem, f"{q}page", {"id": page_id}), q, taken)
    else:
        _colored_part(net, net_elem, page_id, q, taken)
    tool = ET.SubElement(net_elem, f"{q}toolspecific", {"tool": TOOL, "version": TOOL_VERSION})
    ET.SubElement(tool, f"{q}dsl").text = print_net(net)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def symmetric_reason(net: Net) -> str | None:
    """Why ``net`` gets no symmetric-net part in its PNML (None: it gets one, or it is a
    plain net and gets a P/T part)."""
    if _is_pt(net):
        return None
    try:
        _colored_part(net, ET.Element("net"), "page", "", set(), strict=True)
    except Inexpressible as err:
        return str(err)
    return None


def _colored_part(net: Net, net_elem: ET.Element, page_id: str, q: str, taken: set[str],
                  strict: bool = False) -> None:
    """The symmetric net, when the standard can say what the net does; else nothing: a
    skeleton of arc weights would mislead every other reader, and the net is whole in
    ``<toolspecific>`` anyway."""
    names = list(net.place_names) + list(net.transition_names)
    scratch_taken = set(taken)
    ids = dict(zip(names, _ids(list(net.place_names), "p", scratch_taken)
                   + _ids(list(net.transition_names), "t", scratch_taken), strict=True))
    page = ET.Element(f"{q}page", {"id": page_id})
    declarations = ET.Element("scratch")
    try:
        symmetric_part(net, page, declarations, q, ids)
    except Inexpressible:
        if strict:
            raise
        return
    taken |= scratch_taken
    net_elem.set("type", SYMMETRIC_NET)
    net_elem.append(page)
    net_elem.extend(list(declarations))


def _pt_part(net: Net, page: ET.Element, q: str, taken: set[str]) -> None:
    place_ids = _ids(list(net.place_names), "p", taken)
    transition_ids = _ids(list(net.transition_names), "t", taken)
    for pid, place, count in zip(place_ids, net.places, net.initial_marking.counts.tolist(),
                                 strict=True):
        elem = ET.SubElement(page, f"{q}place", {"id": pid})
        _label(elem, f"{q}name", place.name)
        if count:
            _label(elem, f"{q}initialMarking", str(count))
    for tid, t in zip(transition_ids, net.transitions, strict=True):
        elem = ET.SubElement(page, f"{q}transition", {"id": tid})
        _label(elem, f"{q}name", t.name)
    pid_of = dict(zip(net.place_names, place_ids, strict=True))
    tid_of = dict(zip(net.transition_names, transition_ids, strict=True))
    arc_ids = _ids([f"a{i}" for i in range(len(net.arcs))], "a", taken)
    for aid, a in zip(arc_ids, net.arcs, strict=True):
        src, dst = (tid_of[a.transition], pid_of[a.place]) if a.kind == "output" else (
            pid_of[a.place], tid_of[a.transition])
        elem = ET.SubElement(page, f"{q}arc", {"id": aid, "source": src, "target": dst})
        if a.weight != 1:
            _label(elem, f"{q}inscription", str(a.weight))
        if a.kind == "inhibitor":    # both forms in use: PIPE/TAPAAL's and PM4Py's
            ET.SubElement(elem, f"{q}type", {"value": "inhibitor"})
            _label(elem, f"{q}arctype", "inhibitor")


def save_pnml(net: Net, path: str | pathlib.Path) -> None:
    write_text(path, dumps_pnml(net))
