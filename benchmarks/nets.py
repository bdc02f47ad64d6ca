"""Nets shared by the benchmarks: Kanban(N) and the 1,000-place ring."""

from __future__ import annotations

from petrikit import Net, NetBuilder


def kanban(n: int) -> Net:
    """Ciardo and Tilgner's Kanban system: 16 places, 16 transitions, N cards per station."""
    b = NetBuilder(f"kanban_{n}")
    for i in range(1, 5):
        b.place(f"Pm{i}")
        b.place(f"Pback{i}")
        b.place(f"Pkan{i}", tokens=n)
        b.place(f"Pout{i}")
    b.transition("tin1")
    b.arc("Pkan1", "tin1")
    b.arc("tin1", "Pm1")
    for i in range(1, 5):
        for t in (f"tredo{i}", f"tok{i}", f"tback{i}"):
            b.transition(t)
        b.arc(f"Pm{i}", f"tredo{i}")
        b.arc(f"tredo{i}", f"Pback{i}")
        b.arc(f"Pm{i}", f"tok{i}")
        b.arc(f"tok{i}", f"Pout{i}")
        b.arc(f"Pback{i}", f"tback{i}")
        b.arc(f"tback{i}", f"Pm{i}")
    b.transition("tsynch1_23")
    for p in ("Pout1", "Pkan2", "Pkan3"):
        b.arc(p, "tsynch1_23")
    for p in ("Pkan1", "Pm2", "Pm3"):
        b.arc("tsynch1_23", p)
    b.transition("tsynch4_23")
    for p in ("Pout2", "Pout3", "Pkan4"):
        b.arc(p, "tsynch4_23")
    for p in ("Pkan2", "Pkan3", "Pm4"):
        b.arc("tsynch4_23", p)
    b.transition("tout4")
    b.arc("Pout4", "tout4")
    b.arc("tout4", "Pkan4")
    return b.build()


def ring(n: int = 1000) -> Net:
    """t_i: p_i + p_(i+3) -> p_(i+1) + p_(i+4) (indices mod n), a token in every third place."""
    b = NetBuilder(f"ring_{n}")
    for i in range(n):
        b.place(f"p{i}", tokens=1 if i % 3 == 0 else 0)
    for i in range(n):
        b.transition(f"t{i}")
        b.arc(f"p{i}", f"t{i}")
        b.arc(f"p{(i + 3) % n}", f"t{i}")
        b.arc(f"t{i}", f"p{(i + 1) % n}")
        b.arc(f"t{i}", f"p{(i + 4) % n}")
    return b.build()
