"""The unfolding of a finite colored net, where the analyses look for it.

It lives in :mod:`petrikit.core.petri.unfolding`, since the runner plays finite
colored nets on it too (and the core may not import the analyses).
"""

from petrikit.core.petri.unfolding import (
    DEFAULT_MAX_TRANSITIONS,
    UnfoldError,
    Unfolding,
    finite_unfolding,
    resolve,
    unfold,
)

__all__ = ["DEFAULT_MAX_TRANSITIONS", "UnfoldError", "Unfolding", "finite_unfolding",
           "resolve", "unfold"]
