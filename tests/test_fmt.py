"""``petrikit fmt``: canonical source that keeps loops, parameters and comments, so
``fmt --check`` can guard every shipped example (this test is that guard in CI)."""

from __future__ import annotations

import pathlib
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petrikit.cli import main
from petrikit.dsl import _parser, parse_statements
from petrikit.dsl.source import format_source

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "examples").rglob("*.pn"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_shipped_example_is_in_canonical_form(path):
    """It failed on every one, its own --help example included: comments were dropped."""
    assert main(["fmt", "--check", str(path)]) == 0


def test_comments_loops_and_paragraphs_are_kept():
    text = ('# a ring\nnet  ring   # the name\nparam N=3\n\n\n'
            'colorset C = enum {r,g}   # two colors\n'
            'for i in 1..N {\n   # one place a step\n place p[i] : C = 1\'r\n'
            ' transition t[i]: p[i](x) -> p[i % N + 1](x)  # on round\n}\n'
            'query q = "EF p[1] # not a comment"\n')
    assert format_source(text) == (
        "# a ring\nnet ring  # the name\nparam N = 3\n\ncolorset C = enum { r, g }  # two "
        "colors\nfor i in 1..N {\n  # one place a step\n  place p[i] : C = 1'r\n"
        "  transition t[i] : p[i](x) -> p[i % N + 1](x)  # on round\n}\n"
        'query q = "EF p[1] # not a comment"\n')


def test_long_lines_break_where_authors_break_them():
    text = ("transition produce after 1.0 : ready_to_produce + next_item(n) + free_slots -> "
            "buffer(n) + next_item(n + 1) with command = \"move\", component = \"arm\"\n")
    assert format_source(text) == (
        "transition produce after 1.0 :\n"
        "    ready_to_produce + next_item(n) + free_slots -> buffer(n) + next_item(n + 1)\n"
        '    with command = "move", component = "arm"\n')


def _tokens(text: str) -> list[str]:
    return [str(t) for t in _parser().lex(text, dont_ignore=True) if t.type != "WS"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(SHIPPED), st.randoms(use_true_random=False))
def test_any_spacing_formats_to_the_same_statements_and_comments(path, rng):
    """Each shipped example with its tokens re-spaced at random (a comment keeps its line
    end): the result parses to the same statements, keeps every comment in order, and
    formatting it again changes nothing."""
    text = path.read_text()
    tokens = _tokens(text)
    spaced = "".join(t + ("\n" if t.startswith("#") else rng.choice([" ", "  ", "\n", "\t"]))
                     for t in tokens)
    once = format_source(spaced)
    assert parse_statements(once) == parse_statements(text)
    assert re.findall(r"#[^\n]*", once) == [t.rstrip() for t in tokens if t.startswith("#")]
    assert format_source(once) == once


def test_fmt_refuses_what_it_cannot_do(tmp_path, capsys):
    net = tmp_path / "n.pn"
    net.write_text("param N = 2\nfor i in 1..N { place p[i] }\n")
    assert main(["fmt", str(net), "-D", "N=3"]) == 2
    assert "only --expand uses" in capsys.readouterr().err
    assert main(["fmt", str(net), "--expand", "-D", "N=3"]) == 0
    assert "place p[3]" in capsys.readouterr().out
    assert main(["fmt", str(net), "--expand", "--check"]) == 2
    net.write_text("place p = (\n")
    assert main(["fmt", str(net)]) == 2
    assert ":1:12:" in capsys.readouterr().err
