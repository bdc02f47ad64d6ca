"""The common case of PNML, read in one streaming pass: a plain P/T net.

The Model Checking Contest's models are place/transition nets of up to hundreds of
thousands of arcs, written with nothing but pages, places, transitions, arcs, names,
initial markings, inscriptions and graphics.  Building an element tree of such a file
and then a :class:`~petrikit.core.petri.net.NetBuilder` object per arc costs about
100 us per transition; reading expat's events into arrays and making the net from
compressed rows (:class:`~petrikit.core.petri.plain_parts.PlainParts`) costs a tenth
of that.

:func:`read_plain` is an accelerator, never a second reader: it accepts only that
subset, and for anything else (another element, a reference node, an arc type, a
malformed number, a DTD, a name the net would refuse, XML that is not well formed) it
returns None and :mod:`petrikit.io.pnml` reads the file its own way, with its own
checks and error messages.  So the two can never disagree on a file the fast path
accepts without both giving the same net (``tests/test_io.py`` checks this).

A DTD is refused at its declaration, before any entity can be declared or expanded, by
the parser :func:`petrikit.io.xml.expat_parser` makes: the hardening of every XML
reader.

Where the C scanner (``_pnmlscan.c``) is built, bytes go through it first: expat
parses the document once with no handlers (well formed, no DTD), and the scanner
collects the same elements by the same rules in C, leaving to the Python reader
anything it is not sure of (comments, character references, CR in text, ...).
"""

from __future__ import annotations

import importlib
import pyexpat
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.core.petri.net import Net, Place, Transition
from petrikit.core.petri.plain_parts import PlainParts, merge_rows
from petrikit.io.xml import expat_parser

_pnmlscan: Any
try:
    _pnmlscan = importlib.import_module("petrikit.io._pnmlscan")
except ImportError:         # pragma: no cover - no compiler: the expat reader below does
    _pnmlscan = None

__all__ = ["read_plain"]

_NETS = ("ptnet", "PTNet", "pnmlcoremodel")
_SKIPPED = ("graphics", "toolspecific")        # with everything inside them
_LABELS = {"name", "initialMarking", "inscription"}


class _NotPlain(Exception):
    """The document leaves the fast path's subset: read it the careful way."""


class _Reader:
    def __init__(self) -> None:
        self.path: list[str] = []
        self.skip = 0                   # depth inside <graphics> or <toolspecific>
        self.nets = 0
        self.net_name: str | None = None
        self.net_id: str | None = None
        self.places: list[str] = []
        self.place_label: list[str | None] = []
        self.tokens: list[str | None] = []
        self.transitions: list[str] = []
        self.transition_label: list[str | None] = []
        self.arcs: list[tuple[str, str, str | None]] = []
        self.seen: set[str] = set()
        self.owner: str | None = None   # the place, transition or arc being read
        self.label: str | None = None   # the label being read (name, initialMarking, ...)
        self.text: list[str] | None = None
        self.value: str | None = None   # the current label's <text>

    def start(self, name: str, attrs: dict[str, str]) -> None:
        if self.skip:
            self.skip += 1
            return
        parent = self.path[-1] if self.path else None
        if name in _SKIPPED:
            if name == "toolspecific" and attrs.get("tool") == "petrikit":
                raise _NotPlain                 # petrikit's own part: the full reader
            self.skip = 1
            return
        if parent is None:
            if name != "pnml":
                raise _NotPlain
        elif parent == "pnml":
            if name != "net":
                raise _NotPlain
            self.nets += 1
            kind = attrs.get("type", "").rstrip("/")
            if self.nets > 1 or not kind.endswith(_NETS):
                raise _NotPlain
            self.net_id = attrs.get("id")
        elif parent in ("net", "page") and name in ("page", "place", "transition", "arc"):
            ident = attrs.get("id")
            if not ident or ident in self.seen:
                raise _NotPlain
            self.seen.add(ident)
            if name == "place":
                self.places.append(ident)
                self.place_label.append(None)
                self.tokens.append(None)
            elif name == "transition":
                self.transitions.append(ident)
                self.transition_label.append(None)
            elif name == "arc":
                src, dst = attrs.get("source"), attrs.get("target")
                if not src or not dst:
                    raise _NotPlain
                self.arcs.append((src, dst, None))
            if name != "page":
                self.owner = name
        elif name in _LABELS and (parent in ("place", "transition", "arc")
                                  or (parent in ("net", "page") and name == "name")):
            allowed = {"place": ("name", "initialMarking"), "transition": ("name",),
                       "arc": ("inscription",)}.get(parent, ("name",))
            if name not in allowed:
                raise _NotPlain
            self.label = name
            self.value = None
        elif name == "text" and parent in _LABELS and self.label is not None:
            self.text = []
        else:
            raise _NotPlain
        self.path.append(name)

    def end(self, tag: str) -> None:
        if self.skip:
            self.skip -= 1
            return
        name = self.path.pop()
        if name == "text" and self.text is not None:
            if self.value is not None:
                raise _NotPlain                 # two <text> in one label
            self.value = "".join(self.text).strip()
            self.text = None
        elif name in _LABELS and self.label is not None:
            owner = self.path[-1]
            value = self.value
            if value is None and name != "name":
                raise _NotPlain                 # a label without <text>: structure
            if owner == "place":
                if name == "name":
                    self.place_label[-1] = value
                else:
                    self.tokens[-1] = value
            elif owner == "transition":
                self.transition_label[-1] = value
            elif owner == "arc":
                s, d, _ = self.arcs[-1]
                self.arcs[-1] = (s, d, value)
            elif self.path[-1] == "net":
                self.net_name = value
            self.label = self.value = None

    def chars(self, data: str) -> None:
        if self.text is not None:
            self.text.append(data)


