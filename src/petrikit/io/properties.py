"""The Model Checking Contest's property files, read into :mod:`petrikit.core.petri.formula` queries.

A property file (``UpperBounds.xml``, ``ReachabilityCardinality.xml``, ...,
``CTLFireability.xml``, ``LTLCardinality.xml``) is a ``<property-set>`` of
``<property>`` elements, each with an ``<id>`` and a ``<formula>``:

- ``<place-bound>`` with ``<place>`` children: a bound query;
- path quantifiers ``<all-paths>`` (A) and ``<exists-path>`` (E) around the
  temporal operators ``<globally>``, ``<finally>``, ``<next>`` and ``<until>``
  (``<before>`` φ, ``<reach>`` ψ), nested freely, and classified as the
  reachability queries ``EF``/``AG``, CTL or LTL (:func:`petrikit.core.petri.formula.classify`);
- state formulas built from ``<negation>``, ``<conjunction>``, ``<disjunction>``,
  ``<true/>``, ``<false/>``, ``<is-fireable>`` (``<transition>`` children),
  ``<deadlock/>`` and ``<integer-le>`` between integer expressions:
  ``<integer-constant>``, ``<tokens-count>`` (``<place>`` children),
  ``<integer-sum>``, ``<integer-difference>`` and ``<integer-product>`` with
  at most one non-constant factor.

The XML is parsed by :mod:`petrikit.io.xml`, with the same refusals as the PNML
reader: no DTD, so no entity expansion ("billion laughs") and no external entities;
a size limit; a depth limit.  Every error is one line naming the file, the line and
column, and the element: :class:`PropertyError`.  A formula outside CTL and
LTL (CTL*, a product of token counts) is refused by name
(:class:`UnsupportedProperty`); the examinations runner skips such a property
instead of answering it.
"""

from __future__ import annotations

import pathlib
import re
import xml.etree.ElementTree as ET

from petrikit.core.limits import read_capped, recursion_room
from petrikit.core.petri.formula import (
    And,
    Const,
    Deadlock,
    Fireable,
    Formula,
    Le,
    Linear,
    Not,
    Or,
    Path,
    Quantified,
    Query,
    TemporalError,
    classify,
)
from petrikit.core.petri.net import Net
from petrikit.core.petri.unfolding import Unfolding, resolve
from petrikit.errors import PropertyError, UnsupportedProperty
from petrikit.io.xml import Document, local, parse

__all__ = ["MAX_BYTES", "PropertyError", "UnsupportedProperty", "load_properties",
           "parse_properties"]

MAX_BYTES = 64 << 20        # the contest's largest property files are a few MB
_ID = re.compile(r"[^\s\x00-\x1f\x7f-\x9f]+")


