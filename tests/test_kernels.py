"""The C kernels: a boundary that checks what it is given, the same answers as the Python
fallback, and a missing kernel that says so.

The kernel-sensitive tests also run with ``PETRIKIT_NO_KERNEL=1`` (the last test here),
so that the fallback is tested on every run, not only where a compiler is missing.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import plain_nets

from petrikit import Runner
from petrikit.analysis import reachability
from petrikit.core.petri import kernels, tokengame
from petrikit.core.petri.conflict import PriorityPolicy, RandomPolicy
from petrikit.dsl import parse_net

needs_kernels = pytest.mark.skipif(
    tokengame._tokengame is None or reachability._statespace is None,
    reason="the C kernels are not built (or PETRIKIT_NO_KERNEL is set)")

RING = parse_net("place a = 1\nplace b\ntransition t : a -> b\ntransition u : b -> a")


def _game_args(net, steps=10, trace=None):
    tb = net.tables
    counts = np.array(net.initial_marking.counts, dtype=np.int64)
    return [counts, tb.in_ptr, tb.plain_place, tb.plain_weight, tb.d_ptr, tb.d_place, tb.d_val,
            tb.a_ptr, tb.a_t, tb.pos_of, tb.trans_at, tb.group_of, tb.group_start,
            tb.inh_ptr, tb.inh_place, tb.inh_weight, 0, 0, steps, trace]


# ------------------------------------------------------------ the boundary


@needs_kernels
def test_the_token_game_kernel_refuses_float_buffers_and_bad_tables():
    run = tokengame._tokengame.run
    args = _game_args(RING)
    assert run(*args)[0] == 10
    for i in range(16):
        bad = list(_game_args(RING))
        bad[i] = bad[i].astype(np.float64)
        with pytest.raises(TypeError, match="int64"):
            run(*bad)
    cases = [(2, [5]), (2, [-1]), (8, [7, 7]), (9, [0, 0]), (10, [1, 1]), (11, [0, 3]),
             (1, [0, 1, 9]), (12, [0, 5]), (13, [0, 0]), (13, [0, 1, 1]), (14, [0]),
             (15, [0])]
    for index, values in cases:
        bad = list(_game_args(RING))
        bad[index] = np.array(values, dtype=np.int64)
        with pytest.raises(ValueError, match="run: "):
            run(*bad)
    with pytest.raises(ValueError, match="max_steps is negative"):
        run(*_game_args(RING, steps=-1))
    with pytest.raises(ValueError, match="shorter than max_steps"):
        run(*_game_args(RING, steps=10, trace=np.zeros(3, dtype=np.int64)))


@needs_kernels
def test_the_token_game_kernel_survives_random_corruption_of_its_tables():
    # in a child process, so that a crash fails this test instead of killing the run
    code = """
import numpy as np
from petrikit.core.petri import tokengame
from petrikit.dsl import parse_net
net = parse_net("place a = 2\\nplace b\\nplace c = 1\\ntransition t unless 3 b : a + c -> 2 b\\n"
                "transition u : b -> a\\ntransition v priority 1 : 2 b -> c")
tb = net.tables
rng = np.random.default_rng(7)
good = [np.array(net.initial_marking.counts), tb.in_ptr, tb.plain_place, tb.plain_weight,
        tb.d_ptr, tb.d_place, tb.d_val, tb.a_ptr, tb.a_t, tb.pos_of, tb.trans_at,
        tb.group_of, tb.group_start, tb.inh_ptr, tb.inh_place, tb.inh_weight]
refused = 0
for trial in range(3000):
    args = [a.copy() for a in good]
    k = int(rng.integers(0, 16))
    if len(args[k]):
        args[k][int(rng.integers(0, len(args[k])))] = int(rng.integers(-3, 12))
    try:
        tokengame._tokengame.run(*args, int(rng.integers(0, 2)), 1, 200, None)
    except ValueError:
        refused += 1
print(refused)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) > 100          # the corruptions that matter were refused


@needs_kernels
def test_the_state_space_kernel_refuses_short_keys_wide_fields_and_floats():
    net = RING
    layout = reachability._Layout.pack([2, 2])
    tables = reachability._tables(net, layout)

    def explore(**changes):
        args = {"n_words": layout.n_words, "field_word": layout.word,
                "field_shift": layout.shift, "field_max": layout.maximum,
                "initial": layout.encode([1, 0]).view(np.int64), "max_states": 100,
                "keep_edges": True, "keep_parents": False, "progress": None,
                "progress_every": 1000, **tables}
        args.update(changes)
        return reachability._statespace.explore(**args)

    assert explore()["states"] == 2
    with pytest.raises(ValueError, match="initial must have n_words words"):
        explore(initial=np.zeros(0, dtype=np.int64))
    with pytest.raises(ValueError, match="field lies outside the key"):
        explore(field_shift=np.array([0, 64], dtype=np.int64))
    with pytest.raises(ValueError, match="field lies outside the key"):
        explore(field_max=np.array([3, 2**62 + 5], dtype=np.int64))
    with pytest.raises(TypeError, match="64-bit integer"):
        explore(field_max=layout.maximum.astype(np.float64))
    with pytest.raises(ValueError, match="names no place"):
        explore(in_place=np.array([0, 9], dtype=np.int64))
    with pytest.raises(ValueError, match="h_ptr must have one entry per transition"):
        explore(h_ptr=np.zeros(2, dtype=np.int64))
    with pytest.raises(ValueError, match="inhibitor arc names no place"):
        explore(h_ptr=np.array([0, 1, 1], dtype=np.int64), h_place=np.array([5]),
                h_w=np.array([1], dtype=np.int64))
    with pytest.raises(ValueError, match="weight below 1"):
        explore(h_ptr=np.array([0, 1, 1], dtype=np.int64), h_place=np.array([0]),
                h_w=np.array([0], dtype=np.int64))


