"""A self-contained HTML page: sections of text, tables and images embedded as data URIs.

Everything the page shows is inside the one file (PNG and GIF images as base64 ``data:``
URIs, the style sheet inline, no scripts), so a report can be mailed, archived with a run or
opened on a machine without network; nothing on the page refers to another address.
"""

from __future__ import annotations

import base64
import html
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

_MIME = {".png": "image/png", ".gif": "image/gif", ".jpg": "image/jpeg", ".jpeg": "image/jpeg"}

_STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto;
       max-width: 1100px; padding: 0 1em; color: #1b1b1b; line-height: 1.45; }
h1 { font-size: 1.6em; border-bottom: 2px solid #2b6cb0; padding-bottom: .2em; }
h2 { font-size: 1.25em; margin-top: 1.8em; color: #2b4c7e; }
table { border-collapse: collapse; margin: .6em 0; font-size: .92em; }
th, td { border: 1px solid #c8ced6; padding: .25em .6em; text-align: right; }
th { background: #eef2f7; } td:first-child, th:first-child { text-align: left; }
pre { background: #f5f7fa; border: 1px solid #dde3ea; padding: .8em; overflow-x: auto;
      font-size: .85em; }
figure { margin: 1em 0; } figcaption { font-size: .9em; color: #555; }
img { max-width: 100%; height: auto; border: 1px solid #e2e6eb; }
.note { color: #7a4b00; background: #fff7e6; border-left: 4px solid #f0a020; padding: .4em .8em; }
.meta { color: #555; font-size: .9em; }
"""


def escape(text: object) -> str:
    """``text`` as HTML text (``<``, ``>``, ``&`` and quotes escaped)."""
    return html.escape(str(text), quote=True)


def data_uri(path: str | Path) -> str:
    """The file as a ``data:`` URI (PNG, GIF or JPEG)."""
    path = Path(path)
    mime = _MIME.get(path.suffix.lower())
    if mime is None:
        raise ValueError(
            f"cannot embed {path.name}: suffix {path.suffix!r} is not one of {', '.join(_MIME)}"
        )
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """An HTML table; cells are escaped text."""
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{escape(cell)}</td>" for cell in row) + "</tr>" for row in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def markdown_table(text: str) -> str:
    """The pipe tables of a Markdown text (``| a | b |`` rows, ``|---|`` rule) as HTML tables.

    Lines that are not table rows become paragraphs; ``**bold**`` marks are dropped.
    """
    parts: list[str] = []
    block: list[list[str]] = []

    def flush() -> None:
        if block:
            rows = [r for r in block if not all(set(c) <= set("-: ") for c in r)]
            parts.append(table(rows[0], rows[1:]) if rows else "")
            block.clear()

    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("|") and stripped.endswith("|"):
            block.append([c.strip().replace("**", "") for c in stripped[1:-1].split("|")])
            continue
        flush()
        if stripped:
            parts.append(f"<p>{escape(stripped.replace('**', ''))}</p>")
    flush()
    return "\n".join(parts)


@dataclass
class Page:
    """An HTML report page built section by section, written atomically."""

    title: str
    subtitle: str = ""
    body: list[str] = field(default_factory=list)

    def heading(self, text: str) -> None:
        self.body.append(f"<h2>{escape(text)}</h2>")

    def paragraph(self, text: str, css: str = "") -> None:
        attr = f' class="{css}"' if css else ""
        self.body.append(f"<p{attr}>{escape(text)}</p>")

    def note(self, text: str) -> None:
        """A highlighted remark (what is missing or why a section is empty)."""
        self.paragraph(text, "note")

    def pre(self, text: str) -> None:
        self.body.append(f"<pre>{escape(text)}</pre>")

    def raw(self, markup: str) -> None:
        """Markup built by this module's helpers (already escaped)."""
        self.body.append(markup)

    def table(self, header: Sequence[str], rows: Iterable[Sequence[object]]) -> None:
        self.body.append(table(header, rows))

    def image(self, path: str | Path, caption: str = "", alt: str = "") -> None:
        """Embed an image file; ``alt`` defaults to the caption or the file name."""
        path = Path(path)
        alt = alt or caption or path.stem
        cap = f"<figcaption>{escape(caption)}</figcaption>" if caption else ""
        self.body.append(f'<figure><img src="{data_uri(path)}" alt="{escape(alt)}">{cap}</figure>')

    def render(self) -> str:
        sub = f'<p class="meta">{escape(self.subtitle)}</p>' if self.subtitle else ""
        return (
            '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>{escape(self.title)}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n"
            f"<h1>{escape(self.title)}</h1>\n{sub}\n"
            + "\n".join(self.body)
            + "\n</body>\n</html>\n"
        )

    def write(self, out: str | Path) -> Path:
        """Write the page to ``out`` atomically (a reader never sees half a page)."""
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_text(self.render(), encoding="utf-8")
        os.replace(tmp, out)
        return out
