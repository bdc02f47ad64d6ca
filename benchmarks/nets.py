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


def colored_philosophers(n: int) -> str:
    """``examples/philosophers.pn`` as a colored net over ``P = enum {p1 .. pN}`` (DSL
    text): one place per role holding the philosophers in it, one transition per move,
    the right fork ``succ(x)``.  Its unfolding is the hand-written P/T net, place for
    place and transition for transition."""
    members = ", ".join(f"p{i}" for i in range(1, n + 1))
    everyone = " ++ ".join(f"p{i}" for i in range(1, n + 1))
    return f"""net colored_philosophers
colorset P = enum {{ {members} }}
place think : P = {everyone}
place fork : P = {everyone}
place has_left : P
place has_right : P
place eat : P
transition left_first : think(x) + fork(x) -> has_left(x)
transition right_first : think(x) + fork(succ(x)) -> has_right(x)
transition then_right : has_left(x) + fork(succ(x)) -> eat(x)
transition then_left : has_right(x) + fork(x) -> eat(x)
transition put_down : eat(x) -> think(x) + fork(x ++ succ(x))
"""


def colored_grid(n: int) -> str:
    """Two places over ``int 1..n`` and a transition taking one token of each into the
    pair place, for ``x != y``: n * (n - 1) bindings, the unfolding-rate case."""
    return f"""net grid
colorset L = int 1..{n}
colorset LL = L * L
place p : L = 1
place q : L = 2
place r : LL
transition t when x != y : p(x) + q(y) -> r((x, y))
"""


def token_walk(places: int = 2421, transitions: int = 4200, reachable: int = 2201,
               seed: int = 0) -> Net:
    """One token walking a random strongly connected graph: ``places`` places of which
    ``reachable`` can be marked, ``transitions`` moves; ``reachable`` states.  The shape
    of issue 24's held-out case (thousands of places and transitions, a tiny space)."""
    import random

    rng = random.Random(seed)
    b = NetBuilder(f"walk_{places}_{transitions}")
    for i in range(places):
        b.place(f"p{i}", tokens=1 if i == 0 else 0)
    moves = [(i, (i + 1) % reachable) for i in range(reachable)]      # a cycle through all
    while len(moves) < transitions:
        moves.append((rng.randrange(places), rng.randrange(reachable)))
    for k, (a, c) in enumerate(moves):
        b.transition(f"t{k}")
        b.arc(f"p{a}", f"t{k}")
        b.arc(f"t{k}", f"p{c}")
    return b.build()
