from __future__ import annotations

import json

import pytest

from petrikit.cli import main
from petrikit.demos.keyboard import MELODY, NOTE, demonstration, keyboard_notes, run_demo


def test_the_demonstration_plays_the_fourteen_notes():
    demo, onsets = demonstration()
    assert sorted(demo.components) == ["arm", "finger1", "finger2", "finger3"]
    _, notes = keyboard_notes(demo.times, {c: v[:, 0] for c, v in demo.components.items()})
    assert notes == [NOTE[n] for n in MELODY]
    assert len(onsets) == 14
    assert onsets == sorted(onsets)


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("keyboard")
    return run_demo(speeds=(3,), out=out), out


def test_the_tpn_plays_every_note_in_order_and_keeps_time_better_than_a_soft_replay(fast_run):
    report, _ = fast_run
    runs = {r["method"]: r for r in report["runs"]}
    melody = [NOTE[n] for n in MELODY]
    assert runs["tpn"]["notes_played"] == melody
    assert runs["tpn-compensated"]["notes_played"] == melody
    assert runs["tpn"]["iete_abs_mean"] < runs["replay-low"]["iete_abs_mean"]
    # delay compensation makes up the simulated execution delays
    assert abs(runs["tpn-compensated"]["ete_mean"]) < abs(runs["tpn"]["ete_mean"])


def test_the_demo_writes_its_files(fast_run):
    report, out = fast_run
    for name in ("keyboard.pn", "report.json", "ete.png", "iete.png", "demonstration.mid",
                 "tpn-x3.mid", "replay-low-x3.mid"):
        assert (out / name).exists(), name
    saved = json.loads((out / "report.json").read_text())
    for run in saved["runs"]:
        for key in ("method", "speed", "notes", "ete_mean", "ete_std", "iete_mean", "iete_std"):
            assert key in run
    assert {r["method"] for r in saved["runs"]} == {"tpn", "tpn-compensated", "replay-high",
                                                     "replay-low"}
    from petrikit.dsl import load_net

    assert len(load_net(out / "keyboard.pn").places) == report["net"]["places"]


def test_demo_keyboard_from_the_command_line(tmp_path, capsys):
    assert main(["demo", "keyboard", "--speeds", "2", "--out", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["speed"] for r in data["runs"]] == [2.0] * 4
    assert main(["demo", "keyboard", "--speeds", "fast"]) == 2


def test_every_run_is_visible_in_the_plots_even_where_two_are_equal():
    """ete.png drew replay-high exactly under replay-low where their errors were equal."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from petrikit.demos.keyboard import KeyboardRun, metric_figure

    same = [0.001 * k for k in range(14)]
    runs = [KeyboardRun(m, 1.0, [], [], ete=list(same), iete=list(same[1:]))
            for m in ("tpn", "replay-high", "replay-low")]
    fig = metric_figure(runs, "ete")
    lines = fig.axes[0].get_lines()
    assert [line.get_label() for line in lines] == ["tpn", "replay-high", "replay-low"]
    assert len({(line.get_marker(), line.get_linestyle()) for line in lines}) == 3
    assert len({tuple(line.get_xdata()) for line in lines}) == 3   # side by side, not on top
    plt.close(fig)
