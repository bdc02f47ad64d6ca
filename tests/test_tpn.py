from __future__ import annotations

import itertools
import json
import pathlib
import threading

import numpy as np
import pytest

from petrikit.analysis import boundedness, reachability_graph
from petrikit.cli import main
from petrikit.errors import InterchangeError, PluginError
from petrikit.io.demo import Demonstration, load_csv
from petrikit.plugins.executors.sim import SimExecutor, SimOptions
from petrikit.plugins.interfaces import Completion, Executor
from petrikit.plugins.segmenters.velocity import VelocityOptions, VelocitySegmenter
from petrikit.profiles.tpn.construct import TPNError, build_tpn
from petrikit.profiles.tpn.controller import TPNController
from petrikit.profiles.tpn.learn import learn, learn_midi
from petrikit.profiles.tpn.metrics import ete, iete
from petrikit.profiles.tpn.symbols import StreamBundle, Symbol

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def fig4_6():
    """The two streams of Figure 4.6 as the text describes them: the lower-case
    component repeats (a, c, wait) once; A starts during the first wait; b runs while C
    runs."""
    x = [Symbol("x", "a", 0.1, 0, 1), Symbol("x", "c", 0.2, 1, 2),
         Symbol("x", "wait", 0.2, 2, 3), Symbol("x", "a", 0.1, 3, 4),
         Symbol("x", "c", 0.2, 4, 5), Symbol("x", "wait", 0.2, 5, 6),
         Symbol("x", "b", 0.3, 6, 7)]
    X = [Symbol("X", "A", 1, 2.5, 4), Symbol("X", "B", 2, 4, 5.5),
         Symbol("X", "C", 3, 5.5, 7.5)]
    return {"x": x, "X": X}


def _kind(net, place):
    return dict(net.place(place).annotations)


def _by_symbol(net, component, primitive):
    return [p.name for p in net.places if _kind(net, p.name).get("component") == component
            and _kind(net, p.name).get("primitive") == primitive]


# ------------------------------------------------------------ Figure 4.6, from the text


def test_fig4_6_the_repetition_is_folded_into_a_loop_with_a_one_token_count_place():
    net = build_tpn(fig4_6())
    # one place per distinct symbol of the repeated sequence: a and c appear once each
    assert len(_by_symbol(net, "x", "a")) == 1
    assert len(_by_symbol(net, "x", "c")) == 1
    (loop,) = [t for t in net.transitions if t.annotation("loop") == "back"]
    (a_place,) = _by_symbol(net, "x", "a")
    wait_places = _by_symbol(net, "x", "wait")
    assert len(wait_places) == 1
    inputs = {a.place: a for a in net.arcs if a.transition == loop.name and a.kind == "input"}
    outputs = {a.place for a in net.arcs if a.transition == loop.name and a.kind == "output"}
    (value,) = [p for p in inputs if _kind(net, p).get("kind") == "loop-value"]
    assert outputs == {a_place, value}              # the loop goes back to a
    assert _kind(net, value)["loop"] == a_place     # with a's value from the first pass
    (count,) = [p for p in inputs if _kind(net, p).get("kind") == "count"]
    assert net.initial_marking[count] == 1          # the repetition appears once
    assert wait_places[0] in inputs                 # it leaves the wait place


def test_a_loop_whose_durations_differ_has_a_finite_state_space():
    """A loop that ends on an event has no count: each pass starts from the head's value
    kept on entry.  Carried through its places' ratios (0.4 / 0.3, 0.3 / 0.4, rounded),
    a pass came back to the head multiplied by their product, 1 only up to rounding,
    and every pass made new token values: the state space had no end."""
    from petrikit.analysis import is_bounded
    from petrikit.worlds.scripted import perform

    body = [("wait", 0.3), ("move", 2.0, 0.4), ("wait", 0.3), ("move", 1.0, 0.4)]
    script = {"arm": [("move", 1.0, 0.5), *body * 3, ("wait", 0.3), ("move", 0.0, 0.5)]}
    for profile in ("thresholds", "auto"):
        net = learn(perform(script, seed=1, jitter=0.0), loop_exits=["done"],
                    options={"profile": profile})
        assert [t.annotation("loop") for t in net.transitions].count("back") == 1
        assert is_bounded(net)
        graph = reachability_graph(net, max_states=10_000)
        assert graph.complete


