from __future__ import annotations

import os
import pathlib
import re
import stat
import time

import pytest
from conftest import build_fig3_3, build_fig3_5

from petrikit import NetBuilder
from petrikit.dsl import load_net
from petrikit.errors import InterchangeError
from petrikit.io import load, save
from petrikit.io.dot import GRAPHVIZ_HINT, render, to_dot
from petrikit.io.pnml import dumps_pnml, load_pnml, loads_pnml

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"

# A model.pnml the way the Model Checking Contest writes them: namespace, a
# page inside a page, a reference place standing for a place on another page.
MCC_STYLE = """<?xml version="1.0" encoding="UTF-8"?>
<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml">
  <net id="Tiny-PT-001" type="http://www.pnml.org/version-2009/grammar/ptnet">
    <name><text>Tiny-PT-001</text></name>
    <page id="page0">
      <place id="idle"><name><text>idle</text></name>
        <initialMarking><text>2</text></initialMarking></place>
      <transition id="start"><name><text>start</text></name></transition>
      <arc id="a1" source="idle" target="start"/>
      <arc id="a2" source="start" target="ref_busy"><inscription><text>3</text></inscription></arc>
      <referencePlace id="ref_busy" ref="busy"/>
      <page id="page1">
        <place id="busy"><name><text>busy</text></name></place>
        <transition id="stop"><name><text>stop</text></name></transition>
        <arc id="a3" source="busy" target="stop"><inscription><text> 3 </text></inscription></arc>
        <arc id="a4" source="stop" target="idle"/>
      </page>
    </page>
  </net>
</pnml>
"""


def test_mcc_style_multi_page_file_loads():
    net = loads_pnml(MCC_STYLE)
    assert net.name == "Tiny-PT-001"
    assert net.place_names == ("idle", "busy")
    assert net.transition_names == ("start", "stop")
    assert net.pre.tolist() == [[1, 0], [0, 3]]
    assert net.post.tolist() == [[0, 1], [3, 0]]
    assert net.initial_marking.counts.tolist() == [2, 0]


def test_pnml_without_namespace_and_parallel_arcs():
    text = """<pnml><net id="n" type="http://www.pnml.org/version-2009/grammar/ptnet"><page id="g">
      <place id="p"><initialMarking><text>1</text></initialMarking></place>
      <transition id="t"/>
      <arc id="a" source="p" target="t"/><arc id="b" source="p" target="t"/>
    </page></net></pnml>"""
    net = loads_pnml(text)
    assert net.pre.tolist() == [[2]]


@pytest.mark.parametrize("build", [build_fig3_3, build_fig3_5])
def test_petrikit_to_pnml_to_petrikit_is_lossless(build):
    net = build()
    assert loads_pnml(dumps_pnml(net)) == net


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.pn")), ids=lambda p: p.name)
def test_examples_survive_pnml(path):
    net = load_net(path)
    assert loads_pnml(dumps_pnml(net)) == net


def test_other_tools_read_the_pt_skeleton():
    # drop petrikit's own part: what remains is plain PNML any tool reads
    net = load_net(EXAMPLES / "philosophers.pn", defines={"N": 3})
    text = dumps_pnml(net)
    start = text.index("<toolspecific")
    end = text.index("</toolspecific>") + len("</toolspecific>")
    skeleton = loads_pnml(text[:start] + text[end:])
    assert skeleton.place_names == net.place_names          # names like fork[1] survive
    assert (skeleton.pre == net.pre).all()
    assert (skeleton.post == net.post).all()
    assert (skeleton.initial_marking.counts == net.initial_marking.counts).all()


def test_ids_are_valid_xml_names_even_for_odd_names():
    b = NetBuilder("odd net")
    b.place("1 place", tokens=1)
    b.place("fork[2]")
    b.transition("go!")
    b.arc("1 place", "go!")
    b.arc("go!", "fork[2]")
    text = dumps_pnml(b.build())
    assert 'id="p_1_place"' in text
    assert 'id="fork_2_"' in text
    assert 'id="go_"' in text
    assert loads_pnml(text) == b.build()


BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE lolz [
 <!ENTITY lol "lol">
 <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
 <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
 <!ENTITY lol4 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
 <!ENTITY lol5 "&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;">
 <!ENTITY lol6 "&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;">
 <!ENTITY lol7 "&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;">
 <!ENTITY lol8 "&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;">
 <!ENTITY lol9 "&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;">
]>
<pnml><net id="n"><name><text>&lol9;</text></name></net></pnml>
"""

EXTERNAL_ENTITY = """<?xml version="1.0"?>
<!DOCTYPE pnml [<!ENTITY secret SYSTEM "file:///etc/passwd">]>
<pnml><net id="n"><name><text>&secret;</text></name></net></pnml>
"""


@pytest.mark.parametrize("text", [BILLION_LAUGHS, EXTERNAL_ENTITY], ids=["laughs", "external"])
def test_hostile_xml_is_refused_fast_with_a_clear_error(text):
    started = time.process_time()
    with pytest.raises(InterchangeError, match="refused: the XML declares a DTD or entities"):
        loads_pnml(text)
    # "fast" here means no expansion happened: well under a second of CPU
    assert time.process_time() - started < 1.0


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("<pnml><net", "not well-formed XML"),
        ("<petri/>", "root element is <petri>"),
        ("<pnml/>", "holds no <net>"),
        ('<pnml><net id="n" type="http://www.pnml.org/version-2009/grammar/highlevelnet"/></pnml>',
         "not a place/transition net"),
        (('<pnml><net id="n"><place id="p"><initialMarking><text>x</text></initialMarking>'
         "</place></net></pnml>"), "initial marking of place 'p': expected a whole number"),
        (('<pnml><net id="n"><place id="p"/><place id="q"/><arc id="a" source="p" target="q"/>'
         "</net></pnml>"), "arc 'a' joins two places"),
        ('<pnml><net id="n"><place id="p"/><arc id="a" source="p" target="zz"/></net></pnml>',
         "refers to 'zz'"),
        ('<pnml><net id="n"><place id="p"/><place id="p"/></net></pnml>', "id 'p' is used twice"),
        (('<pnml><net id="n"><place id="p"/><transition id="t"/><arc id="a" source="p" '
          'target="t"/><arc id="a" source="p" target="t"/></net></pnml>'), "id 'a' is used twice"),
        (b'<?xml version="1.0" encoding="no-such-codec"?><pnml/>', "encoding Python does not know"),
        (('<pnml><net id="n"><place id="p"/><transition id="t"/><arc id="a" source="p" '
         'target="t"><type value="reset"/></arc></net></pnml>'), "type 'reset'"),
        (('<pnml><net id="n"><place id="p"/><transition id="t"/><arc id="a" source="t" '
         'target="p"><type value="inhibitor"/></arc></net></pnml>'), "goes from a transition"),
    ],
)
def test_bad_pnml_is_named(text, message):
    with pytest.raises(InterchangeError, match=message):
        loads_pnml(text)


def test_load_and_save_by_extension(tmp_path):
    net = build_fig3_5()
    for suffix in ("pn", "pnml"):
        path = tmp_path / f"net.{suffix}"
        save(net, path)
        assert load(path) == net
    with pytest.raises(InterchangeError, match=r"unknown file type '\.txt'"):
        load(tmp_path / "net.txt")
    with pytest.raises(FileNotFoundError, match=r"no such PNML file: .*missing\.pnml"):
        load_pnml(tmp_path / "missing.pnml")
    (tmp_path / "dir.pnml").mkdir()
    with pytest.raises(InterchangeError, match="cannot read"):
        load_pnml(tmp_path / "dir.pnml")


def test_dot_shows_tokens_triggers_and_inscriptions():
    text = to_dot(load_net(EXAMPLES / "fig3_5.pn"))
    assert text.startswith('digraph "fig3_5" {')
    assert 'p0 [shape=circle, label="P0\\n1\'b ++ 1\'g ++ 1\'r\\n: C"];' in text
    assert "t0 -> p2 [label=\"if x == g then 2'r else 1'g\"];" in text
    assert 'p1 -> t0 [label="2 y"];' in text
    timed = to_dot(load_net(EXAMPLES / "controller.pn"))
    assert 'label="stop\\nafter AMBER"' in timed
    assert 'label="press\\non press", style=filled' in timed


def test_rendering_without_graphviz_says_how_to_get_it(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(InterchangeError) as info:
        render(build_fig3_3(), tmp_path / "x.svg")
    assert str(info.value) == GRAPHVIZ_HINT


def test_rendering_calls_dot_with_the_format(tmp_path, monkeypatch):
    fake = tmp_path / "dot"
    fake.write_text('#!/bin/sh\n# records its arguments and its input\n'
                    'echo "$@" > "$(dirname "$0")/args"\ncat > "$(dirname "$0")/input"\n'
                    'echo done > "$3"\n')
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    out = tmp_path / "net.png"
    save(build_fig3_3(), out)
    fmt, flag, target = (tmp_path / "args").read_text().split()
    assert (fmt, flag) == ("-Tpng", "-o")
    assert pathlib.Path(target).parent == tmp_path     # a temporary beside the output ...
    assert out.read_text() == "done\n"                 # ... renamed onto it
    assert not pathlib.Path(target).exists()
    assert (tmp_path / "input").read_text() == to_dot(build_fig3_3())


def test_pages_nested_thousands_deep_are_read_without_recursion():
    pages = "".join(f'<page id="g{i}">' for i in range(5000))
    text = ('<pnml><net id="n">' + pages + '<place id="p"><initialMarking><text>2</text>'
            "</initialMarking></place>" + "</page>" * 5000 + "</net></pnml>")
    net = loads_pnml(text)
    assert net.initial_marking.counts.tolist() == [2]


PM4PY = ('<?xml version="1.0"?><pnml><net id="net1" type="http://www.pnml.org/version-2009/'
         'grammar/pnmlcoremodel"><page id="n0"><place id="p1"><name><text>source</text>'
         '</name><initialMarking><text>1</text></initialMarking></place><place id="p2">'
         '<name><text>sink</text></name></place><transition id="t1"><name><text>a</text>'
         '</name></transition><arc id="a1" source="p1" target="t1"/><arc id="a2" '
         'source="t1" target="p2"{extra}/></page></net></pnml>')


def test_pm4py_files_are_read_with_their_inhibitor_arcs():
    net = loads_pnml(PM4PY.format(extra=""))
    assert net.place_names == ("source", "sink")
    assert net.initial_marking.counts.tolist() == [1, 0]
    inhibitor = PM4PY.format(extra="").replace(
        'source="t1" target="p2"/>', 'source="p2" target="t1"><arctype><text>inhibitor'
        "</text></arctype></arc>")
    arcs = loads_pnml(inhibitor).arcs
    assert [(a.place, a.kind) for a in arcs] == [("source", "input"), ("sink", "inhibitor")]
    reset = inhibitor.replace("<text>inhibitor", "<text>reset")
    with pytest.raises(InterchangeError, match="arc 'a2' is of type 'reset'"):
        loads_pnml(reset)


INTEROP = pathlib.Path(__file__).parent / "data" / "interop"


def test_a_pm4py_fixture_reads_with_its_inhibitor_and_round_trips():
    from petrikit.analysis import reachability_graph

    net = load_pnml(INTEROP / "pm4py_inhibitor.pnml")
    assert net.name == "order handling"
    assert net.place_names == ("source", "busy", "sink")
    g = reachability_graph(net)
    # start waits until busy is empty: 2 0 0, 1 1 0, 1 0 2, 0 1 2, 0 0 4 (without the
    # inhibitor arc 0 2 0 and its successors would be reachable too)
    assert sorted(map(tuple, g.counts().tolist())) == [
        (0, 0, 4), (0, 1, 2), (1, 0, 2), (1, 1, 0), (2, 0, 0)]
    standard = re.sub(r"<toolspecific .*?</toolspecific>", "", dumps_pnml(net), flags=re.DOTALL)
    assert loads_pnml(standard) == net          # the inhibitor arc survives without petrikit


def test_a_snakes_black_token_net_reads_as_a_pt_net():
    """SNAKES' own file (tests/data/interop/README.md): black tokens as a <multiset>."""
    net = load_pnml(INTEROP / "snakes_pt.pnml")
    assert net.place_names == ("p", "q")
    assert net.initial_marking.counts.tolist() == [2, 0]
    assert [(a.place, a.transition, a.kind, a.weight) for a in net.arcs] == [
        ("p", "t", "input", 1), ("q", "t", "output", 2), ("q", "u", "input", 1)]


