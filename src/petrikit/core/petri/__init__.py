"""The colored, timed, synchronized Petri-net engine.

Nets (:mod:`.net`), color sets (:mod:`.colors`), expressions (:mod:`.expr`),
markings (:mod:`.marking`), firing (:mod:`.semantics`) and non-autonomous
execution (:mod:`.runner`, with :mod:`.timed` and :mod:`.sync`).
"""

from petrikit.core.petri.colors import (
    BOOL,
    INT,
    REAL,
    STRING,
    UNIT,
    BoolColors,
    ColorSet,
    EnumColors,
    IntColors,
    Multiset,
    ProductColors,
    RealColors,
    StringColors,
)
from petrikit.core.petri.expr import compile_expression, parse_expression
from petrikit.core.petri.marking import Marking
from petrikit.core.petri.net import Arc, Net, NetBuilder, Place, Transition, Trigger
from petrikit.core.petri.runner import (
    ConflictPolicy,
    Firing,
    PriorityPolicy,
    RandomPolicy,
    Runner,
    RunResult,
)
from petrikit.core.petri.semantics import (
    Binding,
    bindings,
    characteristic_vector,
    enabled,
    enabled_transitions,
    fire,
    fire_sequence,
    fundamental_equation,
    is_enabled,
)

__all__ = [
    "BOOL",
    "INT",
    "REAL",
    "STRING",
    "UNIT",
    "Arc",
    "Binding",
    "BoolColors",
    "ColorSet",
    "ConflictPolicy",
    "EnumColors",
    "Firing",
    "IntColors",
    "Marking",
    "Multiset",
    "Net",
    "NetBuilder",
    "Place",
    "PriorityPolicy",
    "ProductColors",
    "RandomPolicy",
    "RealColors",
    "RunResult",
    "Runner",
    "StringColors",
    "Transition",
    "Trigger",
    "bindings",
    "characteristic_vector",
    "compile_expression",
    "enabled",
    "enabled_transitions",
    "fire",
    "fire_sequence",
    "fundamental_equation",
    "is_enabled",
    "parse_expression",
]