def test_fig4_6_a_waits_for_A_to_start():
    net = build_tpn(fig4_6())
    (wait,) = _by_symbol(net, "x", "wait")
    (big_a,) = _by_symbol(net, "X", "A")
    (loop,) = [t for t in net.transitions if t.annotation("loop") == "back"]
    # the transition that starts A also puts a (zero-valued) token into the wait place
    starts_a = [a.transition for a in net.arcs if a.kind == "output" and a.place == big_a]
    into_wait = {a.transition: a for a in net.arcs if a.kind == "output" and a.place == wait}
    assert set(starts_a) <= set(into_wait)
    assert str(into_wait[starts_a[0]].inscription) == "0.0"
    # and the wait place's arc into the looping transition takes two tokens
    (arc,) = [a for a in net.arcs if a.transition == loop.name and a.place == wait]
    assert str(arc.inscription) == "d ++ 0.0"


def test_fig4_6_the_later_stream_starts_with_a_leading_wait_place():
    net = build_tpn(fig4_6())
    big = [p.name for p in net.places if _kind(net, p.name).get("component") == "X"]
    assert _kind(net, big[0])["primitive"] == "wait"
    assert _kind(net, big[0])["kind"] == "auto"
    assert [_kind(net, p)["primitive"] for p in big] == ["wait", "A", "B", "C"]
    # its output transition is timed by the wait, the moves' by their completion events
    (lead_out,) = [a.transition for a in net.arcs if a.place == big[0] and a.kind == "input"]
    assert net.transition(lead_out).trigger.kind == "after"
    (a_out,) = [a.transition for a in net.arcs if a.place == big[1] and a.kind == "input"]
    assert net.transition(a_out).trigger.event == f"end_{big[1]}"


def test_the_learned_net_is_bounded():
    net = build_tpn(fig4_6())
    assert boundedness(net, graph=reachability_graph(net)).bounded is True


# ------------------------------------------------------------ the controller


@pytest.mark.parametrize("seed", [1.0, 0.5, 1 / 3])
def test_zero_latency_reproduction_repeats_the_demonstration_exactly(seed):
    streams = fig4_6()
    demo = sorted((s.start, s.component, s.primitive) for st in streams.values() for s in st
                  if not s.is_wait)
    report = TPNController(build_tpn(streams), SimExecutor(), seed=seed).run()
    assert report.ok
    got = sorted((d.start, d.symbol.component, d.symbol.primitive) for d in report.dispatched)
    assert [(c, p) for _, c, p in got] == [(c, p) for _, c, p in demo]
    assert [t for t, _, _ in got] == pytest.approx([t * seed for t, _, _ in demo], abs=1e-9)


def test_fixed_rate_mode_is_within_half_a_tick():
    streams = fig4_6()
    tick = 1 / 300
    exact = TPNController(build_tpn(streams), SimExecutor()).run()
    fixed = TPNController(build_tpn(streams), SimExecutor(), mode="tick", tick=tick).run()
    for a, b in zip(exact.dispatched, fixed.dispatched, strict=True):
        assert abs(a.start - b.start) <= tick / 2 + 1e-9


def test_a_failed_command_stops_its_component_and_is_reported():
    report = TPNController(build_tpn(fig4_6()), SimExecutor(SimOptions(fail=[3]))).run()
    assert not report.ok
    assert report.failed_components == ["X"]
    (bad,) = [d for d in report.dispatched if d.status == "failed"]
    assert bad.symbol.id == 3
    assert bad.symbol.component == "X"
    assert "stopped components: X" in report.summary()