def test_a_snakes_colored_net_is_refused_naming_what_it_holds():
    with pytest.raises(InterchangeError, match="given as <multiset> without <text>"):
        load_pnml(INTEROP / "snakes_colored.pnml")
    text = (INTEROP / "snakes_colored.pnml").read_text()
    without_marking = re.sub(r"<initialMarking>.*?</initialMarking>", "", text, flags=re.DOTALL)
    with pytest.raises(InterchangeError, match="transition 't' has a <guard>"):
        loads_pnml(without_marking)
    without_guard = re.sub(r"<guard>.*?</guard>", "", without_marking, flags=re.DOTALL)
    with pytest.raises(InterchangeError, match="weight of arc 'p:t': given as <variable>"):
        loads_pnml(without_guard)
    black = (INTEROP / "snakes_pt.pnml").read_text()
    colored = black.replace("<token/>", '<object type="int">1</object>')
    assert colored != black
    with pytest.raises(InterchangeError, match="given as <multiset> without <text>"):
        loads_pnml(colored)             # a multiset of anything but black tokens


def test_a_marking_given_only_as_structure_is_refused_not_read_as_zero():
    text = PM4PY.format(extra="").replace(
        "<initialMarking><text>1</text></initialMarking>",
        "<initialMarking><structure><numberof/></structure></initialMarking>")
    with pytest.raises(InterchangeError, match="given as <structure> without <text>"):
        loads_pnml(text)


