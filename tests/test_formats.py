"""Which file is what: net formats and demonstration kinds by suffix, by content, and
from installed packages' entry points."""

from __future__ import annotations

import pathlib
import sys
import textwrap

import pytest

from petrikit.errors import InterchangeError
from petrikit.io import demo_kind, load, load_demo, save
from petrikit.io.formats import (
    DEMONSTRATIONS,
    NET_FORMATS,
    DemonstrationKind,
    NetFormat,
    Registry,
    _net_formats,
)

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def test_a_pnml_file_is_known_by_its_contents_whatever_its_name(tmp_path):
    net = load(EXAMPLES / "fig3_3.pn")
    save(net, tmp_path / "model.pnml")
    odd = tmp_path / "model"                     # no suffix: PNML by its first bytes
    odd.write_bytes((tmp_path / "model.pnml").read_bytes())
    assert load(odd).place_names == net.place_names
    xml = tmp_path / "model.xml"                 # a suffix no format claims: the same
    xml.write_bytes(odd.read_bytes())
    assert load(xml).place_names == net.place_names
    plain = tmp_path / "fig"                     # no suffix, not XML: the DSL
    plain.write_text((EXAMPLES / "fig3_3.pn").read_text())
    assert load(plain).place_names == net.place_names


def test_unknown_and_write_only_formats_are_refused_by_name(tmp_path):
    (tmp_path / "a.txt").write_text("hello")
    with pytest.raises(InterchangeError, match=r"unknown file type '\.txt'; petrikit reads pn, "
                                               r"pnml"):
        load(tmp_path / "a.txt")
    (tmp_path / "a.dot").write_text("digraph {}")
    with pytest.raises(InterchangeError, match="dot files are written only"):
        load(tmp_path / "a.dot")
    with pytest.raises(InterchangeError, match="cannot write 'txt'"):
        save(load(EXAMPLES / "fig3_3.pn"), tmp_path / "b.txt")
    with pytest.raises(InterchangeError, match=r"-D parameters apply to \.pn files"):
        load(tmp_path / "x.pnml", defines={"N": 3})


def test_demonstration_kinds_by_suffix_folder_and_content(tmp_path):
    assert demo_kind(EXAMPLES / "reach_and_tap.csv") == "csv"
    midi = tmp_path / "take"                      # MIDI by its header, without a suffix
    midi.write_bytes(b"MThd\x00\x00\x00\x06\x00\x00\x00\x01\x01\xe0"
                     b"MTrk\x00\x00\x00\x04\x00\xff\x2f\x00")
    assert demo_kind(midi) == "midi"
    bag = tmp_path / "ros2"
    bag.mkdir()
    with pytest.raises(InterchangeError, match="not a demonstration"):
        demo_kind(bag)
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    assert demo_kind(bag) == "bag"
    with pytest.raises(InterchangeError, match="takes no option 'groups'"):
        load_demo(EXAMPLES / "reach_and_tap.csv", groups={"a": [60]})


def _install(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch, body: str,
             entry_points: str) -> None:
    """A real installed distribution: a module and a dist-info with entry points."""
    (tmp_path / "tinyformat.py").write_text(textwrap.dedent(body))
    info = tmp_path / "tinyformat-1.2.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tinyformat\nVersion: 1.2\n")
    (info / "entry_points.txt").write_text(textwrap.dedent(entry_points))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "tinyformat", raising=False)


TINY = """
    from petrikit.core.petri.net import NetBuilder
    from petrikit.io.formats import NetFormat

    def read(path, options):
        b = NetBuilder(path.stem)
        for line in path.read_text().split():
            b.place(line, tokens=1)
        return b.build()

    FORMAT = NetFormat("tiny", (".tiny",), "one place name per word", read)
    TAKEN = NetFormat("pn", (".other",), "a second pn", read)
    """


def test_an_installed_format_is_read_and_a_broken_one_is_reported(tmp_path, monkeypatch,
                                                                  caplog):
    _install(tmp_path, monkeypatch, TINY, """
        [petrikit.net_formats]
        tiny = tinyformat:FORMAT
        taken = tinyformat:TAKEN
        missing = tinyformat:NOT_THERE
        broken = no_such_module_anywhere:FORMAT
        """)
    formats = Registry("petrikit.net_formats", NetFormat, _net_formats, default="pn")
    (tmp_path / "ring.tiny").write_text("a b c")
    found = formats.for_path(tmp_path / "ring.tiny")
    assert found is not None
    assert found.read is not None
    assert found.read(tmp_path / "ring.tiny", {}).place_names == ("a", "b", "c")
    assert formats.origins["tiny"] == ("tinyformat", "1.2")
    failed = {f.entry_point: f.error for f in formats.failures}
    assert set(failed) == {"taken", "missing", "broken"}
    assert "the name 'pn' is taken" in failed["taken"]
    assert "ModuleNotFoundError" in failed["broken"]
    assert formats.get("pn").suffixes == (".pn",)            # the built-in keeps its name
    assert "not loaded" in caplog.text