def test_a_command_that_never_completes_times_out():
    report = TPNController(build_tpn(fig4_6()), SimExecutor(SimOptions(hang=[2])),
                           timeout_factor=2.0, timeout_margin=0.5).run()
    (late,) = [d for d in report.dispatched if d.status == "timeout"]
    assert late.symbol.id == 2
    assert late.detail.startswith("no completion within 2.5s")
    assert "x" in report.failed_components
    assert not report.finished


def test_a_completion_after_its_deadline_is_a_timeout_in_simulated_time_too():
    slow = SimExecutor(SimOptions.model_validate({"latency": {"X": {"mean": 5.0}}}))
    report = TPNController(build_tpn(fig4_6()), slow, timeout_factor=2.0,
                           timeout_margin=0.5).run()
    late = [d for d in report.dispatched if d.status == "timeout"]
    assert late, report.summary()
    assert all(d.symbol.component == "X" for d in late)
    assert "after its deadline" in late[0].detail
    assert not report.ok


class DocsExample(Executor):
    """Written as docs/plugins.md shows: ``self._done(symbol)``, no time given."""

    def _start(self, symbol):
        self._done(symbol)


def test_a_completion_without_a_time_is_stamped_on_the_controllers_clock():
    report = TPNController(build_tpn(fig4_6()), DocsExample()).run()
    assert report.ok
    starts = [d.start for d in report.dispatched]
    assert all(d.end == d.start for d in report.dispatched)     # done at once, simulated
    assert max(starts) < 10.0                                   # not seconds since boot


class Raising(Executor):
    def _start(self, symbol):
        if symbol.id == 2:
            raise RuntimeError("motor on fire")
        self._done(symbol)


def test_an_executor_that_raises_fails_that_symbol_and_the_run_ends_cleanly():
    report = TPNController(build_tpn(fig4_6()), Raising()).run()
    (bad,) = [d for d in report.dispatched if d.status == "failed"]
    assert bad.symbol.id == 2
    assert bad.detail == "the executor raised RuntimeError: motor on fire"
    assert bad.symbol.component in report.failed_components
    assert not report.ok


class Threaded(Executor):
    """Completes from other threads, once, and then once more (a duplicate).  Like any
    executor it must not wait for its own completion inside _start (the lock is held)."""

    def __init__(self):
        super().__init__()
        self.clock = lambda: 0.0
        self.threads = []

    def set_clock(self, clock):
        self.clock = clock

    def _start(self, symbol):
        end = self.clock() + symbol.duration
        report = self._report

        def finish():
            self._done(symbol, at=end)
            report(Completion(symbol.id, "done", end))       # a duplicate, ignored

        th = threading.Thread(target=finish)
        self.threads.append(th)
        th.start()


def test_completions_from_threads_are_applied_once():
    executor = Threaded()
    report = TPNController(build_tpn(fig4_6()), executor, grace=5.0).run()
    for th in executor.threads:
        th.join()
    assert report.ok
    assert len(report.ignored) == len(report.dispatched)
    assert all(d.status == "done" for d in report.dispatched)


# ------------------------------------------------------------ segmentation and bad input


def test_velocity_segmenter_follows_the_thesis_rules():
    t = np.linspace(0, 4, 401)
    x = np.interp(t, [0, 0.5, 1.5, 2.0, 3.0, 3.5, 4], [0, 0, 1, 1, 0.2, 0.2, 0.2])
    symbols = VelocitySegmenter(VelocityOptions(min_wait=0.05, profile="thresholds")
                                ).segment(t, x, "finger")
    assert [s.primitive for s in symbols] == ["move", "wait", "move"]
    assert [round(s.start, 2) for s in symbols] == [0.5, 1.5, 2.0]
    assert symbols[0].goal == (1.0,)
    for a, b in itertools.pairwise(symbols):
        assert a.end == b.start                      # a symbol ends where its successor starts


