"""Read a report's HTML with the standard library's parser (no browser)."""

from __future__ import annotations

from html.parser import HTMLParser


class Dom(HTMLParser):
    """The parts of a report the tests read: title, headings, claim and property rows,
    images, links and every tag name."""

    def __init__(self, text: str) -> None:
        super().__init__(convert_charrefs=True)
        self.title = ""
        self.headings: list[str] = []
        self.rows: list[dict] = []
        self.images: list[dict] = []
        self.links: list[str] = []
        self.tags: set[str] = set()
        self.text: list[str] = []
        self._in: list[str] = []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.add(tag)
        self._in.append(tag)
        if tag in ("h1", "h2"):
            self.headings.append("")
        if tag == "tr" and a.get("class") in ("claim", "theorem", "property"):
            self.rows.append(a)
        if tag == "img":
            self.images.append(a)
            self._in.pop()
        if tag in ("a", "link") and "href" in a:
            self.links.append(a["href"])
        if tag in ("meta", "br"):
            self._in.pop()

    def handle_endtag(self, tag):
        if self._in and self._in[-1] == tag:
            self._in.pop()

    def handle_data(self, data):
        if not self._in:
            return
        if self._in[-1] == "title":
            self.title += data
        elif self._in[-1] in ("h1", "h2") and self.headings:
            self.headings[-1] += data
        if self._in[-1] not in ("style", "title"):
            self.text.append(data)

    def claims(self) -> dict[str, str]:
        """``data-claim`` -> ``data-verdict`` of the claims table's rows."""
        return {r["data-claim"]: r["data-verdict"] for r in self.rows if r["class"] == "claim"}
