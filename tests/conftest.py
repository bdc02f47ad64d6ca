from __future__ import annotations

import pytest
from hypothesis import settings

from petrikit import EnumColors, Net, NetBuilder

# no per-example deadlines: a loaded CI machine must not turn slowness into failures
settings.register_profile("petrikit", deadline=None, print_blob=True)
settings.load_profile("petrikit")


def build_fig3_3() -> Net:
    """Figure 3.3 of the thesis, with W- and W+ exactly as printed in section 3.1.2."""
    b = NetBuilder("fig3_3")
    b.place("P0", tokens=1)
    for name in ("P1", "P2", "P3", "P4"):
        b.place(name)
    for name in ("T0", "T1", "T2", "T3"):
        b.transition(name)
    b.arc("P0", "T0")
    b.arc("T0", "P1")
    b.arc("T0", "P3", weight=2)
    b.arc("P1", "T1")
    b.arc("T1", "P2")
    b.arc("P3", "T2")
    b.arc("T2", "P4")
    b.arc("P2", "T3")
    b.arc("P3", "T3")
    b.arc("P4", "T3")
    b.arc("T3", "P0")
    return b.build()


def build_fig3_5() -> Net:
    """Figure 3.5: colors {b, r, g}; T0 takes x from P0 and 2'y from P1, puts
    two red tokens in P2 if x is green, else one green token."""
    b = NetBuilder("fig3_5")
    b.colorset("C", EnumColors("C", ("b", "r", "g")))
    # x can bind to b, g or r; y only to b or r (two of each, one g)
    b.place("P0", color="C", tokens=["b", "r", "g"])
    b.place("P1", color="C", tokens=["b", "b", "r", "r", "g"])
    b.place("P2", color="C")
    b.transition("T0")
    b.arc("P0", "T0", inscription="x")
    b.arc("P1", "T0", weight=2, inscription="y")
    b.arc("T0", "P2", inscription="if x == g then 2'r else 1'g")
    return b.build()


def build_choice() -> Net:
    """One token in p, two transitions that want it: ta (defined first) and tz."""
    b = NetBuilder("c")
    b.place("p", tokens=1)
    b.place("a")
    b.place("z")
    b.transition("ta")
    b.transition("tz")
    b.arc("p", "ta")
    b.arc("ta", "a")
    b.arc("p", "tz")
    b.arc("tz", "z")
    return b.build()


@pytest.fixture
def fig3_3() -> Net:
    return build_fig3_3()


@pytest.fixture
def fig3_5() -> Net:
    return build_fig3_5()
