"""The immutable net structure and the builder that checks it.

A :class:`Net` is the five-tuple ``(P, T, W+, W-, M0)`` of the thesis (3.1.2)
with colors, guards, triggers and priorities.  It never changes after
:meth:`NetBuilder.build`; markings are separate values.

``pre`` (W-) and ``post`` (W+) are read-only ``int64`` arrays of shape
``(places, transitions)`` holding arc weights; ``incidence`` is
``post - pre``.  For plain places and for colored arcs whose inscription is one
value (``p(x)``) the weight is the number of tokens moved, so the fundamental
equation ``M' = M + W s`` holds for the ``counts`` of every marking;
:attr:`Net.counts_exact` says whether that is true of the whole net.  Large
nets should use the sparse forms (``pre_sparse``...) or the compressed rows they
are read from (``net.rows``, which the engine's tables and the analyses' matrices use).

Examples
--------
>>> b = NetBuilder("fig3_1")
>>> b.place("P0", tokens=1); b.place("P1")
>>> b.transition("T0")
>>> b.arc("P0", "T0"); b.arc("T0", "P1", weight=2)
>>> net = b.build()
>>> net.incidence
array([[-1],
       [ 2]])
>>> net.place_index("P1"), net.transitions[0].name
(1, 'T0')
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, TypeVar

import numpy as np
import numpy.typing as npt

from petrikit.core.petri._compiled import (
    CompiledTransition,
    NetTables,
    compile_transition,
    tables,
)
from petrikit.core.petri.colors import (
    BOOL,
    INT,
    REAL,
    STRING,
    UNIT,
    ColorSet,
    EnumColors,
    Multiset,
    ProductColors,
)
from petrikit.core.petri.expr import (
    ENUM_ORDER,
    Const,
    Copies,
    MSum,
    Node,
    parse_expression,
)
from petrikit.core.petri.marking import MAX_TOKENS, Marking, checked_count
from petrikit.errors import ColorError, ExpressionError, NetStructureError, TokenOverflowError

T = TypeVar("T")

if TYPE_CHECKING:
    import scipy.sparse as sp

    from petrikit.core.petri.plain_parts import PlainParts

__all__ = [
    "Arc",
    "Net",
    "NetBuilder",
    "Place",
    "Transition",
    "Trigger",
]

IntMatrix = npt.NDArray[np.int64]
BUILTIN_COLORS: dict[str, ColorSet] = {
    "unit": UNIT, "bool": BOOL, "int": INT, "real": REAL, "string": STRING,
}


class _Annotated:
    """Places and transitions: ``annotation(key)`` reads their ``annotations`` pairs."""

    __slots__ = ()
    annotations: tuple[tuple[str, Any], ...]

    def annotation(self, key: str, default: Any = None) -> Any:
        for k, v in self.annotations:
            if k == key:
                return v
        return default


@dataclass(frozen=True, slots=True)
class Place(_Annotated):
    name: str
    color: ColorSet = UNIT
    initial: int | Multiset = 0
    annotations: tuple[tuple[str, Any], ...] = ()

    @property
    def is_plain(self) -> bool:
        return self.color.is_unit


@dataclass(frozen=True, slots=True)
class Trigger:
    """When an enabled transition fires.

    ``immediate``: at once.  ``after``: when continuously enabled for ``delay``
    (T-timed, enabling memory).  ``on``: when the external ``event`` occurs;
    its payload fields named in ``fields`` bind variables of the same name.
    """

    kind: Literal["immediate", "after", "on"] = "immediate"
    delay: Node | None = None
    event: str | None = None
    fields: tuple[str, ...] = ()

    def __str__(self) -> str:
        if self.kind == "after":
            return f"after {self.delay}"
        if self.kind == "on":
            return f"on {self.event}" + (f"({', '.join(self.fields)})" if self.fields else "")
        return "immediate"


IMMEDIATE = Trigger()


@dataclass(frozen=True, slots=True)
class Transition(_Annotated):
    """A transition.  ``chooses`` pairs a variable that no input arc binds with the
    color set it ranges over (``choose f in C`` in the DSL): each of the set's values
    gives a binding, as a symmetric net's free output variable does."""

    name: str
    guard: Node | None = None
    trigger: Trigger = IMMEDIATE
    priority: int = 0
    annotations: tuple[tuple[str, Any], ...] = ()
    chooses: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True, slots=True)
class Arc:
    """An arc between ``place`` and ``transition``; ``kind`` says which way it points.

    An ``inhibitor`` arc moves no token: the transition is enabled only while the
    place holds fewer than ``weight`` tokens (of any colors), the standard semantics
    (weight 1: while the place is empty)."""

    place: str
    transition: str
    kind: Literal["input", "output", "inhibitor"]
    weight: int = 1
    inscription: Node | None = None

    def __str__(self) -> str:
        if self.kind == "inhibitor":
            return f"{self.place} -o {self.transition}"
        ends = (self.place, self.transition) if self.kind == "input" else (
            self.transition, self.place)
        return f"{ends[0]} -> {ends[1]}"


