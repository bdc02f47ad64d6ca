"""Budgets: every method stops when its budget is spent, and says so; signals keep the report."""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from petrikit.analysis import boundedness, minimal_coverability_set, reachability_graph
from petrikit.analysis.budget import Budget, BudgetExhausted, parse_size
from petrikit.analysis.invariants import farkas
from petrikit.analysis.pumping import find_pumps, value_oblivious
from petrikit.analysis.report import check
from petrikit.cli import main
from petrikit.core import limits
from petrikit.dsl import parse_net

try:
    from petrikit.analysis import _statespace  # type: ignore[attr-defined]  # noqa: F401
    HAVE_KERNEL = True
except ImportError:  # pragma: no cover
    HAVE_KERNEL = False
needs_kernel = pytest.mark.skipif(not HAVE_KERNEL, reason="the C kernel was not built")
EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"

# an unbounded net whose state space and coverability set are large
WIDE = "\n".join(["place s = 1"] + [f"place a{i}" for i in range(12)] +
                 [f"transition t{i} : s -> s + a{i}" for i in range(12)] +
                 [f"transition u{i} : a{i} -> a{(i + 1) % 12}" for i in range(12)])


def test_sizes_and_limits():
    assert parse_size("512M") == 512 << 20
    assert parse_size("1.5G") == int(1.5 * (1 << 30))
    assert parse_size("2gib") == 2 << 30
    assert parse_size(4096) == 4096
    for bad in ("lots", "-1G", "0", "inf", "3X"):
        with pytest.raises(ValueError, match="memory size"):
            parse_size(bad)
    with pytest.raises(ValueError, match="timeout"):
        Budget(timeout=0)
    with pytest.raises(ValueError, match="max_states"):
        Budget(max_states=0)


def test_slices_share_the_parent_cancel_and_cap_time():
    parent = Budget(timeout=100)
    child = parent.slice(0.5, at_most=2.0)
    assert child.timeout is not None
    assert child.timeout <= 2.0
    assert Budget().slice(0.5).timeout is None
    assert Budget().slice(0.5, at_most=3.0).timeout == 3.0
    parent.cancel("SIGTERM")
    assert child.exhausted() == "SIGTERM"
    with pytest.raises(BudgetExhausted, match="SIGTERM"):
        child.check()


def test_memory_ceiling_is_read_from_the_process():
    assert Budget(max_memory=1).exhausted() == "memory"
    assert Budget(max_memory="1T").exhausted() is None


def test_memory_is_read_alike_through_proc_and_through_psutil(monkeypatch):
    """Linux reads /proc; macOS and Windows go through psutil: both paths agree here."""
    psutil = pytest.importorskip("psutil")
    ours = limits.resident_bytes()
    monkeypatch.setattr(limits, "_PROC", False)
    theirs = limits.resident_bytes()
    assert ours is not None
    assert theirs is not None
    assert abs(ours - theirs) < 64 << 20          # two readings a moment apart
    assert limits.machine_bytes() == psutil.virtual_memory().total