@needs_kernels
def test_status_codes_are_the_kernels_own():
    k = tokengame._tokengame
    assert (tokengame.BUDGET, tokengame.DEAD, tokengame.OVERFLOW) == (k.BUDGET, k.DEAD,
                                                                      k.OVERFLOW)
    s = reachability._statespace
    assert len({s.COMPLETE, s.LIMIT, s.OVERFLOW, s.INTERRUPTED, s.NOMEMORY, s.PYERROR,
                s.BUDGET}) == 7


@needs_kernels
def test_the_kernel_releases_the_gil():
    # while the kernel fires 50 million transitions in a thread, this thread keeps
    # running: the longest pause it sees is a small part of the kernel's time
    args = _game_args(RING, steps=50_000_000)
    took: list[float] = []
    started = threading.Event()

    def work():
        started.set()
        t0 = time.perf_counter()
        tokengame._tokengame.run(*args)
        took.append(time.perf_counter() - t0)

    thread = threading.Thread(target=work)
    thread.start()
    started.wait()
    last, longest = time.perf_counter(), 0.0
    while thread.is_alive():
        now = time.perf_counter()
        longest, last = max(longest, now - last), now
    thread.join()
    assert longest < 0.5 * took[0], (longest, took)


# ------------------------------------------------------------ kernel == fallback


@needs_kernels
@settings(max_examples=150, deadline=None)
@given(plain_nets(inhibitors=True), st.integers(0, 2**32), st.booleans())
def test_the_token_game_kernel_and_fallback_agree(net, seed, random):
    def play(use_kernel):
        policy = RandomPolicy(seed) if random else PriorityPolicy()
        counts = np.array(net.initial_marking.counts, dtype=np.int64)
        trace = np.zeros(60, dtype=np.int64)
        out = tokengame.play(net, counts, policy, 60, trace, use_kernel=use_kernel)
        return out, counts.tolist(), trace[:out.fired].tolist()

    assert play(True) == play(False)


@needs_kernels
@settings(max_examples=120, deadline=None)
@given(plain_nets(inhibitors=True))
def test_the_state_space_kernel_and_fallback_agree(net):
    # (the Python engine makes some 10,000 markings a second: 2,000 keep this quick)
    packed = reachability._explore_packed(net, max_states=2000, edges=True, parents=True,
                                          check_in=lambda s, e: False, bounds=None)
    objects = reachability._explore_objects(net, max_states=2000, edges=True, parents=True,
                                            check_in=lambda s, e: False)
    assert packed.complete == objects.complete
    assert packed.n_states == objects.n_states
    assert packed.n_edges == objects.n_edges
    assert {tuple(r) for r in packed.counts().tolist()} == \
        {tuple(r) for r in objects.counts().tolist()}
    assert packed.max_tokens_per_marking == objects.max_tokens_per_marking


# ------------------------------------------------------------ a missing kernel


def test_a_missing_kernel_warns_once_naming_the_cause_and_the_fix(monkeypatch):
    monkeypatch.delenv(kernels.NO_KERNEL, raising=False)
    monkeypatch.setattr(kernels, "_warned", set())
    monkeypatch.setitem(kernels._why, "token game", "ImportError: no _tokengame")
    monkeypatch.setattr(tokengame, "_tokengame", None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        Runner(RING).run(max_firings=10)
        Runner(RING).run(max_firings=10)
    found = [w for w in caught if issubclass(w.category, kernels.KernelWarning)]
    assert len(found) == 1
    text = str(found[0].message)
    assert "ImportError: no _tokengame" in text
    assert "C compiler" in text
    assert kernels.NO_KERNEL in text


def test_no_kernel_forces_the_fallback_and_version_lists_the_engines():
    env = {**os.environ, kernels.NO_KERNEL: "1"}
    out = subprocess.run([sys.executable, "-m", "petrikit", "--version"], env=env,
                         capture_output=True, text=True, check=True).stdout
    assert "token game: Python (PETRIKIT_NO_KERNEL is set)" in out
    assert "state space: Python (PETRIKIT_NO_KERNEL is set)" in out
    code = ("import warnings; warnings.simplefilter('error');"
            "from petrikit.core.petri import tokengame; from petrikit.analysis import "
            "reachability; print(tokengame._tokengame, reachability._statespace)")
    assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, check=True).stdout.split() == ["None", "None"]


KERNEL_SENSITIVE = ["tests/test_runner.py", "tests/test_overflow.py",
                    "tests/test_reference_model.py", "tests/test_semantics.py"]


@pytest.mark.skipif(os.environ.get(kernels.NO_KERNEL), reason="already the fallback")
def test_the_kernel_sensitive_tests_pass_with_the_fallback():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = {**os.environ, kernels.NO_KERNEL: "1"}
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          "-W", "error::petrikit.core.petri.kernels.KernelWarning",
                          *KERNEL_SENSITIVE, "-k", "not analysis"], cwd=root, env=env,
                         capture_output=True, text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
