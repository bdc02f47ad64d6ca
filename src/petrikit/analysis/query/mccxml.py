"""The Model Checking Contest's property files, read into :mod:`.formula` queries.

A property file (``UpperBounds.xml``, ``ReachabilityCardinality.xml``, ...,
``CTLFireability.xml``, ``LTLCardinality.xml``) is a ``<property-set>`` of
``<property>`` elements, each with an ``<id>`` and a ``<formula>``:

- ``<place-bound>`` with ``<place>`` children: a bound query;
- path quantifiers ``<all-paths>`` (A) and ``<exists-path>`` (E) around the
  temporal operators ``<globally>``, ``<finally>``, ``<next>`` and ``<until>``
  (``<before>`` φ, ``<reach>`` ψ), nested freely, and classified as the
  reachability queries ``EF``/``AG``, CTL or LTL (:func:`.formula.classify`);
- state formulas built from ``<negation>``, ``<conjunction>``, ``<disjunction>``,
  ``<true/>``, ``<false/>``, ``<is-fireable>`` (``<transition>`` children),
  ``<deadlock/>`` and ``<integer-le>`` between integer expressions:
  ``<integer-constant>``, ``<tokens-count>`` (``<place>`` children),
  ``<integer-sum>``, ``<integer-difference>`` and ``<integer-product>`` with
  at most one non-constant factor.

The XML is parsed hardened, with the same refusals as the PNML reader: no DTD,
so no entity expansion ("billion laughs") and no external entities; a size
limit; a depth limit.  Every error is one line naming the file, the line and
column, and the element: :class:`PropertyError`.  A formula outside CTL and
LTL (CTL*, a product of token counts) is refused by name
(:class:`UnsupportedProperty`); the examinations runner skips such a property
instead of answering it.
"""

from __future__ import annotations

import pathlib
import re
import xml.parsers.expat
from dataclasses import dataclass, field

