from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import threading

import pytest

from petrikit import NetBuilder, Runner
from petrikit.errors import DuplicatePluginError, PluginError, RunnerError, UnknownPluginError
from petrikit.plugins import (
    Completion,
    ConflictPolicySpec,
    Executor,
    ExecutorSpec,
    NoOptions,
    PluginOptions,
    Registry,
    SegmenterSpec,
    get_plugin_manager,
    hookimpl,
    resolve_policy,
)
from petrikit.plugins import hookspecs as hookspec_module
from petrikit.profiles.tpn.symbols import ExecSymbol, Symbol

ROOT = pathlib.Path(__file__).resolve().parents[1]


def registry_with(*plugins, entry_points=False):
    return Registry(get_plugin_manager(entry_points=entry_points, plugins=plugins))


# ------------------------------------------------------------ one test per hook


class LastDefined:
    def choose(self, net, marking, candidates, time):
        return len(candidates) - 1


class Halves:
    """A segmenter: one symbol for each half of the trajectory."""

    def segment(self, times, samples, component):
        mid = len(times) // 2
        return [Symbol(component, "move", samples[mid - 1], times[0], times[mid - 1]),
                Symbol(component, "move", samples[-1], times[mid], times[-1])]


class LocalPlugin:
    @hookimpl
    def petrikit_segmenters(self):
        return [SegmenterSpec("halves", lambda options: Halves(), NoOptions, "two halves")]

    @hookimpl
    def petrikit_executors(self):
        return [ExecutorSpec("collect", lambda options: Collect(), NoOptions, "collects")]

    @hookimpl
    def petrikit_conflict_policies(self):
        return [ConflictPolicySpec("last", lambda options: LastDefined(), NoOptions,
                                   "the candidate defined last")]


def test_hook_petrikit_segmenters():
    reg = registry_with(LocalPlugin())
    seg = reg.create("segmenter", "halves")
    symbols = seg.segment([0.0, 1.0, 2.0, 3.0], [[0.0], [1.0], [2.0], [3.0]], "arm")
    assert [s.goal for s in symbols] == [(1.0,), (3.0,)]
    assert reg.get("segmenter", "halves").origin.distribution == "(registered)"


def test_hook_petrikit_executors():
    reg = registry_with(LocalPlugin())
    ex = reg.create("executor", "collect")
    reports = []
    ex.bind(reports.append)
    ex.start(ExecSymbol(1, "arm", "move", (0.5,), 1.0))
    assert [r.id for r in reports] == [1]
    assert "record" in reg.names("executor")          # built-ins sit beside it


def test_hook_petrikit_conflict_policies():
    from conftest import build_choice

    reg = registry_with(LocalPlugin())
    policy = reg.create("conflict-policy", "last")
    assert [f.transition for f in Runner(build_choice(), policy=policy).advance_to(0)] == ["tz"]


def test_every_hookspec_has_a_test_and_a_docs_entry():
    specs = [n for n in dir(hookspec_module) if n.startswith("petrikit_")]
    assert specs == ["petrikit_conflict_policies", "petrikit_executors", "petrikit_segmenters"]
    tests = {n for n in globals() if n.startswith("test_hook_")}
    docs = (ROOT / "docs" / "plugins.md").read_text()
    for name in specs:
        assert f"test_hook_{name}" in tests, name
        assert f"`{name}`" in docs, name
        assert getattr(hookspec_module, name).__doc__.strip(), name


# ------------------------------------------------------------ registry rules


def test_builtins_come_through_the_same_hooks():
    reg = registry_with()
    assert reg.names("conflict-policy") == ["fifo", "first", "loop-first", "priority", "random",
                                            "weighted"]
    assert {e.origin.distribution for e in reg.entries("conflict-policy")} == {"petrikit"}


def test_duplicate_names_are_rejected_naming_both_origins():
    class Clash:
        @hookimpl
        def petrikit_conflict_policies(self):
            return [ConflictPolicySpec("random", lambda o: LastDefined(), NoOptions, "")]

    with pytest.raises(DuplicatePluginError, match=r"two plugins offer the conflict-policy "
                       r"'random': petrikit.plugins.conflict \(petrikit .*\) and Clash"):
        registry_with(Clash())


