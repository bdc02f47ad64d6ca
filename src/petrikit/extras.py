"""The optional parts of petrikit, and the one way to ask for one.

``pip install petrikit`` is the Petri-net toolkit: the DSL, the engine, analysis,
plugins, PNML and the view.  What only the robot-learning application needs is an
extra, so that someone who writes and analyses nets does not install a physics engine::

    pip install 'petrikit[robot]'   # MuJoCo, DMPs, MIDI and CAN, plots: the keyboard demo
    pip install 'petrikit[cluster]' # Ray: state spaces explored on several machines

Code that needs an optional package imports it through :func:`require`, which names the
extra to install when the package is missing:

>>> require("math", extra="robot", purpose="arithmetic").__name__
'math'
>>> require("no_such_module_here", extra="robot", purpose="the keyboard demo")
Traceback (most recent call last):
  ...
petrikit.errors.MissingExtraError: the keyboard demo needs the 'no_such_module_here' package, \
which is not installed: install petrikit's 'robot' extra with pip install 'petrikit[robot]'
"""

from __future__ import annotations

import importlib
from types import ModuleType

from petrikit.errors import MissingExtraError

__all__ = ["EXTRAS", "require"]

#: Each extra and the importable modules it brings (the distributions are in
#: pyproject.toml's ``[project.optional-dependencies]``).
EXTRAS: dict[str, tuple[str, ...]] = {
    "robot": ("mujoco", "movement_primitives", "matplotlib", "mido", "can"),
    "midi": ("rtmidi",),
    "ros": ("rosbags",),
    "cluster": ("ray",),
}


def require(module: str, *, extra: str, purpose: str) -> ModuleType:
    """Import ``module``, or raise :class:`~petrikit.errors.MissingExtraError` saying
    that ``purpose`` needs it and which extra of petrikit brings it.

    A module that is installed but fails to load (a native library missing, say) is
    reported the same way, with the reason, so that the fix is in the message.
    """
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as err:
        if err.name is not None and module.split(".")[0] != err.name.split(".")[0]:
            raise   # the module is there, one of its own imports is not: a real bug
        raise MissingExtraError(
            f"{purpose} needs the {module.split('.')[0]!r} package, which is not installed: "
            f"install petrikit's {extra!r} extra with pip install 'petrikit[{extra}]'",
            module=module, extra=extra) from None
    except (ImportError, OSError) as err:   # installed, but its native library fails
        raise MissingExtraError(
            f"{purpose} needs the {module.split('.')[0]!r} package, which could not be "
            f"loaded ({type(err).__name__}: {err}); reinstall it with "
            f"pip install --force-reinstall 'petrikit[{extra}]'",
            module=module, extra=extra) from None
