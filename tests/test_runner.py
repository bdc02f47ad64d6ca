from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import plain_nets

from petrikit import (
    EvaluationError,
    NetBuilder,
    PriorityPolicy,
    RandomPolicy,
    Runner,
    RunnerError,
    ZenoError,
)
from petrikit.core.petri import tokengame
from petrikit.core.petri.conflict import Candidate


def timed_chain(delay="2.5"):
    b = NetBuilder("timed")
    b.place("a", tokens=1)
    b.place("b")
    b.transition("t", after=delay)
    b.arc("a", "t")
    b.arc("t", "b")
    return b.build()


def test_timed_transition_fires_exactly_at_its_delay():
    r = Runner(timed_chain())
    assert r.advance_to(2.4999) == []
    assert r.next_due() == 2.5
    (f,) = r.advance_to(10)
    assert f.time == 2.5
    assert f.transition == "t"
    assert f.marking.counts.tolist() == [0, 1]
    assert r.time == 10


def test_timed_delay_from_binding_and_parameters():
    b = NetBuilder("n", params={"scale": 0.5})
    b.place("jobs", color="real", tokens=[4.0, 2.0])
    b.place("done", color="real")
    b.transition("work", after="d * scale")
    b.arc("jobs", "work", inscription="d")
    b.arc("work", "done", inscription="d")
    r = Runner(b.build())
    assert [(f.time, f.binding["d"]) for f in r.advance_to(5)] == [(1.0, 2.0), (2.0, 4.0)]


def test_enabling_memory_resets_when_disabled():
    # 'slow' needs the token in p continuously for 3 s; 'steal' (on an event) takes it at t=2
    # and 'give' puts it back at t=2.5: the clock restarts, so 'slow' fires at 5.5, not 3
    b = NetBuilder("memory")
    b.place("p", tokens=1)
    b.place("held")
    b.place("out")
    b.transition("slow", after=3)
    b.transition("steal", on="steal")
    b.transition("give", after=0.5)
    b.arc("p", "slow")
    b.arc("slow", "out")
    b.arc("p", "steal")
    b.arc("steal", "held")
    b.arc("held", "give")
    b.arc("give", "p")
    r = Runner(b.build())
    r.signal("steal", at=2.0)
    fired = [(f.time, f.transition) for f in r.advance_to(10)]
    assert fired == [(2.0, "steal"), (2.5, "give"), (5.5, "slow")]


def test_clock_keeps_running_while_enabled_despite_other_firings():
    b = NetBuilder("keep")
    b.place("p", tokens=1)
    b.place("q", tokens=1)
    b.place("out")
    b.transition("slow", after=3)
    b.transition("tick", after=1)
    b.arc("p", "slow")
    b.arc("slow", "out")
    b.arc("q", "tick")          # tick touches q only; slow's clock is not disturbed
    b.arc("tick", "q")
    r = Runner(b.build())
    fired = [(f.time, f.transition) for f in r.advance_to(3.5)]
    # at t=3 both are due: definition order puts slow first
    assert fired == [(1.0, "tick"), (2.0, "tick"), (3.0, "slow"), (3.0, "tick")]


def test_same_instant_order_is_priority_then_definition_order():
    b = NetBuilder("order")
    b.place("p", tokens=1)
    b.place("q", tokens=1)
    for name in ("first", "second", "urgent"):
        b.place(f"out_{name}")
    b.transition("first", after=1)
    b.transition("second", after=1)
    b.transition("urgent", after=1, priority=5)
    b.arc("p", "first")
    b.arc("first", "out_first")
    b.arc("q", "second")
    b.arc("second", "out_second")
    b.arc("p", "urgent")
    b.arc("urgent", "out_urgent")
    r = Runner(b.build())
    # urgent (priority 5) wins p over first; then second fires
    assert [f.transition for f in r.advance_to(2)] == ["urgent", "second"]


def test_events_with_payloads_bind_variables_and_guards():
    b = NetBuilder("sensor", params={"limit": 80})
    b.place("armed", tokens=1)
    b.place("alarms", color="real")
    b.transition("alarm", on="reading", fields=("celsius",), guard="celsius > limit")
    b.arc("armed", "alarm")
    b.arc("alarm", "alarms", inscription="celsius")
    b.arc("alarm", "armed")
    r = Runner(b.build())
    r.signal("reading", at=1, celsius=75.0)
    r.signal("reading", at=2, celsius=85.5)
    fired = r.advance_to(3)
    assert [(f.time, f.binding["celsius"], f.event.name) for f in fired] == [(2.0, 85.5, "reading")]
    assert r.marking["alarms"].as_dict() == {85.5: 1}
    assert [e.payload["celsius"] for e in r.dropped_events] == [75.0]


