"""Every answer given under a budget is the complete run's answer (issue 22).

Random place/transition nets, among them nets whose weights and counts lie near 2**62
and 2**63 - 1, are checked three ways: by an independent breadth-first search on Python
integers (the oracle, when the state space is small), by ``check`` with no budget, and by
``check`` under budgets of every kind.  An answer may be missing (None: not decided); it
may never differ.
"""

from __future__ import annotations

from collections import deque

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petrikit import NetBuilder
from petrikit.analysis import boundedness, minimal_coverability_set
from petrikit.analysis.budget import Budget
from petrikit.analysis.report import check
from petrikit.core.petri.marking import MAX_TOKENS
from petrikit.errors import PetriError

HUGE = [2**61, 2**62 - 1, 2**62, 2**62 + 1, MAX_TOKENS - 1, MAX_TOKENS]
COUNTS = st.one_of(st.integers(0, 3), st.sampled_from(HUGE))
WEIGHTS = st.one_of(st.integers(1, 2), st.sampled_from(HUGE))
ORACLE_STATES = 300


@st.composite
def wide_nets(draw: st.DrawFn):
    n_p = draw(st.integers(1, 4))
    n_t = draw(st.integers(1, 4))
    b = NetBuilder("wide")
    for i in range(n_p):
        b.place(f"p{i}", tokens=draw(COUNTS))
    for j in range(n_t):
        b.transition(f"t{j}")
        for i in sorted(draw(st.sets(st.integers(0, n_p - 1), max_size=2))):
            b.arc(f"p{i}", f"t{j}", weight=draw(WEIGHTS))
        for i in sorted(draw(st.sets(st.integers(0, n_p - 1), max_size=2))):
            b.arc(f"t{j}", f"p{i}", weight=draw(WEIGHTS))
    return b.build()


def oracle(net):
    """The truth, on Python integers: None when the space is larger than ORACLE_STATES
    or a count passes 2**63 - 1 (then the engine must not claim what it cannot hold)."""
    pre = [[int(x) for x in row] for row in net.pre.T.tolist()]
    post = [[int(x) for x in row] for row in net.post.T.tolist()]
    m0 = tuple(int(x) for x in net.initial_marking.counts.tolist())
    index = {m0: 0}
    states, succ = [m0], [[]]
    queue = deque([0])
    while queue:
        s = queue.popleft()
        m = states[s]
        for t, (a, b) in enumerate(zip(pre, post, strict=True)):
            if all(x >= w for x, w in zip(m, a, strict=True)):
                n = tuple(x - w + v for x, w, v in zip(m, a, b, strict=True))
                if max(n, default=0) > MAX_TOKENS:
                    return None
                if n not in index:
                    if len(states) >= ORACLE_STATES:
                        return None
                    index[n] = len(states)
                    states.append(n)
                    succ.append([])
                    queue.append(index[n])
                succ[s].append((t, index[n]))
    n_t = len(pre)

    def forward(s):
        seen, todo = {s}, [s]
        while todo:
            for _, v in succ[todo.pop()]:
                if v not in seen:
                    seen.add(v)
                    todo.append(v)
        return seen

    closures = [forward(s) for s in range(len(states))]
    fires = [{t for t, _ in succ[s]} for s in range(len(states))]
    quasi_live = set().union(*fires) == set(range(n_t))
    live = all(set().union(*(fires[v] for v in c)) == set(range(n_t)) for c in closures)
    maxima = [max(m[p] for m in states) for p in range(len(m0))]
    return {
        "bounded": True,
        "safe": max(maxima, default=0) <= 1,
        "deadlock_free": all(succ[s] for s in range(len(states))),
        "quasi_live": quasi_live,
        "live": live,
        "reversible": all(0 in c for c in closures),
        "maxima": maxima,
    }


def answers(report):
    out = dict(report.properties())
    out["bounds"] = [(p.bound, p.exact, p.decided) for p in report.bounds.places]
    return out


