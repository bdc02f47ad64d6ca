"""The page of ``petrikit view`` in a real browser: headless Chromium from the system
packages, driven by Playwright.  Without the browser these tests skip, saying why
(``.ci/run`` installs it).  Screenshots go to ``test-artifacts/`` (or
``$PETRIKIT_ARTIFACTS``)."""

from __future__ import annotations

import json
import os
import pathlib
import random
import shutil

import pytest

from petrikit.cli import main
from petrikit.core.petri.semantics import bindings, enabled_transitions, fire
from petrikit.dsl import parse_net
from petrikit.io import load
from petrikit.view.page import ViewError, page_model, read_trace, write_page

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
ARTIFACTS = pathlib.Path(os.environ.get("PETRIKIT_ARTIFACTS", ROOT / "test-artifacts"))
CHROMIUM = os.environ.get("PETRIKIT_CHROMIUM") or shutil.which("chromium") or shutil.which(
    "chromium-browser")


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("no Chromium on this machine (apt-get install chromium; .ci/run does)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright is not installed (pip install -e '.[dev]')")
    with sync_playwright() as p:
        chrome = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield chrome
        chrome.close()


@pytest.fixture
def open_page(browser, tmp_path, request):
    pages = []

    def opener(path):
        page = browser.new_page(viewport={"width": 1200, "height": 800})
        errors: list[str] = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(pathlib.Path(path).resolve().as_uri())
        page.wait_for_function("window.petrikitReady === true")
        pages.append((page, errors))
        return page

    yield opener
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    for k, (page, errors) in enumerate(pages):
        page.screenshot(path=str(ARTIFACTS / f"{request.node.name}-{k}.png"))
        assert errors == [], errors              # no console errors, ever
        page.close()


def shown(page) -> dict[str, str]:
    """The marking the page shows, place by place."""
    return page.evaluate("""() => Object.fromEntries([...document.querySelectorAll(
        'g.place')].map(g => [g.dataset.name, g.dataset.tokens]).filter(e => e[1]))""")


def engine_text(marking) -> dict[str, str]:
    """The engine's marking as text, place by place (the page's model gives a text too
    long for a place's circle as [text, count])."""
    from petrikit.view.page import marking_text

    return {k: v[0] if isinstance(v, list) else v for k, v in marking_text(marking).items()}


def inside(page) -> dict[str, str]:
    """What each marked place's circle shows."""
    return page.evaluate("""() => Object.fromEntries([...document.querySelectorAll(
        'g.place')].map(g => [g.dataset.name, g.querySelector('.tokens').textContent])
        .filter(e => e[1]))""")


def test_firing_t0_of_figure_3_3_shows_the_next_marking(open_page, tmp_path):
    path = write_page(load(EXAMPLES / "fig3_3.pn"), tmp_path / "fig3_3.html")
    page = open_page(path)
    assert page.text_content("#marking") == "[1, 0, 0, 0, 0]"
    page.click('g.transition[data-name="T0"]')
    assert page.text_content("#marking") == "[0, 1, 0, 2, 0]"
    page.click("#undo")
    assert page.text_content("#marking") == "[1, 0, 0, 0, 0]"
    page.click('g.transition[data-name="T0"]')
    page.click('g.transition[data-name="T2"]')
    page.click("#reset")
    assert page.text_content("#marking") == "[1, 0, 0, 0, 0]"
    # a transition that is not enabled does nothing
    page.click('g.transition[data-name="T3"]')
    assert page.text_content("#marking") == "[1, 0, 0, 0, 0]"


def test_the_page_agrees_with_the_engine_along_a_random_walk(open_page, tmp_path):
    net = parse_net(
        "colorset C = int 1..3\nplace a : C = 1 ++ 2 ++ 3\nplace b : C\nplace n = 2\n"
        "transition move : a(x) + n -> b(x)\ntransition back : b(x) -> a(x) + n\n"
        "transition swap : b(x) + a(y) -> b(y) + a(x)")
    page = open_page(write_page(net, tmp_path / "walk.html"))
    rng = random.Random(3)
    marking = net.initial_marking
    for _ in range(12):
        names = enabled_transitions(net, marking)
        if not names:
            break
        name = rng.choice(sorted(names))
        options = bindings(net, marking, name)
        binding = rng.choice(options)
        page.click(f'g.transition[data-name="{name}"]')
        if len(options) > 1:       # the page offers the bindings; pick the same one
            text = ", ".join(f"{k}={v}" for k, v in binding.items())
            page.click(f'#choices button:text-is("{text}")')
        marking = fire(net, marking, name, binding)
        assert shown(page) == engine_text(marking)


