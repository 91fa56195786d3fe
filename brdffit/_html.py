"""HTML tables for notebook display (``_repr_html_``), in the manner of lmfit's result tables.

Plain HTML with inline styles and no script, so a notebook renders it the same in
Jupyter, VS Code and on GitHub; every text is escaped.  The numbers arrive already
formatted (``brdffit._format``): this module only lays them out.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from html import escape

_TABLE = "border-collapse:collapse;margin:0.2em 0 0.8em 0;font-size:0.92em"
_CELL = "padding:0.15em 0.7em;border-bottom:1px solid #ddd;text-align:{align}"
_HEAD = "padding:0.15em 0.7em;border-bottom:2px solid #888;text-align:{align}"
_WARN = "color:#a94400;margin:0.1em 0"


def _align(index: int, text: str) -> str:
    return "left" if index == 0 or not _numeric(text) else "right"


def _numeric(text: str) -> bool:
    """Whether a cell starts with a number (``"0.0126 ± 0.0004"``, ``"[0.1, 0.2]"``, ``"3.4%"``)."""
    token = text.strip().lstrip("[(").split(" ")[0].rstrip(",%")
    try:
        float(token)
    except ValueError:
        return False
    return True


def table(header: Sequence[str], rows: Iterable[Sequence[object]], caption: str | None = None) -> str:
    """An HTML table: ``header`` cells, then one ``<tr>`` per row (cells shown with ``str``)."""
    parts = [f'<table style="{_TABLE}">']
    if caption:
        parts.append(f'<caption style="text-align:left;font-weight:bold">{escape(caption)}</caption>')
    if header:
        cells = "".join(
            f'<th style="{_HEAD.format(align="left" if i == 0 else "right")}">{escape(h)}</th>'
            for i, h in enumerate(header)
        )
        parts.append(f"<tr>{cells}</tr>")
    for row in rows:
        texts = ["" if cell is None else str(cell) for cell in row]
        cells = "".join(f'<td style="{_CELL.format(align=_align(i, t))}">{escape(t)}</td>' for i, t in enumerate(texts))
        parts.append(f"<tr>{cells}</tr>")
    parts.append("</table>")
    return "".join(parts)


def warnings(notes: Iterable[str]) -> str:
    """The warnings of a result, one paragraph each (nothing when there are none)."""
    return "".join(f'<p style="{_WARN}">⚠ {escape(note)}</p>' for note in notes)


def document(title: str, *parts: str) -> str:
    """One result's display: a heading, then its tables and warnings."""
    return f'<div><p style="font-weight:bold;margin:0.3em 0">{escape(title)}</p>{"".join(parts)}</div>'
