"""The base install is the toolkit alone: without the robot extra everything else works,
and what needs it says which extra to install.

Each check runs in a child process where the robot extra's packages cannot be imported
(``sys.modules[name] = None`` is what Python does for a module that is not there), so
the suite tests the base install without a second environment.
"""

from __future__ import annotations

import pathlib
import subprocess
import sys
import textwrap

import pytest

from petrikit.errors import MissingExtraError, PetriError
from petrikit.extras import EXTRAS, require

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _without_robot(code: str, cwd: pathlib.Path) -> subprocess.CompletedProcess[str]:
    blocked = ", ".join(repr(m) for m in EXTRAS["robot"])
    script = textwrap.dedent(f"""
        import sys
        for name in ({blocked},):
            sys.modules[name] = None
        """) + textwrap.dedent(code)
    return subprocess.run([sys.executable, "-c", script], check=False, capture_output=True,
                          text=True, cwd=cwd, timeout=120)


def test_require_names_the_extra_and_is_a_petri_error():
    with pytest.raises(MissingExtraError, match=r"pip install 'petrikit\[robot\]'") as err:
        require("no_such_package_anywhere", extra="robot", purpose="a test")
    assert isinstance(err.value, PetriError)
    assert isinstance(err.value, ImportError)
    assert (err.value.module, err.value.extra) == ("no_such_package_anywhere", "robot")


def test_a_module_whose_own_import_fails_is_a_bug_not_a_missing_extra(tmp_path, monkeypatch):
    (tmp_path / "half_broken.py").write_text("import no_such_dependency_of_it\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ModuleNotFoundError, match="no_such_dependency_of_it"):
        require("half_broken", extra="robot", purpose="a test")


def test_the_toolkit_works_without_the_robot_extra(tmp_path):
    done = _without_robot(f"""
        import petrikit, petrikit.analysis, petrikit.io, petrikit.dsl, petrikit.view
        from petrikit.cli import main
        from petrikit.plugins.manager import get_plugin_manager
        get_plugin_manager()     # every built-in and entry-point plugin registers
        net = {str(EXAMPLES / "kanban.pn")!r}
        codes = [main(["check", net]), main(["reach", net]),
                 main(["query", net, "AG not deadlock"]),
                 main(["convert", net, "--to", "pnml", "-o", "k.pnml"]), main(["example"]),
                 main(["view", net, "-o", "k.html"]), main(["plugins"])]
        print("codes", codes)
        """, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "codes [0, 0, 0, 0, 0, 0, 0]" in done.stdout, done.stderr
    assert "keyboard-physics" in done.stdout       # listed; it asks for mujoco when used
    assert (tmp_path / "k.pnml").stat().st_size > 0
    assert (tmp_path / "k.html").stat().st_size > 0


@pytest.mark.parametrize(("args", "missing"), [
    (["demo", "keyboard", "--world", "kinematic"], "movement_primitives"),
    (["demo", "keyboard"], "movement_primitives"),
])
def test_the_keyboard_demo_says_which_extra_to_install(tmp_path, args, missing):
    done = _without_robot(f"""
        import sys
        from petrikit.cli import main
        sys.exit(main({args!r}))
        """, tmp_path)
    assert done.returncode == 2, done.stderr
    assert f"'{missing}' package" in done.stderr
    assert "pip install 'petrikit[robot]'" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "keyboard-demo").exists()      # refused before any work


def test_a_midi_demonstration_says_which_extra_to_install(tmp_path):
    (tmp_path / "take.mid").write_bytes(b"MThd\x00\x00\x00\x06\x00\x00\x00\x01\x01\xe0"
                                        b"MTrk\x00\x00\x00\x04\x00\xff\x2f\x00")
    done = _without_robot("""
        import sys
        from petrikit.cli import main
        sys.exit(main(["learn", "take.mid", "-o", "net.pn"]))
        """, tmp_path)
    assert done.returncode == 2, done.stderr
    assert "'mido' package" in done.stderr
    assert "petrikit[robot]" in done.stderr
    assert "Traceback" not in done.stderr
