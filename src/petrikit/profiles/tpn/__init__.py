"""The task Petri net profile (thesis chapter 4)."""

from petrikit.symbols import WAIT, ExecSymbol, StreamBundle, Symbol

__all__ = ["WAIT", "ExecSymbol", "StreamBundle", "Symbol"]
