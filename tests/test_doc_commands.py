"""Every ``petrikit ...`` command in the README and docs/ runs as written, and what its
comment claims (``# 243 states, 2 deadlocks``, ``# exit 3``) is what it prints.

The commands of one page run in order in one folder (a later command reads what an
earlier one wrote, as a reader who follows the page would), in this process through
``petrikit.cli.main`` (a second interpreter per command would cost half a second
each), with the shell's part done here: ``*`` globs and ``> FILE``.  A command whose input file is a placeholder the page
does not make (``model.pnml``, ``demo.csv``) must fail by saying the file is not
there; the few that cannot run here are listed in :data:`SKIPPED` with the reason.
"""

from __future__ import annotations

import glob
import pathlib
import re
import shlex

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]

SKIPPED = {
    "demo keyboard": "the keyboard demo runs for minutes (tests/test_keyboard_demo.py)",
    "--view": "serves a live page until the run ends",
    "--executor can": "needs a CAN bus",
    "alphabetical": "needs examples/plugin-example installed first, as the page says",
    "[--": "a synopsis, not a command",
    "'EF deadlock' --cluster ray": "a second Ray start on the page; tests/test_distributed.py "
                                   "asks query --cluster",
}
MISSING = re.compile(r"no such (?:[\w ]+ )?(?:file|bag)|no model\.pnml|cannot read the trace")
CLAIM = re.compile(r"(\d[\d,]*) (states|deadlocks?|classes|places)")


def _commands(page: pathlib.Path) -> list[tuple[str, str]]:
    out = []
    for block in re.findall(r"```(?:sh|bash|console)\n(.*?)```", page.read_text(), re.DOTALL):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.strip()
            if line.startswith("petrikit "):
                command, _, comment = line.partition("  #")
                out.append((command.strip(), comment.strip()))
    return out


PAGES = [p for p in (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))) if _commands(p)]


def _argv(command: str, cwd: pathlib.Path) -> tuple[list[str], str | None]:
    """The arguments after ``petrikit``, globs expanded, and the file ``>`` sends to."""
    words = shlex.split(command)[1:]
    target = None
    if ">" in words:
        at = words.index(">")
        words, target = words[:at], words[at + 1]
    out: list[str] = []
    for word in words:
        found = sorted(glob.glob(word, root_dir=cwd)) if "*" in word else []
        out.extend(found or [word])
    return out, target


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_the_commands_of_a_page_run_and_print_what_they_claim(page, tmp_path, monkeypatch,
                                                               capfd):
    from petrikit.cli import main

    commands = _commands(page)
    for name in ("examples", "tests"):
        (tmp_path / name).symlink_to(ROOT / name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("BROWSER", "true")            # nothing opens a browser
    monkeypatch.setenv("COLUMNS", "200")
    ran = tried = 0
    for command, comment in commands:
        if any(marker in command for marker in SKIPPED):
            continue
        tried += 1
        argv, target = _argv(command, tmp_path)
        capfd.readouterr()
        code = main(argv)
        out, err = capfd.readouterr()
        if target is not None:
            (tmp_path / target).write_text(out)
        said = out + err
        assert "Traceback" not in said, (command, said[-2000:])
        if code == 2 and MISSING.search(err):
            continue                    # a placeholder input the page does not make
        exit_code = re.search(r"exit (\d)", comment)
        expected = {int(exit_code.group(1))} if exit_code else {0, 1}
        assert code in expected, (command, code, said[-2000:])
        if code == 1:                   # a finding: only a check or a query has one
            assert argv[0] in ("check", "query"), (command, said[-2000:])
        for number, what in CLAIM.findall(comment):
            n, w = re.escape(number), what[:5]
            assert re.search(rf"\b{n}\b[^\n]*{w}|{w}[^\n]*\b{n}\b", said), (
                command, f"{number} {what}", said[-2000:])
        quoted = re.search(r'"([^"]+)"', comment)
        if quoted and argv[0] in ("reach", "check", "query"):
            assert quoted.group(1) in said, (command, quoted.group(1), said[-2000:])
        ran += 1
    if not tried:
        pytest.skip(f"every command of {page.name} is in SKIPPED")
    assert ran, f"every command of {page.name} reads a placeholder file it does not make"