def test_signal_validates_event_name_payload_and_time():
    b = NetBuilder("s")
    b.place("p", tokens=1)
    b.transition("t", on="go", fields=("speed",))
    b.arc("p", "t")
    r = Runner(b.build())
    with pytest.raises(RunnerError, match="synchronized on event 'stop' \\(events: go\\)"):
        r.signal("stop")
    with pytest.raises(RunnerError, match="needs payload field"):
        r.signal("go")
    r.advance_to(5)
    with pytest.raises(RunnerError, match="in the past"):
        r.signal("go", at=1, speed=1)
    with pytest.raises(RunnerError, match="cannot go back in time"):
        r.advance_to(4)


def _press_net():
    b = NetBuilder("press")
    b.place("ready")
    b.place("wait", tokens=1)
    b.place("done")
    b.transition("arm", after=2)
    b.transition("go", on="press")
    b.arc("wait", "arm")
    b.arc("arm", "ready")
    b.arc("ready", "go")
    b.arc("go", "done")
    return b.build()


def test_drop_mode_forgets_an_event_nothing_takes():
    r = Runner(_press_net())
    r.signal("press", at=1)          # 'go' is enabled only from t=2
    assert [f.transition for f in r.advance_to(5)] == ["arm"]
    assert [e.time for e in r.dropped_events] == [1.0]
    assert r.pending_events == ()


def test_latch_mode_keeps_the_event_until_a_transition_takes_it():
    r = Runner(_press_net(), events="latch")
    r.signal("press", at=1)
    fired = [(f.time, f.transition) for f in r.advance_to(5)]
    assert fired == [(2.0, "arm"), (2.0, "go")]
    assert r.dropped_events == []


def test_an_event_fires_at_most_one_transition():
    b = NetBuilder("one")
    b.place("a", tokens=1)
    b.place("b", tokens=1)
    b.transition("ta", on="e")
    b.transition("tb", on="e")
    b.arc("a", "ta")
    b.arc("b", "tb")
    r = Runner(b.build())
    r.signal("e", at=1)
    assert [f.transition for f in r.advance_to(2)] == ["ta"]
    r.signal("e")
    assert [f.transition for f in r.advance_to(2)] == ["tb"]


def test_immediate_transitions_follow_at_the_same_instant():
    b = NetBuilder("cascade")
    b.place("a", tokens=1)
    b.place("b")
    b.place("c")
    b.transition("slow", after=1)
    b.transition("fast")
    b.arc("a", "slow")
    b.arc("slow", "b")
    b.arc("b", "fast")
    b.arc("fast", "c")
    r = Runner(b.build())
    assert [(f.time, f.transition) for f in r.advance_to(3)] == [(1.0, "slow"), (1.0, "fast")]


def test_zeno_loop_is_reported():
    b = NetBuilder("zeno")
    b.place("p", tokens=1)
    b.transition("spin")
    b.arc("p", "spin")
    b.arc("spin", "p")
    b.transition("spin2", guard="1 == 1")
    b.place("q", color="int", tokens=[1])
    b.arc("q", "spin2", inscription="x")
    b.arc("spin2", "q", inscription="x")
    with pytest.raises(ZenoError, match="more than 50 firings at t=0"):
        Runner(b.build(), max_instant_firings=50).advance_to(1)


def test_bad_delay_is_an_evaluation_error():
    b = NetBuilder("neg")
    b.place("p", color="int", tokens=[-3])
    b.transition("t", after="x")
    b.arc("p", "t", inscription="x")
    with pytest.raises(EvaluationError, match="delay must be a finite number >= 0, got -3"):
        Runner(b.build())


def test_tick_mode_quantizes_to_the_next_tick():
    r = Runner(timed_chain("0.25"), mode="tick", tick=0.1)
    (f,) = r.advance_to(1)
    assert f.time == pytest.approx(0.3)


