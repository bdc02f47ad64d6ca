"""The one hardened XML reader: every XML file petrikit reads goes through here.

PNML (:mod:`.pnml`), symmetric nets (:mod:`.symmetric`) and the Model Checking
Contest's property files (:mod:`.properties`) are parsed by :func:`parse`, with one set
of refusals, each a one-line error of the caller's class that names the file, and where
it can, the line and column:

- a DTD, and with it every entity declaration, expansion ("billion laughs") and
  external entity: defusedxml's parser with ``forbid_dtd``;
- elements nested more than ``max_depth`` deep, :data:`MAX_DEPTH` unless the reader
  says otherwise (the property reader walks its tree by recursion; the PNML reader
  walks pages without it, and reads pages nested thousands deep);
- XML that is not well formed, and an encoding Python does not know (or expat cannot
  read, such as UTF-7).

:func:`expat_parser` gives the same DTD refusal to the one reader that streams instead
(:mod:`.pnml_fast`, the accelerator for plain P/T files, which hands anything it
refuses back to :func:`parse`).

>>> doc = parse(b"<a><b>x</b>\\n<b/></a>", source="t.xml")
>>> [local(e.tag) for e in children(doc.root, "b")], doc.at(doc.root[1])
(['b', 'b'], 't.xml:2:1')
>>> parse('<!DOCTYPE a [<!ENTITY e "x">]><a>&e;</a>', source="t.xml")
Traceback (most recent call last):
  ...
petrikit.errors.InterchangeError: t.xml:1:13: refused: the XML declares a DTD or entities \
(DTDForbidden); petrikit's XML files need neither
"""

from __future__ import annotations

import pyexpat
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import defusedxml.ElementTree as SafeET
from defusedxml import DefusedXmlException

from petrikit.errors import InterchangeError, PetriError

__all__ = ["MAX_DEPTH", "Document", "child", "children", "expat_parser", "local", "parse",
           "text_of"]

MAX_DEPTH = 2_000
"""The deepest nesting of elements read; deeper is refused where it starts."""


def local(tag: str) -> str:
    """A tag without its namespace: ``{http://...}place`` is ``place``."""
    return tag.rsplit("}", 1)[-1]


def children(elem: ET.Element, name: str | None = None) -> list[ET.Element]:
    """The child elements of ``elem`` (named ``name``, when given), in document order."""
    return [c for c in elem if name is None or local(c.tag) == name]


def child(elem: ET.Element, name: str) -> ET.Element | None:
    """The first child element named ``name``, or None."""
    for c in elem:
        if local(c.tag) == name:
            return c
    return None


def text_of(elem: ET.Element | None) -> str | None:
    """The stripped ``<text>`` of a PNML label such as ``<name>``; None without one."""
    if elem is None:
        return None
    text = child(elem, "text")
    if text is None or text.text is None:
        return None
    return text.text.strip()


@dataclass(frozen=True)
class Document:
    """A parsed file: its root element and where each element starts."""

    root: ET.Element
    source: str
    positions: dict[int, tuple[int, int]]

    def position(self, elem: ET.Element) -> tuple[int, int]:
        """``(line, column)``, 1-based, of the start tag of ``elem`` (0, 0 if unknown)."""
        return self.positions.get(id(elem), (0, 0))

    def at(self, elem: ET.Element) -> str:
        """``file:line:column`` of ``elem``, the prefix of a positioned error."""
        line, column = self.position(elem)
        return f"{self.source}:{line}:{column}"


class _Parser(SafeET.DefusedXMLParser):  # type: ignore[misc]
    """defusedxml's hardened parser, noting where each element starts and refusing
    nesting past MAX_DEPTH as the element opens."""

    def __init__(self, source: str, error: type[PetriError], max_depth: int | None,
                 **options: Any) -> None:
        super().__init__(**options)
        self.source = source
        self.error = error
        self.max_depth = max_depth
        self.depth = 0
        self.positions: dict[int, tuple[int, int]] = {}

    def _start(self, tag: str, attr_list: list[str]) -> ET.Element:
        where = (self.parser.CurrentLineNumber, self.parser.CurrentColumnNumber + 1)
        self.depth += 1
        if self.max_depth is not None and self.depth > self.max_depth:
            raise self.error(f"{self.source}:{where[0]}:{where[1]}: elements nested more "
                             f"than {self.max_depth} deep")
        elem: ET.Element = super()._start(tag, attr_list)
        self.positions[id(elem)] = where
        return elem

    def _end(self, tag: str) -> ET.Element:
        self.depth -= 1
        elem: ET.Element = super()._end(tag)
        return elem


def parse(data: str | bytes, *, source: str, error: type[PetriError] = InterchangeError,
          max_depth: int | None = MAX_DEPTH) -> Document:
    """Parse ``data`` hardened, or raise ``error`` (an :class:`InterchangeError` unless
    the caller names its own, :class:`~petrikit.errors.PropertyError` say); elements
    nested past ``max_depth`` are refused (None: no limit)."""
    parser = _Parser(source, error, max_depth, target=ET.TreeBuilder(), forbid_dtd=True)
    try:
        parser.feed(data)
        root = parser.close()
    except PetriError:
        raise                   # a refusal made while parsing (the depth): as it is
    except DefusedXmlException as err:
        where = f"{parser.parser.CurrentLineNumber}:{parser.parser.CurrentColumnNumber + 1}"
        raise error(f"{source}:{where}: refused: the XML declares a DTD or entities "
                    f"({type(err).__name__}); petrikit's XML files need neither") from None
    except ET.ParseError as err:
        line, column = err.position
        reason = str(err).split(":", 1)[0]
        raise error(f"{source}:{line}:{column + 1}: not well-formed XML ({reason})") from None
    except (LookupError, UnicodeError, ValueError) as err:
        # expat hands an encoding it does not know (UTF-7, a made-up name) to Python's
        # codecs, which refuse it with these
        raise error(f"{source}: the XML declares an encoding Python does not know or "
                    f"cannot read ({err}); write it as UTF-8") from None
    except RecursionError:
        raise error(f"{source}: the XML is nested too deeply to read") from None
    return Document(root, source, parser.positions)


def expat_parser(refuse: Callable[..., Any]) -> Any:
    """A bare expat parser that calls ``refuse`` at a DTD or an entity declaration,
    before anything can be declared or expanded: the same hardening as :func:`parse`,
    for a reader that streams."""
    parser = pyexpat.ParserCreate()
    parser.StartDoctypeDeclHandler = refuse
    parser.EntityDeclHandler = refuse
    parser.ExternalEntityRefHandler = refuse
    return parser
