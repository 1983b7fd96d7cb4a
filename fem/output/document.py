"""A report as data: headings, paragraphs, tables and images, written as Markdown or HTML.

``report.md`` and ``report.html`` are two renderings of one list of blocks, so they
cannot disagree on a digit.  The HTML is one self-contained file: images are embedded as
``data:`` URIs and the style sheet is inline, so it opens with no network and can be
mailed as it is.  Every text that may come from a case file (names, descriptions,
comments) is escaped (:func:`html.escape`); nothing of it is ever markup.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Heading:
    text: str
    level: int = 2


@dataclass(frozen=True)
class Paragraph:
    text: str


@dataclass(frozen=True)
class Bullets:
    items: tuple[str, ...]


@dataclass(frozen=True)
class Table:
    """A table: ``header`` cells and ``rows`` of the same length; ``caption`` above it."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    caption: str = ""
    numeric: tuple[bool, ...] = field(default=())  # right-aligned columns (default: none)

    def __post_init__(self) -> None:
        for r in self.rows:
            if len(r) != len(self.header):
                raise ValueError(f"table row {r!r} has {len(r)} cells, header {len(self.header)}")


@dataclass(frozen=True)
class Image:
    """A PNG beside the report (``path`` relative to the report's folder)."""

    path: str
    caption: str = ""


@dataclass(frozen=True)
class Figures:
    """Images side by side (one row), e.g. two designs at the same camera and scale."""

    images: tuple[Image, ...]


@dataclass(frozen=True)
class Details:
    """A block folded away in HTML (long listings), plain in Markdown."""

    summary: str
    blocks: tuple[Block, ...]


@dataclass(frozen=True)
class Preformatted:
    text: str


Block = Heading | Paragraph | Bullets | Table | Image | Figures | Details | Preformatted


def _md_cell(s: str) -> str:
    return s.replace("|", "\\|").replace("\n", " ")


def to_markdown(title: str, blocks: Sequence[Block]) -> str:
    """The blocks as GitHub-flavoured Markdown (images linked, not embedded)."""
    out = [f"# {title}", ""]
    for b in blocks:
        if isinstance(b, Heading):
            out += [f"{'#' * b.level} {b.text}", ""]
        elif isinstance(b, Paragraph):
            out += [b.text, ""]
        elif isinstance(b, Bullets):
            out += [f"- {i}" for i in b.items] + [""]
        elif isinstance(b, Table):
            if b.caption:
                out += [f"**{b.caption}**", ""]
            align = [
                "---:" if (i < len(b.numeric) and b.numeric[i]) else "---"
                for i in range(len(b.header))
            ]
            out.append("| " + " | ".join(_md_cell(h) for h in b.header) + " |")
            out.append("| " + " | ".join(align) + " |")
            out += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in b.rows]
            out.append("")
        elif isinstance(b, Image):
            out += [f"![{b.path}]({b.path})", ""]
            if b.caption:
                out += [f"*{b.caption}*", ""]
        elif isinstance(b, Figures):
            out.append("| " + " | ".join(_md_cell(i.caption) for i in b.images) + " |")
            out.append("| " + " | ".join("---" for _ in b.images) + " |")
            out += ["| " + " | ".join(f"![{i.path}]({i.path})" for i in b.images) + " |", ""]
        elif isinstance(b, Details):
            out += [f"**{b.summary}**", ""]
            out += to_markdown("", b.blocks).split("\n", 2)[2:]
        elif isinstance(b, Preformatted):
            out += ["```", b.text.rstrip("\n"), "```", ""]
    return "\n".join(out).rstrip("\n") + "\n"


STYLE = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;max-width:72em;
margin:2em auto;padding:0 1em;color:#222;line-height:1.4}
h1{font-size:1.6em;border-bottom:2px solid #345}h2{font-size:1.25em;margin-top:1.6em;
border-bottom:1px solid #ccc}h3{font-size:1.05em}
table{border-collapse:collapse;margin:.5em 0 1em;font-size:.92em}
th,td{border:1px solid #ccc;padding:.25em .6em;vertical-align:top}
th{background:#eef2f6;text-align:left}td.n{text-align:right;font-variant-numeric:tabular-nums}
caption{text-align:left;font-weight:600;padding:.3em 0}
figure{margin:1em 0}img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.9em;color:#555}pre{background:#f6f8fa;padding:.6em;overflow-x:auto;
font-size:.85em}details{margin:.6em 0}summary{cursor:pointer;font-weight:600}
.row{display:flex;gap:1em}.row figure{flex:1;margin:.5em 0}
"""


def _data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _html_blocks(blocks: Sequence[Block], folder: Path) -> list[str]:
    e = html.escape
    out: list[str] = []
    for b in blocks:
        if isinstance(b, Heading):
            lv = min(max(b.level, 1), 6)
            out.append(f"<h{lv}>{e(b.text)}</h{lv}>")
        elif isinstance(b, Paragraph):
            out.append(f"<p>{e(b.text)}</p>")
        elif isinstance(b, Bullets):
            out.append("<ul>" + "".join(f"<li>{e(i)}</li>" for i in b.items) + "</ul>")
        elif isinstance(b, Table):
            num = [i < len(b.numeric) and b.numeric[i] for i in range(len(b.header))]
            rows = [
                "<tr>"
                + "".join(
                    f'<td class="n">{e(c)}</td>' if num[i] else f"<td>{e(c)}</td>"
                    for i, c in enumerate(r)
                )
                + "</tr>"
                for r in b.rows
            ]
            cap = f"<caption>{e(b.caption)}</caption>" if b.caption else ""
            head = "<tr>" + "".join(f"<th>{e(h)}</th>" for h in b.header) + "</tr>"
            out.append(f"<table>{cap}<thead>{head}</thead><tbody>{''.join(rows)}</tbody></table>")
        elif isinstance(b, Image):
            src = folder / b.path
            if not src.is_file():
                raise FileNotFoundError(f"report image {src} does not exist")
            cap = f"<figcaption>{e(b.caption)}</figcaption>" if b.caption else ""
            out.append(
                f'<figure><img src="{_data_uri(src)}" alt="{e(b.caption or b.path)}">{cap}</figure>'
            )
        elif isinstance(b, Figures):
            out.append('<div class="row">' + "".join(_html_blocks(b.images, folder)) + "</div>")
        elif isinstance(b, Details):
            inner = "".join(_html_blocks(b.blocks, folder))
            out.append(f"<details><summary>{e(b.summary)}</summary>{inner}</details>")
        elif isinstance(b, Preformatted):
            out.append(f"<pre>{e(b.text)}</pre>")
    return out


def to_html(title: str, blocks: Sequence[Block], folder: Path) -> str:
    """One self-contained HTML page: the images of ``folder`` embedded, no external link."""
    body = "\n".join(_html_blocks(blocks, Path(folder)))
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{html.escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
        f"<h1>{html.escape(title)}</h1>\n{body}\n</body>\n</html>\n"
    )


def write_step_report(
    folder: Path, title: str, blocks: Sequence[Block], pictures: Sequence, warnings: Sequence[str]
) -> list[Path]:
    """``report.md`` and ``report.html`` in ``folder``: ``blocks``, then each picture
    (``.path``, ``.caption``) and the warnings; returns the two paths."""
    out = [*blocks, *(Image(p.path.name, p.caption) for p in pictures)]
    if warnings:
        out += [Heading("Warnings"), Bullets(tuple(warnings))]
    md, page = Path(folder) / "report.md", Path(folder) / "report.html"
    md.write_text(to_markdown(title, out))
    page.write_text(to_html(title, out, Path(folder)))
    return [md, page]