def agree(given_, truth, maxima=None):
    """Every decided answer in ``given_`` equals ``truth``'s."""
    for key, value in given_.items():
        if key == "bounds" or value is None or truth.get(key) is None:
            continue
        assert value == truth[key], (key, value, truth[key])
    for p, (bound, exact, decided) in enumerate(given_["bounds"]):
        if not decided:
            continue
        if maxima is None:
            continue
        assert bound is not None, f"place {p} called unbounded, its bound is {maxima[p]}"
        assert bound >= maxima[p], (p, bound, maxima[p])
        if exact:
            assert bound == maxima[p], (p, bound, maxima[p])


BUDGETS = st.one_of(
    st.builds(lambda k: Budget(max_states=k, timeout=2), st.integers(1, 40)),
    st.builds(lambda t: Budget(timeout=t), st.sampled_from([1e-4, 1e-3, 0.05])),
    st.builds(lambda m: Budget(max_memory=m), st.sampled_from(["1K", "1M"])),
)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(wide_nets(), BUDGETS)
def test_budgeted_answers_are_the_complete_answers(net, budget):
    truth = oracle(net)
    try:
        full = check(net, budget=Budget(max_states=2_000, timeout=2))
    except PetriError:
        full = None      # a refusal by name is an honest answer, never a wrong one
    try:
        cut = check(net, budget=budget)
    except PetriError:
        cut = None
    if truth is not None:
        for report in (full, cut):
            if report is not None:
                agree(answers(report), truth, truth["maxima"])
    if full is not None and cut is not None:
        whole = answers(full)
        agree(answers(cut), {k: v for k, v in whole.items() if k != "bounds"})
        for (b1, e1, d1), (b2, e2, d2) in zip(answers(cut)["bounds"], whole["bounds"],
                                              strict=True):
            if d1 and d2:
                assert (b1 is None) == (b2 is None)
                if e1 and e2:
                    assert b1 == b2


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(wide_nets())
def test_coverability_never_mistakes_a_large_count_for_omega(net):
    truth = oracle(net)
    cover = minimal_coverability_set(net, max_nodes=2_000)
    if truth is not None and cover.complete:
        assert cover.bounded
        assert cover.bounds() == truth["maxima"]
    report = boundedness(net, budget=Budget(max_states=50, timeout=2))
    if truth is not None:
        agree(answers_of(report), {}, truth["maxima"])
    elif report.bounded:
        # the oracle stopped: a count past 2**63 - 1 or a large space, never infinite
        # here unless some transition adds tokens without end, which bounded denies
        assert all(p.bound is not None for p in report.places)


def answers_of(bounds_report):
    return {"bounds": [(p.bound, p.exact, p.decided) for p in bounds_report.places]}


def test_the_reproductions_keep_their_answers_under_a_budget():
    from petrikit.dsl import parse_net

    # bounded, 18 states; q holds 2**63 - 1 after its first firing
    om = parse_net("place s = 1\nplace q\nplace r\nplace k = 5\n"
                   "transition t : s -> 9223372036854775807 q\n"
                   "transition u : 4611686018427387904 q -> r\ntransition w : k ->")
    report = check(om, budget=Budget(max_states=10))
    assert report.bounds.bounded is True
    assert report.bounds.bound("q") == MAX_TOKENS
    assert report.properties()["deadlock_free"] in (None, False)
    # r's bound is 2 * (2**63 - 1): more than a count holds, yet bounded
    lp65 = parse_net("place s = 1\nplace q\nplace r\n"
                     "transition t : s -> 9223372036854775807 q\ntransition u : q -> 2 r")
    report = check(lp65, budget=Budget(max_states=1000))
    assert report.bounds.place("q").bound == MAX_TOKENS
    assert report.bounds.place("r").bound in (None, 2 * MAX_TOKENS)
    assert report.bounds.place("r").decided is False or report.bounds.place("r").bound
