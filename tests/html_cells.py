"""The cells of an HTML table, for tests of the notebook display (``_repr_html_``)."""

from __future__ import annotations

from html.parser import HTMLParser


class _Cells(HTMLParser):
    """Collects the text of every table cell and checks that the tags nest."""

    def __init__(self):
        super().__init__()
        self.open: list[str] = []
        self.cells: list[str] = []
        self._text: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        if tag in ("img", "br"):
            return
        self.open.append(tag)
        if tag in ("td", "th"):
            self._text = []

    def handle_endtag(self, tag):
        assert self.open and self.open[-1] == tag, f"</{tag}> closes <{self.open[-1] if self.open else None}>"
        self.open.pop()
        if tag in ("td", "th"):
            self.cells.append("".join(self._text or []))
            self._text = None

    def handle_data(self, data):
        if self._text is not None:
            self._text.append(data)


def cells(html: str) -> list[str]:
    """The text of every ``<td>`` and ``<th>`` in order; fails on tags that do not nest or close."""
    parser = _Cells()
    parser.feed(html)
    parser.close()
    assert not parser.open, f"unclosed tags: {parser.open}"
    return parser.cells