def test_unknown_names_list_the_choices():
    with pytest.raises(UnknownPluginError, match="no executor named 'robot'; choose one of: "
                                                 "can, midi, record, replay, sim"):
        registry_with().get("executor", "robot")


def test_invalid_options_are_reported_cleanly():
    class Opts(PluginOptions):
        port: int
        rate: float = 1.0

    class WithOptions:
        @hookimpl
        def petrikit_executors(self):
            return [ExecutorSpec("port", lambda o: Collect(), Opts, "")]

    reg = registry_with(WithOptions())
    with pytest.raises(PluginError, match="executor 'port': bad options: port: Field required"):
        reg.create("executor", "port", {})
    with pytest.raises(PluginError, match="rate: Input should be a valid number"):
        reg.create("executor", "port", {"port": 1, "rate": "fast"})
    with pytest.raises(PluginError, match="colour: Extra inputs are not permitted"):
        reg.create("executor", "port", {"port": 1, "colour": "red"})


def test_a_hook_returning_the_wrong_records_is_named():
    class Wrong:
        @hookimpl
        def petrikit_executors(self):
            return [ConflictPolicySpec("x", lambda o: None, NoOptions, "")]

    reg = registry_with(Wrong())
    (failure,) = reg.failures
    assert "petrikit_executors() must return executor specs" in failure.error
    assert "x" not in reg.names("executor")
    assert "sim" in reg.names("executor")


def test_strict_mode_raises_for_a_hook_returning_the_wrong_records(monkeypatch):
    class Wrong:
        @hookimpl
        def petrikit_executors(self):
            return [None]

    monkeypatch.setenv("PETRIKIT_STRICT_PLUGINS", "1")
    with pytest.raises(PluginError, match="petrikit_executors\\(\\) must return executor specs"):
        registry_with(Wrong())


@pytest.mark.parametrize(("body", "error"), [
    ("import sys\nsys.exit(3)\n", "SystemExit: 3"),
    (("from petrikit.plugins import hookimpl\n@hookimpl\ndef petrikit_executors():\n"
     "    raise RuntimeError('hook exploded')\n"), "raised RuntimeError: hook exploded"),
    (("from petrikit.plugins import hookimpl\n@hookimpl\ndef petrikit_executor():\n"
     "    return []\n"), "unknown hook 'petrikit_executor'"),
])
def test_each_broken_plugin_is_isolated(fake_distributions, monkeypatch, body, error):
    # one more distribution, broken in its own way: the others and the built-ins still load
    monkeypatch.delitem(sys.modules, "worse_mod", raising=False)
    (fake_distributions / "worse_mod.py").write_text(body)
    info = fake_distributions / "worse-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: worse\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[petrikit]\nworse = worse_mod\n")
    reg = registry_with(entry_points=True)
    assert "good" in reg.names("conflict-policy")
    assert "sim" in reg.names("executor")
    errors = {f.entry_point: f.error for f in reg.failures}
    assert error in errors["worse"]
    assert errors["brokenplug"] == "ImportError: needs a robot driver"


