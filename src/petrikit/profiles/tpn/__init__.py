"""The task Petri net profile (thesis chapter 4)."""

from petrikit.profiles.tpn.symbols import WAIT, ExecSymbol, StreamBundle, Symbol

__all__ = ["WAIT", "ExecSymbol", "StreamBundle", "Symbol"]
