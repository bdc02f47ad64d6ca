"""The docs cannot rot: every DSL block in them parses, every error example is real, the
plugin they show runs (their commands: test_doc_commands.py)."""

from __future__ import annotations

import pathlib
import re

import pytest

from petrikit.dsl import parse_net

ROOT = pathlib.Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"```pn\n(.*?)```", re.DOTALL)


def _blocks(name: str) -> list[str]:
    return BLOCK.findall((ROOT / "docs" / name).read_text())


@pytest.mark.parametrize("block", _blocks("dsl.md"), ids=lambda b: b.splitlines()[0][:40])
def test_every_dsl_block_in_the_reference_parses(block):
    from petrikit.analysis.query import net_queries

    net = parse_net(block)
    assert net.places
    assert len(net_queries(net)) == len(net.queries)       # and every query in it parses


def test_the_reference_has_a_block_per_construct():
    text = "\n".join(_blocks("dsl.md"))
    for construct in ("net ", "param ", "colorset ", "enum", "place ", "transition ", " when ",
                      " after ", " on ", " priority ", " with ", "for ", "'", "++", '"',
                      "query "):
        assert construct in text, construct


def test_the_error_example_in_the_reference_is_what_petrikit_prints():
    from petrikit.errors import DSLSyntaxError

    shown = re.search(r"```text\n(.*?)```", (ROOT / "docs" / "dsl.md").read_text(), re.DOTALL)
    assert shown is not None
    with pytest.raises(DSLSyntaxError) as info:
        parse_net("net demo\nplace p\ntransition take1: p q r\n", filename="model.pn")
    assert str(info.value) == shown.group(1).rstrip("\n")


def test_the_plugin_in_the_plugins_page_registers_and_writes_json_lines(tmp_path):
    """The page's executor, run as written: registered through the hook, it writes one
    JSON object a line and reports each symbol done."""
    import importlib.util
    import json

    from petrikit.plugins.manager import Registry, get_plugin_manager
    from petrikit.symbols import ExecSymbol

    code = re.search(r"```python\n(.*?)```", (ROOT / "docs" / "plugins.md").read_text(),
                     re.DOTALL).group(1)
    source = tmp_path / "page_plugin.py"              # the page's module, imported as one
    source.write_text(code)
    spec = importlib.util.spec_from_file_location("page_plugin", source)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    reg = Registry(get_plugin_manager(entry_points=False, plugins=[module]))
    out = tmp_path / "out.jsonl"
    executor = reg.create("executor", "jsonl", {"path": str(out)})
    done = []
    executor.bind(done.append)
    executor.start(ExecSymbol(1, "arm", "move", (0.5,), 0.25))
    executor.close()
    assert [json.loads(line) for line in out.read_text().splitlines()] == [
        {"id": 1, "component": "arm", "primitive": "move", "goal": [0.5], "duration": 0.25}]
    assert [(c.id, c.status) for c in done] == [(1, "done")]
