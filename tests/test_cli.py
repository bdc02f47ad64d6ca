from __future__ import annotations

import json
import pathlib
import re
import subprocess
import sys

import pytest

import petrikit
from petrikit.cli import main
from petrikit.dsl import load_net


def test_bare_petrikit_runs_the_bundled_example(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "mixing_plant" in out
    for name in ("start", "drain", "drained"):
        assert name in out
    assert "dropped at t=4s: event reading(celsius=71.5)" in out


def test_example_as_json_lines(capsys):
    assert main(["example", "--json"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    firings = [line for line in lines if line["kind"] == "firing"]
    assert [(f["time"], f["transition"]) for f in firings] == [
        (3.0, "start"), (9.0, "drain"), (17.0, "drained"), (20.0, "start")]
    assert firings[1]["binding"] == {"celsius": 82.0, "v": 80.0}
    assert firings[1]["event"] == "reading"
    assert {"kind": "dropped", "time": 4.0, "event": "reading",
            "payload": {"celsius": 71.5}} in lines


def test_example_in_tick_mode_quantizes(capsys):
    assert main(["example", "--json", "--tick", "0.7"]) == 0
    times = [json.loads(x)["time"] for x in capsys.readouterr().out.splitlines()
             if "transition" in x]
    assert times[0] == pytest.approx(3.5)     # first tick at or after 3 s


def test_usage_errors_exit_2_without_traceback(capsys):
    assert main(["no-such-command"]) == 2
    assert main(["example", "--until", "soon"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "No such command" in err


def test_version_and_console_script():
    out = subprocess.run([sys.executable, "-m", "petrikit.cli", "--version"],
                         capture_output=True, text=True, check=True).stdout
    assert out.startswith(f"petrikit {petrikit.__version__}\n")
    assert "token game: " in out
    assert "state space: " in out
    for module in ("petrikit", "petrikit.cli"):       # python -m works on both
        again = subprocess.run([sys.executable, "-m", module, "--version"],
                               capture_output=True, text=True, check=True).stdout
        assert again == out


def test_tables_are_not_cut_when_piped(tmp_path, capsys):
    assert main(["run", str(EXAMPLES / "fig3_3.pn")]) == 0
    out = capsys.readouterr().out
    assert "…" not in out


def test_library_errors_become_one_line_messages(capsys, monkeypatch):
    from petrikit.demos import plant

    def broken(target=80.0):
        from petrikit import NetBuilder

        b = NetBuilder("broken")
        b.place("p")
        b.place("p")

    monkeypatch.setattr(plant, "plant_net", broken)
    assert main(["example"]) == 2
    err = capsys.readouterr().err
    assert err.strip() == "petrikit: error: duplicate name 'p': already a place"


EXAMPLES = __import__("pathlib").Path(__file__).resolve().parents[1] / "examples"


def test_run_a_file_with_events_as_json(capsys):
    code = main(["run", str(EXAMPLES / "controller.pn"), "--until", "60", "--json",
                 "--events", str(EXAMPLES / "controller.events.jsonl")])
    assert code == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [(x["time"], x["transition"]) for x in lines if x["kind"] == "firing"] == [
        (20.0, "green_elapsed"), (25.0, "press"), (28.0, "stop"), (36.0, "walk_over"),
        (56.0, "green_elapsed")]
    assert [x["time"] for x in lines if x["kind"] == "dropped"] == [5.0, 40.0]
    assert lines[-1] == {"kind": "end", "time": 60.0, "fired": 5, "reason": "until",
                         "marking": {"cars_green": 1, "may_stop": 1}}


def test_run_with_seed_and_defines_is_reproducible(capsys):
    args = ["run", str(EXAMPLES / "philosophers.pn"), "-D", "N=4", "--seed", "3",
            "--max-firings", "50", "--json"]
    assert main(args) == 0
    first = capsys.readouterr().out
    assert main(args) == 0
    assert capsys.readouterr().out == first
    end = json.loads(first.splitlines()[-1])
    assert end["fired"] == 50 or end["reason"] == "dead"


def test_run_table_output(capsys):
    assert main(["run", str(EXAMPLES / "fig3_3.pn")]) == 0
    out = capsys.readouterr().out
    assert "fig3_3" in out
    assert "T0" in out
    assert "stopped at t=0s after 4 firing(s): nothing can happen any more" in out


def test_bad_events_file_names_line_and_field(tmp_path, capsys):
    events = tmp_path / "ev.jsonl"
    events.write_text('{"time": 1, "event": "press"}\n{"time": -1, "event": "press"}\n')
    assert main(["run", str(EXAMPLES / "controller.pn"), "--events", str(events)]) == 2
    assert "ev.jsonl:2: time: Input should be greater than or equal to 0" in \
        capsys.readouterr().err
    events.write_text('{"time": 1, "event": "honk"}\n')
    assert main(["run", str(EXAMPLES / "controller.pn"), "--events", str(events)]) == 2
    assert "event 1: no transition of 'crossing' is synchronized on event 'honk'" in \
        capsys.readouterr().err
    events.write_text('{"time": 1, "event": "press", "extra": 2}\n')
    assert main(["run", str(EXAMPLES / "controller.pn"), "--events", str(events)]) == 2
    assert "ev.jsonl:1: extra: Extra inputs are not permitted" in capsys.readouterr().err


def test_dsl_error_shows_position_and_caret(tmp_path, capsys):
    bad = tmp_path / "bad.pn"
    bad.write_text("place p\ntransition take1: p q r\n")
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].endswith("bad.pn:2:23: expected '->' between the inputs and outputs of "
                           "transition 'take1' (found 'r')")
    assert err[2].strip() == "^"
    assert "Traceback" not in "\n".join(err)


def test_missing_file_and_unknown_parameter(capsys):
    assert main(["run", "nowhere.pn"]) == 2
    assert "no such net file: nowhere.pn" in capsys.readouterr().err
    assert main(["run", str(EXAMPLES / "kanban.pn"), "-D", "M=2"]) == 2
    assert "the net has no parameter 'M' (parameters: N)" in capsys.readouterr().err
    assert main(["run", str(EXAMPLES / "kanban.pn"), "-D", "oops"]) == 2
    assert "write NAME=VALUE" in capsys.readouterr().err


def test_fmt_check_write_and_print(tmp_path, capsys):
    source = tmp_path / "ring.pn"
    source.write_text("place a = 1\nplace b\ntransition t: a -> b\n")
    assert main(["fmt", str(source), "--check"]) == 1
    assert "is not in canonical form" in capsys.readouterr().err
    assert main(["fmt", str(source)]) == 0
    printed = capsys.readouterr().out
    assert printed == "place a = 1\nplace b\ntransition t : a -> b\n"
    assert main(["fmt", str(source), "--expand"]) == 0
    assert capsys.readouterr().out.startswith("net ring\n")     # the net, named by its file
    assert main(["fmt", str(source), "--write"]) == 0
    assert source.read_text() == printed
    assert main(["fmt", str(source), "--check"]) == 0


def test_convert_between_formats(tmp_path, capsys):
    pnml = tmp_path / "k.pnml"
    assert main(["convert", str(EXAMPLES / "kanban.pn"), "-D", "N=3", "--to", "pnml",
                 "-o", str(pnml)]) == 0
    assert main(["convert", str(pnml), "--to", "pn"]) == 0
    text = capsys.readouterr().out
    assert "place Pkan[1] = 3" in text
    assert main(["convert", str(pnml), "--to", "dot"]) == 0
    assert capsys.readouterr().out.startswith('digraph "kanban"')
    assert main(["convert", str(pnml), "--to", "png"]) == 2
    assert "needs -o OUT" in capsys.readouterr().err
    assert main(["run", str(pnml), "-D", "N=2"]) == 2
    assert "-D parameters apply to .pn files" in capsys.readouterr().err


def test_convert_to_svg_draws_without_graphviz_and_png_says_it_needs_it(tmp_path, capsys,
                                                                         monkeypatch):
    import xml.etree.ElementTree as ET

    monkeypatch.setenv("PATH", str(tmp_path))
    out = tmp_path / "x.svg"
    assert main(["convert", str(EXAMPLES / "fig3_3.pn"), "--to", "svg", "-o", str(out)]) == 0
    root = ET.parse(out).getroot()           # a whole SVG document, petrikit's drawing
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    assert {"P0", "T3"} <= {t.text for t in root.iter("{http://www.w3.org/2000/svg}text")}
    assert main(["convert", str(EXAMPLES / "fig3_3.pn"), "--to", "png", "-o",
                 str(tmp_path / "x.png")]) == 2
    assert "Graphviz's 'dot' program is not installed" in capsys.readouterr().err


def test_check_json_has_the_documented_keys(capsys):
    assert main(["check", str(EXAMPLES / "philosophers.pn"), "-D", "N=3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("places", "transitions", "bounded", "place_bounds", "safe", "deadlock_free",
                "quasi_live", "live", "reversible", "state_space"):
        assert key in data
    assert data["places"] == 15
    assert data["bounded"] is True
    assert data["safe"] is True
    assert data["deadlock_free"] is False
    assert data["live"] is False
    assert data["place_bounds"]["fork[1]"] == 1
    assert data["state_space"] == {"complete": True, "reason": "complete", "states": 27,
                                   "edges": 63, "max_tokens_in_place": 1,
                                   "max_tokens_per_marking": 6,
                                   "seconds": data["state_space"]["seconds"],
                                   "engine": "packed C kernel"}
    assert data["deadlock"]["count"] == 2
    assert len(data["deadlock"]["trace"]) == 3


def test_check_unbounded_net_reports_inf_and_a_witness(tmp_path, capsys):
    net = tmp_path / "grow.pn"
    net.write_text("place p = 1\nplace q\ntransition t : p -> p + q\n")
    # exit 3: liveness and the rest stay unknown in an infinite state space
    assert main(["check", str(net), "--json", "--max-states", "1000"]) == 3
    data = json.loads(capsys.readouterr().out)
    assert data["complete"] is False
    assert data["bounded"] is False
    assert data["place_bounds"] == {"p": 1, "q": "inf"}
    assert data["witnesses"]["q"]["pump"] == ["t"]
    assert data["state_space"]["complete"] is False


def test_check_require_exits_1_when_a_property_fails(capsys):
    args = ["check", str(EXAMPLES / "philosophers.pn"), "-D", "N=3"]
    assert main([*args, "--require", "bounded,safe"]) == 0
    capsys.readouterr()
    assert main([*args, "--require", "bounded,deadlock-free,live"]) == 1
    err = capsys.readouterr().err
    assert "required properties not shown: deadlock-free (no), live (no)" in err
    assert main([*args, "--require", "fast"]) == 2
    assert "unknown property 'fast'" in capsys.readouterr().err


def test_check_human_report(capsys):
    """Kanban(20) with the explicit states capped at 1,000: its 8 x 10^11 markings are
    read off a decision diagram (which stores none of them), and every property is
    decided; the bounds come from the LPs, attained."""
    assert main(["check", str(EXAMPLES / "kanban.pn"), "-D", "N=20", "--max-states",
                 "1000"]) == 0
    out = capsys.readouterr().out
    assert "state equation (LP), attained" in out
    assert "decision diagram: 805,422,366,595 states" in out
    assert "bounded: yes  safe: no  deadlock-free: yes  quasi-live: yes  live: yes  " \
           "reversible: yes" in out


def test_reach_json_and_dot(tmp_path, capsys):
    assert main(["reach", str(EXAMPLES / "kanban.pn"), "-D", "N=1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["states"], data["edges"], data["complete"]) == (160, 616, True)
    assert main(["reach", str(EXAMPLES / "kanban.pn"), "-D", "N=1", "--json",
                 "--no-edges"]) == 0
    assert json.loads(capsys.readouterr().out)["states"] == 160
    dot = tmp_path / "g.dot"
    assert main(["reach", str(EXAMPLES / "fig3_3.pn"), "--dot", str(dot)]) == 0
    text = dot.read_text()
    assert text.count(" -> ") == 9
    assert 's0 [label="P0=1", peripheries=2];' in text
    assert main(["reach", str(EXAMPLES / "fig3_3.pn"), "--dot", str(dot), "--no-edges"]) == 2


def test_unwritable_output_is_a_one_line_error(capsys):
    assert main(["convert", str(EXAMPLES / "fig3_3.pn"), "--to", "pn", "-o",
                 "/nonexistent/dir/out.pn"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("petrikit: error: No such file or directory: /nonexistent/dir/out.pn")


def test_every_command_has_help_for_every_option_and_an_example():
    import click

    from petrikit.cli import EXAMPLES, cli

    def walk(cmd, path):
        if isinstance(cmd, click.Group):
            for name, sub in cmd.commands.items():
                yield from walk(sub, [*path, name])
        else:
            yield " ".join(path), cmd

    for name, cmd in walk(cli, []):
        assert name in EXAMPLES, name
        assert "Examples:" in (cmd.epilog or ""), name
        for param in cmd.params:
            if isinstance(param, click.Option):
                assert param.help, f"{name} {param.opts}"


def test_the_examples_in_the_help_run(tmp_path, monkeypatch, capsys):
    import shlex

    from petrikit.cli import EXAMPLES

    root = pathlib.Path(__file__).resolve().parents[1]
    monkeypatch.chdir(tmp_path)
    import mido

    mid = mido.MidiFile()
    track = mido.MidiTrack()
    mid.tracks.append(track)
    for note in (60, 62, 60, 62):
        track.append(mido.Message("note_on", note=note, velocity=64, time=0))
        track.append(mido.Message("note_off", note=note, velocity=0, time=240))
    mid.save(tmp_path / "take.mid")
    for lines in EXAMPLES.values():
        for line in lines:
            if "--executor can" in line:
                continue        # needs a device answering on the bus
            args = [a.replace("examples/", f"{root}/examples/")
                     .replace("tests/data/", f"{root}/tests/data/")
                    for a in shlex.split(line)[1:]]
            code = main(args)
            err = capsys.readouterr().err
            assert code in (0, 1, 3), (line, code, err)
            assert "Traceback" not in err


def test_learn_json_summarises_the_net(tmp_path, capsys):
    out = tmp_path / "task.pn"
    assert main(["learn", str(EXAMPLES / "reach_and_tap.csv"), "-o", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["output"] == str(out)
    assert data["text"] is None
    assert data["places"] == len(load_net(out).places)
    assert sum(data["symbols"].values()) >= 2


def test_a_missing_file_is_named_and_is_a_file_not_found_error(capsys):
    from petrikit.errors import MissingFileError

    assert main(["check", "nope.pn"]) == 2
    assert capsys.readouterr().err == "petrikit: error: no such net file: nope.pn\n"
    with pytest.raises(FileNotFoundError) as err:
        load_net("missing.pn")
    assert isinstance(err.value, MissingFileError)
    assert err.value.filename == "missing.pn"


def test_play_with_a_real_world_executor_runs_in_real_time(tmp_path, capsys, monkeypatch):
    from petrikit.plugins.executors.sim import SimExecutor

    monkeypatch.setattr(SimExecutor, "wall_clock", True)
    task = tmp_path / "task.pn"
    assert main(["learn", str(EXAMPLES / "reach_and_tap.csv"), "-o", str(task)]) == 0
    capsys.readouterr()
    assert main(["play", str(task), "--speed", "8", "--json"]) == 0
    captured = capsys.readouterr()
    assert "played in real time (--realtime)" in captured.err
    end = json.loads(captured.out.splitlines()[-1])
    assert end["finished"] is True
    assert end["jitter"] is not None           # measured: it ran against the wall clock


def test_every_help_names_only_options_its_command_has():
    """A help text (its epilog too) that cites --require, --max-states ... cites an option
    of that command, or of another command it names (``petrikit play --json``)."""
    import click

    from petrikit.cli import cli

    def commands(group, path=()):
        for name, command in group.commands.items():
            if isinstance(command, click.Group):
                yield from commands(command, (*path, name))
            else:
                yield (*path, name), command

    wrong = []
    for path, command in commands(cli):
        text = " ".join(command.get_help(click.Context(command, info_name=path[-1])).split())
        own = {o for p in command.params for o in (*p.opts, *p.secondary_opts)} | {"--help"}
        for m in re.finditer(r"(?<![\w-])--[a-z][a-z-]*", text):
            before = text[max(0, m.start() - 60):m.start()]
            other = re.search(r"petrikit ([a-z]+)[^,;()]*$", before)
            if m.group(0) not in own and not (other and other.group(1) != path[-1]):
                wrong.append(f"petrikit {' '.join(path)}: {m.group(0)}")
    assert not wrong, wrong


def test_a_property_decided_on_the_way_is_shown_decided(tmp_path, capsys):
    """--require bounded explores the space anyway: the deadlock it finds, and the bound
    of 2 it measures, decide deadlock-free and safe, which the summary used to print as
    'not decided' beside the trace and the bound."""
    task = tmp_path / "task.pn"
    assert main(["learn", str(EXAMPLES / "reach_and_tap.csv"), "-o", str(task)]) == 0
    capsys.readouterr()
    assert main(["check", str(task), "--require", "bounded"]) == 0
    out = capsys.readouterr().out
    assert "safe: no" in out
    assert "deadlock-free: no" in out
    assert "deadlock (1 in all)" in out
    assert main(["check", str(task), "--require", "bounded", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["safe"], data["deadlock_free"], data["complete"]) == (False, False, True)


@pytest.mark.parametrize("shell", ["bash", "zsh", "fish"])
def test_shell_completion_scripts_are_what_the_readme_says(shell):
    import os

    done = subprocess.run([sys.executable, "-m", "petrikit"], capture_output=True, text=True,
                          env={**os.environ, "_PETRIKIT_COMPLETE": f"{shell}_source"},
                          timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    assert "_PETRIKIT_COMPLETE" in done.stdout
    readme = (EXAMPLES.parent / "README.md").read_text()
    assert f"_PETRIKIT_COMPLETE={shell}_source petrikit" in readme
    compline = subprocess.run(
        [sys.executable, "-m", "petrikit"], capture_output=True, text=True, timeout=60,
        env={**os.environ, "_PETRIKIT_COMPLETE": "bash_complete", "COMP_WORDS": "petrikit ch",
             "COMP_CWORD": "1"}, check=False)
    assert "check" in compline.stdout


def test_at_80_columns_nothing_a_reader_needs_is_cut():
    """The demo's method names were cut to 'replay-…' twice; the exploration's progress
    line cut its own clock."""
    import io

    from rich.console import Console

    from petrikit.cli._render import progress_text
    from petrikit.cli.task import _runs_table

    runs = [{"method": m, "speed": s, "notes": 14, "in_order": True, "ete_mean": 1.25,
             "ete_std": 22.5, "iete_mean": -3.5, "iete_std": 40.0, "iete_abs_mean": 37.6}
            for m in ("demonstration", "tpn", "tpn-no-comp", "replay-high", "replay-low")
            for s in (1, 2, 3)]
    screen = Console(width=80, file=io.StringIO(), color_system=None)
    screen.print(_runs_table(runs))
    text = screen.file.getvalue()
    for method in ("demonstration", "replay-high", "replay-low", "tpn-no-comp"):
        assert f" {method} " in text, text
    assert max(len(line) for line in text.splitlines()) <= 80
    # 80 columns less the spinner (2) and the clock (8 and a space each side)
    assert len(progress_text(9_999_999_999, 99_999_999_999, 0.5, 999_999.0)) <= 68


def test_one_spelling_of_a_marking_everywhere(capsys):
    """The check summary, the run table and the picture's tooltip write a colored marking
    one way (it was [['r', 1]] in one, r:1c in another, 1'r in a third)."""
    import html

    from petrikit.core.petri.jsonout import marking_text, tokens_text
    from petrikit.view.svg import net_svg

    net = load_net(EXAMPLES / "fig3_5.pn")
    assert main(["check", str(EXAMPLES / "fig3_5.pn")]) in (0, 1)
    checked = capsys.readouterr().out
    assert main(["run", str(EXAMPLES / "fig3_5.pn"), "--seed", "1"]) == 0
    ran = capsys.readouterr().out
    line = next(x for x in checked.splitlines() if x.startswith("deadlock"))
    dead = line.split("-> ", 1)[1]
    assert dead.startswith("P0: ")
    assert "[[" not in checked
    assert "c " not in dead
    final = ran.strip().splitlines()[-1].split("marking ", 1)[1]
    assert final.startswith("P0: ")          # the old run table: P0[1'r] P1[...]
    assert "[" not in final
    assert "=" not in final
    assert marking_text(net.initial_marking) == (
        'P0: "b" ++ "g" ++ "r", P1: 2\'"b" ++ "g" ++ 2\'"r"')     # no colors: as values
    assert marking_text(net.initial_marking, net=net) == "P0: b ++ g ++ r, P1: 2'b ++ g ++ 2'r"
    assert dead == "P0: r, P1: g, P2: g ++ 2'r"                # enum members bare, as the DSL
    shown = tokens_text(net.initial_marking["P0"], color=net.place("P0").color)
    tooltip = html.escape(f"P0: {shown}")
    assert tooltip in net_svg(net, engine="builtin")


def test_both_token_counts_of_a_colored_net_are_named(capsys):
    """reach --json said 5 and mcc's MAX_TOKEN_IN_PLACE said 1 for one model, under two
    definitions nothing named: both are in the JSON now, by name."""
    model = EXAMPLES.parent / "tests" / "data" / "mcc" / "Philosophers-COL-000005"
    assert main(["reach", str(model / "model.pnml"), "--json"]) == 0
    space = json.loads(capsys.readouterr().out)
    assert (space["max_tokens_in_place"], space["max_tokens_in_unfolded_place"]) == (5, 1)
    assert main(["mcc", str(model), "--examination", "StateSpace", "--jobs", "1"]) == 0
    assert "STATE_SPACE MAX_TOKEN_IN_PLACE 1 " in capsys.readouterr().out