def _timed_net_for_agreement():
    b = NetBuilder("agree")
    b.place("idle", tokens=2)
    b.place("busy")
    b.place("done")
    b.place("pending")
    b.transition("start", after=0.02, priority=1)
    b.transition("finish", after=0.05)
    b.transition("ack", on="ack")
    b.transition("reset", after=0.1)
    b.arc("idle", "start")
    b.arc("start", "busy")
    b.arc("busy", "finish")
    b.arc("finish", "pending")
    b.arc("pending", "ack")
    b.arc("ack", "done")
    b.arc("done", "reset")
    b.arc("reset", "idle")
    return b.build()


def test_tick_and_exact_modes_agree_when_delays_are_multiples_of_the_tick():
    tick = 0.01
    traces = []
    for mode in ("exact", "tick"):
        r = Runner(_timed_net_for_agreement(), mode=mode, tick=tick if mode == "tick" else None)
        for k in (12, 13, 40, 41, 75):
            r.signal("ack", at=k * tick)
        trace = []
        for step in range(120):
            trace += [(round(f.time / tick), f.transition) for f in r.advance_to(step * tick)]
        traces.append(trace)
    assert traces[0] == traces[1]
    assert len(traces[0]) > 10


def test_tick_mode_advance_moves_one_tick():
    r = Runner(timed_chain("0.02"), mode="tick", tick=0.01)
    assert r.advance() == []
    assert [f.transition for f in r.advance()] == ["t"]
    assert r.time == pytest.approx(0.02)
    with pytest.raises(RunnerError, match="tick mode needs tick="):
        Runner(timed_chain(), mode="tick")
    with pytest.raises(RunnerError, match="advance\\(\\) needs dt"):
        Runner(timed_chain()).advance()


def test_observers_see_every_firing():
    seen = []
    r = Runner(timed_chain("1"))
    r.observe(lambda f: seen.append((f.time, f.transition, f.marking.counts.tolist())))
    r.advance_to(2)
    assert seen == [(1.0, "t", [0, 1])]


class Last:
    """A custom policy: the last candidate."""

    def choose(self, net, marking, candidates, time):
        assert all(isinstance(c, Candidate) for c in candidates)
        return len(candidates) - 1


def test_custom_policy_chooses_among_candidates():
    from conftest import build_choice

    r = Runner(build_choice(), policy=Last())
    assert [f.transition for f in r.advance_to(0)] == ["tz"]

    class Broken:
        def choose(self, net, marking, candidates, time):
            return 99

    with pytest.raises(RunnerError, match="returned 99"):
        Runner(build_choice(), policy=Broken()).advance_to(0)


# ------------------------------------------------------------ the batched token game


def test_batched_run_of_fig3_3(fig3_3):
    res = Runner(fig3_3).run(max_firings=10, trace=True)
    assert res.trace.tolist() == [0, 1, 2, 2]
    assert res.reason == "dead"


def test_live_untimed_net_needs_a_budget():
    b = NetBuilder("loop")
    b.place("p", tokens=1)
    b.transition("t")
    b.arc("p", "t")
    b.arc("t", "p")
    r = Runner(b.build(), max_instant_firings=1000)
    with pytest.raises(ZenoError, match="give run\\(\\) max_firings"):
        r.run()
    assert r.run(max_firings=500).reason == "max_firings"


def _general_trace(net, policy, n):
    """The same run through the general (unbatched) path of the runner."""
    r = Runner(net, policy=policy, max_instant_firings=n + 1)
    out = []
    for _ in range(n):
        f = r.step()
        if f is None:
            break
        out.append(net.transition_index(f.transition))
    return out, r.marking


@settings(max_examples=80, deadline=None)
@given(plain_nets(), st.integers(0, 2**64 - 1), st.booleans())
def test_kernel_python_fallback_and_general_runner_agree(net, seed, random):
    n = 40
    make = (lambda: RandomPolicy(seed)) if random else PriorityPolicy
    counts_c = np.array(net.initial_marking.counts)
    trace_c = np.zeros(n, dtype=np.int64)
    out_c = tokengame.play(net, counts_c, make(), n, trace_c)
    counts_py = np.array(net.initial_marking.counts)
    trace_py = np.zeros(n, dtype=np.int64)
    out_py = tokengame.play(net, counts_py, make(), n, trace_py, use_kernel=False)
    general, marking = _general_trace(net, make(), n)
    assert out_c == out_py
    assert trace_c[: out_c.fired].tolist() == trace_py[: out_py.fired].tolist() == general
    assert counts_c.tolist() == counts_py.tolist() == marking.counts.tolist()


