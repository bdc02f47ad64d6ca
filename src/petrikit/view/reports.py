"""What the analyses report, as HTML for a notebook: ``check``, ``query`` and ``mcc``
results show themselves as tables (their ``_repr_html_``), in the words the command
line prints.

>>> from petrikit.analysis import check
>>> from petrikit.dsl import parse_net
>>> html = check_html(check(parse_net("place a = 1\\nplace b\\ntransition t : a -> b")))
>>> "deadlock-free" in html and "<table" in html
True
"""

from __future__ import annotations

from html import escape
from typing import Any

__all__ = ["check_html", "outcome_html", "query_html"]

_STYLE = ("border-collapse:collapse;font-family:ui-monospace,monospace;font-size:12px;"
          "text-align:left")
_CELL = "padding:2px 8px;border-bottom:1px solid #ddd;text-align:left"
_MOST_ROWS = 200        # the table of bounds is cut here: a notebook is not a database


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]], more: int = 0) -> str:
    head = "".join(f'<th style="{_CELL}">{escape(h)}</th>' for h in header)
    body = "".join("<tr>" + "".join(f'<td style="{_CELL}">{escape(str(c))}</td>' for c in r)
                   + "</tr>" for r in rows)
    tail = (f'<tr><td style="{_CELL}" colspan="{len(header)}">... and {more:,} more'
            "</td></tr>" if more else "")
    return f'<table style="{_STYLE}"><tr>{head}</tr>{body}{tail}</table>'


def _decided(value: bool | None) -> str:
    colour = "#888" if value is None else ("#1a7f37" if value else "#cf222e")
    word = "not decided" if value is None else ("yes" if value else "no")
    return f'<span style="color:{colour};font-weight:600">{word}</span>'


def check_html(report: Any) -> str:
    """A :class:`~petrikit.analysis.report.CheckReport` as HTML: the properties, each
    yes, no or not decided, then what ``petrikit check`` prints, then the bounds."""
    data = report.to_json()
    lines = report.summary(data)
    props = report.properties()
    badges = " &nbsp; ".join(f"{escape(k.replace('_', '-'))}: {_decided(v)}"
                             for k, v in props.items() if k in report.wanted)
    rows = report.bound_rows()
    text = "".join(f"<div>{escape(line)}</div>" for line in lines[1:])
    return (f'<div style="font-family:system-ui,sans-serif;font-size:13px">'
            f"<div><b>{escape(lines[0])}</b></div><div>{badges}</div>"
            f'<div style="font-family:ui-monospace,monospace;font-size:12px;'
            f'margin:4px 0">{text}</div>'
            + _table(("place", "bound", "how it is known"), rows[:_MOST_ROWS],
                     max(0, len(rows) - _MOST_ROWS)) + "</div>")


def query_html(result: Any) -> str:
    """A :class:`~petrikit.analysis.query.QueryResult` as one line of HTML."""
    return (f'<div style="font-family:ui-monospace,monospace;font-size:12px">'
            f"{escape(result.text())}</div>")


def outcome_html(outcome: Any) -> str:
    """An MCC examination's outcome: its result lines, as the contest prints them."""
    lines = "".join(f"<div>{escape(line)}</div>" for line in outcome.lines)
    return f'<div style="font-family:ui-monospace,monospace;font-size:12px">{lines}</div>'