def test_an_edited_pt_part_disagreeing_with_the_toolspecific_part_is_refused():
    from petrikit.io.pnml import dumps_pnml

    net = load_net(EXAMPLES / "fig3_3.pn")
    text = dumps_pnml(net)
    edited = re.sub(r"(<initialMarking>\s*<text>)1(</text>)", r"\g<1>2\2", text, count=1)
    assert edited != text
    with pytest.raises(InterchangeError, match="holds 2 token\\(s\\) in the P/T part and 1"):
        loads_pnml(edited)
    assert loads_pnml(edited, prefer="toolspecific") == net
    assert loads_pnml(text) == net


def test_prefer_toolspecific_on_the_command_line(tmp_path, capsys):
    import re

    from petrikit.cli import main
    from petrikit.io.pnml import dumps_pnml

    path = tmp_path / "edited.pnml"
    path.write_text(re.sub(r"(<initialMarking>\s*<text>)1(</text>)", r"\g<1>2\2",
                           dumps_pnml(load_net(EXAMPLES / "fig3_3.pn")), count=1))
    assert main(["reach", str(path)]) == 2
    assert "edited by another tool" in capsys.readouterr().err
    assert main(["--prefer", "toolspecific", "reach", str(path)]) == 0
    assert "7 states" in capsys.readouterr().out


def test_a_colored_net_the_standard_cannot_express_gets_no_standard_part():
    from petrikit.io.pnml import dumps_pnml

    net = load_net(EXAMPLES / "producer_consumer.pn")      # unbounded integer colors
    text = dumps_pnml(net)
    assert "<place" not in text
    assert "<arc" not in text
    assert loads_pnml(text) == net                           # the toolspecific part is whole
    other_tool = text.replace("<toolspecific", '<page id="page0"><place id="x"/></page>'
                              "<toolspecific")
    with pytest.raises(InterchangeError, match="P/T part beside petrikit's colored net"):
        loads_pnml(other_tool)


def _full_reader(data: bytes, ids: bool, monkeypatch: pytest.MonkeyPatch):
    from petrikit.io import pnml_fast

    with monkeypatch.context() as m:
        m.setattr(pnml_fast, "read_plain", lambda *_: None)
        return loads_pnml(data, ids=ids)


