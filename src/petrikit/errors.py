"""The petrikit exception tree.

Every error petrikit raises about what it was given (a net, a file, a formula, a
demonstration, a plugin, a budget spent) is a :class:`PetriError`, so a caller can
catch "anything from petrikit" in one clause.  Where a built-in exception has the same
meaning it is mixed in, so ``except ValueError`` keeps working.  A Python call with an
argument of the wrong type or out of its range (``Budget(timeout=-1)``) raises
``TypeError`` or ``ValueError``, as Python's own functions do, and pydantic models at
the edges raise pydantic's ``ValidationError``::

    PetriError
     +-- NetStructureError(PetriError, ValueError)    a net that cannot be built
     +-- ColorError(PetriError, ValueError)           a token outside its color set
     +-- ExpressionError(PetriError)                  inscriptions, guards, delays
     |    +-- ExpressionSyntaxError(ExpressionError, ValueError)
     |    +-- EvaluationError(ExpressionError)        failed while firing
     +-- MarkingError(PetriError, ValueError)         a marking that does not fit its net
     |    +-- TokenOverflowError(MarkingError)        a count past 2**63 - 1
     +-- NotEnabledError(PetriError)                  firing a transition that may not fire
     +-- RunnerError(PetriError)                      the non-autonomous runner
     |    +-- ZenoError(RunnerError)                  endless firing at one instant
     +-- UnboundedError(PetriError)
     +-- DSLError(PetriError)                        file:line:column: message
     |    +-- DSLSyntaxError(DSLError)
     +-- InterchangeError(PetriError, ValueError)    PNML and other files
     |    +-- JSONInputError(InterchangeError)       a JSON text petrikit does not read
     +-- MissingFileError(PetriError, FileNotFoundError)   a file to read is not there
     +-- MissingExtraError(PetriError, ImportError)  an optional part not installed
     +-- PluginError(PetriError)
     |    +-- DuplicatePluginError(PluginError)
     |    +-- UnknownPluginError(PluginError, LookupError)
     +-- PrimitiveError(PetriError, ValueError)    a movement primitive that cannot be made
     +-- WorldError(PetriError)                    a simulated world gone wrong
     +-- UnfoldError(PetriError)                   a colored net that cannot be unfolded
     +-- AnalysisError(PetriError)                 an analysis this net cannot have
     +-- CoverabilityError(PetriError)             coverability of a colored net
     +-- BudgetExhausted(PetriError)               time, memory or states spent
     +-- QueryError(PetriError, ValueError)        a query that cannot be read
     |    +-- TemporalError(QueryError)            a formula outside CTL and LTL
     +-- PropertyError(PetriError, ValueError)     an MCC property file
     |    +-- UnsupportedProperty(PropertyError)   outside what petrikit answers
     +-- MCCError(PetriError)                      an MCC folder or examination
     +-- SymbolError(PetriError, ValueError)       a symbol or a stream that cannot be
     +-- TPNError(PetriError)                      a task net that cannot be built
     +-- MergeError(PetriError)                    demonstrations that do not merge
     +-- ObserveError(PetriError, ValueError)      an observation rule
     +-- RunError(PetriError, ValueError)          a recorded run
     +-- ViewError(PetriError, ValueError)         what petrikit view cannot show

Each is raised where its module says (``UnfoldError`` by the unfolding, ``QueryError``
by the query parser ...) and may be imported from there too; they live here so that
the whole tree reads in one place.

The core never prints and never exits; the command line turns these into
one-line messages and exit codes.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "AnalysisError",
    "BudgetExhausted",
    "ColorError",
    "CoverabilityError",
    "DSLError",
    "DSLSyntaxError",
    "DuplicatePluginError",
    "EvaluationError",
    "ExpressionError",
    "ExpressionSyntaxError",
    "InterchangeError",
    "JSONInputError",
    "MCCError",
    "MarkingError",
    "MergeError",
    "MissingExtraError",
    "MissingFileError",
    "NetStructureError",
    "NotEnabledError",
    "ObserveError",
    "PetriError",
    "PluginError",
    "PrimitiveError",
    "PropertyError",
    "QueryError",
    "RunError",
    "RunnerError",
    "SymbolError",
    "TPNError",
    "TemporalError",
    "TokenOverflowError",
    "UnboundedError",
    "UnfoldError",
    "UnknownPluginError",
    "UnsupportedProperty",
    "ViewError",
    "WorldError",
    "ZenoError",
]


class PetriError(Exception):
    """Root of every error petrikit raises on purpose."""


class NetStructureError(PetriError, ValueError):
    """A net cannot be built: duplicate or unknown names, bad arcs or weights.

    ``element`` names the place or transition at fault, when there is one.
    """

    def __init__(self, message: str, *, element: str | None = None) -> None:
        super().__init__(message)
        self.element = element


class ColorError(PetriError, ValueError):
    """A token value is not a member of its place's color set."""


class ExpressionError(PetriError):
    """Something is wrong with an inscription, a guard or a delay."""


class ExpressionSyntaxError(ExpressionError, ValueError):
    """An expression does not parse; ``line`` and ``column`` are 1-based."""

    def __init__(self, message: str, *, text: str = "", line: int = 0, column: int = 0) -> None:
        super().__init__(message)
        self.text = text
        self.line = line
        self.column = column


class EvaluationError(ExpressionError):
    """An expression failed while a transition was checked or fired."""


class MarkingError(PetriError, ValueError):
    """A marking does not fit its net (wrong size, negative counts, unknown place)."""


