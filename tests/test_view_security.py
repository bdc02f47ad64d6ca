"""The view's pages against hostile text and hostile neighbours (issue 22): text in a net
never ends or escapes the embedded script, and the live view answers only its own URL."""

from __future__ import annotations

import http.client
import json
import re
import urllib.parse

import pytest

from petrikit import NetBuilder
from petrikit.view.live import LiveView
from petrikit.view.page import embedded_json, page_html, page_model

HOSTILE = ["<!--<script", "</script><script>alert(1)</script>", "<!--", "-->", "&lt;",
           "a & b > c", "]]>", "a\u2028b\u2029c"]


@pytest.mark.parametrize("text", HOSTILE)
def test_embedded_json_has_no_markup_and_reads_back_the_same(text):
    data = embedded_json({"name": text, "tokens": [text]})
    assert not re.search(r"[<>&]", data)
    assert json.loads(data) == {"name": text, "tokens": [text]}


def _page(name: str, token: str) -> str:
    b = NetBuilder("n")
    b.place(name, tokens=1)
    b.place("s", color="string", tokens=[token])
    b.transition("t")
    b.arc(name, "t")
    return page_html(page_model(b.build()))


@pytest.mark.parametrize("text", HOSTILE)
def test_a_place_named_like_markup_leaves_the_pages_scripts_as_they_are(text):
    plain = _page("p", "x")
    html = _page(text, text)
    for marker in ("<script", "</script", "<!--", "-->"):
        assert html.count(marker) == plain.count(marker), marker


def _get(view: LiveView, path: str, host: str | None = None) -> int:
    conn = http.client.HTTPConnection("127.0.0.1", view.port, timeout=5)
    headers = {"Host": host} if host is not None else {}
    conn.request("GET", path, headers=headers)
    status = conn.getresponse().status
    conn.close()
    return status


def test_the_live_view_answers_only_its_own_url():
    view = LiveView("<html>page</html>")
    try:
        query = urllib.parse.urlsplit(view.url).query
        assert query.startswith("token=")
        assert len(query) > 20
        assert _get(view, f"/?{query}") == 200
        assert _get(view, "/") == 403                                   # no token
        assert _get(view, "/?token=guess") == 403
        assert _get(view, "/events") == 403
        # DNS rebinding: the browser sends the attacker's name as Host
        assert _get(view, f"/?{query}", host=f"evil.example:{view.port}") == 403
        assert _get(view, f"/?{query}", host=f"localhost:{view.port}") == 200
        assert _get(view, f"/nothing?{query}") == 404
        view.finish()
        assert _get(view, f"/events?{query}") == 200
    finally:
        view.close()