def test_random_policy_is_reproducible_and_continues_its_stream():
    from conftest import build_fig3_3

    net = build_fig3_3()
    a = Runner(net, policy=RandomPolicy(5)).run(max_firings=50, trace=True)
    b = Runner(net, policy=RandomPolicy(5)).run(max_firings=50, trace=True)
    assert a.trace.tolist() == b.trace.tolist()
    # a run in two parts with one policy object continues the same stream
    policy = RandomPolicy(5)
    r = Runner(net, policy=policy)
    parts = r.run(max_firings=20, trace=True).trace.tolist()
    parts += r.run(max_firings=30, trace=True).trace.tolist()
    assert parts == a.trace.tolist()
    assert a.trace.tolist() != Runner(net, policy=RandomPolicy(6)).run(
        max_firings=50, trace=True).trace.tolist()


def test_splitmix64_reference_value():
    # first output of splitmix64 seeded with 0 (Vigna's reference implementation)
    assert RandomPolicy(0).next_u64() == 0xE220A8397B1DCDAF


def test_batched_run_tells_observers_every_firing(fig3_3):
    seen = []
    r = Runner(fig3_3)
    r.observe(lambda f: seen.append(f.marking.counts.tolist()))
    r.run(max_firings=10)
    assert seen[0] == [0, 1, 0, 2, 0]
    assert len(seen) == 4
    assert r.marking.counts.tolist() == seen[-1]


def test_a_firing_that_takes_a_shared_token_restarts_the_clocks_it_disables():
    # 'touch' takes q and puts it back every second; in the intermediate marking
    # (q taken, not yet returned) 'slow' is disabled, so its 3 s clock restarts each time
    b = NetBuilder("intermediate")
    b.place("p", tokens=1)
    b.place("q", tokens=1)
    b.place("out")
    b.place("count")
    b.transition("slow", after=3)
    b.transition("touch", after=1)
    b.arc("p", "slow")
    b.arc("q", "slow")
    b.arc("slow", "out")
    b.arc("q", "touch")
    b.arc("touch", "q")
    b.arc("touch", "count")
    r = Runner(b.build())
    fired = {f.transition for f in r.advance_to(10)}
    assert fired == {"touch"}
    assert r.marking["count"] == 10


def test_a_single_server_consumer_takes_one_item_per_period():
    from petrikit.dsl import parse_net

    net = parse_net('''
        place ready = 1
        place items : int = 1 ++ 2 ++ 3
        place done : int
        transition take after 2 : ready + items(n) -> done(n) + ready
    ''')
    r = Runner(net)
    assert [(f.time, f.binding["n"]) for f in r.advance_to(10)] == [(2.0, 1), (4.0, 2), (6.0, 3)]


class _Broken:
    def choose(self, net, marking, candidates, time):
        raise ValueError("policy broke")


def test_a_policy_that_raises_ends_the_run_with_an_error_naming_it():
    b = NetBuilder("conflict")
    b.place("p", tokens=1)
    for t in ("left", "right"):
        b.place(f"{t}_done")
        b.transition(t)
        b.arc("p", t)
        b.arc(t, f"{t}_done")
    runner = Runner(b.build(), policy=_Broken())
    with pytest.raises(RunnerError, match=r"conflict policy _Broken failed at t=0 choosing "
                                          r"among left, right: ValueError: policy broke"):
        runner.run()


def test_latched_events_are_taken_oldest_first_per_name():
    from petrikit import NetBuilder, Runner

    b = NetBuilder("latch")
    b.place("p", tokens=2)
    b.place("q", tokens=1)
    b.place("out", color="int")
    b.transition("t", on="go", fields=("x",))
    b.transition("u", on="stop")
    b.arc("p", "t")
    b.arc("t", "out", inscription="x")
    b.arc("q", "u")
    runner = Runner(b.build(), events="latch")
    for k in range(5):
        runner.signal("go", at=0.0, x=k)
    runner.signal("stop", at=0.0)
    runner.advance_to(1.0)
    assert runner.marking["out"].as_dict() == {0: 1, 1: 1}      # the two oldest
    assert [e.payload["x"] for e in runner.pending_events if e.name == "go"] == [2, 3, 4]
