"""Where lark may keep its grammar analysis between runs.

Building the LALR tables of the DSL and expression grammars costs about a third of
a second, more than many commands take otherwise.  lark can store them (its
``cache`` option, keyed by a hash of the grammar and the options, so a stale
file is never used); petrikit keeps them in the user's own cache directory,
never in a shared temporary one, and does without where that is not writable.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
from typing import Any

from lark import Lark


def cache_file(tag: str, grammar: str) -> str | bool:
    """A cache path for lark's ``cache=`` option, or False to build afresh."""
    if os.environ.get("PETRIKIT_NO_CACHE"):
        return False
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = pathlib.Path(base) / "petrikit"
    try:
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    except OSError:
        return False
    if not os.access(folder, os.W_OK):
        return False
    digest = hashlib.sha256(grammar.encode()).hexdigest()[:16]
    return str(folder / f"lark-{tag}-{digest}.cache")


def cached_lalr(grammar: str, tag: str, **options: Any) -> Lark:
    """An LALR parser for ``grammar`` whose tables come from the cache when they can."""
    return Lark(grammar, parser="lalr", cache=cache_file(tag, grammar), **options)
