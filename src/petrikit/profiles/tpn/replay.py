"""A TPN run, as ``petrikit play --json`` wrote it, replayed through the TPN controller:
every symbol completes when the run says it did, and at each firing the marking the
controller had is kept.  ``petrikit view task.pn --run run.jsonl`` shows it.

>>> from petrikit.plugins.executors.sim import SimExecutor
>>> from petrikit.profiles.tpn.controller import TPNController
>>> from petrikit.profiles.tpn.learn import learn
>>> from petrikit.worlds.scripted import perform
>>> net = learn(perform({"arm": [("move", 1.0, 0.5), ("wait", 0.4), ("move", 0.0, 0.5)]},
...                     seed=1))
>>> played = TPNController(net, SimExecutor()).run()
>>> replayed = replay_run(net, [d.to_dict() for d in played.dispatched])
>>> [round(f[0], 3) for f in replayed["frames"]][:3], replayed["components"]
([0.0, 0.0, 0.505], ['arm'])
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

from petrikit.core.petri.net import Net
from petrikit.errors import PetriError, RunError
from petrikit.plugins.interfaces import Executor

__all__ = ["RunError", "read_run", "replay_run"]


class _Replay(Executor):
    """Completes each symbol when the recorded run says it did."""

    def __init__(self, ends: Mapping[int, tuple[str, float | None]]) -> None:
        super().__init__()
        self.ends = ends

    def _start(self, symbol: Any) -> None:
        status, end = self.ends.get(symbol.id, ("hang", None))
        if status == "done" and end is not None:
            self._done(symbol, at=end)
        elif status in ("failed", "timeout") and end is not None:
            self._failed(symbol, f"{status} in the recorded run", at=end)


def replay_run(net: Net, run: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """``components``, ``symbols`` (as recorded), ``frames`` (time, marking) and
    ``end`` of a recorded run on ``net``.

    Raises
    ------
    RunError
        No symbols in the run, or symbols the net does not make in that order.
    """
    from petrikit.profiles.tpn.controller import TPNController

    symbols = [r for r in run if "id" in r]
    if not symbols:
        raise RunError("the run has no execution symbols (write it with petrikit play "
                       "--json)")
    try:
        ends = {int(r["id"]): (str(r.get("status", "done")),
                               None if r.get("end") is None else float(r["end"]))
                for r in symbols}
        recorded = [(str(r["component"]), str(r["primitive"]), str(r["place"]))
                    for r in symbols]
    except (KeyError, TypeError, ValueError) as err:
        raise RunError(f"a symbol of the run lacks a field or has a bad one: {err}") from None
    try:
        controller = TPNController(net, _Replay(ends))
    except PetriError as err:
        raise RunError(f"the run cannot be replayed on this net: {err}") from None
    frames: list[tuple[float, Any]] = [(0.0, controller.runner.marking)]
    controller.runner.observe(lambda f: frames.append((round(f.time, 9), f.marking)))
    last = max([0.0, *(e for _, e in ends.values() if e is not None)])
    report = controller.run(until=last + 1.0)
    replayed = [(d.symbol.component, d.symbol.primitive, d.place) for d in report.dispatched]
    if replayed[:len(recorded)] != recorded:
        raise RunError("the run does not fit this net, it was played on another one (the "
                       f"run starts {recorded[:2]}, this net {replayed[:2]})")
    return {"components": list(dict.fromkeys(c for c, _, _ in recorded)),
            "symbols": [{k: r.get(k) for k in ("id", "component", "primitive", "place",
                                               "start", "end", "status", "goal")}
                        for r in symbols],
            "frames": frames, "end": max(last, frames[-1][0])}


def read_run(path: str | pathlib.Path) -> list[dict[str, Any]]:
    """The JSON lines of ``petrikit play --json``."""
    from petrikit.schema.jsonin import json_lines

    out = []
    for k, record in json_lines(path, what="run file", error=RunError):
        if not isinstance(record, dict):
            raise RunError(f"{path}:{k}: a line of petrikit play --json is an object")
        out.append(record)
    return out