def test_the_default_registries_and_load_use_installed_formats(tmp_path, monkeypatch):
    _install(tmp_path, monkeypatch, TINY, """
        [petrikit.net_formats]
        tiny = tinyformat:FORMAT
        """)
    monkeypatch.setattr(NET_FORMATS, "_items", None)      # read the entry points again
    try:
        (tmp_path / "ring.tiny").write_text("x y")
        assert load(tmp_path / "ring.tiny").place_names == ("x", "y")
        import petrikit.io

        assert "tiny" in petrikit.io.FORMATS
    finally:
        NET_FORMATS._items = None


def test_a_registered_demonstration_kind_is_used_by_learn(tmp_path, capsys):
    import numpy as np

    from petrikit.cli import main
    from petrikit.io.demo import Demonstration

    def read(path, options):
        t = np.linspace(0.0, 2.0, 201)
        x = np.interp(t, [0, 0.5, 1.0, 2.0], [0, 0, 1, 1])
        return Demonstration(t, {"arm": x[:, None]}, {"arm": ["x"]})

    DEMONSTRATIONS.add(DemonstrationKind("ramp", (".ramp",), "a test ramp", read))
    try:
        (tmp_path / "one.ramp").write_text("")
        assert demo_kind(tmp_path / "one.ramp") == "ramp"
        assert main(["learn", str(tmp_path / "one.ramp"), "--json"]) == 0
        assert '"places"' in capsys.readouterr().out
        with pytest.raises(InterchangeError, match="already registered"):
            DEMONSTRATIONS.add(DemonstrationKind("ramp", (".r2",), "again", read))
    finally:
        DEMONSTRATIONS.remove("ramp")
    assert "ramp" not in DEMONSTRATIONS.names()


def _performance(path: pathlib.Path, events: list[tuple[int, str, int]]) -> None:
    """A one-track MIDI file from (tick, note_on|note_off, note), 480 ticks a beat."""
    mido = pytest.importorskip("mido")
    mid = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    now = 0
    for tick, kind, note in events:
        track.append(mido.Message(kind, note=note, velocity=64, time=tick - now))
        now = tick
    mid.save(path)


def test_a_midi_performance_is_segmented_through_the_segmenter_protocol(tmp_path):
    from petrikit.io.midi import load_midi
    from petrikit.profiles.tpn.learn import segment

    path = tmp_path / "legato.mid"
    # 60 released and struck again at one tick; 62 pressed while 64 (same hand) is held
    _performance(path, [(0, "note_on", 60), (480, "note_off", 60), (480, "note_on", 60),
                        (960, "note_off", 60), (960, "note_on", 64), (1200, "note_on", 62),
                        (1440, "note_off", 64), (1680, "note_off", 62)])
    demo = load_midi(path, groups={"hand": [62, 64]})
    assert demo.clock == "events"
    streams = segment(demo, segmenter="midi-notes")
    assert [(s.primitive, s.start, s.end) for s in streams["note60"]] == [
        ("press", 0.0, 0.5), ("press", 0.5, 1.0)]               # two presses, no gap
    assert [(s.primitive, s.goal, s.start, s.end) for s in streams["hand"]] == [
        ("press", (64.0,), 1.0, 1.5), ("press", (62.0,), 1.5, 1.75)]   # 62 waits for 64


def test_a_note_wholly_inside_another_of_its_component_is_reported(tmp_path):
    from petrikit.io.midi import load_midi

    path = tmp_path / "inside.mid"
    _performance(path, [(0, "note_on", 60), (100, "note_on", 62), (200, "note_off", 62),
                        (480, "note_off", 60)])
    with pytest.warns(UserWarning, match="1 note"):
        demo = load_midi(path, groups={"hand": [60, 62]})
    assert list(demo.components) == ["hand"]
    with pytest.raises(InterchangeError, match="in both 'a' and 'b'"):
        load_midi(path, groups={"a": [60], "b": [60]})
