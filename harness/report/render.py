"""A report as a list of blocks, rendered to Markdown and to one self-contained HTML page.

``document`` decides *what* a report says; this module only decides how it is written. Both
outputs come from the same blocks, so report.md and index.html cannot drift apart. Every piece
of text is escaped for its target (object names, notes and commands come from users and
databases), and the HTML page loads nothing: images are inlined as data: URIs and a
Content-Security-Policy forbids every other source, so a page that would need the network or a
neighbouring file shows it at once instead of quietly working only on the author's machine.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass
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
    headers: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    numeric: tuple[bool, ...] = ()  # right-aligned columns
    row_classes: tuple[str, ...] = ()  # HTML only: a CSS class per row ('' for none)


@dataclass(frozen=True)
class Image:
    path: Path
    caption: str


@dataclass(frozen=True)
class Gallery:
    """Images shown side by side in HTML (one after another in Markdown)."""

    images: tuple[Image, ...]


CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2rem auto; max-width: 72rem;
       padding: 0 1.5rem; color: #222; line-height: 1.45; }
h1 { font-size: 1.7rem; margin-bottom: 0.2rem; } h2 { margin-top: 2.2rem; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #ddd; padding: 0.25rem 0.6rem; } th { background: #f3f5f8; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.wrong td { background: #fdecea; } tr.notok td { background: #f4f4f4; color: #666; }
figure { margin: 1rem 0; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.85rem; color: #555; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(26rem, 1fr)); gap: 1rem; }
.gallery figure { margin: 0; }
""".strip()

_CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"
_MD_SPECIAL = "\\`*_[]<>#|"


def markdown(title: str, blocks, base: Path) -> str:
    """Markdown text; images are linked relative to ``base`` (the folder report.md is written to)."""
    out = [f"# {md_escape(title)}", ""]
    for block in blocks:
        out.extend(_md_block(block, base))
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def html_page(title: str, blocks) -> str:
    body = "\n".join(_html_block(block) for block in blocks)
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">\n'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>{esc(title)}</title>\n<style>\n{CSS}\n</style>\n</head>\n<body>\n"
            f"<h1>{esc(title)}</h1>\n{body}\n</body>\n</html>\n")


def esc(text) -> str:
    return html.escape(str(text), quote=True)


def md_escape(text) -> str:
    """Backslash-escape what Markdown would read as markup; newlines become spaces."""
    text = " ".join(str(text).splitlines())
    return "".join("\\" + c if c in _MD_SPECIAL else c for c in text)


def data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def _md_block(block, base: Path) -> list[str]:
    if isinstance(block, Heading):
        return ["#" * block.level + " " + md_escape(block.text)]
    if isinstance(block, Paragraph):
        return [md_escape(block.text)]
    if isinstance(block, Bullets):
        return [f"- {md_escape(item)}" for item in block.items]
    if isinstance(block, Table):
        align = [("---:" if num else "---") for num in _numeric(block)]
        rows = [block.headers, *block.rows]
        lines = ["| " + " | ".join(md_escape(cell) for cell in row) + " |" for row in rows]
        return [lines[0], "| " + " | ".join(align) + " |", *lines[1:]]
    if isinstance(block, Image):
        rel = Path(block.path).resolve().relative_to(base.resolve()).as_posix()
        return [f"![{md_escape(block.caption)}]({rel})", "", f"*{md_escape(block.caption)}*"]
    if isinstance(block, Gallery):
        lines = []
        for image in block.images:
            lines.extend([*_md_block(image, base), ""])
        return lines[:-1]
    raise TypeError(f"no Markdown for {type(block).__name__}")


def _html_block(block) -> str:
    if isinstance(block, Heading):
        return f"<h{block.level}>{esc(block.text)}</h{block.level}>"
    if isinstance(block, Paragraph):
        return f"<p>{esc(block.text)}</p>"
    if isinstance(block, Bullets):
        return "<ul>\n" + "\n".join(f"<li>{esc(item)}</li>" for item in block.items) + "\n</ul>"
    if isinstance(block, Table):
        numeric = _numeric(block)
        head = "".join(f"<th>{esc(h)}</th>" for h in block.headers)
        rows = []
        for i, row in enumerate(block.rows):
            cls = block.row_classes[i] if i < len(block.row_classes) and block.row_classes[i] else ""
            cells = "".join(f'<td class="num">{esc(c)}</td>' if num else f"<td>{esc(c)}</td>"
                            for c, num in zip(row, numeric, strict=True))
            rows.append(f'<tr class="{esc(cls)}">{cells}</tr>' if cls else f"<tr>{cells}</tr>")
        return f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n" + "\n".join(rows) + "\n</tbody>\n</table>"
    if isinstance(block, Image):
        return (f'<figure><img src="{data_uri(block.path)}" alt="{esc(block.caption)}">'
                f"<figcaption>{esc(block.caption)}</figcaption></figure>")
    if isinstance(block, Gallery):
        return '<div class="gallery">\n' + "\n".join(_html_block(i) for i in block.images) + "\n</div>"
    raise TypeError(f"no HTML for {type(block).__name__}")


def _numeric(table: Table) -> tuple[bool, ...]:
    return tuple(table.numeric) + (False,) * (len(table.headers) - len(table.numeric))
