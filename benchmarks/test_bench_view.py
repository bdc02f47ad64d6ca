"""The page of petrikit view for a net of 500 places (philosophers, N = 100): drawing it
in headless Chromium (the layout itself is computed in Python and written into the
page) and petrikit view itself, whole process (pytest-benchmark; not in the test run).

    python -m pytest benchmarks/test_bench_view.py --benchmark-only -p no:xdist -s
"""

from __future__ import annotations

import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
NET = str(ROOT / "examples" / "philosophers.pn")
CHROMIUM = shutil.which("chromium")


@pytest.fixture(scope="module")
def page_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("view") / "philosophers100.html"
    subprocess.run([sys.executable, "-m", "petrikit", "view", NET, "-D", "N=100",
                    "--max-states", "2000", "--no-open", "-o", str(out)], check=True)
    return out


def test_petrikit_view_whole_process(benchmark, tmp_path):
    args = [sys.executable, "-m", "petrikit", "view", NET, "-D", "N=100", "--max-states",
            "2000", "--no-open", "-o", str(tmp_path / "p.html")]
    benchmark.pedantic(subprocess.run, args=(args,), kwargs={"check": True}, rounds=3,
                       iterations=1)


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium (apt-get install chromium)")
def test_layout_of_500_places_in_the_browser(benchmark, page_file):
    from playwright.sync_api import sync_playwright

    layouts = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])

        def load() -> None:
            page = browser.new_page()
            page.goto(page_file.resolve().as_uri())
            page.wait_for_function("window.petrikitReady === true", timeout=60_000)
            layouts.append(page.evaluate("window.petrikitLayoutMs"))
            page.close()

        benchmark.pedantic(load, rounds=3, iterations=1)
        browser.close()
    print(f"\ndrawing 500 places: {', '.join(f'{ms:.0f}' for ms in layouts)} ms")