def test_short_waits_are_filtered_and_neighbours_merged():
    t = np.linspace(0, 3, 301)
    x = np.interp(t, [0, 0.5, 1.0, 1.05, 1.6, 3], [0, 0, 0.5, 0.5, 1.0, 1.0])
    symbols = VelocitySegmenter(VelocityOptions(min_wait=0.2)).segment(t, x, "arm")
    assert [s.primitive for s in symbols] == ["move"]
    assert symbols[0].goal == (1.0,)
    assert round(symbols[0].start, 2) == 0.5


def test_multidimensional_samples_and_a_still_component():
    t = np.linspace(0, 2, 201)
    arm = np.stack([np.interp(t, [0, 1, 2], [0, 1, 1]), np.interp(t, [0, 1, 2], [0, 2, 2]),
                    np.zeros_like(t)], axis=1)
    assert len(VelocitySegmenter().segment(t, arm, "arm")) == 1
    assert VelocitySegmenter().segment(t, np.zeros_like(t), "idle") == []


@pytest.mark.parametrize(("times", "samples", "message"), [
    ([], [], "the trajectory is empty"),
    ([0.0, 1.0], [0.0, float("nan")], "sample 1 .* is not a number"),
    ([0.0, 2.0, 1.0], [0.0, 1.0, 2.0], "time goes backwards"),
    ([0.0, 1.0], [0.0], "need one sample per time stamp"),
])
def test_bad_trajectories_are_named(times, samples, message):
    with pytest.raises(PluginError, match=message):
        VelocitySegmenter().segment(times, samples, "arm")


def test_one_sample_gives_an_empty_stream():
    assert VelocitySegmenter().segment([0.0], [1.0], "arm") == []


def test_no_movement_at_all_is_a_clear_error():
    t = np.linspace(0, 1, 11)
    demo = Demonstration(t, {"arm": np.zeros((11, 1))}, {"arm": ["x"]})
    with pytest.raises(TPNError, match="no component moved"):
        learn(demo)


def test_stream_bundle_order_and_tie_break():
    a = [Symbol("a", "move", 0, 0, 1), Symbol("a", "move", 1, 1, 2)]
    b = [Symbol("b", "move", 0, 1, 2)]
    assert [(s.component, s.start) for s in StreamBundle({"b": b, "a": a})] == [
        ("a", 0.0), ("b", 1.0), ("a", 1.0)]        # ties: the given component order


@pytest.mark.parametrize(("text", "message"), [
    ("", "the file is empty"),
    ("t,arm.x\n0,0\n1,1\n", "first column must be 'time'"),
    ("time,arm\n0,0\n1,1\n", "name it <component>.<dimension>"),
    ("time,arm.x\n0,0\n", "at least two samples"),
    ("time,arm.x\n0,0\n1,nan\n", "'nan' is not a finite number"),
    ("time,arm.x\n0,0\n1,\n", "the sample is missing"),
    ("time,arm.x\n0,0\n2,1\n1,2\n", r":4: time goes backwards"),
    ("time,arm.x\n0,0,1\n", "3 values, the header has 2"),
])
def test_bad_demonstration_files(tmp_path, text, message):
    path = tmp_path / "demo.csv"
    path.write_text(text)
    with pytest.raises(InterchangeError, match=message):
        load_csv(path)


# ------------------------------------------------------------ metrics


def test_ete_and_iete_follow_equations_5_1_and_5_2():
    demo = [0.0, 1.0, 2.5, 4.0]
    repro = [10.0, 11.2, 12.6, 14.0]
    assert ete(demo, repro).tolist() == pytest.approx([0.0, 0.2, 0.1, 0.0])
    assert iete(demo, repro).tolist() == pytest.approx([0.2, -0.1, -0.1])
    with pytest.raises(ValueError, match="compares event by event"):
        ete([0.0], [0.0, 1.0])


# ------------------------------------------------------------ the command line