class _Reader:
    def __init__(self, net: Net, doc: Document, unfolding: Unfolding | None = None,
                 ltl: bool = False) -> None:
        self.ltl = ltl
        self.net = net
        self.doc = doc
        # a colored model analysed through its unfolding: the file names colored places
        # and transitions, each standing for all of its unfolded ones
        self.unfolding = unfolding

    def fail(self, el: ET.Element, message: str, kind: type[PropertyError] = PropertyError
             ) -> PropertyError:
        return kind(f"{self.doc.at(el)}: <{local(el.tag)}>: {message}")

    def only(self, el: ET.Element, n: int | None = None) -> list[ET.Element]:
        kids = list(el)
        if n is not None and len(kids) != n:
            raise self.fail(el, f"expected {n} child element{'s' if n != 1 else ''}, "
                                f"found {len(kids)}")
        return kids

    def place(self, el: ET.Element) -> list[int]:
        """The places (of the analysed net) that ``<place>name</place>`` stands for."""
        return self._resolve(el, "place")

    def transition(self, el: ET.Element) -> list[int]:
        """The transitions that ``<transition>name</transition>`` stands for."""
        return self._resolve(el, "transition")

    def _resolve(self, el: ET.Element, kind: str) -> list[int]:
        name = self._name(el, kind)
        found = resolve(self.net, self.unfolding, kind, name)
        if found is None:
            raise self.fail(el, f"unknown {kind} {name!r}")
        return found

    def _name(self, el: ET.Element, kind: str) -> str:
        """The name that ``<kind>name</kind>`` gives."""
        if local(el.tag) != kind:
            raise self.fail(el, f"expected <{kind}>")
        return _text(el)

    def integer(self, el: ET.Element) -> Linear:
        tag = local(el.tag)
        if tag == "integer-constant":
            try:
                return Linear((), int(_text(el)))
            except ValueError:
                raise self.fail(el, f"not an integer: {_text(el)!r}") from None
        if tag == "tokens-count":
            acc: dict[int, int] = {}
            for c in self.only(el):
                for p in self.place(c):
                    acc[p] = acc.get(p, 0) + 1
            if not acc:
                raise self.fail(el, "names no place")
            return Linear.of(acc)
        if tag in ("integer-sum", "integer-difference"):
            parts = [self.integer(c) for c in self.only(el)]
            if not parts:
                raise self.fail(el, "has no operand")
            acc_l = parts[0]
            for x in parts[1:]:
                acc_l = acc_l.minus(x) if tag == "integer-difference" else acc_l.minus(
                    Linear.of({p: -c for p, c in x.terms}, -x.constant))
            return acc_l
        if tag == "integer-product":
            parts = [self.integer(c) for c in self.only(el)]
            variable = [x for x in parts if x.terms]
            if len(variable) > 1:
                raise self.fail(el, "a product of token counts is not linear; not supported",
                                UnsupportedProperty)
            k = 1
            for x in parts:
                if not x.terms:
                    k *= x.constant
            if not variable:
                return Linear((), k)
            v = variable[0]
            return Linear.of({p: c * k for p, c in v.terms}, v.constant * k)
        raise self.fail(el, "not a supported integer expression", UnsupportedProperty)

    def state(self, el: ET.Element) -> Formula:
        tag = local(el.tag)
        # double negations and nested conjunctions (disjunctions) are flattened as they
        # are read, so that a deep file makes a shallow formula for the analyses
        if tag == "negation":
            inner = self.state(self.only(el, 1)[0])
            return inner.item if isinstance(inner, Not) else Not(inner)
        if tag in ("conjunction", "disjunction"):
            kind = And if tag == "conjunction" else Or
            items: list[Formula] = []
            for c in self.only(el):
                f = self.state(c)
                items.extend(f.items if isinstance(f, kind) else (f,))
            if not items:
                raise self.fail(el, "has no operand")
            return kind(tuple(items))
        if tag in ("true", "false"):
            return Const(tag == "true")
        if tag == "deadlock":
            return Deadlock()
        if tag == "is-fireable":
            ts = tuple(sorted({t for c in self.only(el) for t in self.transition(c)}))
            if ts:
                return Fireable(ts)
            if self.unfolding is not None and self.only(el):
                return Const(False)     # a colored transition no binding allows never fires
            raise self.fail(el, "names no transition")
        if tag in ("integer-le", "integer-ge", "integer-lt", "integer-gt", "integer-eq"):
            a, b = (self.integer(c) for c in self.only(el, 2))
            if tag == "integer-ge":
                a, b = b, a
            if tag == "integer-gt":
                a, b = b, a
            if tag in ("integer-lt", "integer-gt"):
                return Le(a.minus(b).minus(Linear((), -1)))
            if tag == "integer-eq":
                return And((Le(a.minus(b)), Le(b.minus(a))))
            return Le(a.minus(b))
        if tag in _PATH_OPS:
            kids = self.only(el, 1)
            return Path(_PATH_OPS[tag], (self.state(kids[0]),))  # type: ignore[arg-type]
        if tag == "until":
            kids = self.only(el, 2)
            parts = {local(c.tag): c for c in kids}
            if set(parts) != {"before", "reach"}:
                raise self.fail(el, "expected <before> and <reach>")
            before, reach = (self.state(self.only(parts[k], 1)[0]) for k in ("before", "reach"))
            return Path("U", (before, reach))
        if tag in ("all-paths", "exists-path"):
            inner = self.state(self.only(el, 1)[0])
            return Quantified("A" if tag == "all-paths" else "E", inner)
        raise self.fail(el, "not supported in a formula", UnsupportedProperty)

    def formula(self, el: ET.Element) -> tuple[str, Formula | None, tuple[int, ...]]:
        body = self.only(el, 1)[0]
        if local(body.tag) == "place-bound":
            places = tuple(sorted({p for c in self.only(body) for p in self.place(c)}))
            if not places:
                raise self.fail(body, "names no place")
            return "bound", None, places
        try:
            kind, formula = classify(self.state(body), ltl=self.ltl)
        except TemporalError as err:
            raise self.fail(body, str(err), UnsupportedProperty) from None
        return kind, formula, ()