def _with_origin(built: tuple[Any, ...], origin: Mapping[str, Any]) -> Net:
    """Unpickle a net that has an origin: build it, then give it the origin."""
    make, args = built
    net: Net = make(*args)
    return net.with_origin(origin)


class Net:
    """An immutable colored, timed, synchronized Petri net.

    Build one with :class:`NetBuilder` (or the DSL).  Places and transitions
    keep their definition order, which is the index order of every array.
    """

    __slots__ = (
        "_arcs",
        "_cache",
        "_colorsets",
        "_compiled",
        "_constants",
        "_initial",
        "_name",
        "_origin",
        "_params",
        "_parts",
        "_place_index",
        "_place_names",
        "_places",
        "_queries",
        "_transition_index",
        "_transition_names",
        "_transitions",
    )

    _name: str
    _places: tuple[Place, ...]
    _transitions: tuple[Transition, ...]
    _arcs: tuple[Arc, ...]
    _params: dict[str, Any]
    _colorsets: dict[str, ColorSet]
    _place_names: tuple[str, ...]
    _place_index: dict[str, int]
    _transition_index: dict[str, int]
    _cache: dict[Any, Any]  # derived data (matrices, semantic tables): see derived()
    _constants: dict[str, Any]
    _compiled: tuple[CompiledTransition, ...]
    _initial: Marking
    _queries: tuple[tuple[str, str], ...]
    _parts: PlainParts | None            # a net made from arrays: see plain_parts
    _origin: Mapping[str, Any] | None    # what the file it was read from called things
    _transition_names: tuple[str, ...]

    def __init__(self, name: str, places: tuple[Place, ...], transitions: tuple[Transition, ...],
                 arcs: tuple[Arc, ...], params: Mapping[str, Any] | None = None,
                 colorsets: Mapping[str, ColorSet] | None = None,
                 queries: tuple[tuple[str, str], ...] = ()) -> None:
        builder = NetBuilder(name, params=params)
        for qname, qtext in queries:
            builder.query(qname, qtext)
        for cname, cs in (colorsets or {}).items():
            if cname not in BUILTIN_COLORS:
                builder.colorset(cname, cs)
        for p in places:
            builder.place(p.name, color=p.color, tokens=p.initial, annotations=dict(p.annotations))
        for t in transitions:
            builder.transition(t.name, guard=t.guard, trigger=t.trigger, priority=t.priority,
                               annotations=dict(t.annotations), chooses=dict(t.chooses))
        for a in arcs:
            builder._add_arc(a.kind, a.place, a.transition, a.weight, a.inscription)
        built = builder.build()
        for slot in Net.__slots__:
            object.__setattr__(self, slot, getattr(built, slot))

    @classmethod
    def from_rows(cls, name: str, places: tuple[Place, ...], rows: PlainParts) -> Net:
        """A place/transition net whose transitions are ``rows`` (correct by
        construction: no check is made); its transition, arc and compiled objects are
        made on first use.  The unfolding, the fast PNML reader and the reductions make
        their nets so."""
        return cls._assemble(name, places, rows=rows)

    @classmethod
    def _assemble(cls, name: str, places: tuple[Place, ...], *,
                  rows: PlainParts | None = None,
                  transitions: tuple[Transition, ...] = (), arcs: tuple[Arc, ...] = (),
                  params: Mapping[str, Any] | None = None,
                  colorsets: Mapping[str, ColorSet] | None = None,
                  queries: tuple[tuple[str, str], ...] = ()) -> Net:
        """The one way a net is made: from rows (objects on demand) or from a builder's
        checked objects (compiled here, rows on demand)."""
        net = object.__new__(cls)
        sa = object.__setattr__
        params, colorsets = dict(params or {}), dict(colorsets or {})
        names = rows.names if rows is not None else tuple(t.name for t in transitions)
        sa(net, "_name", name)
        sa(net, "_origin", None)
        sa(net, "_queries", tuple(queries))
        sa(net, "_places", places)
        sa(net, "_params", params)
        sa(net, "_colorsets", colorsets)
        sa(net, "_place_names", tuple(p.name for p in places))
        sa(net, "_place_index", {p.name: i for i, p in enumerate(places)})
        sa(net, "_parts", rows)
        sa(net, "_transition_names", names)
        sa(net, "_transition_index", dict(zip(names, range(len(names)), strict=True)))
        sa(net, "_cache", {})
        sa(net, "_constants", expression_constants(params, colorsets.values()))
        if rows is None:
            sa(net, "_transitions", transitions)
            sa(net, "_arcs", arcs)
            made = []
            for i, t in enumerate(transitions):
                try:
                    made.append(compile_transition(net, i, list(net.arcs_of(i))))
                except ExpressionError as err:
                    raise NetStructureError(f"transition {t.name!r}: {err}",
                                            element=t.name) from None
            sa(net, "_compiled", tuple(made))
        sa(net, "_initial", _initial_marking(net))
        return net

    def __getattr__(self, key: str) -> Any:
        # reached only for a slot not set yet: the objects of a net made from parts
        if key in _MADE_ON_DEMAND:
            parts = self._parts
            if parts is not None:
                if key == "_transitions":
                    value: Any = parts.transitions()
                elif key == "_arcs":
                    value = parts.arcs(self._place_names)
                else:
                    value = parts.compiled(self)
                object.__setattr__(self, key, value)
                return value
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {key!r}")

    def __setattr__(self, key: str, value: Any) -> None:
        raise AttributeError("a Net is immutable; build a new one with NetBuilder")

    def __delattr__(self, key: str) -> None:
        raise AttributeError("a Net is immutable")

    # ------------------------------------------------------------ structure

    @property
    def name(self) -> str:
        return self._name

    @property
    def places(self) -> tuple[Place, ...]:
        return self._places

    @property
    def transitions(self) -> tuple[Transition, ...]:
        return self._transitions

    @property
    def arcs(self) -> tuple[Arc, ...]:
        return self._arcs

    @property
    def params(self) -> Mapping[str, Any]:
        return dict(self._params)

    @property
    def queries(self) -> tuple[tuple[str, str], ...]:
        """``(name, text)`` of each query declared with the net (``query`` in the DSL);
        :func:`petrikit.analysis.query.net_queries` parses them."""
        return self._queries

    @property
    def colorsets(self) -> Mapping[str, ColorSet]:
        """The named color sets declared for this net (built-ins excluded)."""
        return dict(self._colorsets)

    @property
    def place_names(self) -> tuple[str, ...]:
        return self._place_names

    @property
    def transition_names(self) -> tuple[str, ...]:
        return self._transition_names

    @property
    def constants(self) -> Mapping[str, Any]:
        """Names an expression may use as constants: parameters and enum members."""
        return dict(self._constants)

    @property
    def is_plain(self) -> bool:
        """No colored place and no variable anywhere: a place/transition net."""
        if self._parts is not None:
            return True
        return self.derived(_all_plain)     # asked per query: kept, not recounted

    @property
    def priorities(self) -> tuple[int, ...]:
        """Each transition's priority, in definition order."""
        return tuple(self.rows.priorities().tolist())

    @property
    def is_autonomous(self) -> bool:
        """Every transition is immediate (no delays, no events)."""
        return self.rows.all_immediate

    @property
    def rows(self) -> PlainParts:
        """The arcs as compressed rows, one per transition (inputs, outputs, inhibitors:
        places ascending, with their weights): what every matrix of the net is read from
        (:mod:`petrikit.core.petri.plain_parts`).  A net made from rows has them; a net
        a builder made reads them off its arcs, once."""
        if self._parts is not None:
            return self._parts
        from petrikit.core.petri.plain_parts import PlainParts

        return self.derived(PlainParts.of_arcs)

    def place_index(self, name: str) -> int:
        try:
            return self._place_index[name]
        except KeyError:
            raise NetStructureError(f"net {self._name!r} has no place {name!r}") from None

    def transition_index(self, name: str) -> int:
        try:
            return self._transition_index[name]
        except KeyError:
            raise NetStructureError(f"net {self._name!r} has no transition {name!r}") from None

    def place(self, name: str) -> Place:
        return self._places[self.place_index(name)]

    def transition(self, name: str) -> Transition:
        return self._transitions[self.transition_index(name)]

    # ------------------------------------------------------------ matrices

    def _sparse(self, kind: str) -> sp.csc_array:
        key = "sparse_" + kind
        if key not in self._cache:
            import scipy.sparse as sp  # made on demand: importing scipy costs ~0.1 s

            # a transition's row is a column of places x transitions, places ascending
            ptr, place, weight = self.rows.arrays(kind)
            shape = (len(self._places), len(self._transition_names))
            self._cache[key] = sp.csc_array((weight, place, ptr), shape=shape)
        result: sp.csc_array = self._cache[key]
        return result

    @property
    def pre_sparse(self) -> sp.csc_array:
        """W- as a scipy sparse CSC array (places x transitions)."""
        return self._sparse("input")

    @property
    def post_sparse(self) -> sp.csc_array:
        """W+ as a scipy sparse CSC array (places x transitions)."""
        return self._sparse("output")

    def derived(self, factory: Callable[[Net], T], key: Hashable = None) -> T:
        """``factory(self)``, made once and kept with the net (a Net is immutable, so
        whatever is derived from it stays true).

        The cache is keyed by ``factory`` (and ``key``, for one factory that derives
        several things): every table the engine or an analysis derives from a net goes
        through here, so no two modules build the same one.

        >>> from petrikit import NetBuilder
        >>> b = NetBuilder("n"); b.place("p", tokens=1)
        >>> net = b.build()
        >>> net.derived(lambda n: len(n.places))
        1
        """
        slot = factory if key is None else (factory, key)
        try:
            found: T = self._cache[slot]
        except KeyError:
            found = self._cache[slot] = factory(self)
        return found

    @property
    def tables(self) -> NetTables:
        """The tables the engine derives from the net (inputs, changes, consumers,
        affected transitions, priority groups), built once: see ``core/petri/_compiled``."""
        return self.derived(tables)

    @property
    def compiled(self) -> tuple[CompiledTransition, ...]:
        """Each transition as the semantics sees it (arcs split into plain and colored,
        inscriptions, guard and delay compiled); an internal view for the analyses."""
        return self._compiled

    def has_place(self, name: str) -> bool:
        return name in self._place_index

    def has_transition(self, name: str) -> bool:
        return name in self._transition_index

    def arcs_of(self, transition: int) -> tuple[Arc, ...]:
        """The arcs of transition number ``transition``, in arc order."""
        return self.derived(_arcs_by_transition)[transition]

    @property
    def has_inhibitors(self) -> bool:
        """Whether an arc inhibits a transition: then adding tokens can disable one, and
        the analyses that rely on the contrary (coverability, pumping witnesses, the
        state equation's deadlock test) do not run."""
        return self.rows.has_inhibitors

    def arc_arrays(self, kind: Literal["input", "output", "inhibitor"]
                   ) -> tuple[IntMatrix, IntMatrix, IntMatrix]:
        """Place index, transition index and weight of every arc of one kind, by
        transition, places ascending (:attr:`rows` as coordinates)."""
        key = "arcs_" + kind
        if key not in self._cache:
            self._cache[key] = self.rows.triples(kind)
        triples: tuple[IntMatrix, IntMatrix, IntMatrix] = self._cache[key]
        return triples

    def _weights(self, kind: Literal["input", "output", "inhibitor"]) -> IntMatrix:
        """The dense weight matrix of one arc kind, straight from the rows (no scipy)."""
        m = np.zeros((len(self._places), len(self._transition_names)), dtype=np.int64)
        places, transitions, weights = self.arc_arrays(kind)
        m[places, transitions] = weights        # one entry per place and transition
        return m

    def _dense(self, key: str, make: Any) -> IntMatrix:
        if key not in self._cache:
            arr = np.ascontiguousarray(make(), dtype=np.int64)
            arr.flags.writeable = False
            self._cache[key] = arr
        result: IntMatrix = self._cache[key]
        return result

    @property
    def pre(self) -> IntMatrix:
        """W-: input arc weights, read-only ``int64``, places x transitions."""
        return self._dense("pre", lambda: self._weights("input"))

    @property
    def post(self) -> IntMatrix:
        """W+: output arc weights, read-only ``int64``, places x transitions."""
        return self._dense("post", lambda: self._weights("output"))

    @property
    def incidence(self) -> IntMatrix:
        """W = W+ - W- (thesis equation 3.1)."""
        return self._dense("incidence", lambda: self.post - self.pre)

    @property
    def conflict(self) -> npt.NDArray[np.bool_]:
        """Transitions x transitions: True where two distinct transitions share an input
        place, the structural conflict relation; a conflict policy resolves the effective
        conflicts among them at run time (:mod:`petrikit.core.petri.conflict`)."""
        if "conflict" not in self._cache:
            uses = (self.pre_sparse > 0).astype(np.int64)
            shared = (uses.T @ uses).toarray() > 0
            np.fill_diagonal(shared, False)
            shared.flags.writeable = False
            self._cache["conflict"] = shared
        result: npt.NDArray[np.bool_] = self._cache["conflict"]
        return result

    @property
    def counts_exact(self) -> bool:
        """Whether ``counts`` always obey ``M' = M + W s`` (every arc moves ``weight`` tokens)."""
        if "counts_exact" not in self._cache:
            self._cache["counts_exact"] = self._parts is not None or all(
                a.inscription is None or _single_token(a.inscription) for a in self._arcs)
        exact: bool = self._cache["counts_exact"]
        return exact

    # ------------------------------------------------------------ markings

    @property
    def initial_marking(self) -> Marking:
        """M0."""
        return self._initial

    def marking(self, tokens: Mapping[str, Any] | None = None, /, **by_name: Any) -> Marking:
        """A marking of this net from place names; unnamed places are empty.

        Values are counts for plain places and, for colored places, an iterable
        of values, a ``{value: count}`` mapping or a :class:`Multiset`.

        >>> b = NetBuilder("n"); b.place("p"); b.place("q", color="bool")
        >>> b.build().marking(p=2, q=[True, True])
        Marking({p: 2, q: {True: 2}})
        """
        given = dict(tokens or {})
        given.update(by_name)
        for name in given:
            self.place_index(name)
        counts = np.zeros(len(self._places), dtype=np.int64)
        colored: list[Multiset | None] = [None] * len(self._places)
        for i, p in enumerate(self._places):
            value = given.get(p.name, 0 if p.is_plain else ())
            try:
                tokens_i = _tokens_for(p, value)
            except ColorError as err:
                raise ColorError(f"marking: {err}") from None
            if isinstance(tokens_i, Multiset):
                colored[i] = tokens_i
                counts[i] = tokens_i.size
            else:
                counts[i] = tokens_i
        return Marking(self._place_names, counts, tuple(colored))

    # ------------------------------------------------------------ equality

    def _key(self) -> tuple[Any, ...]:
        return (self._name, tuple(sorted(self._params.items(), key=repr)),
                tuple(self._colorsets.items()), self._places, self._transitions, self._arcs)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Net):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    @property
    def origin(self) -> Mapping[str, Any] | None:
        """What the file the net was read from called its parts, where the reader keeps
        that (the symmetric-net reader does: XML ids, names, labels), so that writing
        the net back in that format keeps them.  Not part of the net: equal nets may
        differ in it, and a net built anew (edited, reduced, unfolded) has none."""
        return self._origin

    def with_origin(self, origin: Mapping[str, Any] | None) -> Net:
        """This net, with ``origin`` (see :attr:`origin`)."""
        net = object.__new__(Net)
        for slot in Net.__slots__:
            object.__setattr__(net, slot, getattr(self, slot))
        object.__setattr__(net, "_origin", None if origin is None else dict(origin))
        return net

    def __reduce__(self) -> tuple[Any, ...]:
        # compiled closures cannot be pickled; rebuild from the structure instead: the
        # rows of a net made from rows (an unfolding sent to a portfolio worker), so
        # that no object is made on either side
        if self._parts is not None:
            built: tuple[Any, ...] = (Net.from_rows, (self._name, self._places, self._parts))
        else:
            built = (Net, (self._name, self._places, self._transitions, self._arcs,
                           self._params, self._colorsets, self._queries))
        if self._origin is None:
            return built
        return (_with_origin, (built, self._origin))

    def _repr_svg_(self) -> str:
        """The net as a picture in a notebook (petrikit.view.svg)."""
        from petrikit.view.svg import net_svg

        return net_svg(self)

    def __repr__(self) -> str:
        return (f"<Net {self._name!r}: {len(self._places)} places, "
                f"{len(self._transitions)} transitions, {len(self._arcs)} arcs>")


