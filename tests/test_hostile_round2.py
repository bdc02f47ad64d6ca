"""The second round of hostile input (issue 22): numbers past int64 in questions, property
files that are deep, long, oddly encoded or forge result lines, budgets that are not
numbers, a clock tick larger than the task.  Each family gets a one-line error and exit 2
(or an answer), never a traceback or a hang."""

from __future__ import annotations

import pathlib
import shutil

import pytest

from petrikit.cli import main

DATA = pathlib.Path(__file__).parent / "data" / "mcc"
EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"
ROBOT = DATA / "RobotManipulation-PT-00002"
BIG = "99999999999999999999"


def _no_traceback(err: str) -> None:
    assert "Traceback" not in err
    assert "Error:" not in err.replace("Error: Invalid value", "")


# ------------------------------------------------------------ numbers past int64


@pytest.mark.parametrize(("query", "answer"), [
    (f"EF P0 >= {BIG}", "FALSE"),
    (f"AG P0 <= {BIG}", "TRUE"),
    (f"EF {BIG} * P0 >= 1", "TRUE"),
    (f"EF P0 - {BIG} * P3 >= 1", "TRUE"),
    (f"AG P0 + P3 + {BIG}0000 > 1", "TRUE"),
    (f"EF {BIG}{BIG} * P3 <= {BIG}", "TRUE"),
])
def test_queries_with_numbers_past_int64_are_answered_exactly(capsys, query, answer):
    rc = main(["query", str(EXAMPLES / "fig3_3.pn"), query])
    out, err = capsys.readouterr()
    _no_traceback(err)
    assert f": {answer} " in out
    assert rc == (0 if answer == "TRUE" else 1)


def test_query_declarations_with_numbers_past_int64(tmp_path, capsys):
    net = tmp_path / "q.pn"
    net.write_text(f'place p = 1\ntransition t : p -> p\nquery big = "EF p >= {BIG}"\n'
                   f'query f = "EF {BIG} * p >= 1"\n')
    assert main(["query", str(net)]) == 1
    out, err = capsys.readouterr()
    _no_traceback(err)
    assert "big: FALSE" in out
    assert "f: TRUE" in out


def test_counts_near_2_63_are_summed_exactly_in_queries(tmp_path, capsys):
    net = tmp_path / "n.pn"
    net.write_text("place a = 9223372036854775807\nplace b = 9223372036854775807\n"
                   "transition t : a -> a\n")
    # a + b is 2**64 - 2 in every marking: int64 arithmetic would wrap it to -2
    assert main(["query", str(net), "AG a + b >= 18446744073709551614",
                 "EF a + b <= 0"]) == 1
    out, _ = capsys.readouterr()
    assert "AG a + b >= 18446744073709551614: TRUE" in out
    assert "EF a + b <= 0: FALSE" in out


# ------------------------------------------------------------ hostile property files


def _model(tmp_path: pathlib.Path, name: str, body: str) -> pathlib.Path:
    shutil.copy(ROBOT / "model.pnml", tmp_path / "model.pnml")
    (tmp_path / name).write_text(body)
    return tmp_path


def _prop(ident: str, formula: str) -> str:
    return (f"<property-set><property><id>{ident}</id><formula>{formula}</formula>"
            "</property></property-set>")


def _le(a: str, b: str) -> str:
    return f"<exists-path><finally><integer-le>{a}{b}</integer-le></finally></exists-path>"


TOKENS = "<tokens-count><place>move</place></tokens-count>"


@pytest.mark.parametrize("constant", [
    f"<integer-constant>{BIG}</integer-constant>",
    (f"<integer-product><integer-constant>{BIG}</integer-constant>"
    f"<integer-constant>{BIG}</integer-constant>{TOKENS}</integer-product>"),
    (f"<integer-product>{''.join(f'<integer-constant>{BIG}</integer-constant>' for _ in range(40))}"
    "</integer-product>"),
])
def test_mcc_constants_and_products_past_int64(tmp_path, capsys, constant):
    folder = _model(tmp_path, "ReachabilityCardinality.xml",
                    _prop("R-00", _le(constant, TOKENS)))
    assert main(["mcc", str(folder), "--examination", "ReachabilityCardinality",
                 "--timeout", "20"]) in (0, 3)
    out, err = capsys.readouterr()
    _no_traceback(err)
    assert out.startswith("FORMULA R-00 ")