@pytest.fixture
def fake_distributions(tmp_path, monkeypatch):
    """Two installed distributions with petrikit entry points: one good, one broken."""
    for name, module, body in [
        ("goodplug", "goodplug_mod",
         ("from petrikit.plugins import hookimpl, ConflictPolicySpec, NoOptions\n"
         "class P:\n    def choose(self, net, marking, candidates, time):\n        return 0\n"
         "@hookimpl\ndef petrikit_conflict_policies():\n"
         "    return [ConflictPolicySpec('good', lambda o: P(), NoOptions, 'from goodplug')]\n")),
        ("brokenplug", "brokenplug_mod", "raise ImportError('needs a robot driver')\n"),
    ]:
        (tmp_path / f"{module}.py").write_text(body)
        info = tmp_path / f"{name}-1.0.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
        (info / "entry_points.txt").write_text(f"[petrikit]\n{name} = {module}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    for var in ("PETRIKIT_STRICT_PLUGINS", "PETRIKIT_DISABLE_PLUGINS"):
        monkeypatch.delenv(var, raising=False)
    return tmp_path


def test_a_broken_plugin_is_reported_and_skipped(fake_distributions, caplog):
    reg = registry_with(entry_points=True)
    assert "good" in reg.names("conflict-policy")
    assert reg.get("conflict-policy", "good").origin.distribution == "goodplug"
    (failure,) = reg.failures
    assert failure.entry_point == "brokenplug"
    assert failure.error == "ImportError: needs a robot driver"
    assert "brokenplug" in caplog.text
    assert "PETRIKIT_STRICT_PLUGINS" in caplog.text


def test_strict_mode_re_raises(fake_distributions, monkeypatch):
    monkeypatch.setenv("PETRIKIT_STRICT_PLUGINS", "1")
    with pytest.raises(PluginError, match=r"plugin 'brokenplug' .* failed to load: ImportError"):
        get_plugin_manager()


def test_plugins_can_be_disabled_by_name(fake_distributions, monkeypatch):
    monkeypatch.setenv("PETRIKIT_DISABLE_PLUGINS", "brokenplug, goodplug")
    reg = registry_with(entry_points=True)
    assert reg.failures == []
    assert "good" not in reg.names("conflict-policy")


def test_nothing_is_loaded_at_import():
    code = "import sys, petrikit; print('petrikit.plugins.manager' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"


# ------------------------------------------------------------ built-in policies


def _choice_net():
    b = NetBuilder("choice")
    b.place("p", tokens=1)
    b.place("count", tokens=3)
    b.place("out")
    b.transition("exit", annotations={"loop": "exit"})
    b.transition("again", annotations={"loop": "back"})
    b.arc("p", "exit")
    b.arc("exit", "out")
    b.arc("p", "again")
    b.arc("count", "again")
    b.arc("again", "p")
    return b.build()


def test_loop_first_runs_the_loop_before_the_exit():
    r = Runner(_choice_net(), policy=resolve_policy("loop-first"))
    assert [f.transition for f in r.advance_to(0)] == ["again"] * 3 + ["exit"]
    r = Runner(_choice_net(), policy=resolve_policy("priority"))
    assert [f.transition for f in r.advance_to(0)] == ["exit"]


def test_fifo_fires_the_longest_waiting_first():
    b = NetBuilder("fifo")
    b.place("a", tokens=1)
    b.place("b")
    b.place("done_a")
    b.place("done_b")
    b.transition("make_b", after=1)
    b.transition("old", after=2)
    b.transition("new", after=1)
    b.place("src", tokens=1)
    b.arc("src", "make_b")
    b.arc("make_b", "b")
    b.arc("a", "old")
    b.arc("old", "done_a")
    b.arc("b", "new")
    b.arc("new", "done_b")
    r = Runner(b.build(), policy=resolve_policy("fifo"))
    fired = [(f.time, f.transition) for f in r.advance_to(5)]
    # at t=2 both are due; 'old' has been enabled since 0, 'new' only since 1
    assert fired == [(1.0, "make_b"), (2.0, "old"), (2.0, "new")]


def test_weighted_follows_the_weights_and_the_seed():
    b = NetBuilder("w")
    b.place("p", tokens=1)
    for name, w in (("rare", 1), ("often", 9)):
        b.place(f"n_{name}")
        b.transition(name, annotations={"weight": w})
        b.arc("p", name)
        b.arc(name, "p")
        b.arc(name, f"n_{name}")
    net = b.build()
    r = Runner(net, policy=resolve_policy("weighted", {"seed": 4}))
    r.run(max_firings=2000)
    share = r.marking["n_often"] / 2000
    assert 0.85 < share < 0.95
    again = Runner(net, policy=resolve_policy("weighted", {"seed": 4}))
    again.run(max_firings=2000)
    assert again.marking == r.marking


def test_resolve_policy_by_name_object_or_default():
    from petrikit.core.petri.conflict import PriorityPolicy, RandomPolicy

    chosen = resolve_policy("random", {"seed": 9})
    assert isinstance(chosen, RandomPolicy)
    assert chosen.seed == 9
    assert resolve_policy("random", seed=3).seed == 3
    assert isinstance(resolve_policy(), PriorityPolicy)
    assert resolve_policy(seed=5).seed == 5
    mine = PriorityPolicy()
    assert resolve_policy(mine) is mine
    with pytest.raises(UnknownPluginError, match="choose one of"):
        resolve_policy("nope")
    with pytest.raises(PluginError, match="takes no seed"):
        resolve_policy("loop-first", seed=1)
    with pytest.raises(PluginError, match="already built"):
        resolve_policy(mine, {"seed": 1})
    with pytest.raises(RunnerError, match=r"resolve_policy\('fifo'\)"):
        Runner(_choice_net(), policy="fifo")


# ------------------------------------------------------------ the Executor base class


class Collect(Executor):
    def __init__(self):
        super().__init__()
        self.started = []

    def _start(self, symbol):
        self.started.append(symbol)
        self._done(symbol)


class Slow(Executor):
    """Completes from another thread, after the call returns."""

    def _start(self, symbol):
        threading.Timer(0.3, self._done, args=(symbol,)).start()   # well after cancel()


def test_executor_contract():
    ex = Collect()
    with pytest.raises(PluginError, match="start before bind"):
        ex.start(ExecSymbol(1, "arm", "move"))
    got = []
    ex.bind(got.append)
    ex.start(ExecSymbol(1, "arm", "move"))
    with pytest.raises(PluginError, match="needs an ExecSymbol"):
        ex.start({"id": 2})
    ex.close()
    ex.close()
    with pytest.raises(PluginError, match="is closed"):
        ex.start(ExecSymbol(2, "arm", "move"))
    assert [(c.id, c.status) for c in got] == [(1, "done")]


def test_cancel_reports_failed_once_and_threads_may_report():
    import queue

    inbox = queue.SimpleQueue()
    ex = Slow()
    ex.bind(inbox.put)
    for i in range(1, 21):
        ex.start(ExecSymbol(i, "arm", "move"))
    ex.cancel(5)
    seen = [inbox.get(timeout=2) for _ in range(20)]
    assert sorted(c.id for c in seen) == list(range(1, 21))
    assert [c.status for c in seen if c.id == 5] == ["failed"]
    assert all(isinstance(c, Completion) for c in seen)


# ------------------------------------------------------------ the worked example, installed


@pytest.fixture(scope="module")
def installed_example(tmp_path_factory):
    target = tmp_path_factory.mktemp("site")
    cmd = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target",
           str(target), str(ROOT / "examples" / "plugin-example")]
    result = subprocess.run([*cmd[:4], "--no-build-isolation", *cmd[4:]], capture_output=True,
                            text=True, check=False)
    if result.returncode != 0:  # no local build tools: let pip fetch them
        subprocess.run(cmd, capture_output=True, text=True, check=True)
    return target


