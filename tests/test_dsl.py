from __future__ import annotations

import pathlib

import pytest
from conftest import build_fig3_3, build_fig3_5

from petrikit import Multiset, PetriError, Runner, fire
from petrikit.dsl import load_net, parse_define, parse_net, print_net
from petrikit.dsl.errors import CONTEXTS, SYNTAX_EXAMPLES
from petrikit.errors import DSLError, DSLSyntaxError

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


# ------------------------------------------------------------ the examples


def test_fig3_3_file_is_the_thesis_net():
    assert load_net(EXAMPLES / "fig3_3.pn") == build_fig3_3()


def test_fig3_5_file_is_the_thesis_net():
    assert load_net(EXAMPLES / "fig3_5.pn") == build_fig3_5()


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.pn")), ids=lambda p: p.name)
def test_every_example_loads_and_round_trips(path):
    net = load_net(path)
    assert parse_net(print_net(net)) == net


def test_parametric_family_instantiates_with_defines():
    net = load_net(EXAMPLES / "philosophers.pn", defines={"N": 7})
    assert len(net.places) == 35
    assert len(net.transitions) == 35
    assert net.transition("put_down[7]") is not None
    inputs = [a.place for a in net.arcs if a.transition == "right_first[7]" and a.kind == "input"]
    assert inputs == ["think[7]", "fork[1]"]                 # fork[i % N + 1] wraps around


def test_kanban_file_matches_the_benchmark_generator():
    net = load_net(EXAMPLES / "kanban.pn", defines={"N": 3})
    assert len(net.places) == 16
    assert len(net.transitions) == 16
    assert net.initial_marking.counts.sum() == 12


def test_controller_example_runs_against_its_events():
    from petrikit.schema.events import read_events

    net = load_net(EXAMPLES / "controller.pn")
    r = Runner(net)
    for e in read_events(EXAMPLES / "controller.events.jsonl"):
        r.signal(e.event, at=e.time, **e.payload)
    fired = [(f.time, f.transition) for f in r.advance_to(60)]
    assert fired == [(20.0, "green_elapsed"), (25.0, "press"), (28.0, "stop"),
                     (36.0, "walk_over"), (56.0, "green_elapsed")]
    assert [e.time for e in r.dropped_events] == [5.0, 40.0]


def test_producer_consumer_keeps_the_buffer_bounded():
    net = load_net(EXAMPLES / "producer_consumer.pn")
    r = Runner(net)
    worst = 0
    r.observe(lambda f: None)
    for step in range(1, 61):
        r.advance_to(step * 0.5)
        worst = max(worst, r.marking["buffer"].size)
    assert worst == 3
    assert r.marking["consumed"].size == 19


# ------------------------------------------------------------ syntax errors


@pytest.mark.parametrize(("label", "snippet"),
                         [(label, s) for label, snippets in SYNTAX_EXAMPLES.items()
                          for s in snippets])
def test_every_example_snippet_gets_its_own_message(label, snippet):
    with pytest.raises(DSLSyntaxError) as info:
        parse_net(snippet)
    assert info.value.message.startswith(label.split("{transition}")[0]), info.value.message
    if "{transition}" in label:
        assert "transition 't" in info.value.message


@pytest.mark.parametrize("prefix", CONTEXTS[1:])
def test_messages_hold_after_other_statements_and_inside_loops(prefix):
    closing = "}" * prefix.count("{")
    with pytest.raises(DSLSyntaxError, match="expected '->' between the inputs and outputs of "
                                             "transition 'take'"):
        parse_net(prefix + "place a\ntransition take : a b\n" + closing)


def test_syntax_error_prints_file_line_column_source_and_caret():
    text = "net demo\nplace p\ntransition take1: p q r\nplace r\n"
    with pytest.raises(DSLSyntaxError) as info:
        parse_net(text, filename="model.pn")
    err = info.value
    assert (err.line, err.column) == (3, 23)
    lines = str(err).splitlines()
    assert lines[0] == ("model.pn:3:23: expected '->' between the inputs and outputs of "
                        "transition 'take1' (found 'r')")
    assert lines[1] == "    transition take1: p q r"
    assert lines[2] == "    " + " " * 22 + "^"


