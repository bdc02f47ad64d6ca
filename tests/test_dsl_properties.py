"""Properties of the DSL: exact round trips, and no input ever crashes the reader."""

from __future__ import annotations

import contextlib
import pathlib

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import any_nets, plain_nets

from petrikit.dsl import parse_net, print_net
from petrikit.errors import DSLError

EXAMPLES = sorted((pathlib.Path(__file__).resolve().parents[1] / "examples").glob("*.pn"))
SOURCES = [p.read_text() for p in EXAMPLES]


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(any_nets())
def test_print_then_parse_is_the_same_net(net):
    text = print_net(net)
    again = parse_net(text)
    assert again == net
    assert print_net(again) == text


@settings(max_examples=100, deadline=None)
@given(plain_nets(max_places=10, max_transitions=10))
def test_plain_nets_round_trip(net):
    assert parse_net(print_net(net)) == net


def _read(text: str) -> None:
    with contextlib.suppress(DSLError):
        parse_net(text)


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(SOURCES), st.lists(
    st.tuples(st.integers(0, 10_000), st.integers(0, 3),
              st.sampled_from(list("(){}[]:;+-*/'\"=.,#<>!@$ \n\tabcN0123456789")) |
              st.sampled_from(["->", "..", "++", "place", "transition", "for", "when",
                               "after", "on", "1e309", "2'", "\\"])),
    min_size=1, max_size=6))
def test_mutated_examples_give_a_net_or_a_dsl_error(source, edits):
    text = source
    for position, action, piece in edits:
        at = position % (len(text) + 1)
        if action == 0:
            text = text[:at] + piece + text[at:]
        elif action == 1:
            text = text[:at] + text[at + len(piece):]
        else:
            text = text[:at] + piece + text[at + 1:]
    _read(text)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=300))
def test_random_text_gives_a_net_or_a_dsl_error(text):
    _read(text)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from([
    "place", "transition", "colorset", "param", "for", "net", "p", "q", "t", "x", "N", ":",
    "->", "+", "(", ")", "[", "]", "{", "}", "=", "..", "1", "2", "0.5", "'", "++", "when",
    "after", "on", "priority", "with", "enum", "int", "real", "in", "if", "then", "else",
    "true", "*", "/", "//", "%", ",", '"s"', ";", "\n"]), max_size=40))
def test_random_token_soup_gives_a_net_or_a_dsl_error(tokens):
    _read(" ".join(tokens))


def _both_parsers():
    from petrikit.dsl import _fast_parser, _parser

    fast = _fast_parser()
    if fast is None:  # pragma: no cover - lark-cython is a dependency on CPython
        import pytest

        pytest.skip("lark-cython is not installed: only the reference parser exists")
    return fast, _parser()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(any_nets())
def test_compiled_and_reference_parsers_agree_to_the_position(net):
    fast, pure = _both_parsers()
    text = print_net(net)
    assert repr(fast.parse(text)) == repr(pure.parse(text))


def test_compiled_and_reference_parsers_agree_on_the_examples():
    fast, pure = _both_parsers()
    for source in SOURCES:
        assert repr(fast.parse(source)) == repr(pure.parse(source))