_PATH_OPS = {"next": "X", "finally": "F", "globally": "G"}


def _text(el: ET.Element) -> str:
    return (el.text or "").strip()


def parse_properties(data: str | bytes, net: Net, *, source: str = "<properties>",
                     skip_unsupported: bool = False,
                     unfolding: Unfolding | None = None, ltl: bool = False) -> list[Query]:
    """The queries of an MCC property file, in file order.

    With ``skip_unsupported`` a property whose formula petrikit does not read is
    left out (the contest's convention for a property one does not answer)
    instead of failing the whole file; a malformed file still fails.  With an
    ``unfolding`` (``net`` is its P/T net), the file's colored places and transitions
    stand for all of their unfolded ones: a place's tokens are the sum over its colors,
    a transition is fireable when one of its bindings is.  ``ltl`` says the file holds
    LTL formulas (``LTLCardinality``, ``LTLFireability``): there ``all-paths`` around
    ``next`` is LTL's, not CTL's ``AX`` (they differ at a dead marking).
    """
    raw = data.encode() if isinstance(data, str) else data
    # formulas nested up to MAX_DEPTH elements are read by recursion: room for it
    with recursion_room():
        try:
            return _parse(raw, net, source, skip_unsupported, unfolding, ltl)
        except RecursionError:
            raise PropertyError(f"{source}: a formula nests too deep to read") from None


def _shown(text: str) -> str:
    return repr(text if len(text) <= 60 else text[:60] + "...")


def _parse(raw: bytes, net: Net, source: str, skip_unsupported: bool,
           unfolding: Unfolding | None, ltl: bool) -> list[Query]:
    if len(raw) > MAX_BYTES:
        raise PropertyError(f"{source}: larger than {MAX_BYTES >> 20} MB; not read")
    doc = parse(raw, source=source, error=PropertyError)
    root = doc.root
    reader = _Reader(net, doc, unfolding, ltl)
    if local(root.tag) != "property-set":
        raise reader.fail(root, "expected <property-set>")
    out: list[Query] = []
    seen: set[str] = set()
    for prop in root:
        if local(prop.tag) != "property":
            raise reader.fail(prop, "expected <property>")
        ids = [c for c in prop if local(c.tag) == "id"]
        forms = [c for c in prop if local(c.tag) == "formula"]
        if len(ids) != 1 or len(forms) != 1:
            raise reader.fail(prop, "needs exactly one <id> and one <formula>")
        ident = _text(ids[0])
        if not ident:
            raise reader.fail(ids[0], "empty id")
        if not _ID.fullmatch(ident):
            # an id is printed in a result line: a newline in it would forge another
            raise reader.fail(ids[0], f"the id {_shown(ident)} has a space or a control "
                                      "character; ids are printed on result lines")
        if ident in seen:
            raise reader.fail(ids[0], f"duplicate property id {ident!r}")
        seen.add(ident)
        try:
            kind, formula, places = reader.formula(forms[0])
        except UnsupportedProperty:
            if skip_unsupported:
                continue
            raise
        out.append(Query(kind, formula, places, ident))  # type: ignore[arg-type]
    return out


def load_properties(path: str | pathlib.Path, net: Net, *,
                    skip_unsupported: bool = False,
                    unfolding: Unfolding | None = None, ltl: bool = False) -> list[Query]:
    """Read an MCC property file (see :func:`parse_properties`)."""
    p = pathlib.Path(path)
    try:
        data = read_capped(p, MAX_BYTES)
        if data is None:
            raise PropertyError(f"{p}: larger than {MAX_BYTES >> 20} MB; not read")
    except OSError as err:
        raise PropertyError(f"{p}: cannot be read ({err.strerror or err})") from None
    return parse_properties(data, net, source=str(p), skip_unsupported=skip_unsupported,
                            unfolding=unfolding, ltl=ltl)