def test_unexpected_character():
    with pytest.raises(DSLSyntaxError, match=r"<text>:1:13: unexpected character '\$'"):
        parse_net("place p = 3 $")


# ------------------------------------------------------------ semantic errors


@pytest.mark.parametrize(
    ("text", "message", "line", "column"),
    [
        ("place p\nplace p\n", "duplicate name 'p'", 2, 1),
        ("place p\ntransition t : p -> q\n", "place 'q' is not declared", 2, 21),
        ("place p\ntransition t : p -> t\n", "place 't' is not declared (it is a transition)",
         2, 21),
        ("colorset C = enum { a }\nplace p : C = b\n",
         "'b' is not a parameter, loop variable or enum member", 2, 1),
        ("colorset C = enum { a, b }\ncolorset D = enum { x }\nplace p : C = x\n",
         "token 'x' is not in color set C", 3, 1),
        ("place p : int = 1\nplace q : int\ntransition t : p(x) -> q(y)\n",
         "variable 'y' is bound by no input arc", 3, 1),
        ("place p\ntransition t : 0 p ->\n", "must be >= 1, got 0", 2, 16),
        ("place p\ntransition t : 1.5 p ->\n", "must be a whole number, got 1.5", 2, 16),
        ("for i in 3..1 { place p[i] }\n", "the range 3..1 of loop variable 'i' is empty", 1, 1),
        ("for i in 1..2000000 { place p[i] }\n", "has 2,000,000 values; at most 1,000,000",
         1, 1),
        ("for i in 1..2000 { for j in 1..1000 { place p[i,j] } }\n",
         "the loops expand to more than 1,000,000 places and transitions", 1, 1),
        (("place q\nfor i in 1..1000 { for j in 1..1000 { for k in 1..1000 { place p[i,j,k] } } }"
         "\n"), "the loops expand to more than 1,000,000", 2, 1),
        ("for i in 1..1000 { for j in 1..i { place p[i,j] transition t[i,j] : p[i,j] -> } }\n",
         "the loops expand to more than 1,000,000", 1, 1),
        ("place p = M\n", "'M' is not a parameter", 1, 1),
        ("place p : Color\n", "unknown color set 'Color'", 1, 1),
        ("param N = 1\nparam N = 2\n", "parameter 'N' is declared twice", 2, 1),
        ("place p\ntransition t after 1 on e : p ->\n", "both 'after' and 'on'", 2, 22),
        ("place p\ntransition t when true when false : p ->\n", "two 'when' clauses", 2, 24),
        ("for i in 1..2 { param N = 1 }\n", "'param' belongs at the top", 1, 17),
        ("param N = 2\nfor N in 1..2 { place p[N] }\n", "hides a parameter", 2, 1),
        ("place p with a = 1, a = 2\n", "annotation 'a' is given twice", 1, 21),
        ("colorset C = bool 0..1\n", "only int and real color sets take a range", 1, 1),
        ("place p = 1 / 0\n", "division by zero", 1, 1),
    ],
)
def test_semantic_errors_point_at_the_mistake(text, message, line, column):
    with pytest.raises(DSLError, match=message.replace("(", r"\(").replace(")", r"\)")) as info:
        parse_net(text, filename="bad.pn")
    assert (info.value.line, info.value.column) == (line, column)
    assert str(info.value).startswith(f"bad.pn:{line}:{column}: ")


def test_unknown_define_names_the_declared_parameters():
    with pytest.raises(DSLError, match=r"-D M: the net has no parameter 'M' \(parameters: N\)"):
        parse_net("param N = 1\nplace p = N\n", defines={"M": 3})