@pytest.mark.parametrize("ids", [True, False])
def test_the_streaming_reader_gives_the_full_readers_net(ids, monkeypatch):
    # every P/T model of the contest's development set: the one-pass reader is taken,
    # and it reads the same places, transitions, weights, marking and names
    from petrikit.io.pnml_fast import read_plain

    models = sorted((pathlib.Path(__file__).parent / "data" / "mcc").glob("*-PT-*/model.pnml"))
    assert len(models) >= 10
    for path in models:
        data = path.read_bytes()
        fast = read_plain(data, ids)
        assert fast is not None, path
        slow = _full_reader(data, ids, monkeypatch)
        assert fast.name == slow.name
        assert fast.place_names == slow.place_names
        assert fast.transition_names == slow.transition_names
        assert (fast.initial_marking.counts == slow.initial_marking.counts).all()
        assert (fast.incidence == slow.incidence).all()
        assert sorted(map(str, fast.arcs)) == sorted(map(str, slow.arcs))


@pytest.mark.parametrize("extra", [
    '<referencePlace id="r" ref="p"/>',                                 # a reference node
    '<arc id="i" source="p" target="t"><type value="inhibitor"/></arc>',  # an arc type
    '<place id="x"><initialMarking><text>1_0</text></initialMarking></place>',
    '<transition id="g"><guard><text>x</text></guard></transition>',
    '<toolspecific tool="petrikit"><dsl>place p</dsl></toolspecific>',
    '<place id="p"/>',                                                  # an id twice
    '<arc id="a2" source="p" target="p"/>',                              # two places
])
def test_anything_outside_the_plain_subset_goes_to_the_full_reader(extra):
    from petrikit.io.pnml_fast import read_plain

    def doc(more: str) -> str:
        return ('<pnml><net id="n" type="http://www.pnml.org/version-2009/grammar/ptnet">'
                '<page id="pg"><place id="p"/><transition id="t"/><arc id="a" source="p" '
                f'target="t"/>{more}</page></net></pnml>')

    assert read_plain(doc(extra), True) is None
    assert read_plain(doc(""), True) is not None


def test_a_dtd_is_refused_by_the_streaming_reader_too():
    from petrikit.io.pnml_fast import read_plain

    doc = ('<?xml version="1.0"?><!DOCTYPE pnml [<!ENTITY a "aaaa">]><pnml><net id="n" '
           'type="http://www.pnml.org/version-2009/grammar/ptnet"><place id="&a;"/></net></pnml>')
    assert read_plain(doc, True) is None
    with pytest.raises(InterchangeError, match="refused: the XML declares a DTD"):
        loads_pnml(doc)


def _both_readers(doc: bytes, ids: bool = True):
    """The C scanner's net and the expat reader's (None where one leaves the document
    to the full reader)."""
    from petrikit.io import pnml_fast

    fast = pnml_fast.read_plain(doc, ids)
    saved = pnml_fast._pnmlscan
    try:
        pnml_fast._pnmlscan = None
        slow = pnml_fast.read_plain(doc, ids)
    finally:
        pnml_fast._pnmlscan = saved
    return fast, slow


def _same_net(a, b):
    return (a.name == b.name and a.place_names == b.place_names
            and a.transition_names == b.transition_names
            and (a.initial_marking.counts == b.initial_marking.counts).all()
            and (a.incidence == b.incidence).all()
            and sorted(map(str, a.arcs)) == sorted(map(str, b.arcs)))


_BASE = ('<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"><net id="n" '
         'type="http://www.pnml.org/version-2009/grammar/ptnet"><name><text> N </text></name>'
         '<page id="pg"><place id="p"><name><text>P</text></name><initialMarking><text>2'
         '</text></initialMarking></place><transition id="t"><name><text>T</text></name>'
         '</transition><arc id="a" source="p" target="t"><inscription><text>2</text>'
         '</inscription></arc>{extra}</page></net></pnml>')


