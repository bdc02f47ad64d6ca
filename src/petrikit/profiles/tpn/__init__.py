"""The task Petri net profile (thesis chapter 4)."""

from petrikit.profiles.tpn.symbols import ExecSymbol, Symbol

__all__ = ["ExecSymbol", "Symbol"]