@pytest.mark.parametrize(("text", "expected"), [
    ("N=7", ("N", 7)), ("rate=0.5", ("rate", 0.5)), ("on=true", ("on", True)),
    ('s="x y"', ("s", "x y")), ("word=hello", ("word", "hello")), (" N = 3 ", ("N", 3)),
])
def test_parse_define(text, expected):
    assert parse_define(text) == expected


@pytest.mark.parametrize("text", ["N", "=3", "1N=2", "N=(1,2)"])
def test_bad_defines(text):
    with pytest.raises(DSLError):
        parse_define(text)


# ------------------------------------------------------------ language features


def test_colored_timed_synchronized_net_in_the_dsl():
    net = parse_net('''
        net sensor
        param limit = 80
        colorset Reading = real 0.0..200.0
        place armed = 1
        place alarms : Reading
        transition alarm on reading(celsius) when celsius > limit priority 2 :
            armed -> alarms(celsius) + armed
            with doc = "raise an alarm", level = 3
    ''')
    t = net.transition("alarm")
    assert t.priority == 2
    assert t.trigger.event == "reading"
    assert t.trigger.fields == ("celsius",)
    assert dict(t.annotations) == {"doc": "raise an alarm", "level": 3}
    r = Runner(net)
    r.signal("reading", at=1, celsius=90.0)
    assert [f.transition for f in r.advance_to(2)] == ["alarm"]
    assert r.marking["alarms"] == Multiset({90.0: 1})


def test_loop_variables_are_substituted_and_parameters_kept():
    net = parse_net('''
        param K = 10
        for i in 1..2 {
          place src[i] : int = i * K
          place dst[i] : int
          transition move[i] after i * K : src[i](x) -> dst[i](x + i)
        }
    ''')
    assert str(net.transition("move[2]").trigger.delay) == "2 * K"
    m = fire(net, net.initial_marking, "move[2]")
    assert m["dst[2]"] == Multiset({22: 1})


def test_nested_loops_and_multi_indices():
    net = parse_net("for i in 1..2 { for j in 1..3 { place cell[i, j] = i * j } }")
    assert net.place_names[-1] == "cell[2, 3]"
    assert net.initial_marking["cell[2, 3]"] == 6
    assert parse_net(print_net(net)) == net


def test_quoted_names_and_reserved_words():
    net = parse_net('place "on" = 1\nplace "two words"\ntransition "go!" : "on" -> "two words"')
    assert net.place_names == ("on", "two words")
    assert 'transition "go!" : "on" -> "two words"' in print_net(net)
    assert parse_net(print_net(net)) == net


def test_product_colors_and_tuple_patterns():
    net = parse_net('''
        colorset Kind = enum { small, large }
        colorset Item = Kind * int
        place stock : Item = (small, 1) ++ 2'(large, 5)
        place out : int
        transition pick : stock((large, w)) -> out(w)
    ''')
    assert net.initial_marking["stock"].size == 3
    m = fire(net, net.initial_marking, "pick")
    assert m["out"] == Multiset({5: 1})


@pytest.mark.parametrize("depth", [500, 20_000, 200_000])
def test_deep_nesting_gives_a_net_or_a_clear_error(depth):
    text = "place p = " + "(" * depth + "1" + ")" * depth
    try:
        net = parse_net(text)
    except PetriError as err:
        message = str(err)
    else:
        message = "parsed"
        assert net.initial_marking["p"] == 1
    assert message == "parsed" or "nested too deeply" in message


def test_comments_and_semicolons_are_ignored():
    net = parse_net("# a comment\nplace p = 1; place q # trailing\n;;transition t: p -> q")
    assert net.place_names == ("p", "q")


@pytest.mark.parametrize("text", ["place p = 1e309", "place p\ntransition t : 1e309 p ->",
                                  "place p : real = -1e999"])
def test_numbers_too_large_for_a_float_are_syntax_errors(text):
    # found by the fuzz test: 1e309 became inf and broke an error message
    with pytest.raises(DSLSyntaxError, match=r"the number .* is too large"):
        parse_net(text)