def _refuse(*_: object) -> None:
    raise _NotPlain


def _whole(text: str | None, default: int) -> int:
    if text is None or text == "":
        return default
    if not text.isascii() or not text.isdigit() or len(text.lstrip("0")) > 18:
        raise _NotPlain                         # the full reader words the error
    return int(text)


def read_plain(data: str | bytes, ids: bool) -> Net | None:
    """The net of a plain P/T document, or None when the document is anything else."""
    if isinstance(data, bytes) and _pnmlscan is not None:
        handled, net = _scanned(data, ids)
        if handled:
            return net
    reader = _Reader()
    # no namespace processing: PNML's elements come unprefixed in its default namespace,
    # and a prefixed name ("pnml:place") is simply not in the subset
    parser = expat_parser(_refuse)
    parser.StartElementHandler = reader.start
    parser.EndElementHandler = reader.end
    parser.CharacterDataHandler = reader.chars
    parser.buffer_text = True
    try:
        parser.Parse(data, True)
        return _net(reader, ids)
    except (_NotPlain, pyexpat.ExpatError, ValueError, LookupError, RecursionError):
        return None


def _scanned(data: bytes, ids: bool) -> tuple[bool, Net | None]:
    """The C scanner's reading (``_pnmlscan.c``): expat first checks that the document
    is well formed and has no DTD (with no handlers, a tenth of the cost), then the
    scanner collects the elements.  ``(False, None)`` when it leaves the document to
    the reader above; ``(True, None)`` when it is not a plain P/T net at all."""
    parser = expat_parser(_refuse)
    try:
        parser.Parse(data, True)
    except (_NotPlain, pyexpat.ExpatError, ValueError, LookupError, RecursionError):
        return True, None
    found = _pnmlscan.scan(data)
    if found is None:
        return False, None
    net_id, net_name, p_ids, p_names, p_marks, t_ids, t_names, arcs, n_arcs = found
    columns = np.frombuffer(arcs, dtype=np.int64).reshape(3, n_arcs)
    try:
        return True, _built(net_name or net_id or "pnml", p_ids, p_names, p_marks, t_ids,
                            t_names, columns, ids)
    except (_NotPlain, ValueError):
        return True, None


def _built(name: str, p_ids: list[str], p_names: list[str | None],
           p_marks: list[str | None], t_ids: list[str], t_names: list[str | None],
           arcs: npt.NDArray[np.int64], ids: bool) -> Net | None:
    """The net from the scanner's columns (``arcs``: sources, targets, weights; a
    place by its index, transition t as -1 - t)."""
    labels = p_names + t_names
    use_labels = not ids and all(labels) and len(set(labels)) == len(labels)
    place_names = [str(n) for n in p_names] if use_labels else p_ids
    transition_names = [str(n) for n in t_names] if use_labels else t_ids
    names = [*place_names, *transition_names]
    if len(set(names)) != len(names) or any(
            not n or n != n.strip() or "\n" in n for n in names):
        return None
    src, dst, weight = arcs
    n_t = len(t_ids)
    rows: list[npt.NDArray[np.int64]] = []
    for chosen, owner, place in ((src >= 0, -1 - dst, src), (dst >= 0, -1 - src, dst)):
        w = weight[chosen]
        if len(w) and int(w.max()) * len(w) >= 1 << 63:
            return None                 # parallel arcs might add up past 2**63 - 1
        rows += merge_rows(n_t, owner[chosen], place[chosen], w)
    empty = np.zeros(0, dtype=np.int64)
    i_ptr, i_place, i_weight, o_ptr, o_place, o_weight = rows
    parts = PlainParts(tuple(transition_names), np.zeros(n_t, dtype=np.int64),
                       (Transition("t"),), i_ptr, i_place, i_weight, o_ptr, o_place,
                       o_weight, np.zeros(n_t + 1, dtype=np.int64), empty, empty)
    places = tuple(Place(n, initial=_whole(k, 0)) for n, k in zip(place_names, p_marks,
                                                                   strict=True))
    return Net.from_rows(name, places, parts)


def _net(r: _Reader, ids: bool) -> Net | None:
    """The net of what the expat reader collected, in the scanner's columns."""
    if r.nets != 1:
        return None
    # one code per id: a place's index, or -1 - a transition's; anything else is absent
    code = {ident: k for k, ident in enumerate(r.places)}
    code.update((ident, -1 - k) for k, ident in enumerate(r.transitions))
    absent = len(r.places) + len(r.transitions) + 1
    srcs, dsts, inscriptions = zip(*r.arcs, strict=True) if r.arcs else ((), (), ())
    src = np.array([code.get(x, absent) for x in srcs], dtype=np.int64)
    dst = np.array([code.get(x, absent) for x in dsts], dtype=np.int64)
    # most inscriptions are absent or "1"
    weight = np.array([1 if w is None or w == "1" else _whole(w, 1) for w in inscriptions],
                      dtype=np.int64)
    one_place = ((src >= 0) & (src < absent) & (dst < 0)) | \
        ((dst >= 0) & (dst < absent) & (src < 0))
    if not one_place.all() or (len(weight) and int(weight.min()) < 1):
        return None                     # a reference, a page, two places: the full reader
    return _built(r.net_name or r.net_id or "pnml", r.places, r.place_label, r.tokens,
                  r.transitions, r.transition_label, np.stack([src, dst, weight]), ids)
