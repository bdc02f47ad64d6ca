"""The mixing plant of the thesis's Figure 3.4, as a timed, synchronized colored net.

A mixer stirs one tank while a heater warms another.  The temperature
sensor reports readings as ``reading(celsius)`` events; the transition
``drain`` is synchronized on them and guarded by ``celsius >= target``, so
only a hot enough reading switches heater and mixer off and opens both
valves.  Draining takes a delay that depends on the batch's volume (a real
token color), and the next batch starts after a pause.

>>> from petrikit import Runner
>>> r = Runner(plant_net())
>>> for t, name, payload in PLANT_EVENTS:
...     _ = r.signal(name, at=t, **payload)
>>> [f.transition for f in r.advance_to(30.0)]
['start', 'drain', 'drained', 'start']
"""

from __future__ import annotations

from typing import Any

from petrikit.core.petri.net import Net, NetBuilder

__all__ = ["PLANT_EVENTS", "plant_net"]

# (time in seconds, event, payload): a reading too cold, then one hot enough.
PLANT_EVENTS: tuple[tuple[float, str, dict[str, Any]], ...] = (
    (4.0, "reading", {"celsius": 71.5}),
    (9.0, "reading", {"celsius": 82.0}),
)


def plant_net(target: float = 80.0) -> Net:
    """Build the plant net; ``target`` is the temperature that ends heating."""
    b = NetBuilder("mixing_plant", params={"target": target, "pause": 3.0})
    b.place("idle", tokens=1)
    b.place("batches", color="real", tokens=[120.0, 80.0])   # litres per batch
    b.place("mixing", color="real")
    b.place("heating")
    b.place("valves_open", color="real")
    b.place("done", color="real")
    b.transition("start", after="pause")
    b.arc("idle", "start")
    b.arc("batches", "start", inscription="v")
    b.arc("start", "mixing", inscription="v")
    b.arc("start", "heating")
    b.transition("drain", on="reading", fields=("celsius",), guard="celsius >= target")
    b.arc("mixing", "drain", inscription="v")
    b.arc("heating", "drain")
    b.arc("drain", "valves_open", inscription="v")
    b.transition("drained", after="v / 10")          # 10 litres per second
    b.arc("valves_open", "drained", inscription="v")
    b.arc("drained", "done", inscription="v")
    b.arc("drained", "idle")
    return b.build()
