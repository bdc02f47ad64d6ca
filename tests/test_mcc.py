"""The Model Checking Contest examinations against the contest's consensus answers.

``tests/data/mcc`` holds twelve place/transition models of the public MCC 2025
development set with their property files and ``expected.txt``.  Every answer
petrikit prints must be the expected one; on the bounded models every question
must be answered.
"""

from __future__ import annotations

import json
import pathlib

import pytest

from petrikit import mcc
from petrikit.cli import main

DATA = pathlib.Path(__file__).parent / "data" / "mcc"
MODELS = sorted(p.name for p in DATA.iterdir() if p.is_dir())
UNBOUNDED = {"DoubleLock-PT-p1s1", "FunctionPointer-PT-a002"}


def _expected(folder: pathlib.Path) -> dict[str, str]:
    out = {}
    for line in (folder / "expected.txt").read_text().splitlines():
        words = line.split()
        if words[0] == "FORMULA":
            out[words[1]] = words[2]
        elif words[0] == "STATE_SPACE":
            out["STATE_SPACE " + words[1]] = words[2]
    return out


def _check(folder: pathlib.Path, outcome: mcc.Outcome) -> int:
    """Assert every printed answer is the contest's; return how many were printed."""
    expected = _expected(folder)
    answered = 0
    for line in outcome.lines:
        words = line.split()
        if words[0] == "FORMULA":
            # a few formulas of the unbounded models have no consensus answer
            assert expected.get(words[1], words[2]) == words[2], (folder.name, line)
            assert words[3] == "TECHNIQUES", line
            assert len(words) > 4, line
            answered += 1
        elif words[0] == "STATE_SPACE":
            assert expected["STATE_SPACE " + words[1]] == words[2], (folder.name, line)
            answered += 1
        else:
            assert line == "CANNOT_COMPUTE", line
    return answered


@pytest.mark.parametrize("model", MODELS)
def test_every_answer_is_the_contests_and_bounded_models_are_answered_fully(model):
    folder = DATA / model
    timeout = 3.0 if model in UNBOUNDED else 120.0
    for exam in mcc.EXAMINATIONS:
        if exam in mcc.TEMPORAL:
            continue                # below, one test per examination
        outcome = mcc.run(folder, exam, timeout=timeout)
        answered = _check(folder, outcome)
        if model in UNBOUNDED:
            continue
        if exam in mcc.PROPERTY_FILES:
            assert answered == 16, (exam, outcome.lines)
        elif exam == "StateSpace":
            assert answered == 4, outcome.lines
        else:
            assert answered == 1, (exam, outcome.lines)
        assert outcome.complete


# Kanban(5) (2.5 million markings) answers all four in 3-25 s each; LTLFireability is
# asked here, the others by benchmarks/mcc_devset.py, to keep the suite short
SLOW = {("Kanban-PT-00005", e) for e in mcc.TEMPORAL if e != "LTLFireability"}


@pytest.mark.parametrize("exam", mcc.TEMPORAL)
@pytest.mark.parametrize("model", MODELS)
def test_ctl_and_ltl_answers_are_the_contests_and_bounded_models_answer_all(model, exam):
    if (model, exam) in SLOW:
        pytest.skip("asked by benchmarks/mcc_devset.py (the suite stays under 5 minutes)")
    folder = DATA / model
    outcome = mcc.run(folder, exam, timeout=2.0 if model in UNBOUNDED else 120.0)
    answered = _check(folder, outcome)
    if model in UNBOUNDED:
        assert answered >= 1, outcome.lines        # answered from partial spaces
    else:
        assert answered == 16, (exam, outcome.lines)
        assert outcome.complete


@pytest.mark.parametrize("model", sorted(UNBOUNDED))
def test_unbounded_models_answer_the_global_examinations_and_skip_the_state_space(model):
    folder = DATA / model
    for exam in mcc.GLOBAL:
        assert _check(folder, mcc.run(folder, exam, timeout=5)) == 1, exam
    assert mcc.run(folder, "StateSpace", timeout=1).lines == ["CANNOT_COMPUTE"]


