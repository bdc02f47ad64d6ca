"""Notebook display: nets, state spaces, reports and TPN runs show as SVG or HTML."""

from __future__ import annotations

import pathlib
import xml.etree.ElementTree as ET

import pytest

from petrikit.analysis import analyse, boundedness, reachability_graph
from petrikit.dsl import parse_net
from petrikit.io import load
from petrikit.view import svg

EXAMPLES = pathlib.Path(__file__).parent.parent / "examples"
NS = "{http://www.w3.org/2000/svg}"


def texts(picture: str) -> list[str]:
    root = ET.fromstring(picture)           # well-formed, or this raises
    return [t.text or "" for t in root.iter(f"{NS}text")]


@pytest.fixture
def no_graphviz(monkeypatch):
    monkeypatch.setattr(svg.shutil, "which", lambda name: None)


def test_a_net_draws_itself_without_graphviz(no_graphviz):
    net = load(EXAMPLES / "fig3_3.pn")
    shown = texts(net._repr_svg_())
    for name in ("P0", "P1", "P2", "P3", "P4", "T0", "T1", "T2", "T3"):
        assert name in shown
    assert "1" in shown                    # P0's token
    assert "2" in shown                    # the weight of T0 -> P3


def test_colored_tokens_and_inscriptions_are_escaped(no_graphviz):
    net = parse_net('place a : string = "<b>&"\nplace b : string\ntransition t : a(x) -> b(x)')
    picture = net._repr_svg_()
    titles = [e.text or "" for e in ET.fromstring(picture).iter("{http://www.w3.org/2000/svg}title")]
    assert any("<b>&" in t for t in titles)          # the whole token, in the tooltip
    assert "&lt;b&gt;&amp;" in picture


def test_the_picture_keeps_every_fact_and_is_the_same_under_any_hash_seed(no_graphviz):
    """The weight of 2 P1(y) was dropped; tokens overflowed their circles; each layer's
    order came from a set, so philosophers.pn gave three SVGs under three hash seeds."""
    import subprocess
    import sys

    picture = load(EXAMPLES / "fig3_5.pn")._repr_svg_()
    shown = texts(picture)
    assert "2 y" in shown                                   # weight and term
    assert "3" in shown                                     # P0's three tokens, counted
    assert all(len(t) <= 4 for t in shown if t.startswith('"'))
    code = ("from petrikit.io import load; from petrikit.view.svg import net_svg; "
            f"print(net_svg(load({str(EXAMPLES / 'philosophers.pn')!r}), engine='builtin'))")
    drawn = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            env={"PYTHONHASHSEED": seed, "PATH": ""}, check=True).stdout
             for seed in ("1", "2", "3")}
    assert len(drawn) == 1

def test_a_large_net_shows_a_summary(no_graphviz):
    text = "\n".join(f"place p{i} = 1\ntransition t{i} : p{i} -> p{i}" for i in range(600))
    shown = " ".join(texts(parse_net(text)._repr_svg_()))
    assert "600 places (600 marked), 600 transitions" in shown
    assert "too large to draw here" in shown


def test_a_state_space_draws_its_states_or_a_summary():
    small = reachability_graph(load(EXAMPLES / "fig3_3.pn"))
    shown = texts(small._repr_svg_())
    assert [str(i) for i in range(small.n_states)] == [t for t in shown if t.isdigit()][
        -small.n_states:]
    assert "T0" in shown
    big = reachability_graph(load(EXAMPLES / "kanban.pn"))
    assert big.n_states > svg.MAX_STATES
    summary = " ".join(texts(big._repr_svg_()))
    assert f"{big.n_states} states" in summary
    assert "not drawn" in summary


def test_reports_are_tables_with_their_traces():
    report = analyse(load(EXAMPLES / "philosophers.pn"))
    page = report._repr_html_()
    assert "shortest trace to a deadlock" in page
    assert " ".join(report.deadlock_trace) in page
    unbounded = boundedness(parse_net("place a = 1\nplace b\ntransition t : a -> a + b"))
    page = unbounded._repr_html_()
    assert "unbounded" in page
    assert "witness" in page


def test_a_tpn_run_is_a_timeline():
    from petrikit.plugins.executors.sim import SimExecutor
    from petrikit.profiles.tpn.controller import TPNController
    from petrikit.profiles.tpn.learn import learn
    from petrikit.worlds.scripted import perform

    net = learn(perform({"arm": [("move", 1.0, 0.5), ("wait", 0.4), ("move", 0.0, 0.5)],
                         "hand": [("wait", 0.6), ("move", 1.0, 0.3)]}, seed=1))
    report = TPNController(net, SimExecutor()).run()
    picture = report._repr_svg_()
    shown = texts(picture)
    assert shown[:2] == ["arm", "hand"]
    root = ET.fromstring(picture)
    bars = [g for g in root.iter(f"{NS}g") if g.get("class") == "symbol"]
    assert len(bars) == len(report.dispatched)


def test_reports_show_themselves_in_a_notebook():
    """check, query and mcc results have an HTML display and a short repr, in the words
    the command line prints (a CheckReport's repr was a 3 kB dataclass dump)."""
    from petrikit import analysis, mcc
    from petrikit.dsl import load_net

    report = analysis.check(load_net(EXAMPLES / "philosophers.pn"))
    assert repr(report) == ("<CheckReport philosophers: bounded: yes, safe: yes, "
                            "deadlock-free: no, quasi-live: yes, live: no, reversible: no, "
                            "243 states>")
    html = report._repr_html_()
    for line in report.summary():
        assert line.split(":")[0] in html
    assert "deadlock (2 in all)" in html
    assert html.count("<tr>") == len(report.net.places) + 1      # a row a place
    answer = analysis.query(load_net(EXAMPLES / "kanban.pn"), "AG not deadlock")
    assert "AG not deadlock: TRUE" in answer._repr_html_()
    outcome = mcc.run(EXAMPLES.parent / "tests" / "data" / "mcc" / "Kanban-PT-00005",
                      "ReachabilityDeadlock", timeout=60, jobs=1)
    assert "FORMULA ReachabilityDeadlock FALSE TECHNIQUES" in outcome._repr_html_()
