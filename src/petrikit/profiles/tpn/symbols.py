"""The TPN profile's symbols; they are defined in :mod:`petrikit.symbols`, below both the
plugins and the profiles, and named here too for the profile's users."""

from petrikit.symbols import WAIT, Completion, ExecSymbol, StreamBundle, Symbol, end_event

__all__ = ["WAIT", "Completion", "ExecSymbol", "StreamBundle", "Symbol", "end_event"]