@pytest.mark.parametrize("family", ["SharedMemory", "TokenRing"])
def test_a_colored_model_unfolds_to_the_state_space_of_its_pt_twin(family):
    colored = next(DATA.glob(f"{family}-COL-*"))
    twin = next(DATA.glob(f"{family}-PT-*"))
    a = mcc.run(colored, "StateSpace", timeout=60).lines
    b = mcc.run(twin, "StateSpace", timeout=60).lines
    assert [line.split()[:3] for line in a] == [line.split()[:3] for line in b]


def test_the_cli_follows_the_benchkit_conventions(monkeypatch, capsys):
    folder = DATA / "CircadianClock-PT-000001"
    monkeypatch.chdir(folder)
    monkeypatch.setenv("BK_EXAMINATION", "UpperBounds")
    monkeypatch.setenv("BK_TIME_CONFINEMENT", "30")
    assert main(["mcc"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 16
    assert all(line.startswith("FORMULA CircadianClock-PT-000001-UpperBounds-") for line in lines)
    _check(folder, mcc.Outcome("UpperBounds", lines))
    monkeypatch.setenv("BK_EXAMINATION", "LTLFireability")
    assert main(["mcc"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 16
    assert _check(folder, mcc.Outcome("LTLFireability", lines)) == 16


def test_the_cli_json_and_bad_input(tmp_path, capsys):
    folder = DATA / "RobotManipulation-PT-00002"
    assert main(["mcc", str(folder), "--examination", "OneSafe", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["lines"] == ["FORMULA OneSafe FALSE TECHNIQUES INITIAL_MARKING"]
    assert main(["mcc", str(tmp_path), "--examination", "OneSafe"]) == 2
    assert "no model.pnml" in capsys.readouterr().err
    assert main(["mcc", str(folder), "--examination", "Nonsense"]) == 2
    assert "unknown examination 'Nonsense'" in capsys.readouterr().err
    (tmp_path / "model.pnml").write_bytes((folder / "model.pnml").read_bytes())
    (tmp_path / "UpperBounds.xml").write_text("<property-set><property><id>x</id>"
                                              "<formula><place-bound><place>nope</place>"
                                              "</place-bound></formula></property>"
                                              "</property-set>")
    assert main(["mcc", str(tmp_path), "--examination", "UpperBounds"]) == 2
    err = capsys.readouterr().err
    assert "UpperBounds.xml:1:" in err
    assert "unknown place 'nope'" in err


def test_a_small_state_space_is_explored_before_any_lp(tmp_path):
    # issue 24's first symptom: a net of many places and transitions but few markings
    # spent seconds in per-place LPs and a disjunctive MILP before it explored
    from petrikit import NetBuilder
    from petrikit.io.pnml import save_pnml

    n = 400
    b = NetBuilder("ring")
    for i in range(n):
        b.place(f"p{i}", tokens=1 if i == 0 else 0)
    for i in range(n):
        b.transition(f"t{i}")
        b.arc(f"p{i}", f"t{i}")
        b.arc(f"t{i}", f"p{(i + 1) % n}")
    save_pnml(b.build(), tmp_path / "model.pnml")
    assert mcc.run(tmp_path, "OneSafe", timeout=30).lines == [
        "FORMULA OneSafe TRUE TECHNIQUES EXPLICIT"]
    assert mcc.run(tmp_path, "ReachabilityDeadlock", timeout=30).lines == [
        "FORMULA ReachabilityDeadlock FALSE TECHNIQUES EXPLICIT STUBBORN_SETS"]
    assert mcc.run(tmp_path, "StableMarking", timeout=30).lines == [
        "FORMULA StableMarking FALSE TECHNIQUES EXPLICIT"]