def test_stepping_through_a_deadlock_trace_of_the_philosophers(open_page, tmp_path, capsys):
    check = tmp_path / "check.json"
    main(["check", str(EXAMPLES / "philosophers.pn"), "--json"])
    check.write_text(capsys.readouterr().out)
    trace, _ = read_trace(check)
    page_file = tmp_path / "philosophers.html"
    assert main(["view", str(EXAMPLES / "philosophers.pn"), "--trace", str(check),
                 "--no-open", "-o", str(page_file)]) == 0
    page = open_page(page_file)
    for k in range(len(trace)):
        page.click("#trace-next")
        assert page.text_content("#trace-step").startswith(f"step {k + 1} of {len(trace)}")
    expected = json.loads(check.read_text())["deadlock"]["marking"]
    assert {p: int(v) for p, v in shown(page).items()} == expected
    assert "none (dead)" in page.text_content("#status")
    page.click("#trace-prev")
    assert "dead" not in page.text_content("#status")


def test_scrubbing_a_tpn_run_shows_the_marking_at_that_instant(open_page, tmp_path, capsys):
    from petrikit.io.demo import save_csv
    from petrikit.profiles.tpn.replay import read_run, replay_run
    from petrikit.worlds.scripted import perform

    save_csv(perform({"arm": [("move", 1.0, 0.5), ("wait", 0.4), ("move", 0.0, 0.5)],
                      "hand": [("wait", 0.6), ("move", 1.0, 0.3)]}, seed=1), tmp_path / "d.csv")
    task = tmp_path / "task.pn"
    assert main(["learn", str(tmp_path / "d.csv"), "-o", str(task)]) == 0
    capsys.readouterr()
    assert main(["play", str(task), "--json"]) == 0
    run = tmp_path / "run.jsonl"
    run.write_text(capsys.readouterr().out)
    page_file = tmp_path / "run.html"
    assert main(["view", str(task), "--run", str(run), "--no-open", "-o", str(page_file)]) == 0
    page = open_page(page_file)
    frames = replay_run(load(task), read_run(run))["frames"]
    for t in (0.2, 0.7, 1.2):
        page.evaluate(f"""() => {{ const s = document.getElementById('scrub');
            s.value = {t}; s.dispatchEvent(new Event('input')); }}""")
        at = [m for time, m in frames if time <= t + 1e-9][-1]
        assert shown(page) == engine_text(at)
        assert page.text_content("#run-time") == f"t = {t:.3f} s"
    # a task net's place says what it stands for
    assert "arm move (" in page.locator('g.place[data-name="P0"] title').text_content()
    bars = page.locator("#timeline rect.bar")
    assert bars.count() == len(read_run(run)) - 1          # one per symbol (not the end)


def test_timed_and_event_transitions_get_a_clock_and_an_event_box(open_page, tmp_path):
    net = parse_net("place a = 1\nplace b\nplace c\ntransition slow after 2.5 : a -> b\n"
                    "transition go on press : b -> c")
    page = open_page(write_page(net, tmp_path / "timed.html"))
    page.click('g.transition[data-name="slow"]')
    assert page.text_content("#clock") == "2.5"
    page.fill("#event", "nothing")
    page.click("#send")
    assert "no transition on event 'nothing'" in page.text_content("#note")
    page.fill("#event", "press")
    page.click("#send")
    assert shown(page) == {"c": "1"}


def test_a_large_net_shows_a_summary(open_page, tmp_path):
    text = "\n".join(f"place p{i} = 1" for i in range(1100)) + "\ntransition t : p0 -> p1"
    page = open_page(write_page(parse_net(text), tmp_path / "large.html"))
    assert "too large to draw here (1100 places): a summary is shown" in page.text_content(
        "#summary")


def test_bad_traces_and_runs_are_named(tmp_path):
    net = load(EXAMPLES / "fig3_3.pn")
    with pytest.raises(ViewError, match="step 1 of the trace: T1 is not enabled"):
        page_model(net, trace=["T1"])
    with pytest.raises(ViewError, match="no transition 'nope'"):
        page_model(net, trace=["nope"])
    junk = tmp_path / "junk.json"
    junk.write_text('{"net": "x"}')
    with pytest.raises(ViewError, match="holds no firing sequence"):
        read_trace(junk)
    assert main(["view", str(EXAMPLES / "fig3_3.pn"), "--run", str(junk), "--no-open",
                 "-o", str(tmp_path / "x.html")]) == 2