def test_learn_and_play_from_the_command_line(tmp_path, capsys):
    task = tmp_path / "task.pn"
    assert main(["learn", str(EXAMPLES / "reach_and_tap.csv"), "-o", str(task)]) == 0
    capsys.readouterr()
    assert main(["check", str(task), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["bounded"] is True
    assert main(["play", str(task), "--executor", "sim", "--json"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    symbols = [x for x in lines if "id" in x]
    assert {x["component"] for x in symbols} == {"arm", "finger"}
    for key in ("id", "component", "primitive", "goal", "start", "duration"):
        assert key in symbols[0]
    assert lines[-1]["finished"] is True
    assert main(["play", str(task), "--speed", "2", "--json"]) == 0
    fast = [json.loads(x) for x in capsys.readouterr().out.splitlines() if '"id"' in x]
    assert [f["start"] for f in fast] == pytest.approx([s["start"] / 2 for s in symbols])


def test_play_reports_faults_with_exit_code_1(tmp_path, capsys):
    task = tmp_path / "task.pn"
    assert main(["learn", str(EXAMPLES / "reach_and_tap.csv"), "-o", str(task)]) == 0
    assert main(["play", str(task), "--option", "fail=[1]"]) == 1
    assert "not carried out completely" in capsys.readouterr().err


def test_an_external_fixed_rate_loop_with_advance_and_signal_exec_end():
    class Manual(Executor):
        """Leaves completion to the loop below (signal_exec_end)."""

        def _start(self, symbol):
            pass

    c = TPNController(build_tpn(fig4_6()), Manual(), mode="tick", tick=0.01)
    ends: dict[int, float] = {}
    for _ in range(1000):
        for s in c.advance():
            ends[s.id] = c.runner.time + s.duration
        due = [i for i, t in ends.items() if t <= c.runner.time + 1e-9]
        if due:
            c.signal_exec_end(due)
            for i in due:
                del ends[i]
    report = c.report()
    assert len(report.dispatched) == 8
    assert report.failed_components == []
    assert report.finished


def _midi(path, notes):
    """Write a MIDI file: notes as (note, on, off) seconds, at 120 bpm, 480 ticks/beat."""
    import mido

    mid = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    events = sorted([(on, "note_on", n) for n, on, _ in notes] +
                    [(off, "note_off", n) for n, _, off in notes])
    now = 0
    for t, kind, n in events:
        tick = round(mido.second2tick(t, 480, 500_000))
        track.append(mido.Message(kind, note=n, velocity=64, time=tick - now))
        now = tick
    mid.save(path)


def test_midi_performance_as_a_demonstration(tmp_path, capsys):
    from petrikit.io.midi import load_midi
    from petrikit.profiles.tpn.learn import segment

    path = tmp_path / "tune.mid"
    _midi(path, [(60, 0.0, 0.4), (62, 0.5, 0.9), (60, 1.0, 1.4), (64, 1.5, 2.0)])
    demo = load_midi(path, groups={"thumb": [60, 62], "index": [64]})
    streams = segment(demo, segmenter="midi-notes")     # the Segmenter protocol, as for CSV
    assert [s.primitive for s in streams["thumb"]] == ["press", "wait", "press", "wait", "press"]
    assert [s.goal for s in streams["thumb"] if not s.is_wait] == [(60.0,), (62.0,), (60.0,)]
    assert streams["index"][0].start == pytest.approx(1.5)
    task = tmp_path / "tune.pn"
    assert main(["learn", str(path), "-o", str(task)]) == 0
    assert main(["play", str(task), "--json"]) == 0
    played = [json.loads(x) for x in capsys.readouterr().out.splitlines() if '"id"' in x]
    starts = sorted(p["start"] for p in played)
    assert starts == pytest.approx([0.0, 0.5, 1.0, 1.5], abs=1e-6)


def test_components_must_share_the_clock():
    t = np.linspace(0, 1, 11)
    demo = Demonstration(t, {"arm": np.zeros((11, 1)), "hand": np.zeros((6, 1))},
                         {"arm": ["x"], "hand": ["q"]})
    with pytest.raises(PluginError, match="'hand': need one sample per time stamp, got 11 "
                                          "times and 6 samples"):
        learn(demo)


def test_realtime_mode_follows_the_wall_clock_and_records_jitter():
    import time

    streams = {"x": [Symbol("x", "move", 1, 0.0, 0.05), Symbol("x", "wait", 1, 0.05, 0.1),
                     Symbol("x", "move", 2, 0.1, 0.15)]}
    c = TPNController(build_tpn(streams), SimExecutor(SimOptions(realtime=True)),
                      realtime=True)
    started = time.perf_counter()
    report = c.run()
    assert report.ok
    assert time.perf_counter() - started >= 0.14       # it waited for the wall clock
    stats = c.jitter_stats()
    assert stats is not None
    assert stats["count"] == 2
    assert stats["max_ms"] >= stats["p99_ms"]
    # on the wall clock a late dispatch delays what follows it: no exact times here
    intended = [i for i, _ in c.jitter]
    assert intended == pytest.approx([0.0, 0.1], abs=0.05)


@pytest.mark.parametrize("notes", [25, 100])
def test_repeated_notes_fold_into_one_loop_and_replay_the_same(tmp_path, notes):
    # learning used to be cubic in the repetitions (100 notes: over two minutes)
    path = tmp_path / "rep.mid"
    _midi(path, [(60, 0.5 * i, 0.5 * i + 0.25) for i in range(notes)])
    net = learn_midi(path)
    loops = [t for t in net.transitions if dict(t.annotations).get("loop") == "back"]
    assert loops
    assert len(net.places) <= notes + 5        # unfolded: two places (press, wait) a note
    report = TPNController(net, SimExecutor()).run()
    starts = [d.start for d in report.dispatched if d.symbol.primitive == "press"]
    assert starts == pytest.approx([0.5 * i for i in range(notes)])


# ------------------------------------------------------------ folding within its time


def test_folding_stops_on_its_time_limit_and_keeps_a_correct_net():
    from petrikit.profiles.tpn.construct import FoldingStopped, fold_time_limit

    folded = build_tpn(fig4_6())
    with fold_time_limit(0.0), pytest.warns(FoldingStopped, match="loop folding stopped"):
        unfolded = build_tpn(fig4_6())
    assert len(_by_symbol(unfolded, "x", "a")) == 2      # the repetition stays as it was
    assert len(_by_symbol(folded, "x", "a")) == 1
    starts = [(d.symbol.component, d.symbol.primitive, round(d.start, 6))
              for d in TPNController(unfolded, SimExecutor()).run().dispatched]
    again = [(d.symbol.component, d.symbol.primitive, round(d.start, 6))
             for d in TPNController(folded, SimExecutor()).run().dispatched]
    assert starts == again


def test_a_fold_the_runner_cannot_play_is_refused_not_raised(monkeypatch):
    from petrikit.errors import ZenoError
    from petrikit.profiles.tpn import construct

    real = construct._behaviour
    calls = []

    def behaviour(net):
        calls.append(net)
        if len(calls) > 1:          # every trial fold "loops without time passing"
            raise ZenoError("more than 100000 firings at t=80.0 and still going")
        return real(net)

    monkeypatch.setattr(construct, "_behaviour", behaviour)
    net = build_tpn(fig4_6())
    assert len(calls) > 1
    assert len(_by_symbol(net, "x", "a")) == 2           # nothing folded, nothing raised


def test_learn_names_its_folding_time_on_the_command_line(tmp_path, capsys):
    out = tmp_path / "t.pn"
    assert main(["learn", str(EXAMPLES / "reach_and_tap.csv"), "--fold-timeout", "0",
                 "-o", str(out)]) == 0
    assert out.exists()
    assert main(["learn", str(EXAMPLES / "reach_and_tap.csv"), "--tolerance", "nan"]) == 2
    assert "tolerance" in capsys.readouterr().err
