"""Report documents: Markdown and self-contained HTML from tables and figures."""

from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Figure", "Section", "Table", "render_html", "render_markdown"]


@dataclass(frozen=True)
class Table:
    """A table: header and rows of already formatted cells."""

    title: str
    header: Sequence[str]
    rows: Sequence[Sequence[str]]
    note: str = ""


@dataclass(frozen=True)
class Figure:
    """A PNG beside the report (``path`` relative to the report folder)."""

    path: str
    caption: str


@dataclass(frozen=True)
class Section:
    """A report section: paragraphs, tables and figures in that order."""

    title: str
    paragraphs: Sequence[str] = ()
    tables: Sequence[Table] = ()
    figures: Sequence[Figure] = field(default_factory=tuple)


def _md_cell(text: str) -> str:
    """A table cell: ``|`` escaped (``max |e|`` would split the row), one line."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def render_markdown(title: str, sections: Sequence[Section]) -> str:
    """The report as Markdown (figures referenced by relative path).

    Parameters
    ----------
    title : str
        Report title (the level-1 heading).
    sections : sequence of Section
        Paragraphs, tables and figures, in order.

    Returns
    -------
    str
        The Markdown text.

    Examples
    --------
    >>> sec = Section("Results", ["One run."], [Table("Errors", ["case", "max e (um)"],
    ...                                               [["C1", "3.1"]])])
    >>> print(render_markdown("Report", [sec]))
    # Report
    <BLANKLINE>
    ## Results
    <BLANKLINE>
    One run.
    <BLANKLINE>
    **Errors**
    <BLANKLINE>
    | case | max e (um) |
    |---|---|
    | C1 | 3.1 |
    <BLANKLINE>
    """
    out = [f"# {title}", ""]
    for sec in sections:
        out += [f"## {sec.title}", ""]
        for p in sec.paragraphs:
            out += [p, ""]
        for t in sec.tables:
            out += [f"**{t.title}**", ""]
            out.append("| " + " | ".join(_md_cell(h) for h in t.header) + " |")
            out.append("|" + "---|" * len(t.header))
            for row in t.rows:
                out.append("| " + " | ".join(_md_cell(c) for c in row) + " |")
            out.append("")
            if t.note:
                out += [f"*{t.note}*", ""]
        for f in sec.figures:
            out += [f"![{f.caption}]({f.path})", "", f"*{f.caption}*", ""]
    return "\n".join(out)


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:60rem;
margin:2rem auto;padding:0 1rem;color:#222;line-height:1.45}
h1{font-size:1.6rem}h2{font-size:1.25rem;border-bottom:1px solid #ddd;padding-bottom:.2rem;
margin-top:2rem}table{border-collapse:collapse;margin:.5rem 0 1rem}
th,td{border:1px solid #ccc;padding:.25rem .6rem;text-align:right}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}
caption{caption-side:top;font-weight:600;text-align:left;padding:.3rem 0}
figure{margin:1rem 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.9rem;color:#555}.note{font-size:.9rem;color:#555}
"""


def render_html(title: str, sections: Sequence[Section]) -> str:
    """The report as one HTML page (inline CSS, no scripts, images beside it).

    Parameters
    ----------
    title : str
        Page title and level-1 heading (escaped).
    sections : sequence of Section
        Paragraphs, tables and figures, in order (all text is escaped).

    Returns
    -------
    str
        A complete HTML document.

    Examples
    --------
    >>> page = render_html("R & D", [Section("Fig.", figures=[Figure("a.png", "Bode")])])
    >>> page.startswith("<!DOCTYPE html>"), "<h1>R &amp; D</h1>" in page
    (True, True)
    >>> '<img src="a.png" alt="Bode">' in page
    True
    """
    e = html.escape
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{e(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{e(title)}</h1>",
    ]
    for sec in sections:
        out.append(f"<section><h2>{e(sec.title)}</h2>")
        for p in sec.paragraphs:
            out.append(f"<p>{e(p)}</p>")
        for t in sec.tables:
            out.append(f"<table><caption>{e(t.title)}</caption><thead><tr>")
            out += [f"<th>{e(h)}</th>" for h in t.header]
            out.append("</tr></thead><tbody>")
            for row in t.rows:
                out.append("<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>")
            out.append("</tbody></table>")
            if t.note:
                out.append(f'<p class="note">{e(t.note)}</p>')
        for f in sec.figures:
            out.append(
                f'<figure><img src="{e(f.path)}" alt="{e(f.caption)}">'
                f"<figcaption>{e(f.caption)}</figcaption></figure>"
            )
        out.append("</section>")
    out.append("</body></html>")
    return "\n".join(out)


def write_documents(folder: Path, title: str, sections: Sequence[Section]) -> tuple[Path, Path]:
    """Write ``report.html`` and ``report.md`` into ``folder``."""
    folder = Path(folder)
    h = folder / "report.html"
    m = folder / "report.md"
    h.write_text(render_html(title, sections), encoding="utf-8")
    m.write_text(render_markdown(title, sections), encoding="utf-8")
    return h, m