class TokenOverflowError(MarkingError):
    """A place would hold more than 2**63 - 1 tokens, the most an ``int64`` count holds.

    Every path raises it, the C kernels and the Python fallbacks alike: a count is
    exact or refused, never wrapped.
    """


class NotEnabledError(PetriError):
    """A transition was fired in a marking (or with a binding) that does not enable it."""


class RunnerError(PetriError):
    """Misuse of the runner: time going backwards, unknown events."""


class ZenoError(RunnerError):
    """Transitions kept firing at one instant past the runner's limit."""


class UnboundedError(PetriError):
    """An operation needs a bounded net and the net is not."""


class DSLError(PetriError):
    """A DSL text says something impossible; it knows where.

    ``str(err)`` is ``file.pn:12:7: message``, then the source line and a
    caret under the column, when the position is known.
    """

    def __init__(self, message: str, *, filename: str | None = None, line: int = 0,
                 column: int = 0, source: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.filename = filename
        self.line = line
        self.column = column
        self.source_line = ""
        if source is not None and line > 0:
            lines = source.splitlines()
            if line <= len(lines):
                self.source_line = lines[line - 1]

    def located(self, *, filename: str | None = None, source: str | None = None) -> DSLError:
        """The same error with the file name (and, from ``source``, the line) filled in."""
        err = type(self)(self.message, filename=filename or self.filename, line=self.line,
                         column=self.column, source=source)
        err.source_line = err.source_line or self.source_line
        return err

    def __str__(self) -> str:
        if not self.filename and not self.line:
            return self.message
        where = self.filename or "<text>"
        if self.line:
            head = f"{where}:{self.line}:{self.column}: {self.message}"
        else:
            head = f"{where}: {self.message}"
        if self.source_line:
            caret = " " * (max(self.column, 1) - 1) + "^"
            return f"{head}\n    {self.source_line}\n    {caret}"
        return head


class DSLSyntaxError(DSLError):
    """A DSL text does not parse."""


class InterchangeError(PetriError, ValueError):
    """A PNML, DOT or other interchange file cannot be read or written."""


class JSONInputError(InterchangeError):
    """A text that is not JSON petrikit reads (too deep, NaN, not JSON at all); the
    message says why (:func:`petrikit.schema.jsonin.loads_json`)."""


class MissingFileError(PetriError, FileNotFoundError):
    """A file petrikit was asked to read does not exist.

    It is a :class:`FileNotFoundError` too (``errno``, ``filename``), so callers catch
    it as they would any missing file.
    """

    def __init__(self, path: object, what: str = "file") -> None:
        import errno

        super().__init__(errno.ENOENT, "No such file or directory", str(path))
        self.what = what

    def __str__(self) -> str:
        return f"no such {self.what}: {self.filename}"


class MissingExtraError(PetriError, ImportError):
    """An optional part of petrikit is not installed; the message names the extra that
    brings it (``pip install 'petrikit[robot]'``), ``extra`` and ``module`` say it to
    programs (:func:`petrikit.extras.require`)."""

    def __init__(self, message: str, *, module: str, extra: str) -> None:
        super().__init__(message, name=module)
        self.module = module
        self.extra = extra


class PluginError(PetriError):
    """A plugin cannot be loaded or used."""


class DuplicatePluginError(PluginError):
    """Two plugins offer the same name."""


class UnknownPluginError(PluginError, LookupError):
    """No plugin has the requested name."""


class PrimitiveError(PetriError, ValueError):
    """A movement primitive (DMP) cannot be learned or run: too few samples, a stored
    shape that is malformed, a duration that is not positive."""


class WorldError(PetriError):
    """A simulated world cannot be made or has gone wrong: its physics engine is
    missing, or the simulation became unstable (the message names the component and
    the time; what was recorded until then is kept in ``events`` and ``samples``)."""

    def __init__(self, message: str, *, events: list[Any] | None = None,
                 samples: list[Any] | None = None) -> None:
        super().__init__(message)
        self.events = list(events or [])
        self.samples = list(samples or [])


class UnfoldError(PetriError):
    """A colored net cannot be unfolded: an infinite color set, event fields, a binding
    that produces a token outside its color set, or more transitions than allowed."""


class AnalysisError(PetriError):
    """An analysis cannot be carried out on this net (or within its limits)."""


class CoverabilityError(PetriError):
    """The coverability construction needs a place/transition net."""


class BudgetExhausted(PetriError):
    """A method ran out of its budget (time, memory, states) or was cancelled."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class QueryError(PetriError, ValueError):
    """A query is malformed or names something the net does not have."""


class TemporalError(QueryError):
    """A formula outside CTL and LTL (a CTL* formula, say); the message says why."""


class PropertyError(PetriError, ValueError):
    """A property file is malformed, hostile, or names what the net does not have."""


class UnsupportedProperty(PropertyError):
    """A well-formed property outside the fragment petrikit answers (CTL, LTL, ...)."""


class MCCError(PetriError):
    """An MCC directory or examination that cannot be used (missing model, bad name)."""


class SymbolError(PetriError, ValueError):
    """A symbol that cannot be (it ends before it starts), or a stream of symbols out of
    temporal order or holding another component's symbol."""


class TPNError(PetriError):
    """A task Petri net cannot be built from these streams."""


class MergeError(PetriError):
    """Several demonstrations cannot be merged into one task net."""


class ObserveError(PetriError, ValueError):
    """An observation or loop-exit rule that is malformed or does not fit the net."""


class RunError(PetriError, ValueError):
    """A recorded run that cannot be read, or does not fit the net."""


class ViewError(PetriError, ValueError):
    """A trace or a run that does not fit the net, or a file that is not one."""
