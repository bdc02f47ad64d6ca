"""``petrikit plugins``: what is installed, and what failed to load."""

from __future__ import annotations

from typing import Any

import click

from petrikit.cli._app import cli
from petrikit.cli._render import console, echo_json


@cli.command()
@click.option("--json", "as_json", is_flag=True, help="A JSON object instead of a table.")
def plugins(as_json: bool) -> None:
    """List every segmenter, executor, conflict policy, net format and demonstration
    kind, and where it comes from."""
    from petrikit.io.formats import DEMONSTRATIONS, NET_FORMATS
    from petrikit.plugins import registry
    from petrikit.plugins.specs import Kind

    reg = registry()
    rows: list[dict[str, Any]] = []
    kinds: tuple[Kind, ...] = ("segmenter", "executor", "conflict-policy")
    for kind in kinds:
        for entry in reg.entries(kind):
            spec = entry.spec
            rows.append({"kind": kind, "name": spec.name, "description": spec.description,
                         "plugin": entry.origin.plugin,
                         "distribution": entry.origin.distribution,
                         "version": entry.origin.version,
                         "options": {k: {"type": str(f.annotation),
                                         "default": None if f.is_required() else f.default,
                                         "required": f.is_required()}
                                     for k, f in spec.options.model_fields.items()}})
    for group, formats in (("net-format", NET_FORMATS), ("demonstration", DEMONSTRATIONS)):
        for fmt in formats:
            distribution, version = formats.origins.get(fmt.name, ("", ""))
            rows.append({"kind": group, "name": fmt.name, "description":
                         f"{fmt.description} ({', '.join(fmt.suffixes)})",
                         "plugin": fmt.name, "distribution": distribution, "version": version,
                         "options": {}})
    failures = [{"entry_point": f.entry_point, "value": f.value, "error": f.error}
                for f in [*reg.failures, *NET_FORMATS.failures, *DEMONSTRATIONS.failures]]
    if as_json:
        echo_json({"plugins": rows, "failed": failures}, default=str)
        return
    from rich.table import Table

    table = Table("kind", "name", "description", "from")
    for r in rows:
        table.add_row(r["kind"], r["name"], r["description"],
                      f"{r['distribution']} {r['version']}".strip())
    out = console()
    out.print(table)
    for f in failures:
        out.print(f"[red]failed to load[/] plugin {f['entry_point']} ({f['value']}): "
                      f"{f['error']}")

