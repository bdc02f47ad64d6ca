"""The optional C kernels: which are there, why one is missing, and the fallback switch.

petrikit has two kernels, built by ``setup.py`` where a C compiler is found: the token
game (``petrikit.core.petri._tokengame``) and the state-space explorer
(``petrikit.analysis._statespace``).  Without them the same algorithms run in Python,
with the same results, 100 to 440 times slower.  A missing kernel is never silent: the
first use warns once (:class:`KernelWarning`), naming the cause and the fix, and
``petrikit --version`` lists the engines.  ``PETRIKIT_NO_KERNEL=1`` forces the
fallback (to compare engines, or to test without them), and then nothing is warned.
"""

from __future__ import annotations

import importlib
import os
import warnings
from types import ModuleType

__all__ = ["KERNELS", "NO_KERNEL", "KernelWarning", "engines", "load", "warn_missing"]

NO_KERNEL = "PETRIKIT_NO_KERNEL"

KERNELS = {"token game": "petrikit.core.petri._tokengame",
           "state space": "petrikit.analysis._statespace"}

_why: dict[str, str] = {}
_warned: set[str] = set()


class KernelWarning(RuntimeWarning):
    """A C kernel is missing, so petrikit runs its Python fallback (much slower)."""


def forced_off() -> bool:
    return os.environ.get(NO_KERNEL, "") not in ("", "0")


def load(what: str) -> ModuleType | None:
    """The kernel ``what`` (a key of :data:`KERNELS`), or None to use the fallback."""
    if forced_off():
        _why[what] = f"{NO_KERNEL} is set"
        return None
    try:
        return importlib.import_module(KERNELS[what])
    except ImportError as err:
        _why[what] = f"{type(err).__name__}: {err}"
        return None


def warn_missing(what: str) -> None:
    """Warn once that ``what`` runs in Python, unless the user asked for that."""
    if what in _warned or forced_off():
        return
    _warned.add(what)
    warnings.warn(
        f"petrikit's C kernel for the {what} is not built ({_why.get(what, 'not found')}), "
        f"so it runs in Python, 100 to 440 times slower. Install a C compiler (e.g. "
        "apt-get install build-essential) and reinstall petrikit with "
        "'python -m pip install --force-reinstall --no-binary petrikit petrikit' (or "
        "'pip install -e .' in a checkout), or install a wheel built for your platform; "
        f"set {NO_KERNEL}=1 to choose the Python engine on purpose.",
        KernelWarning, stacklevel=3)


def engines() -> dict[str, str]:
    """Each kernel and the engine that runs it: ``"C"`` or ``"Python (<why>)"``."""
    out = {}
    for what in KERNELS:
        out[what] = "C" if load(what) is not None else f"Python ({_why.get(what, '?')})"
    return out