def test_where_memory_cannot_be_read_a_memory_budget_is_refused(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(limits, "_PROC", False)
    monkeypatch.setattr(limits, "_psutil", lambda: None)
    monkeypatch.setattr(limits, "_psutil_process", lambda: None)
    assert limits.resident_bytes() is None
    assert limits.machine_bytes() is None
    with pytest.raises(ValueError, match="memory budget cannot be kept"):
        Budget(max_memory="1G")
    net = tmp_path / "n.pn"
    net.write_text("place p = 1\ntransition t : p -> p\n")
    assert main(["reach", str(net), "--max-memory", "1G"]) == 2
    assert "memory budget cannot be kept" in capsys.readouterr().err
    assert main(["reach", str(net)]) == 0        # without one, the default is no ceiling


@needs_kernel
def test_the_kernel_stops_on_the_deadline_and_names_it():
    net = parse_net(WIDE)
    started = time.monotonic()
    g = reachability_graph(net, edges=False, parents=False, budget=Budget(timeout=0.5))
    elapsed = time.monotonic() - started
    assert (g.complete, g.reason) == (False, "timeout")
    assert elapsed < 2.0
    g = reachability_graph(net, edges=False, parents=False, budget=Budget(max_states=5000))
    assert (g.reason, g.n_states) == ("max_states", 5000)


def test_coverability_and_invariants_stop_on_the_budget():
    # tokens can be thrown away: not conservative, so MP runs, over many markings
    lossy = (EXAMPLES / "kanban.pn").read_text() + "transition lose : Pm[1] ->\n"
    net = parse_net(lossy, defines={"N": 6})
    b = Budget(timeout=0.3)
    started = time.monotonic()
    cover = minimal_coverability_set(net, budget=b)
    assert cover.complete is False
    assert time.monotonic() - started < 1.5
    rows = np.eye(14, dtype=int).tolist()
    big = [[1 if (i + j) % 3 else -1 for j in range(14)] for i in range(40)]
    b = Budget(timeout=0.001)
    time.sleep(0.01)
    with pytest.raises(BudgetExhausted):
        farkas(big, budget=b)
    assert farkas(rows) == []


def test_a_spent_budget_leaves_answers_unknown_not_wrong():
    net = parse_net(WIDE)
    b = Budget(timeout=0.001)
    time.sleep(0.01)
    report = check(net, budget=b)
    data = report.to_json()
    assert data["complete"] is False
    assert data["stopped"] == "timeout"
    assert (data["live"], data["reversible"]) == (None, None)


def test_pumps_prove_unboundedness_and_replay():
    nested = parse_net("place s = 1\nplace a\nplace b\ntransition t1 : s -> s + a\n"
                       "transition t2 : 2 a -> b")
    found = find_pumps(nested)
    assert set(found) == {1, 2}
    assert (found[2].pump[-1], found[2].prefix) == ("t2", [])
    assert boundedness(parse_net(WIDE), tight=False).bounded is False


def test_colored_pumps_only_where_values_do_not_matter():
    from petrikit.io import load

    pc = load(EXAMPLES / "producer_consumer.pn")
    assert value_oblivious(pc)
    assert [w.pump for w in find_pumps(pc).values()] == [["produce", "consume"]]
    guarded = parse_net("place p : int = 1\nplace q : int\n"
                        "transition t when x < 3 : p(x) -> p(x + 1) + q(x)")
    assert not value_oblivious(guarded)
    assert find_pumps(guarded) == {}
    constant = parse_net("colorset C = enum { r, g }\nplace p : C = r\nplace q : C\n"
                         "transition t : p(r) -> p(r) + q(r)")
    assert not value_oblivious(constant)       # p(r) selects tokens by value


@needs_kernel
def test_the_kernel_refuses_tables_that_do_not_fit_together():
    from petrikit.analysis import _statespace  # type: ignore[attr-defined]

    def arr(*xs: int) -> np.ndarray:
        return np.array(xs, dtype=np.int64)

    good = {"n_words": 1, "field_word": arr(0), "field_shift": arr(0), "field_max": arr(7),
            "initial": arr(1), "in_ptr": arr(0, 1), "in_place": arr(0), "in_w": arr(1),
            "up_ptr": arr(0, 0), "up_place": arr(), "up_val": arr(), "d_ptr": arr(0, 1),
            "d_word": arr(0), "d_add": arr(-1), "h_ptr": arr(0, 0), "h_place": arr(),
            "h_w": arr(),
            "max_states": 10, "keep_edges": False, "keep_parents": False,
            "progress": None, "progress_every": 100}
    assert _statespace.explore(**good)["states"] == 2
    for key, value, message in [("in_place", arr(5), "names no place"),
                                ("initial", arr(), "initial must have"),
                                ("in_ptr", arr(0, 9), "not increasing"),
                                ("field_shift", arr(70), "outside the key"),
                                ("d_ptr", arr(0), "d_ptr must have one entry"),
                                ("d_word", arr(3), "outside the key"),
                                ("d_add", arr(), "d_word and d_add one per entry")]:
        with pytest.raises(ValueError, match=message):
            _statespace.explore(**{**good, key: value})


def test_check_with_a_timeout_prints_the_report_and_exits_3(tmp_path, capsys):
    path = tmp_path / "wide.pn"
    path.write_text(WIDE)
    started = time.monotonic()
    assert main(["check", str(path), "--json", "--timeout", "1"]) == 3
    assert time.monotonic() - started < 3.0
    data = json.loads(capsys.readouterr().out)
    assert data["complete"] is False
    assert data["bounded"] is False                    # decided before the time was up
    assert main(["reach", str(path), "--json", "--timeout", "0.5"]) == 3
    summary = json.loads(capsys.readouterr().out)
    # unbounded: reach proves it with a pump and explores the first million states only,
    # if the time lasts that long
    assert summary["unbounded"] is not None
    assert summary["reason"] in ("timeout", "max_states")
    assert main(["check", str(path), "--max-memory", "lots"]) == 2
    assert "not a memory size" in capsys.readouterr().err


def _big_ring(n: int, *, keep: bool):
    """A ring of ``n`` places with a token in every third: ``t_i`` takes from ``p_i`` and
    ``p_(i+3)`` and gives to ``p_(i+1)``, and with ``keep`` to ``p_(i+4)`` too."""
    from petrikit.core.petri.net import NetBuilder

    b = NetBuilder("bigring")
    for i in range(n):
        b.place(f"p{i}", tokens=1 if i % 3 == 0 else 0)
    for i in range(n):
        b.transition(f"t{i}")
        b.arc(f"p{i}", f"t{i}")
        b.arc(f"p{(i + 3) % n}", f"t{i}")
        b.arc(f"t{i}", f"p{(i + 1) % n}")
        if keep:
            b.arc(f"t{i}", f"p{(i + 4) % n}")
    return b.build()


def _wait_until_caught(pid: int, sig: int, seconds: float = 60.0) -> None:
    """Until process pid has a handler for sig (Linux: SigCgt in /proc/PID/status)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            text = pathlib.Path(f"/proc/{pid}/status").read_text()
        except OSError:
            return
        caught = int(next(line.split()[1] for line in text.splitlines()
                          if line.startswith("SigCgt:")), 16)
        if caught >> (int(sig) - 1) & 1:
            return
        time.sleep(0.05)


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_still_prints_the_report(sig, tmp_path):
    # a ring of 2,500 places holding 834 tokens: bounded, with a state space far too large
    # to list in the test, and a ring closed over every place, the decision diagrams'
    # worst case (Kanban(9), used before, is read off a diagram in a second)
    from petrikit.io.pnml import save_pnml

    model = tmp_path / "ring.pnml"
    save_pnml(_big_ring(2500, keep=False), model)
    proc = subprocess.Popen([sys.executable, "-m", "petrikit.cli", "check", str(model),
                             "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    # signal once the command catches it (on a loaded machine its imports alone can take
    # longer than a fixed wait), and no sooner than two seconds in, into the exploration.
    # The command installs its SIGINT and SIGTERM handlers together, and Python catches
    # SIGINT from the start, so SIGTERM's tells: a SIGINT during the imports was a
    # KeyboardInterrupt and exit 2 ("aborted", seen once in a loaded suite)
    started = time.monotonic()
    _wait_until_caught(proc.pid, signal.SIGTERM)
    time.sleep(max(1.0, 2.0 - (time.monotonic() - started)))
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 3, err
    data = json.loads(out)
    assert data["complete"] is False
    assert data["stopped"] == sig.name
    assert data["bounded"] is True                     # the LP had proved it already
    assert data["state_space"]["complete"] is False


def test_a_net_too_large_for_dense_matrices_still_gets_an_honest_report(tmp_path, capsys):
    from petrikit.core.petri.matrices import is_small
    from petrikit.io.pnml import save_pnml

    # 2,500 x 2,500: the sparse paths (dense would be 50 MB a matrix)
    net = _big_ring(2500, keep=True)
    assert not is_small(net)
    path = tmp_path / "model.pnml"
    save_pnml(net, path)
    started = time.monotonic()
    code = main(["check", str(path), "--json", "--timeout", "3"])
    assert time.monotonic() - started < 15
    data = json.loads(capsys.readouterr().out)
    assert code == 3
    assert data["bounded"] is True                # y = 1: no transition adds tokens
    assert data["invariants"]["note"].startswith("not computed")
    assert main(["query", str(path), "EF p1 >= 1", "AG p0 + p1 <= 9999"]) in (0, 3)
    out = capsys.readouterr().out
    assert "EF p1 >= 1: TRUE" in out


def test_the_kernel_checks_in_within_one_wide_state():
    """20,000 successors of one state, each a key of some 1,300 words: the budget is
    looked at while they are made and stored, not only between states, and a state cut
    short stays unexpanded with no edges."""
    from petrikit import NetBuilder

    b = NetBuilder("fan")
    b.place("src", tokens=1)
    for i in range(20_000):
        b.place(f"p{i}")
        b.transition(f"t{i}")
        b.arc("src", f"t{i}")
        b.arc(f"t{i}", f"p{i}")
    net = b.build()
    calls = []

    def stop(states, edges):
        calls.append(states)
        if len(calls) > 3:
            raise KeyboardInterrupt

    g = reachability_graph(net, progress=stop, bounds=[4] * len(net.places))
    assert g.reason == "interrupted"
    assert len(calls) > 3                    # (between states there is one check-in)
    assert 1 <= g.n_states < 20_001
    assert g.expanded == 0
    assert g.n_edges == 0


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_the_memory_ceiling_holds_for_the_whole_process(tmp_path):
    """The kernel stops before the growth that would pass --max-memory (its hash table
    doubles while the old one is held), and says memory, not 'interrupted'."""
    kanban = pathlib.Path(__file__).resolve().parents[1] / "examples" / "kanban.pn"
    cap = 200 << 20
    # the child reports its own peak: VmHWM is of its address space, made anew at exec
    # (ru_maxrss would carry over the forking test process's size)
    script = ("import re, sys\nfrom petrikit.cli import main\n"
              f"rc = main(['reach', {str(kanban)!r}, '-D', 'N=9', '--max-memory', '{cap}', "
              "'--json'])\nhwm = re.search(r'VmHWM:\\s*(\\d+)', "
              "open('/proc/self/status').read()).group(1)\n"
              "print(hwm, file=sys.stderr)\nsys.exit(rc)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300, check=False)
    peak = int(done.stderr.split()[-1]) * 1024
    assert done.returncode == 3, done.stderr
    summary = json.loads(done.stdout)
    assert summary["reason"] == "memory"
    assert summary["states"] > 100_000
    assert peak <= cap * 1.03, (f"peak {peak / 2**20:.0f} MiB over a {cap / 2**20:.0f} MiB cap", summary)