def _single_token(node: Node) -> bool:
    return not isinstance(node, MSum | Copies) and not _may_be_multiset(node)


def _may_be_multiset(node: Node) -> bool:
    from petrikit.core.petri.expr import Cond

    if isinstance(node, MSum | Copies):
        return True
    if isinstance(node, Cond):
        return _may_be_multiset(node.then) or _may_be_multiset(node.orelse)
    return False


# --------------------------------------------------------------- the builder


def _check_name(kind: str, name: Any) -> str:
    if not isinstance(name, str) or not name or name != name.strip() or "\n" in name:
        raise NetStructureError(f"{kind} name must be non-empty text without surrounding "
                                f"spaces, got {name!r}")
    return name


def _as_node(value: Any, what: str) -> Node | None:
    if value is None:
        return None
    if isinstance(value, Node):
        return value
    if isinstance(value, bool):
        return Const(value)
    if isinstance(value, int | float):
        if isinstance(value, float) and not math.isfinite(value):
            raise NetStructureError(f"{what} must be finite, got {value!r}")
        return Const(value)
    if isinstance(value, str):
        try:
            return parse_expression(value)
        except ExpressionError as err:
            raise NetStructureError(f"{what}: {err}") from None
    raise NetStructureError(f"{what} must be an expression (text), got {type(value).__name__}")