@pytest.mark.parametrize("depth", [990, 1_990])
def test_deep_property_files_are_read_up_to_the_documented_limit(tmp_path, capsys, depth):
    inner = "<true/>"
    for _ in range(depth // 2):
        inner = f"<negation><negation>{inner}</negation></negation>"
    folder = _model(tmp_path, "ReachabilityCardinality.xml",
                    _prop("D-00", f"<exists-path><finally>{inner}</finally></exists-path>"))
    assert main(["mcc", str(folder), "--examination", "ReachabilityCardinality",
                 "--timeout", "20"]) == 0
    out, err = capsys.readouterr()
    _no_traceback(err)
    assert "FORMULA D-00 TRUE" in out


def test_deeper_than_the_limit_is_refused_by_name(tmp_path, capsys):
    inner = "<true/>"
    for _ in range(1_100):
        inner = f"<negation><negation>{inner}</negation></negation>"
    folder = _model(tmp_path, "ReachabilityCardinality.xml",
                    _prop("D-00", f"<exists-path><finally>{inner}</finally></exists-path>"))
    assert main(["mcc", str(folder), "--examination", "ReachabilityCardinality"]) == 2
    err = capsys.readouterr().err
    _no_traceback(err)
    assert "nested more than 2000 deep" in err


@pytest.mark.parametrize("encoding", ["UTF-7", "x-made-up", "EBCDIC-US"])
def test_an_unreadable_xml_encoding_is_named(tmp_path, capsys, encoding):
    folder = _model(tmp_path, "UpperBounds.xml", "")
    (folder / "UpperBounds.xml").write_bytes(
        f'<?xml version="1.0" encoding="{encoding}"?>'.encode()
        + _prop("U-00", "<place-bound><place>move</place></place-bound>").encode())
    assert main(["mcc", str(folder), "--examination", "UpperBounds"]) == 2
    err = capsys.readouterr().err
    _no_traceback(err)
    assert "UpperBounds.xml" in err


@pytest.mark.parametrize("ident", ["x\nFORMULA Forged-01 TRUE TECHNIQUES X", "a b",
                                   "tab\there", "nel\x85x", "nl\u2028x", "cr&#13;x"])
def test_an_id_that_could_forge_a_result_line_is_refused(tmp_path, capsys, ident):
    folder = _model(tmp_path, "UpperBounds.xml",
                    _prop(ident, "<place-bound><place>move</place></place-bound>"))
    assert main(["mcc", str(folder), "--examination", "UpperBounds"]) == 2
    out, err = capsys.readouterr()
    _no_traceback(err)
    assert "Forged" not in out
    assert "space or a control character" in err


def test_a_long_text_in_a_property_file_is_read_in_linear_time(tmp_path, capsys):
    # a megabyte of newlines inside <id>: joined once, not added up piece by piece
    folder = _model(tmp_path, "UpperBounds.xml",
                    _prop("\n" * 1_000_000 + "U-00",
                          "<place-bound><place>move</place></place-bound>"))
    assert main(["mcc", str(folder), "--examination", "UpperBounds",
                 "--timeout", "20"]) == 0
    assert capsys.readouterr().out.startswith("FORMULA U-00 ")


# ------------------------------------------------------------ budgets and clocks


@pytest.mark.parametrize("args", [
    ["check", "--timeout", "nan"], ["check", "--timeout", "inf"],
    ["check", "--max-memory", "0.5"], ["reach", "--timeout", "nan"],
    ["query", "--timeout", "nan"],
])
def test_budgets_that_are_not_sizes_are_refused(capsys, args):
    assert main([args[0], str(EXAMPLES / "fig3_3.pn"), *args[1:]]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert args[1] in err or "memory size" in err


def test_a_time_confinement_that_is_not_a_number_is_refused(monkeypatch, capsys):
    monkeypatch.setenv("BK_TIME_CONFINEMENT", "nan")
    assert main(["mcc", str(ROBOT), "--examination", "OneSafe"]) == 2
    assert "time confinement" in capsys.readouterr().err


@pytest.mark.parametrize("tick", ["1e12", "1e300"])
def test_a_tick_longer_than_the_task_still_ends(tmp_path, capsys, tick):
    task = tmp_path / "task.pn"
    assert main(["learn", str(EXAMPLES / "reach_and_tap.csv"), "-o", str(task)]) == 0
    assert main(["play", str(task), "--tick", tick]) == 0
    assert "execution symbols completed" in capsys.readouterr().out


# ------------------------------------------------------------ writing only regular files


def _net(tmp_path):
    src = tmp_path / "src.pn"
    src.write_text("place  p=1\ntransition t : p -> p\n")
    return src


def test_output_through_a_symlink_writes_its_target_and_keeps_the_link(tmp_path, capsys):
    import os

    src = _net(tmp_path)
    real = tmp_path / "real.pn"
    real.write_text("old\n")
    link = tmp_path / "link.pn"
    os.symlink(real, link)
    assert main(["convert", str(src), "--to", "pn", "-o", str(link)]) == 0
    assert link.is_symlink()
    assert "place p = 1" in real.read_text()
    # fmt --write through a link formats the file the link names
    messy = tmp_path / "messy.pn"
    messy.write_text("place  q=2\n")
    alias = tmp_path / "alias.pn"
    os.symlink(messy, alias)
    assert main(["fmt", "--write", str(alias)]) == 0
    assert alias.is_symlink()
    assert "place q = 2" in messy.read_text()


@pytest.mark.parametrize("kind", ["fifo", "hardlink", "directory", "device"])
def test_anything_but_a_regular_file_is_refused_by_name(tmp_path, capsys, kind):
    import os
    import stat

    src = _net(tmp_path)
    target = tmp_path / "out"
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "hardlink":
        target.write_text("mine\n")
        os.link(target, tmp_path / "other")
    elif kind == "directory":
        target.mkdir()
    else:
        if os.geteuid() != 0:
            pytest.skip("making a device node needs root")
        os.mknod(target, 0o600 | stat.S_IFCHR, os.makedev(1, 3))   # like /dev/null
    before = os.lstat(target)
    assert main(["convert", str(src), "--to", "pn", "-o", str(target)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert str(target) in err
    after = os.lstat(target)
    assert (after.st_mode, after.st_ino) == (before.st_mode, before.st_ino)
    if kind == "hardlink":
        assert target.read_text() == "mine\n"
        assert after.st_nlink == 2


# ------------------------------------------------------------ event payloads


@pytest.mark.parametrize(("value", "message"), [
    ("[1,2]", "is a list"), ('{"a":1}', "is a dict"),
])
def test_an_event_field_that_cannot_be_a_token_is_refused(tmp_path, capsys, value, message):
    from petrikit.io.demo import save_csv
    from petrikit.worlds.scripted import perform

    save_csv(perform({"arm": [("move", (1.0, 0.5), 0.5), ("wait", 0.4),
                              ("move", (0.0, 0.0), 0.5)]}, seed=1, jitter=0.0),
             tmp_path / "d.csv")
    task = tmp_path / "t.pn"
    assert main(["learn", str(tmp_path / "d.csv"), "--observe", "obs(dx): arm.x0 = x0 + dx",
                 "-o", str(task)]) == 0
    capsys.readouterr()
    assert main(["play", str(task), "--event", f"obs dx={value}"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert message in err


def test_runner_signal_refuses_unfit_payloads():
    from petrikit import NetBuilder, Runner
    from petrikit.errors import RunnerError

    b = NetBuilder("e")
    b.place("p", tokens=1)
    b.transition("t", on="go")
    b.arc("p", "t")
    runner = Runner(b.build())
    for value, message in [([1], "list"), (float("nan"), "nan"), (1 << 5000, "bits"),
                           ({1}, "set"), (("a", [1]), "list")]:
        with pytest.raises(RunnerError, match=message):
            runner.signal("go", x=value)
    runner.signal("go", x=(1, "a", 2.5, True))


# ------------------------------------------------------------ MIDI headers


def _midi(division: int = 480, track_claims: int | None = None,
          header_claims: int = 6) -> bytes:
    import struct

    events = b"\x00\x90\x3c\x40\x83\x60\x80\x3c\x00\x00\xff\x2f\x00"
    track = b"MTrk" + struct.pack(">I", len(events) if track_claims is None
                                  else track_claims) + events
    return b"MThd" + struct.pack(">IHHH", header_claims, 0, 1, division) + track


@pytest.mark.parametrize(("data", "message"), [
    (_midi(division=0), "division is 0"),
    (_midi(track_claims=0xE8D4A510), "claims 3,906,250,000 bytes"),
    (_midi(header_claims=0xE8D4A510), "claims 3,906,250,000 bytes"),
])
def test_midi_headers_that_lie_are_refused_before_reading(tmp_path, capsys, data, message):
    path = tmp_path / "take.mid"
    path.write_bytes(data)
    assert main(["learn", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert message in err


def test_an_honest_midi_file_of_the_same_shape_is_learned(tmp_path, capsys):
    path = tmp_path / "take.mid"
    path.write_bytes(_midi())
    assert main(["learn", str(path)]) == 0
    assert "transition" in capsys.readouterr().out


# ------------------------------------------------------------ traces and runs to view


@pytest.mark.parametrize(("data", "message"), [
    (b"\xff\xfe[1,2", "not UTF-8"),
    (b"[" * 5000 + b"]" * 5000, "nested more than 100"),
    (b'{"a":' * 5000 + b"1" + b"}" * 5000, "nested more than 100"),
])
@pytest.mark.parametrize("option", ["--trace", "--run"])
def test_a_trace_or_run_that_is_not_json_is_named(tmp_path, capsys, data, message, option):
    path = tmp_path / "in.json"
    path.write_bytes(data)
    assert main(["view", str(EXAMPLES / "fig3_3.pn"), option, str(path),
                 "-o", str(tmp_path / "v.html")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert message in err


# ------------------------------------------------------------ colors: lazy and bounded

GUARDED = """colorset Big = int 0..99999
place a : Big = 1
place b : Big = 2
place c : Big
transition t when x + y < 0 : a(x) + b(y) -> c(x)
"""


def test_a_guard_that_rejects_every_binding_stops_on_the_budget(tmp_path, capsys):
    from petrikit.analysis.budget import Budget
    from petrikit.core.petri.unfolding import UnfoldError, unfold
    from petrikit.dsl import parse_net

    net = parse_net(GUARDED)
    with pytest.raises(UnfoldError, match=r"stopped after trying .* bindings: timeout"):
        unfold(net, budget=Budget(timeout=0.5), prune=False)
    # only x = 1 and y = 2 can ever be there: one candidate, which the guard rejects
    pruned = unfold(net, budget=Budget(timeout=0.5))
    assert len(pruned.net.transitions) == 0
    path = tmp_path / "g.pn"
    path.write_text(GUARDED)
    assert main(["query", str(path), "EF c >= 1", "--timeout", "3"]) == 1
    assert "EF c >= 1: FALSE" in capsys.readouterr().out


def test_the_binding_search_is_bounded_without_a_budget(monkeypatch):
    from petrikit.core.petri import unfolding
    from petrikit.dsl import parse_net

    monkeypatch.setattr(unfolding, "MIN_TRIES", 50_000)
    with pytest.raises(unfolding.UnfoldError, match="the guards reject nearly all"):
        unfolding.unfold(parse_net(GUARDED), max_transitions=1_000, prune=False)


@pytest.mark.parametrize("text", [
    "colorset Big = int 1..1000000000\nplace p : Big = 5\ntransition t : p(x) -> p(x)\n",
    "colorset C = enum { a, b, c }\ncolorset P = " + " * ".join(["C"] * 20)
    + "\nplace p : P\ntransition t : p(x) -> p(x)\n",
])
def test_large_color_sets_are_never_listed(text):
    from petrikit.analysis.report import check
    from petrikit.core.petri.unfolding import UnfoldError, finite_unfolding, unfold
    from petrikit.dsl import parse_net

    net = parse_net(text)
    with pytest.raises(UnfoldError, match="more than 2,000,000 places"):
        unfold(net, prune=False)                  # refused before listing a color
    # the colors that can be there are few: the unfolding lists those alone
    u = finite_unfolding(net)
    assert u is not None
    assert len(u.net.places) <= 1
    report = check(net)
    assert report.bounds.bounded is True


def test_a_large_range_is_counted_not_listed():
    from petrikit.core.petri.colors import MAX_LISTED, IntColors, ProductColors
    from petrikit.errors import ColorError

    big = IntColors("Big", 1, 10**9)
    assert big.cardinality() == 10**9
    assert big.contains(123_456_789)
    with pytest.raises(ColorError, match="never listed"):
        big.values()
    small = IntColors("S", 0, 2)
    assert ProductColors("P", (small,) * 20).cardinality() == 3**20 > MAX_LISTED


def test_a_symmetric_marking_too_large_to_explore_is_refused(tmp_path, monkeypatch):
    from petrikit.errors import InterchangeError
    from petrikit.io import symmetric
    from petrikit.io.pnml import loads_pnml

    monkeypatch.setattr(symmetric, "MAX_MARKED_COLORS", 200_000)

    head = ('<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"><net id="n" '
            'type="http://www.pnml.org/version-2009/grammar/symmetricnet"><page id="g">')
    decl = ('<declaration><structure><declarations><namedsort id="c" name="C">'
            '<finiteintrange start="1" end="99999"/></namedsort></declarations></structure>'
            '</declaration>')
    places = "".join(
        f'<place id="p{i}"><type><structure><usersort declaration="c"/></structure></type>'
        '<hlinitialMarking><structure><all><usersort declaration="c"/></all></structure>'
        '</hlinitialMarking></place>' for i in range(3))
    with pytest.raises(InterchangeError, match=r"more than 200,000 .place, color. pairs"):
        loads_pnml(head + places + "</page>" + decl + "</net></pnml>", ids=True)


def test_terms_nested_900_deep_are_read(tmp_path):
    from petrikit.io.pnml import loads_pnml

    head = ('<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"><net id="n" '
            'type="http://www.pnml.org/version-2009/grammar/symmetricnet"><page id="g">')
    decl = ('<declaration><structure><declarations><namedsort id="c" name="C">'
            '<cyclicenumeration><feconstant id="c1" name="1"/><feconstant id="c2" '
            'name="2"/></cyclicenumeration></namedsort><variabledecl id="vx" name="x">'
            '<usersort declaration="c"/></variabledecl></declarations></structure>'
            '</declaration>')
    arc = ('<arc id="a{k}" source="{s}" target="{t}"><hlinscription><structure><numberof>'
           '<subterm><numberconstant value="1"><positive/></numberconstant></subterm>'
           '<subterm>{term}</subterm></numberof></structure></hlinscription></arc>')
    x = '<variable refvariable="vx"/>'
    term = x
    for _ in range(900):
        term = f"<successor><subterm>{term}</subterm></successor>"
    place = ('<place id="p"><type><structure><usersort declaration="c"/></structure></type>'
             '<hlinitialMarking><structure><all><usersort declaration="c"/></all>'
             '</structure></hlinitialMarking></place>')
    text = (head + place + '<transition id="t"/>' + arc.format(k=1, s="p", t="t", term=x)
            + arc.format(k=2, s="t", t="p", term=term) + "</page>" + decl + "</net></pnml>")
    net = loads_pnml(text, ids=True)
    assert net.transition_names == ("t",)


# ------------------------------------------------------------ reach on an infinite space


def test_reach_says_an_unbounded_net_is_infinite_and_stops(capsys):
    import json

    assert main(["reach", str(EXAMPLES / "producer_consumer.pn")]) == 3
    err = capsys.readouterr().err
    assert "is unbounded, so its state space is infinite" in err
    assert "consumed" in err
    assert main(["reach", str(EXAMPLES / "producer_consumer.pn"), "--json",
                 "--max-states", "500"]) == 3
    data = json.loads(capsys.readouterr().out)
    assert data["states"] == 500
    assert data["unbounded"]["place"] == "consumed"


def test_reach_of_a_bounded_net_looks_for_no_pump(capsys):
    assert main(["reach", str(EXAMPLES / "fig3_3.pn")]) == 0
    assert "unbounded" not in capsys.readouterr().err


# ------------------------------------------------------------ input sizes


def test_a_huge_name_is_refused_before_parsing(tmp_path, capsys):
    path = tmp_path / "n.pn"
    path.write_text("place " + "a" * 200_000 + "\n")
    assert main(["fmt", str(path)]) == 2
    err = capsys.readouterr().err
    assert "a word of more than 10,000 characters" in err
    assert ":1:7:" in err


def test_many_plain_places_are_counted_before_parsing(tmp_path, capsys, monkeypatch):
    from petrikit.dsl import compile as dsl_compile

    monkeypatch.setattr(dsl_compile, "MAX_INSTANCES", 1_000)
    path = tmp_path / "n.pn"
    path.write_text("".join(f"place p{i}\n" for i in range(20_000)))
    assert main(["fmt", "--expand", str(path)]) == 2
    err = capsys.readouterr().err
    assert "more than 1,000 places and transitions" in err
    assert "loops" not in err                       # the file has none
    assert ":1001:" in err


def test_a_device_is_read_no_further_than_the_limit(capsys, monkeypatch):
    from petrikit import dsl

    monkeypatch.setattr(dsl, "MAX_SOURCE", 1_000)
    assert main(["fmt", "/dev/zero"]) == 2
    assert "larger than 1,000 bytes" in capsys.readouterr().err
