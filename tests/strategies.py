"""Hypothesis strategies for random plain nets and markings."""

from __future__ import annotations

from hypothesis import strategies as st

from petrikit import Net, NetBuilder


@st.composite
def plain_nets(draw: st.DrawFn, max_places: int = 6, max_transitions: int = 6) -> Net:
    n_p = draw(st.integers(1, max_places))
    n_t = draw(st.integers(1, max_transitions))
    b = NetBuilder("random")
    for i in range(n_p):
        b.place(f"p{i}", tokens=draw(st.integers(0, 3)))
    for j in range(n_t):
        b.transition(f"t{j}", priority=draw(st.integers(0, 1)))
        ins = draw(st.sets(st.integers(0, n_p - 1), max_size=3))
        outs = draw(st.sets(st.integers(0, n_p - 1), max_size=3))
        for i in sorted(ins):
            b.arc(f"p{i}", f"t{j}", weight=draw(st.integers(1, 2)))
        for i in sorted(outs):
            b.arc(f"t{j}", f"p{i}", weight=draw(st.integers(1, 2)))
    return b.build()
