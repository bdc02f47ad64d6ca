"""Deadlock freedom by siphons and traps: never claimed for a net that can deadlock."""

from __future__ import annotations

import glob
import pathlib

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from petrikit import NetBuilder
from petrikit.analysis.budget import Budget
from petrikit.analysis.query.solve import Solver
from petrikit.analysis.siphons import applies, deadlock_free, largest_trap
from petrikit.core.petri.formula import Deadlock, Query
from petrikit.core.petri.matrices import steps
from petrikit.dsl import parse_net
from petrikit.io.pnml import load_pnml

DATA = pathlib.Path(__file__).parent / "data" / "mcc"


@st.composite
def ordinary_nets(draw):
    n_p, n_t = draw(st.integers(1, 5)), draw(st.integers(1, 5))
    b = NetBuilder("ordinary")
    for p in range(n_p):
        b.place(f"p{p}", tokens=draw(st.integers(0, 2)))
    for t in range(n_t):
        b.transition(f"t{t}")
        for p in sorted(draw(st.sets(st.integers(0, n_p - 1), min_size=1, max_size=3))):
            b.arc(f"p{p}", f"t{t}")
        for p in sorted(draw(st.sets(st.integers(0, n_p - 1), max_size=3))):
            b.arc(f"t{t}", f"p{p}", weight=draw(st.integers(1, 2)))
    return b.build()


def _reaches_a_deadlock(net, limit=5000):
    st_ = steps(net)
    start = tuple(net.initial_marking.counts.tolist())
    seen, todo = {start}, [start]
    while todo:
        m = np.array(todo.pop(), dtype=np.int64)
        enabled = np.flatnonzero(st_.enabled(m))
        if not len(enabled):
            return True
        for t in enabled.tolist():
            nxt = tuple(st_.fire(m, t).tolist())
            if nxt not in seen:
                if len(seen) > limit:
                    return None
                seen.add(nxt)
                todo.append(nxt)
    return False


@settings(max_examples=150, deadline=None)
@given(ordinary_nets())
def test_a_proof_of_deadlock_freedom_is_never_wrong(net):
    if deadlock_free(net):
        assert _reaches_a_deadlock(net) is not True


def test_the_largest_trap_and_what_the_argument_needs():
    net = parse_net("place a = 1\nplace b\nplace c\ntransition t : a -> b\n"
                    "transition u : b -> a\ntransition v : c -> c")
    assert largest_trap(net, {0, 1, 2}) == {0, 1, 2}
    assert largest_trap(net, {0}) == set()           # t takes from a and gives to b
    assert "weight" in applies(parse_net("place a = 2\ntransition t : 2 a -> a"))
    assert "inhibitor" in applies(parse_net("place a = 1\nplace b\n"
                                            "transition t unless b : a -> a"))


def test_contest_models_known_to_be_deadlock_free_are_proved_so():
    # the consensus says ReachabilityDeadlock FALSE for these; the argument proves it
    for model in ("Dekker-PT-010", "TokenRing-PT-005", "FMS-PT-00002"):
        net = load_pnml(DATA / model / "model.pnml", ids=True)
        assert deadlock_free(net), model
        [r] = Solver(net, Budget(timeout=30, jobs=1)).solve([Query("EF", Deadlock())],
                                                            explore=False)
        assert r.value is False, model
        assert r.techniques in (("STATE_EQUATION",), ("SIPHON_TRAP",)), model
    for model in glob.glob(str(DATA / "*-PT-*")):
        text = (pathlib.Path(model) / "expected.txt").read_text()
        if "ReachabilityDeadlock TRUE" in text:
            assert not deadlock_free(load_pnml(pathlib.Path(model) / "model.pnml", ids=True))