def test_play_view_serves_the_page_on_localhost_and_streams_the_run(browser, tmp_path):
    import subprocess
    import sys

    from petrikit.io.demo import save_csv
    from petrikit.worlds.scripted import perform

    save_csv(perform({"arm": [("move", 1.0, 0.3), ("wait", 0.2), ("move", 0.0, 0.3)]},
                     seed=1), tmp_path / "d.csv")
    task = tmp_path / "task.pn"
    assert main(["learn", str(tmp_path / "d.csv"), "-o", str(task)]) == 0
    proc = subprocess.Popen([sys.executable, "-m", "petrikit", "play", str(task), "--view",
                             "--view-linger", "20"], stderr=subprocess.PIPE, text=True)
    try:
        url = ""
        for line in proc.stderr:                           # the command prints the address
            if "live view at" in line:
                url = line.split("live view at ")[1].strip()
                break
        assert url.startswith("http://127.0.0.1:")
        page = browser.new_page()
        errors: list[str] = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(url)
        page.wait_for_function("document.body.dataset.live === 'over'", timeout=30_000)
        assert "(the task is over)" in page.text_content("#run-time")
        assert page.locator("#timeline rect.bar").count() == 2
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "test_play_view_live.png"))
        assert errors == []
        page.close()
    finally:
        proc.kill()
        proc.wait()
        proc.stderr.close()


def test_hostile_token_text_is_shown_not_run(open_page, tmp_path):
    net = parse_net('place a : string = "</script><img src=x onerror=alert(1)>"\n'
                    "place b : string\ntransition t : a(x) -> b(x)")
    page = open_page(write_page(net, tmp_path / "hostile.html"))
    assert page.locator("img").count() == 0
    assert "</script><img" in shown(page)["a"]
    page.click('g.transition[data-name="t"]')
    assert "onerror" in shown(page)["b"]


def test_a_net_without_a_state_space_is_shown_without_a_token_game(open_page, tmp_path):
    net = parse_net("place a = 1\nplace seen : real\nplace b\n"
                    "transition look on where(dx) : a -> b + seen(dx)")
    page = open_page(write_page(net, tmp_path / "observed.html"))
    assert "No token game for this net" in page.text_content("#note")
    assert "binds the event fields dx" in page.text_content("#note")
    assert shown(page) == {"a": "1"}


def node_boxes(page) -> list[tuple[str, list[float]]]:
    """Every place's circle and transition's bar as drawn, in screen pixels."""
    return page.evaluate("""() => [...document.querySelectorAll(
        'g.place circle, g.transition rect')].map(e => { const b = e.getBoundingClientRect();
        return [e.parentNode.dataset.name, [b.left, b.top, b.right, b.bottom]]; })""")


def overlapping(boxes) -> list[tuple[str, str]]:
    out = []
    ordered = sorted(boxes, key=lambda b: b[1][0])
    for i, (a, (_l1, t1, r1, b1)) in enumerate(ordered):
        for b, (l2, t2, _r2, b2) in ordered[i + 1:]:
            if l2 >= r1:
                break
            if t2 < b1 and t1 < b2:
                out.append((a, b))
    return out


@pytest.mark.parametrize("n", [5, 40])
def test_the_philosophers_read_as_a_ring_with_no_node_over_another(open_page, tmp_path, n):
    """d3-force drew the 25 places as a tangled column and scrambled the 200-place ring
    (then_right[2] beside then_right[8]) in a 24.8 MB page."""
    import math

    net = load(EXAMPLES / "philosophers.pn", defines={"N": n})
    path = write_page(net, tmp_path / f"philosophers{n}.html")
    assert path.stat().st_size < 3_000_000
    page = open_page(path)
    page.set_viewport_size({"width": 2400 if n == 40 else 1400, "height": 1600})
    page.wait_for_timeout(50)
    boxes = node_boxes(page)
    assert len(boxes) == 10 * n
    assert overlapping(boxes) == []
    centre = {name: ((l + r) / 2, (t + b) / 2) for name, (l, t, r, b) in boxes}
    xs = [c[0] for c in centre.values()]
    ys = [c[1] for c in centre.values()]
    mid = ((min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2)
    angles = [math.atan2(centre[f"think[{i}]"][1] - mid[1], centre[f"think[{i}]"][0] - mid[0])
              for i in range(1, n + 1)]
    # philosopher i + 1 sits next to i, all the way round: the steps make one turn
    steps = [(b - a) % (2 * math.pi) for a, b in zip(angles, angles[1:] + angles[:1], strict=False)]
    assert abs(sum(steps) - 2 * math.pi) < 1e-6
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"philosophers-{n * 5}-places.png"))


def test_the_page_is_the_same_bytes_under_any_hash_seed(tmp_path):
    import subprocess
    import sys

    pages = set()
    for seed in ("1", "2", "3"):
        out = tmp_path / f"p{seed}.html"
        subprocess.run([sys.executable, "-m", "petrikit", "view", str(EXAMPLES / "philosophers.pn"),
                        "--no-open", "-o", str(out)], check=True, capture_output=True,
                       env={**os.environ, "PYTHONHASHSEED": seed})
        pages.add(out.read_bytes())
    assert len(pages) == 1