def _tokens_for(place: Place | tuple[str, ColorSet], value: Any) -> int | Multiset:
    name, color = (place.name, place.color) if isinstance(place, Place) else place
    where = f"place {name!r}"
    if color.is_unit:
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ColorError(f"{where} is plain: its tokens are a whole number, got {value!r}")
        if value < 0:
            raise ColorError(f"{where}: token count must be >= 0, got {value}")
        return checked_count(int(value), where)
    if isinstance(value, Multiset):
        pairs: Iterable[tuple[Any, int]] = value.items()
    elif isinstance(value, Mapping):
        pairs = value.items()
    elif isinstance(value, int) and not isinstance(value, bool) and value == 0:
        pairs = ()
    elif isinstance(value, Iterable) and not isinstance(value, str | bytes):
        pairs = [(v, 1) for v in value]
    else:
        raise ColorError(f"{where} has color {color.describe()}: give its tokens as a list of "
                         f"values or a {{value: count}} mapping, got {value!r}")
    tokens = Multiset((color.check(v, where), n) for v, n in pairs)
    checked_count(tokens.size, where)
    return tokens


class NetBuilder:
    """Collects places, transitions and arcs, checks them, and builds a :class:`Net`.

    Every mistake raises :class:`NetStructureError` naming the element, at the
    call that makes it (or at :meth:`build` for checks that need the whole net).

    Parameters
    ----------
    name:
        The net's name.
    params:
        Net parameters, usable as constants in every expression.
    """

    def __init__(self, name: str = "net", *, params: Mapping[str, Any] | None = None) -> None:
        self._name = _check_name("net", name)
        self._params: dict[str, Any] = {}
        self._colorsets: dict[str, ColorSet] = {}
        self._places: dict[str, Place] = {}
        self._transitions: dict[str, Transition] = {}
        self._arcs: dict[tuple[str, str, str], Arc] = {}
        self._queries: dict[str, str] = {}
        for k, v in (params or {}).items():
            self.param(k, v)

    def param(self, name: str, value: Any) -> None:
        """Declare a net parameter (a number, a bool or text)."""
        _check_name("parameter", name)
        if not isinstance(value, bool | int | float | str):
            raise NetStructureError(f"parameter {name!r} must be a number, bool or text, "
                                    f"got {value!r}")
        self._params[name] = value

    def colorset(self, name: str, colors: ColorSet) -> None:
        """Declare a named color set, e.g. ``colorset("RGB", EnumColors("RGB", ("r", "g")))``."""
        _check_name("color set", name)
        if name in BUILTIN_COLORS or name in self._colorsets:
            raise NetStructureError(f"color set {name!r} is already defined")
        if not isinstance(colors, ColorSet):
            raise NetStructureError(f"color set {name!r} must be a ColorSet, got {colors!r}")
        if colors.name != name:
            raise NetStructureError(f"color set {colors.describe()} is named {colors.name!r}; "
                                    f"declare it under that name, not {name!r}")
        if isinstance(colors, ProductColors):
            for part in colors.components:
                self._register(part, name)
        self._colorsets[name] = colors

    def _register(self, color: ColorSet, place: str) -> None:
        """Declare a color set given as an object (and its components) under its name."""
        if isinstance(color, ProductColors):
            for part in color.components:
                self._register(part, place)
        if color.name in BUILTIN_COLORS:
            if BUILTIN_COLORS[color.name] != color:
                raise NetStructureError(f"place {place!r}: color set {color.describe()} uses "
                                        f"the built-in name {color.name!r}")
            return
        known = self._colorsets.get(color.name)
        if known is None:
            self._colorsets[color.name] = color
        elif known != color:
            raise NetStructureError(f"place {place!r}: a different color set named "
                                    f"{color.name!r} is already defined")

    def _color(self, color: str | ColorSet, place: str) -> ColorSet:
        if isinstance(color, ColorSet):
            self._register(color, place)
            return color
        if color in BUILTIN_COLORS:
            return BUILTIN_COLORS[color]
        if color in self._colorsets:
            return self._colorsets[color]
        known = ", ".join([*BUILTIN_COLORS, *self._colorsets])
        raise NetStructureError(f"place {place!r}: unknown color set {color!r} (known: {known})")

    def _check_new(self, kind: str, name: str) -> None:
        _check_name(kind, name)
        if name in self._places or name in self._transitions:
            other = "place" if name in self._places else "transition"
            raise NetStructureError(f"duplicate name {name!r}: already a {other}")

    def query(self, name: str, text: str) -> None:
        """Attach a named query (petrikit's query language) for ``check`` to answer.

        The text is parsed when it is answered, against the finished net.
        """
        _check_name("query", name)
        if name in self._queries:
            raise NetStructureError(f"query {name!r} is declared twice", element=name)
        if not isinstance(text, str) or not text.strip():
            raise NetStructureError(f"query {name!r} has no text", element=name)
        self._queries[name] = text

    def place(self, name: str, *, color: str | ColorSet = "unit", tokens: Any = None,
              annotations: Mapping[str, Any] | None = None) -> None:
        """Add a place.  ``tokens`` is a count (plain) or values (colored)."""
        self._check_new("place", name)
        cs = self._color(color, name)
        if tokens is None:
            tokens = 0 if cs.is_unit else ()
        try:
            initial = _tokens_for((name, cs), tokens)
        except (ColorError, TokenOverflowError) as err:
            raise NetStructureError(f"initial marking: {err}") from None
        self._places[name] = Place(name, cs, initial, _annotations(annotations, name))

    def transition(self, name: str, *, guard: str | Node | None = None,
                   after: str | float | Node | None = None, on: str | None = None,
                   fields: Iterable[str] = (), priority: int = 0,
                   annotations: Mapping[str, Any] | None = None,
                   trigger: Trigger | None = None,
                   chooses: Mapping[str, str] | None = None) -> None:
        """Add a transition: immediate, ``after=`` a delay, or ``on=`` an event.

        ``fields`` names the event payload fields that bind variables; ``chooses``
        maps variables that no input arc binds to the finite color set each ranges
        over (every value gives a binding).
        """
        self._check_new("transition", name)
        if trigger is None:
            if after is not None and on is not None:
                raise NetStructureError(f"transition {name!r}: give either after= or on=, "
                                        "not both (a transition has one trigger)")
            if after is not None:
                trigger = Trigger("after", delay=_as_node(after, f"transition {name!r} delay"))
            elif on is not None:
                trigger = Trigger("on", event=_check_name(f"transition {name!r} event", on),
                                  fields=tuple(fields))
            elif tuple(fields):
                raise NetStructureError(f"transition {name!r}: fields= needs on=EVENT")
            else:
                trigger = IMMEDIATE
        if trigger.kind == "on":
            for f in trigger.fields:
                _check_name(f"transition {name!r} event field", f)
            if len(set(trigger.fields)) != len(trigger.fields):
                raise NetStructureError(f"transition {name!r}: an event field is repeated")
        if isinstance(priority, bool) or not isinstance(priority, int):
            raise NetStructureError(f"transition {name!r}: priority must be an integer, "
                                    f"got {priority!r}")
        chosen = []
        for var, colorset in (chooses or {}).items():
            _check_name(f"transition {name!r} chosen variable", var)
            if not isinstance(colorset, str) or (colorset not in self._colorsets
                                                 and colorset not in BUILTIN_COLORS):
                raise NetStructureError(f"transition {name!r}: choose {var} in {colorset!r}: "
                                        "no such color set")
            chosen.append((var, colorset))
        self._transitions[name] = Transition(
            name, _as_node(guard, f"transition {name!r} guard"), trigger, priority,
            _annotations(annotations, name), tuple(chosen))

    def arc(self, source: str, target: str, *, weight: int = 1,
            inscription: str | Node | None = None) -> None:
        """Add an arc from a place to a transition or from a transition to a place."""
        if source in self._places and target in self._transitions:
            self._add_arc("input", source, target, weight, inscription)
            return
        if source in self._transitions and target in self._places:
            self._add_arc("output", target, source, weight, inscription)
            return
        if source in self._places and target in self._places:
            raise NetStructureError(f"arc {source} -> {target} joins two places; an arc joins "
                                    "a place and a transition")
        if source in self._transitions and target in self._transitions:
            raise NetStructureError(f"arc {source} -> {target} joins two transitions; an arc "
                                    "joins a place and a transition")
        unknown = source if source not in self._places and source not in self._transitions \
            else target
        raise NetStructureError(f"arc {source} -> {target}: {unknown!r} is neither a place nor "
                                "a transition (declare it first)")

    def inhibitor(self, place: str, transition: str, *, weight: int = 1) -> None:
        """Add an inhibitor arc: ``transition`` is enabled only while ``place`` holds
        fewer than ``weight`` tokens (DSL: ``transition t unless place``)."""
        if place not in self._places and place in self._transitions:
            raise NetStructureError(f"inhibitor arc {place} -o {transition}: an inhibitor arc "
                                    "goes from a place to a transition")
        self._add_arc("inhibitor", place, transition, weight, None)

    def _add_arc(self, kind: Literal["input", "output", "inhibitor"], place: str,
                 transition: str, weight: int, inscription: str | Node | None) -> None:
        label = {"input": f"arc {place} -> {transition}", "output": f"arc {transition} -> {place}",
                 "inhibitor": f"inhibitor arc {place} -o {transition}"}[kind]
        if place not in self._places or transition not in self._transitions:
            raise NetStructureError(f"{label}: unknown place or transition")
        if isinstance(weight, bool) or not isinstance(weight, int | np.integer) or weight < 1:
            raise NetStructureError(f"{label}: weight must be a whole number >= 1, got {weight!r}")
        if weight > MAX_TOKENS:
            raise NetStructureError(f"{label}: weight {weight} is more than 2**63 - 1, the most "
                                    "tokens a place can hold")
        key = (kind, place, transition)
        if key in self._arcs and kind == "inhibitor":
            raise NetStructureError(f"duplicate {label}: one inhibitor arc per place and "
                                    "transition (its weight is the threshold)")
        if key in self._arcs:
            raise NetStructureError(f"duplicate {label}: give the one arc a larger weight "
                                    "or a multiset inscription")
        if kind == "inhibitor":
            self._arcs[key] = Arc(place, transition, kind, int(weight))
            return
        node = _as_node(inscription, f"{label} inscription")
        plain = self._places[place].is_plain
        if plain and node is not None:
            raise NetStructureError(f"{label}: place {place!r} is plain, so its arcs carry a "
                                    "weight, not an inscription")
        if not plain and node is None:
            raise NetStructureError(f"{label}: place {place!r} has color "
                                    f"{self._places[place].color.describe()}, so the arc needs "
                                    "an inscription naming the token values")
        self._arcs[key] = Arc(place, transition, kind, int(weight), node)

    def build(self) -> Net:
        """Check the whole net and return it.

        Raises
        ------
        NetStructureError
            For variables bound by nothing, names clashing with constants,
            and expressions that cannot be compiled.
        """
        enum_members: dict[str, str] = {}
        for cs in self._colorsets.values():
            if isinstance(cs, EnumColors):
                for m in cs.members:
                    if m in self._params:
                        raise NetStructureError(f"enum member {m!r} of {cs.name!r} has the name "
                                                "of a parameter")
                    if m in enum_members and enum_members[m] != cs.name:
                        raise NetStructureError(f"enum member {m!r} is in both "
                                                f"{enum_members[m]!r} and {cs.name!r}")
                    enum_members[m] = cs.name
        try:
            # canonical arc order: by transition, inputs first, otherwise as added
            order = {name: i for i, name in enumerate(self._transitions)}
            arcs = sorted(self._arcs.values(),
                          key=lambda a: (order[a.transition], _ARC_ORDER[a.kind]))
            return Net._assemble(self._name, tuple(self._places.values()),
                                 transitions=tuple(self._transitions.values()),
                                 arcs=tuple(arcs), params=self._params,
                                 colorsets=self._colorsets, queries=tuple(self._queries.items()))
        except ExpressionError as err:
            raise NetStructureError(str(err)) from None


