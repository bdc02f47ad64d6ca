"""Batched token game for plain immediate nets (the runner's fast path).

The runner uses this when every transition of the net is plain and immediate
and the policy is the built-in priority or random policy: then a run is a
pure function of the counts, the policy state and the number of steps, and it
can be handed to the C kernel ``_tokengame`` in one call.  Where the kernel
was not built, :func:`_play_python` runs the same algorithm (same choices,
same random draws), only slower.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from petrikit.core.petri import kernels
from petrikit.core.petri._compiled import NetTables, tables
from petrikit.core.petri.conflict import PriorityPolicy, RandomPolicy
from petrikit.core.petri.net import Net

# the optional C kernel (setup.py builds it; petrikit runs without it, see kernels.py)
_tokengame: Any = kernels.load("token game")

__all__ = ["HAVE_KERNEL", "Outcome", "play", "supports"]

HAVE_KERNEL = _tokengame is not None
I64 = npt.NDArray[np.int64]

# how a batch ended: the kernel's codes, by name (defined in C); the Python twin uses
# the same values, so that either engine's outcome reads the same
BUDGET, DEAD, OVERFLOW = ((_tokengame.BUDGET, _tokengame.DEAD, _tokengame.OVERFLOW)
                          if _tokengame is not None else (0, 1, 2))


@dataclass(frozen=True, slots=True)
class Outcome:
    fired: int
    status: int   # BUDGET (max_steps reached), DEAD (nothing enabled), OVERFLOW


def supports(net: Net, policy: object, *, colored: bool = False) -> bool:
    """Whether a run of ``net`` under ``policy`` can take the batched path: on the net
    itself when it is plain, or (``colored=True``) on its unfolding when it is not
    (see :mod:`petrikit.core.petri.unfolded_game`, which says whether it unfolds)."""
    if type(policy) not in (PriorityPolicy, RandomPolicy) or not net.is_autonomous \
            or not len(net.transitions):
        return False
    if colored:
        return not net.is_plain
    return all(ct.plain and ct.guard_constant is not False for ct in net._compiled)


def play(net: Net, counts: I64, policy: PriorityPolicy | RandomPolicy, max_steps: int,
         trace: I64 | None, *, use_kernel: bool = True) -> Outcome:
    """Fire up to ``max_steps`` transitions in place on ``counts`` (int64, writable)."""
    tb = net.derived(tables)
    is_random = isinstance(policy, RandomPolicy)
    state = policy.state if isinstance(policy, RandomPolicy) else 0
    if use_kernel and _tokengame is not None:
        fired, state, status = _tokengame.run(
            counts, tb.in_ptr, tb.plain_place, tb.plain_weight, tb.d_ptr, tb.d_place, tb.d_val,
            tb.a_ptr, tb.a_t, tb.pos_of, tb.trans_at, tb.group_of, tb.group_start,
            tb.inh_ptr, tb.inh_place, tb.inh_weight, 1 if is_random else 0, state, max_steps,
            trace)
    else:
        if use_kernel:
            kernels.warn_missing("token game")
        fired, state, status = _play_python(tb, counts, policy, max_steps, trace)
    if isinstance(policy, RandomPolicy):
        policy.state = state
    return Outcome(int(fired), int(status))


def _play_python(tb: NetTables, counts: I64, policy: PriorityPolicy | RandomPolicy,
                 max_steps: int, trace: I64 | None) -> tuple[int, int, int]:
    """The kernel's algorithm in Python: same enabled set, same choices, same draws."""
    c = counts.tolist()
    in_ptr, in_place, in_w = tb.in_ptr.tolist(), tb.plain_place.tolist(), tb.plain_weight.tolist()
    d_ptr, d_place, d_val = tb.d_ptr.tolist(), tb.d_place.tolist(), tb.d_val.tolist()
    a_ptr, a_t = tb.a_ptr.tolist(), tb.a_t.tolist()
    pos_of, trans_at = tb.pos_of.tolist(), tb.trans_at.tolist()
    group_of, starts = tb.group_of.tolist(), tb.group_start.tolist()
    h_ptr, h_place, h_w = tb.inh_ptr.tolist(), tb.inh_place.tolist(), tb.inh_weight.tolist()
    nt = len(pos_of)
    limit = (1 << 63) - 1

    def ok(t: int) -> bool:
        return all(c[in_place[a]] >= in_w[a] for a in range(in_ptr[t], in_ptr[t + 1])) and \
            all(c[h_place[h]] < h_w[h] for h in range(h_ptr[t], h_ptr[t + 1]))

    on = [False] * nt           # by position
    gcount = [0] * (len(starts) - 1)
    for t in range(nt):
        if ok(t):
            on[pos_of[t]] = True
            gcount[group_of[pos_of[t]]] += 1
    fired, status = 0, BUDGET
    random = policy if isinstance(policy, RandomPolicy) else None
    while fired < max_steps:
        g = next((i for i, n in enumerate(gcount) if n), None)
        if g is None:
            status = DEAD
            break
        k = random.below(gcount[g]) if random is not None and gcount[g] > 1 else 0
        for pos in range(starts[g], starts[g + 1]):
            if on[pos]:
                if k == 0:
                    break
                k -= 1
        t = trans_at[pos]
        if any(d_val[d] > 0 and c[d_place[d]] > limit - d_val[d]
               for d in range(d_ptr[t], d_ptr[t + 1])):
            status = OVERFLOW
            break
        for d in range(d_ptr[t], d_ptr[t + 1]):
            c[d_place[d]] += d_val[d]
        if trace is not None:
            trace[fired] = t
        fired += 1
        for a in range(a_ptr[t], a_ptr[t + 1]):
            u = a_t[a]
            now, p2 = ok(u), pos_of[u]
            if now != on[p2]:
                on[p2] = now
                gcount[group_of[p2]] += 1 if now else -1
    counts[:] = c
    return fired, random.state if random is not None else 0, status