@pytest.mark.parametrize("extra", [
    "",
    '<place id="q"/>',
    '<place id="q"><name><text>  spaced  </text></name></place>',
    '<place id="q"><name/></place>',
    '<place id="q"><initialMarking><text/></initialMarking></place>',
    '<place id="q"><initialMarking/></place>',
    '<place id="q"><graphics><position x="1" y="2"/></graphics></place>',
    '<place id="q"><toolspecific tool="other"><x><y/></x></toolspecific></place>',
    '<place id="q"><name><text>a<graphics/>b</text></name></place>',
    '<place id="q"><name><text>x</text><text>y</text></name></place>',
    '<place id="q"><name><text>caf\u00e9</text></name></place>',
    '<place id="q"><name><text>a\r\nb</text></name></place>',
    '<place id="q\tr"/>',
    "<place id='q'/>",
    '<place id="q" ><name ><text >q</text ></name ></place >',
    '<!-- a comment --><place id="q"/>',
    '<place id="q"><name><text>a<!-- split -->b</text></name></place>',
    '<place id="q"><name><text><!-- before -->b</text></name></place>',
    '<place id="q"><name><text><![CDATA[q]]></text></name></place>',
    '<place id="q"><name><text>a &amp; b</text></name></place>',
    '<place id="q"><place id="r"/></place>',
    '<arc id="b" source="t" target="p"/>',
    '<arc id="b" source="p" target="p"/>',
    '<arc id="b" source="t" target="p"><inscription><text>0</text></inscription></arc>',
    '<arc id="b" source="t" target="nowhere"/>',
    '<page id="inner"><place id="q"/></page>',
    '<page id="p"/>',
    '<pnml:place xmlns:pnml="x" id="q"/>',
    '<?pi data?><place id="q"/>',
    '<arc id="b" source="t" target="q"/><place id="q"/>',          # an arc before its place
    '<arc id="b" source="t" target="p"><inscription><text> 007 </text></inscription></arc>',
    ('<arc id="b" source="t" target="p"><inscription><text>1234567890123456789</text>'
     '</inscription></arc>'),
    '<arc id="p" source="t" target="p"/>',                           # an id twice
    '<place id="q"><initialMarking><text>  3 </text></initialMarking></place>',
    '<place id="q"><name><text>\u00a0q\u00a0</text></name></place>',
    '<place id="q"><name><text>q\u2003</text></name></place>',
    '<transition id="u"><name><text>P</text></name></transition>',  # a name twice: ids
])
def test_the_c_scanner_reads_what_the_expat_reader_reads(extra):
    doc = ('<?xml version="1.0" encoding="UTF-8"?>\n' + _BASE.format(extra=extra)).encode()
    for ids in (True, False):
        fast, slow = _both_readers(doc, ids)
        assert (fast is None) == (slow is None), extra
        if fast is not None:
            assert _same_net(fast, slow), extra


@pytest.mark.parametrize("head", [b"", b"\xef\xbb\xbf", b'<?xml version="1.0"?>',
                                  b"<?xml version='1.0' encoding='latin-1'?>"])
def test_the_c_scanner_and_declarations(head):
    body = _BASE.format(extra='<place id="q"><name><text>Q</text></name></place>')
    fast, slow = _both_readers(head + body.encode("latin-1"))
    assert (fast is None) == (slow is None)
    if fast is not None:
        assert _same_net(fast, slow)


def test_the_c_scanner_takes_the_contest_models():
    scanner = pytest.importorskip("petrikit.io._pnmlscan")
    models = sorted((pathlib.Path(__file__).parent / "data" / "mcc").glob("*-PT-*/model.pnml"))
    for path in models:
        assert scanner.scan(path.read_bytes()) is not None, path    # not left to Python


def test_pm4py_final_marking_becomes_a_query_check_answers(capsys):
    """PM4Py's own file (tests/data/interop/README.md): its final marking was dropped
    without a word; it is now the net's query final_marking."""
    from petrikit.cli import main

    net = load_pnml(INTEROP / "pm4py_final_marking.pnml")
    held = '"source" == 0 and "busy" == 0 and "sink" == 2'
    assert net.queries == (("final_marking", f"EF ({held})"),)
    assert main(["check", str(INTEROP / "pm4py_final_marking.pnml")]) == 0
    assert "final_marking: TRUE" in capsys.readouterr().out
    bad = (INTEROP / "pm4py_final_marking.pnml").read_text().replace('idref="sink"',
                                                                     'idref="nowhere"')
    with pytest.raises(InterchangeError, match="final marking names 'nowhere'"):
        loads_pnml(bad)
