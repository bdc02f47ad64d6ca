from __future__ import annotations

import json
import subprocess
import sys

import pytest

from petrikit.cli import main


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
    assert out.startswith("petrikit, version ")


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