from petrikit.analysis.query.formula import (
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
from petrikit.analysis.unfolding import Unfolding, resolve
from petrikit.core.limits import read_capped, recursion_room
from petrikit.core.petri.net import Net
from petrikit.errors import PropertyError, UnsupportedProperty

__all__ = ["MAX_BYTES", "PropertyError", "UnsupportedProperty", "load_properties",
           "parse_properties"]

MAX_BYTES = 64 << 20        # the contest's largest property files are a few MB
MAX_DEPTH = 2_000
_ID = re.compile(r"[^\s\x00-\x1f\x7f-\x9f]+")


@dataclass
class _El:
    tag: str
    line: int
    column: int
    children: list[_El] = field(default_factory=list)
    # expat hands text over in pieces (one per line, say): joined once, at the end tag,
    # since adding them up one by one is quadratic in a long text
    parts: list[str] = field(default_factory=list, repr=False)
    text: str = ""


def _tree(data: bytes, where: str) -> _El:
    """A hardened expat parse into a small tree that remembers positions."""
    if len(data) > MAX_BYTES:
        raise PropertyError(f"{where}: larger than {MAX_BYTES >> 20} MB; not read")
    parser = xml.parsers.expat.ParserCreate()
    stack: list[_El] = []
    root: list[_El] = []

    def refuse(what: str) -> None:
        raise PropertyError(f"{where}:{parser.CurrentLineNumber}:"
                            f"{parser.CurrentColumnNumber + 1}: {what} refused "
                            "(property files need none)")

    def start(tag: str, attrs: dict[str, str]) -> None:
        del attrs
        el = _El(tag.rsplit("}", 1)[-1].rsplit(":", 1)[-1], parser.CurrentLineNumber,
                 parser.CurrentColumnNumber + 1)
        if len(stack) >= MAX_DEPTH:
            raise PropertyError(f"{where}:{el.line}:{el.column}: elements nested more than "
                                f"{MAX_DEPTH} deep")
        if stack:
            stack[-1].children.append(el)
        else:
            root.append(el)
        stack.append(el)

    def end(tag: str) -> None:
        del tag
        el = stack.pop()
        if el.parts:
            el.text = "".join(el.parts)
            el.parts = []

    def chars(text: str) -> None:
        if stack:
            stack[-1].parts.append(text)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = chars
    parser.StartDoctypeDeclHandler = lambda *a: refuse("a DTD")
    parser.EntityDeclHandler = lambda *a: refuse("an entity declaration")
    parser.ExternalEntityRefHandler = lambda *a: refuse("an external entity")  # type: ignore
    parser.ProcessingInstructionHandler = None
    try:
        parser.Parse(data, True)
    except PropertyError:
        raise                   # a refusal made in a handler (depth, DTD): as it is
    except xml.parsers.expat.ExpatError as err:
        raise PropertyError(f"{where}:{err.lineno}:{err.offset + 1}: not well-formed XML "
                            f"({xml.parsers.expat.errors.messages[err.code]})") from None
    except (LookupError, ValueError, UnicodeError) as err:
        # expat hands an encoding it does not know (UTF-7, a made-up name) to Python's
        # codecs, which refuse it with these
        raise PropertyError(f"{where}: the XML declares an encoding that cannot be read "
                            f"({err}); property files are UTF-8") from None
    if not root:
        raise PropertyError(f"{where}: no XML element")
    return root[0]


class _Reader:
    def __init__(self, net: Net, where: str, unfolding: Unfolding | None = None,
                 ltl: bool = False) -> None:
        self.ltl = ltl
        self.net = net
        self.where = where
        # a colored model analysed through its unfolding: the file names colored places
        # and transitions, each standing for all of its unfolded ones
        self.unfolding = unfolding

    def fail(self, el: _El, message: str, kind: type[PropertyError] = PropertyError
             ) -> PropertyError:
        return kind(f"{self.where}:{el.line}:{el.column}: <{el.tag}>: {message}")

    def only(self, el: _El, n: int | None = None) -> list[_El]:
        kids = el.children
        if n is not None and len(kids) != n:
            raise self.fail(el, f"expected {n} child element{'s' if n != 1 else ''}, "
                                f"found {len(kids)}")
        return kids

    def place(self, el: _El) -> list[int]:
        """The places (of the analysed net) that ``<place>name</place>`` stands for."""
        return self._resolve(el, "place")

    def transition(self, el: _El) -> list[int]:
        """The transitions that ``<transition>name</transition>`` stands for."""
        return self._resolve(el, "transition")

    def _resolve(self, el: _El, kind: str) -> list[int]:
        name = self._name(el, kind)
        found = resolve(self.net, self.unfolding, kind, name)
        if found is None:
            raise self.fail(el, f"unknown {kind} {name!r}")
        return found

    def _name(self, el: _El, kind: str) -> str:
        """The name that ``<kind>name</kind>`` gives."""
        if el.tag != kind:
            raise self.fail(el, f"expected <{kind}>")
        return el.text.strip()

    def integer(self, el: _El) -> Linear:
        tag = el.tag
        if tag == "integer-constant":
            try:
                return Linear((), int(el.text.strip()))
            except ValueError:
                raise self.fail(el, f"not an integer: {el.text.strip()!r}") from None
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

    def state(self, el: _El) -> Formula:
        tag = el.tag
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
            parts = {c.tag: c for c in kids}
            if set(parts) != {"before", "reach"}:
                raise self.fail(el, "expected <before> and <reach>")
            before, reach = (self.state(self.only(parts[k], 1)[0]) for k in ("before", "reach"))
            return Path("U", (before, reach))
        if tag in ("all-paths", "exists-path"):
            inner = self.state(self.only(el, 1)[0])
            return Quantified("A" if tag == "all-paths" else "E", inner)
        raise self.fail(el, "not supported in a formula", UnsupportedProperty)

    def formula(self, el: _El) -> tuple[str, Formula | None, tuple[int, ...]]:
        body = self.only(el, 1)[0]
        if body.tag == "place-bound":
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
    root = _tree(raw, source)
    reader = _Reader(net, source, unfolding, ltl)
    if root.tag != "property-set":
        raise reader.fail(root, "expected <property-set>")
    out: list[Query] = []
    seen: set[str] = set()
    for prop in root.children:
        if prop.tag != "property":
            raise reader.fail(prop, "expected <property>")
        ids = [c for c in prop.children if c.tag == "id"]
        forms = [c for c in prop.children if c.tag == "formula"]
        if len(ids) != 1 or len(forms) != 1:
            raise reader.fail(prop, "needs exactly one <id> and one <formula>")
        ident = ids[0].text.strip()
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
