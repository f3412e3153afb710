"""One self-contained HTML page from tables, figures and notes (``couette-dem report``).

The page needs no network: its CSS is inline and each figure is embedded as a base64 PNG data
URI. Every text given is escaped (:func:`html.escape`); only this module writes markup. A
small script, run after the page has loaded, counts the images that decoded
(``naturalWidth > 0``) and writes the counts to ``document.body.dataset.imagesLoaded`` and
``imagesTotal`` (``data-images-loaded`` / ``data-images-total``), so a headless browser can check
them. Nothing here reads a run folder: :mod:`couette_dem.runs.run_page` decides what to show.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Columns", "Figure", "Note", "Section", "Table", "data_uri", "render_page"]


@dataclass(frozen=True)
class Table:
    """A table: ``headers`` (may be empty: a key-value table) and rows of cell texts."""

    rows: Sequence[Sequence[object]]
    headers: Sequence[str] = ()
    caption: str = ""


@dataclass(frozen=True)
class Figure:
    """A PNG embedded in the page, with its caption."""

    path: str | Path
    caption: str = ""


@dataclass(frozen=True)
class Note:
    """A paragraph; ``kind`` "absent" (a part the folder lacks), "warning" or "info"."""

    text: str
    kind: str = "info"


@dataclass(frozen=True)
class Columns:
    """Tables (and figures) side by side (wrapping onto the next line when the page is narrow)."""

    tables: Sequence[Table | Figure]


Block = Table | Figure | Note | Columns


@dataclass
class Section:
    """A titled part of the page: its blocks in order."""

    title: str
    blocks: list[Block] = field(default_factory=list)
    anchor: str = ""


_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 0;
       background: #f4f5f7; color: #1d2330; line-height: 1.4; }
header { background: #22324a; color: #fff; padding: 18px 28px; }
header h1 { margin: 0 0 4px 0; font-size: 22px; }
header p { margin: 0; color: #c9d3e3; font-size: 13px; word-break: break-all; }
nav { padding: 8px 28px; background: #e3e8ef; font-size: 13px; }
nav a { margin-right: 14px; color: #22324a; }
main { max-width: 1120px; margin: 0 auto; padding: 12px 28px 40px 28px; }
section { background: #fff; border: 1px solid #d7dce4; border-radius: 6px; margin: 16px 0;
          padding: 6px 20px 16px 20px; }
h2 { font-size: 18px; border-bottom: 1px solid #e3e8ef; padding-bottom: 6px; }
table { border-collapse: collapse; margin: 8px 0 14px 0; font-size: 13px; }
caption { text-align: left; font-weight: 600; padding: 4px 0; color: #3b4a61; }
th, td { border: 1px solid #dde2ea; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #eef1f6; }
table.kv td:first-child { color: #3b4a61; white-space: nowrap; }
tr:nth-child(even) td { background: #fafbfc; }
figure { margin: 10px 0 18px 0; }
figure img { max-width: 100%; max-height: 760px; height: auto; border: 1px solid #e3e8ef; }
.columns { display: flex; flex-wrap: wrap; gap: 0 28px; align-items: flex-start; }
.columns figure { flex: 0 0 auto; width: min-content; }
.columns figure img { max-width: none; }
.figure-row > .scroll { flex: 1 1 320px; min-width: 0; }
figcaption { font-size: 13px; color: #3b4a61; margin-top: 4px; }
p.note { font-size: 14px; padding: 8px 12px; border-radius: 4px; margin: 8px 0; }
p.absent { background: #fff6e0; border-left: 4px solid #e0a800; }
p.warning { background: #fde8e8; border-left: 4px solid #c0392b; }
p.info { background: #eaf2fb; border-left: 4px solid #3a7bd5; }
ul.absent { font-size: 14px; }
.scroll { overflow-x: auto; }
"""

_SCRIPT = """
window.addEventListener("load", function () {
  var imgs = document.getElementsByTagName("img");
  var loaded = 0;
  for (var i = 0; i < imgs.length; i++) { if (imgs[i].complete && imgs[i].naturalWidth > 0) { loaded++; } }
  document.body.dataset.imagesLoaded = String(loaded);
  document.body.dataset.imagesTotal = String(imgs.length);
});
"""


def _e(value: object) -> str:
    return html.escape("" if value is None else str(value), quote=True)


def data_uri(path: str | Path) -> str:
    """The PNG at ``path`` as a ``data:image/png;base64,...`` URI."""
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def _table(t: Table) -> str:
    kv = not t.headers
    out = [f'<div class="scroll"><table class="{"kv" if kv else "grid"}">']
    if t.caption:
        out.append(f"<caption>{_e(t.caption)}</caption>")
    if t.headers:
        out.append("<thead><tr>" + "".join(f"<th>{_e(h)}</th>" for h in t.headers) + "</tr></thead>")
    out.append("<tbody>")
    for row in t.rows:
        out.append("<tr>" + "".join(f"<td>{_e(cell)}</td>" for cell in row) + "</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


def _figure(f: Figure) -> str:
    alt = f.caption or Path(f.path).name
    caption = f"<figcaption>{_e(f.caption)}</figcaption>" if f.caption else ""
    return f'<figure><img src="{data_uri(f.path)}" alt="{_e(alt)}">{caption}</figure>'


def _note(n: Note) -> str:
    kind = n.kind if n.kind in ("absent", "warning", "info") else "info"
    return f'<p class="note {kind}">{_e(n.text)}</p>'


def _block(block: Block) -> str:
    if isinstance(block, Table):
        return _table(block)
    if isinstance(block, Figure):
        return _figure(block)
    if isinstance(block, Columns):
        cells = [_figure(t) if isinstance(t, Figure) else _table(t) for t in block.tables]
        kind = "columns figure-row" if any(isinstance(t, Figure) for t in block.tables) else "columns"
        return f'<div class="{kind}">' + "".join(cells) + "</div>"
    return _note(block)


def _anchor(section: Section, index: int) -> str:
    return section.anchor or f"s{index}"


def render_page(title: str, subtitle: str, sections: Sequence[Section], absent: Sequence[str] = ()) -> str:
    """The whole page as HTML text.

    Parameters
    ----------
    title : str
        The page's heading (and ``<title>``).
    subtitle : str
        One line under it (e.g. the folder and when the page was made).
    sections : sequence of Section
        In order; a navigation bar links to each.
    absent : sequence of str
        What the folder lacks, each a sentence saying how to get it: listed in a first
        section "Not in this report" (none: no such section).

    Returns
    -------
    str
        A complete HTML5 document.
    """
    parts = list(sections)
    if absent:
        parts.insert(0, Section("Not in this report", [Note(text, "absent") for text in absent], anchor="absent"))
    nav = " ".join(f'<a href="#{_anchor(s, i)}">{_e(s.title)}</a>' for i, s in enumerate(parts))
    body = []
    for i, s in enumerate(parts):
        blocks = "\n".join(_block(b) for b in s.blocks)
        body.append(f'<section id="{_e(_anchor(s, i))}"><h2>{_e(s.title)}</h2>\n{blocks}\n</section>')
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{_e(title)}</title><style>{_CSS}</style></head>\n"
        f'<body data-images-loaded="0" data-images-total="0">\n'
        f"<header><h1>{_e(title)}</h1><p>{_e(subtitle)}</p></header>\n"
        f"<nav>{nav}</nav>\n<main>\n" + "\n".join(body) + "\n</main>\n"
        f"<script>{_SCRIPT}</script>\n</body></html>\n"
    )
