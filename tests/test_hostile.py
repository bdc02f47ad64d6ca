"""Hostile input, one family per test: every case gets a clear PetriError (exit 2 on the
command line), never a traceback, a hang or memory taken before any work."""

from __future__ import annotations

import json

import pytest

from petrikit import EvaluationError, NetBuilder, Runner
from petrikit.cli import main
from petrikit.core.petri.expr import MAX_INT_BITS, MAX_TEXT
from petrikit.errors import InterchangeError
from petrikit.io.demo import load_csv
from petrikit.schema.events import read_events
from petrikit.schema.jsonin import JSONInputError, loads_json


def _doubling(color: str, initial: object, inscription: str) -> Runner:
    b = NetBuilder("bomb")
    b.place("a", color=color, tokens=[initial])
    b.transition("t")
    b.arc("a", "t", inscription="x")
    b.arc("t", "a", inscription=inscription)
    return Runner(b.build())


@pytest.mark.parametrize(("color", "initial", "inscription", "message"), [
    ("string", "ab", "x + x", f"more than {MAX_TEXT:,}"),
    ("int", 3, "x * x", f"more than {MAX_INT_BITS:,}"),
    ("int", 2, "x * x * x", f"more than {MAX_INT_BITS:,}"),
    ("int", -3, "x * x - 1", f"more than {MAX_INT_BITS:,}"),
])
def test_token_values_cannot_grow_without_limit(color, initial, inscription, message):
    runner = _doubling(color, initial, inscription)
    with pytest.raises(EvaluationError, match=message) as err:
        runner.run(max_firings=100)
    assert len(str(err.value)) < 400          # the value is cut short in the message


@pytest.mark.parametrize(("text", "message"), [
    ("[" * 5000 + "]" * 5000, "nested more than 100 levels deep"),
    ("9" * 5000, "a number is too long"),
    ("NaN", "NaN is not a JSON value"),
    ('{"a": -Infinity}', "-Infinity is not a JSON value"),
    ("{", "not JSON"),
])
def test_json_input_errors_are_named(text, message):
    with pytest.raises(JSONInputError, match=message):
        loads_json(text)


def test_events_files_with_hostile_lines_name_file_and_line(tmp_path):
    path = tmp_path / "ev.jsonl"
    good = json.dumps({"time": 1.0, "event": "e"})
    for bad, message in [('{"time": ' + "1" * 5000 + ', "event": "e"}', "too long"),
                         ('{"time": 1, "event": "e", "payload": ' + "[" * 3000 + "]" * 3000
                          + "}", "nested"),
                         ('{"time": NaN, "event": "e"}', "NaN")]:
        path.write_text(good + "\n" + bad + "\n")
        with pytest.raises(InterchangeError, match=rf"ev\.jsonl:2: .*{message}"):
            read_events(path)


def test_a_csv_field_over_the_module_limit_is_named(tmp_path):
    path = tmp_path / "demo.csv"
    path.write_text("time,arm.x\n0," + "1" * 200_000 + "\n")
    with pytest.raises(InterchangeError, match=r"demo\.csv:2: not CSV: field larger"):
        load_csv(path)


@pytest.mark.parametrize(("args", "message"), [
    (["demo", "keyboard", "--speeds", "1e-9"], "speeds are numbers from 0.1 to 10"),
    (["run", "{net}", "--tick", "1e-12"], "below 1e-06 s"),
])
def test_absurd_sizes_are_refused_up_front(tmp_path, capsys, args, message):
    net = tmp_path / "n.pn"
    net.write_text("place p = 1\ntransition t after 1 : p -> p\n")
    assert main([a.format(net=net) for a in args]) == 2
    assert message in capsys.readouterr().err


def test_a_long_run_keeps_memory_flat_and_streams_json(tmp_path, capsys):
    net = tmp_path / "ring.pn"
    net.write_text("place a = 1\nplace b\ntransition t : a -> b\ntransition u : b -> a\n")
    assert main(["run", str(net), "--max-firings", "200000"]) == 0
    out = capsys.readouterr().out
    assert "the table shows the first 1,000 firings" in out
    assert "after 200000 firing(s)" in out
    assert main(["run", str(net), "--max-firings", "3000", "--json"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3001
    assert json.loads(lines[-1])["fired"] == 3000


def test_a_failed_write_leaves_the_source_whole_and_no_temporary(tmp_path, capsys,
                                                                  monkeypatch):
    import os

    from petrikit.io import atomic

    source = tmp_path / "model.pn"
    original = "for i in 1..3000 { place p[i] = 1 }\n"
    source.write_text(original)
    source.chmod(0o640)
    real_replace = os.replace

    def full_disk(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", full_disk)
    assert main(["fmt", "--write", str(source)]) == 2
    assert f"No space left on device: {source}" in capsys.readouterr().err
    assert source.read_text() == original
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.pn"]
    monkeypatch.setattr(atomic.os, "replace", real_replace)
    assert main(["fmt", "--write", str(source)]) == 0
    assert source.read_text() != original
    assert source.stat().st_mode & 0o777 == 0o640          # the mode is kept


@pytest.mark.parametrize("args", [["convert", "{src}", "--to", "pnml", "-o", "{out}"],
                                  ["convert", "{src}", "--to", "dot", "-o", "{out}"]])
def test_convert_writes_atomically_too(tmp_path, monkeypatch, capsys, args):
    from petrikit.io import atomic

    src = tmp_path / "n.pn"
    src.write_text("place p = 1\n")
    out = tmp_path / "out.file"
    out.write_text("precious")
    monkeypatch.setattr(atomic.os, "fsync", lambda fd: (_ for _ in ()).throw(
        OSError(5, "Input/output error")))
    assert main([a.format(src=src, out=out) for a in args]) == 2
    assert out.read_text() == "precious"
    assert "Input/output error" in capsys.readouterr().err


def test_json_lines_name_the_file_and_the_line(tmp_path):
    from petrikit.errors import MissingFileError, RunError
    from petrikit.schema.jsonin import json_lines

    path = tmp_path / "run.jsonl"
    path.write_text('{"a": 1}\n\n# a comment\n{"b": NaN}\n')
    with pytest.raises(RunError, match=r"run\.jsonl:3: not a JSON line"):
        json_lines(path, what="run file", error=RunError)
    with pytest.raises(RunError, match=r"run\.jsonl:4: not a JSON line .*NaN"):
        json_lines(path, what="run file", error=RunError, comments=True)
    path.write_bytes(b'{"a": 1}\n\xff\n')
    with pytest.raises(RunError, match="is not UTF-8 text"):
        json_lines(path, what="run file", error=RunError)
    with pytest.raises(MissingFileError, match="no such run file"):
        json_lines(tmp_path / "gone.jsonl", what="run file", error=RunError)
    path.write_text('{"a": 1}\n\n[2]\n')
    assert json_lines(path, what="run file", error=RunError) == [(1, {"a": 1}), (3, [2])]