_ARC_ORDER = {"input": 0, "inhibitor": 1, "output": 2}
_MADE_ON_DEMAND = frozenset({"_transitions", "_arcs", "_compiled"})


def _arcs_by_transition(net: Net) -> tuple[tuple[Arc, ...], ...]:
    grouped: list[list[Arc]] = [[] for _ in net._transitions]
    index = net._transition_index
    for a in net._arcs:
        grouped[index[a.transition]].append(a)
    return tuple(tuple(g) for g in grouped)


def expression_constants(params: Mapping[str, Any],
                         colorsets: Iterable[ColorSet]) -> dict[str, Any]:
    """What an expression may name as a constant: the parameters and every enumeration
    member (as itself), plus, under :data:`ENUM_ORDER`, each member's successor,
    predecessor and position for ``succ``, ``pred`` and ``ord`` (cyclic, in declaration
    order)."""
    constants: dict[str, Any] = dict(params)
    order: dict[str, tuple[str, str, int]] = {}
    for cs in colorsets:
        if isinstance(cs, EnumColors):
            members = cs.members
            for k, member in enumerate(members):
                constants.setdefault(member, member)
                order[member] = (members[(k + 1) % len(members)], members[k - 1], k)
    constants[ENUM_ORDER] = order
    return constants


def _annotations(annotations: Mapping[str, Any] | None,
                 owner: str) -> tuple[tuple[str, Any], ...]:
    out = []
    for k, v in (annotations or {}).items():
        if not isinstance(k, str):
            raise NetStructureError(f"{owner!r}: annotation keys must be text, got {k!r}")
        if not _plain_data(v):
            raise NetStructureError(f"{owner!r}: annotation {k!r} must be plain data "
                                    f"(text, number, bool or tuples), got {v!r}")
        out.append((k, v))
    return tuple(out)


def _plain_data(v: Any) -> bool:
    if isinstance(v, tuple):
        return all(_plain_data(x) for x in v)
    return v is None or isinstance(v, str | bool | int | float)


def _initial_marking(net: Net) -> Marking:
    counts = np.zeros(len(net.places), dtype=np.int64)
    colored: list[Multiset | None] = []
    for i, p in enumerate(net.places):
        if isinstance(p.initial, Multiset):
            counts[i] = p.initial.size
            colored.append(p.initial)
        else:
            counts[i] = p.initial
            colored.append(None)
    return Marking(net.place_names, counts, tuple(colored))


def _all_plain(net: Net) -> bool:
    return all(c.plain for c in net._compiled)
