"""petrikit: non-autonomous colored Petri nets.

Where to start:

- a net from a file: ``petrikit.io.load("net.pn")`` (the DSL, PNML, installed
  formats), or from text: ``petrikit.dsl.parse_net(...)``; from Python:
  :class:`NetBuilder`;
- the token game: :func:`fire`, :func:`enabled_transitions`, and :class:`Runner` for
  time and external events;
- analysis: ``petrikit.analysis.check(net)`` (every property at once) and
  ``petrikit.analysis.query(net, "EF p >= 2")``; ``petrikit.mcc.run(folder, ...)`` for
  the Model Checking Contest's folders;
- pictures: a net shows itself in a notebook; ``petrikit.view`` writes the page;
- task nets learned from demonstrations: ``petrikit.profiles.tpn.learn`` (the robot
  application: ``pip install 'petrikit[robot]'``);
- the command line: ``petrikit --help``; the guides are in the repository's docs/.

>>> from petrikit import NetBuilder, fire
>>> b = NetBuilder("tiny"); b.place("p", tokens=1); b.place("q"); b.transition("t")
>>> b.arc("p", "t"); b.arc("t", "q")
>>> fire(b.build(), b.build().initial_marking, "t").counts
array([0, 1])
"""

from importlib.metadata import PackageNotFoundError, version

from petrikit.core.petri import (
    BOOL,
    INT,
    REAL,
    STRING,
    UNIT,
    Arc,
    Binding,
    BoolColors,
    ColorSet,
    ConflictPolicy,
    EnumColors,
    Firing,
    IntColors,
    Marking,
    Multiset,
    Net,
    NetBuilder,
    Place,
    PriorityPolicy,
    ProductColors,
    RandomPolicy,
    RealColors,
    RunResult,
    StringColors,
    Transition,
    Trigger,
    bindings,
    characteristic_vector,
    compile_expression,
    enabled,
    enabled_transitions,
    fire,
    fire_sequence,
    fundamental_equation,
    is_enabled,
    parse_expression,
)
from petrikit.core.petri.runner import Runner
from petrikit.errors import (
    ColorError,
    EvaluationError,
    ExpressionError,
    ExpressionSyntaxError,
    MarkingError,
    NetStructureError,
    NotEnabledError,
    PetriError,
    RunnerError,
    TokenOverflowError,
    ZenoError,
)

try:
    __version__ = version("petrikit")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"

__all__ = [
    "BOOL",
    "INT",
    "REAL",
    "STRING",
    "UNIT",
    "Arc",
    "Binding",
    "BoolColors",
    "ColorError",
    "ColorSet",
    "ConflictPolicy",
    "EnumColors",
    "EvaluationError",
    "ExpressionError",
    "ExpressionSyntaxError",
    "Firing",
    "IntColors",
    "Marking",
    "MarkingError",
    "Multiset",
    "Net",
    "NetBuilder",
    "NetStructureError",
    "NotEnabledError",
    "PetriError",
    "Place",
    "PriorityPolicy",
    "ProductColors",
    "RandomPolicy",
    "RealColors",
    "RunResult",
    "Runner",
    "RunnerError",
    "StringColors",
    "TokenOverflowError",
    "Transition",
    "Trigger",
    "ZenoError",
    "__version__",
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
