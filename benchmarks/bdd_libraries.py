"""The two BDD libraries the symbolic engine was weighed against, on the same job:
the reachable markings of Kanban(N) by chaining (each transition's image applied to a
fixpoint in turn), places binary-encoded, current and next bits interleaved, each
transition's relation over the places it touches only.  Prints states, seconds, nodes.

    pip install dd oxidd        # neither is a petrikit dependency
    python benchmarks/bdd_libraries.py dd 10
    python benchmarks/bdd_libraries.py oxidd 10
    petrikit reach examples/kanban.pn --symbolic -D N=10          # the same, on petrikit's

dd is CUDD 3 through Cython (``dd.cudd``); oxidd 0.13 is Rust (``oxidd.bdd``).
"""

from __future__ import annotations

import sys
import time

sys.path.insert(0, "benchmarks")
from nets import kanban

from petrikit.analysis.symbolic import touched


def _bits(n: int) -> int:
    return max(1, n.bit_length())


def with_dd(n: int) -> tuple[int, float, int]:
    from dd.cudd import BDD

    net = kanban(n)
    width = _bits(n)
    bdd = BDD()
    names = []
    for p in range(len(net.places)):
        for b in range(width):
            names += [f"x{p}_{b}", f"y{p}_{b}"]
    bdd.declare(*names)

    def value(prefix: str, p: int, v: int):
        u = bdd.true
        for b in range(width):
            lit = bdd.var(f"{prefix}{p}_{b}")
            u &= lit if (v >> b) & 1 else ~lit
        return u

    started = time.perf_counter()
    relations = []
    for entry in touched(net):
        rel = bdd.true
        for p, (pre, post, _inh) in entry.items():
            part = bdd.false
            for i in range(pre, n + 1):
                j = i - pre + post
                if j <= n:
                    part |= value("x", p, i) & value("y", p, j)
            rel &= part
        cur = [f"x{p}_{b}" for p in entry for b in range(width)]
        rename = {f"y{p}_{b}": f"x{p}_{b}" for p in entry for b in range(width)}
        relations.append((rel, cur, rename))
    m0 = net.initial_marking.counts.tolist()
    reach = bdd.true
    for p, v in enumerate(m0):
        reach &= value("x", p, int(v))
    changed = True
    while changed:
        changed = False
        for rel, cur, rename in relations:
            while True:
                step = bdd.let(rename, bdd.exist(cur, reach & rel))
                more = reach | step
                if more == reach:
                    break
                reach, changed = more, True
    states = int(bdd.count(reach, nvars=len(net.places) * width * 2) // 2 ** (len(net.places) * width))
    return states, time.perf_counter() - started, len(reach)


def with_oxidd(n: int) -> tuple[int, float, int]:
    import oxidd.bdd as ob

    net = kanban(n)
    width = _bits(n)
    manager = ob.BDDManager(1 << 24, 1 << 22, 1)
    n_p = len(net.places)
    x = [[None] * width for _ in range(n_p)]
    y = [[None] * width for _ in range(n_p)]
    for p in range(n_p):
        for b in range(width):
            x[p][b] = manager.var(manager.add_vars(1).start)
            y[p][b] = manager.var(manager.add_vars(1).start)

    def value(bits, v: int):
        u = manager.true()
        for b in range(width):
            u = u & (bits[b] if (v >> b) & 1 else ~bits[b])
        return u

    started = time.perf_counter()
    relations = []
    for entry in touched(net):
        rel = manager.true()
        for p, (pre, post, _inh) in entry.items():
            part = manager.false()
            for i in range(pre, n + 1):
                j = i - pre + post
                if j <= n:
                    part = part | (value(x[p], i) & value(y[p], j))
            rel = rel & part
        cube = manager.true()
        for p in entry:
            for b in range(width):
                cube = cube & x[p][b]
        sub = ob.BDDSubstitution([(y[p][b].node_var(), x[p][b]) for p in entry
                                  for b in range(width)]) \
            if hasattr(ob, "BDDSubstitution") else None
        relations.append((rel, cube, sub))
    reach = manager.true()
    for p, v in enumerate(net.initial_marking.counts.tolist()):
        reach = reach & value(x[p], int(v))
    changed = True
    while changed:
        changed = False
        for rel, cube, sub in relations:
            while True:
                step = (reach & rel).exists(cube).substitute(sub)
                more = reach | step
                if more == reach:
                    break
                reach, changed = more, True
    total = n_p * width * 2
    states = int(reach.sat_count(total)) // 2 ** (n_p * width)
    return states, time.perf_counter() - started, reach.node_count()


if __name__ == "__main__":
    run = {"dd": with_dd, "oxidd": with_oxidd}[sys.argv[1]]
    states, seconds, nodes = run(int(sys.argv[2]))
    print(f"{sys.argv[1]}: Kanban({sys.argv[2]}): {states:,} states in {seconds:.2f} s, "
          f"{nodes:,} nodes in the reachable set")