def _petrikit(args, target, cwd):
    env = dict(os.environ, PYTHONPATH=str(target))
    return subprocess.run([sys.executable, "-m", "petrikit.cli", *args], capture_output=True,
                          text=True, env=env, cwd=cwd, check=False)


def test_the_installed_example_is_listed(installed_example, tmp_path):
    out = _petrikit(["plugins", "--json"], installed_example, tmp_path)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    mine = {(p["kind"], p["name"]): p for p in data["plugins"]
            if p["distribution"] == "petrikit-jsonl-example"}
    assert set(mine) == {("executor", "jsonl"), ("conflict-policy", "alphabetical")}
    assert mine[("executor", "jsonl")]["version"] == "0.1.0"
    assert mine[("executor", "jsonl")]["options"]["path"]["required"] is True
    assert data["failed"] == []


def test_the_installed_example_runs_a_net(installed_example, tmp_path):
    commands = tmp_path / "commands.jsonl"
    out = _petrikit(["run", str(ROOT / "examples" / "plugin-example" / "demo.pn"),
                     "--executor", "jsonl", "--option", f"path={commands}",
                     "--policy", "alphabetical", "--json"], installed_example, tmp_path)
    assert out.returncode == 0, out.stderr
    lines = [json.loads(x) for x in commands.read_text().splitlines()]
    assert [(x["id"], x["component"]) for x in lines] == [(1, "left_arm"), (2, "right_arm")]
    assert lines[1]["goal"] == [0.5, 0.2]
    assert lines[1]["duration"] == 1.5
    kinds = [json.loads(x)["kind"] for x in out.stdout.splitlines()]
    assert kinds.count("completion") == 2
    bad = _petrikit(["run", str(ROOT / "examples" / "plugin-example" / "demo.pn"),
                     "--executor", "jsonl"], installed_example, tmp_path)
    assert bad.returncode == 2
    assert "executor 'jsonl': bad options: path: Field required" in bad.stderr
