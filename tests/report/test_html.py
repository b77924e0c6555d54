"""The HTML page builder: escaping, embedded images, Markdown tables, atomic write."""

from __future__ import annotations

import base64
from html.parser import HTMLParser
from pathlib import Path

import pytest

from loopfit.report.html import Page, data_uri, markdown_table, table

PNG_1PX = base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg=="
)


class _Checker(HTMLParser):
    """Collects tags and attributes, and checks every opened tag is closed in order."""

    VOID = frozenset({"meta", "img", "br", "hr", "link", "input"})

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.attrs: list[tuple[str, str, str | None]] = []

    def handle_starttag(self, tag, attrs):
        self.attrs += [(tag, k, v) for k, v in attrs]
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, f"</{tag}> closes {self.stack[-1:]}"
        self.stack.pop()


def parse(text: str) -> _Checker:
    checker = _Checker()
    checker.feed(text)
    checker.close()
    assert checker.stack == [], f"unclosed tags: {checker.stack}"
    return checker


def test_page_is_well_formed_escaped_and_self_contained(tmp_path: Path):
    png = tmp_path / "p.png"
    png.write_bytes(PNG_1PX)
    page = Page("a <task> & more", "sub")
    page.heading("H & h")
    page.paragraph("x < y")
    page.note("missing")
    page.table(("a", "b"), [(1, "<2>")])
    page.image(png, "caption")
    page.pre("key: <value>")
    out = page.write(tmp_path / "r" / "report.html")
    text = out.read_text()
    checker = parse(text)
    assert "a &lt;task&gt; &amp; more" in text and "&lt;2&gt;" in text
    sources = [v for tag, k, v in checker.attrs if k in ("src", "href")]
    assert sources and all(v.startswith("data:image/png;base64,") for v in sources)
    assert "http://" not in text and "https://" not in text
    assert not (tmp_path / "r" / "report.html.tmp").exists()


def test_data_uri_round_trips_and_rejects_unknown_suffix(tmp_path: Path):
    png = tmp_path / "p.png"
    png.write_bytes(PNG_1PX)
    uri = data_uri(png)
    assert base64.b64decode(uri.split(",", 1)[1]) == PNG_1PX
    other = tmp_path / "p.svg"
    other.write_text("<svg/>")
    with pytest.raises(ValueError, match=r"\.svg"):
        data_uri(other)


def test_markdown_table_becomes_html_rows():
    text = "intro **bold**\n\n| a | b |\n|---|---|\n| 1 | **2** |\n| 3 | 4 |\n\nafter"
    markup = markdown_table(text)
    parse(markup)
    assert markup.count("<tr>") == 3  # header and two rows, the rule dropped
    assert "<td>2</td>" in markup and "<p>intro bold</p>" in markup and "<p>after</p>" in markup
    assert table(("x",), [("<y>",)]).count("&lt;y&gt;") == 1
