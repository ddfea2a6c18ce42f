"""The documentation builds with no warning, and no internal link of the built site is broken."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"


class _Page(HTMLParser):
    """Every id of a page, and every href/src with the tag it is on."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.refs: list[tuple[str, str]] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("id", "name"):
            if a.get(key) and (key == "id" or tag == "a"):
                self.ids.add(a[key])
        for key in ("href", "src"):
            if a.get(key) is not None:
                self.refs.append((tag, a[key]))


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


def _internal(ref: str) -> bool:
    parts = urlsplit(ref)
    return not (parts.scheme or parts.netloc or ref.startswith(("mailto:", "javascript:", "data:")))


def broken_links(site: Path) -> list[str]:
    """Every internal href/src of every HTML file that names no file, or no id of it."""
    pages = {p: _parse(p) for p in site.rglob("*.html")}
    broken = []
    for path, page in pages.items():
        for tag, ref in page.refs:
            if not _internal(ref) or tag == "link" and ref.endswith(".xml"):
                continue
            parts = urlsplit(ref)
            if not parts.path:
                target = path
            elif parts.path.startswith("/"):                 # absolute: from the site's root
                target = (site / unquote(parts.path).lstrip("/")).resolve()
            else:
                target = (path.parent / unquote(parts.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            if not target.is_file():
                broken.append(f"{path.relative_to(site)}: {ref} (no file)")
                continue
            if parts.fragment and target.suffix == ".html":
                ids = pages[target].ids if target in pages else _parse(target).ids
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{path.relative_to(site)}: {ref} (no id {parts.fragment!r})")
    return broken


def test_the_docs_build_strict_with_no_warning(site):
    assert site.returncode == 0, site.stderr[-3000:]
    assert "WARNING" not in site.stderr, site.stderr[-3000:]
    for page in ("index.html", "cli.html", "design-files.html", "certificate-format.html",
                 "methods/assumption-2.html", "findings.html", "performance.html"):
        assert (site.site / page).is_file(), page


def test_no_internal_link_of_the_site_is_broken(site):
    assert site.returncode == 0
    assert len(list(site.site.rglob("*.html"))) >= 15
    assert broken_links(site.site) == []


def test_the_link_checker_finds_a_broken_link_and_a_missing_id(tmp_path):
    (tmp_path / "a.html").write_text('<p id="here"><a href="b.html#nowhere">x</a><img src="c.png">'
                                     '<a href="#here">y</a><a href="https://example.org/">z</a></p>')
    (tmp_path / "b.html").write_text('<h1 id="top">b</h1><a href="a.html#here">back</a>'
                                     '<a href="/b.html#top">root</a><a href="/x/">gone</a>')
    assert sorted(broken_links(tmp_path)) == ["a.html: b.html#nowhere (no id 'nowhere')",
                                              "a.html: c.png (no file)", "b.html: /x/ (no file)"]


def test_the_certificate_format_is_the_package_spec_included(site):
    """docs/ includes mrverify/format/SPEC.md (one source), and the page shows all of it."""
    page = (DOCS / "certificate-format.md").read_text()
    assert '--8<-- "mrverify/format/SPEC.md"' in page
    html = (site.site / "certificate-format.html").read_text()
    for heading in re.findall(r"^## (.+)$", (ROOT / "mrverify" / "format" / "SPEC.md").read_text(), re.M):
        words = re.sub(r"[`*]", "", heading).split()[0]
        assert words in html, heading
    assert "The trusted base" in html and "Exit codes of" in html


def _images(md: Path) -> list[str]:
    text = md.read_text(encoding="utf-8")
    return re.findall(r"!\[[^\]]*\]\(([^)\s]+)", text) + re.findall(r'<img [^>]*src="([^"]+)"', text)


def test_every_image_the_docs_reference_exists():
    refs = [(md, ref) for md in sorted(DOCS.rglob("*.md")) for ref in _images(md)]
    assert len(refs) >= 10
    missing = [f"{md.relative_to(ROOT)}: {ref}" for md, ref in refs
               if not (md.parent / ref).resolve().is_file()]
    assert missing == []
    for md, ref in refs:           # every figure lives in docs/figures, drawn by tools/figures.py
        assert (md.parent / ref).resolve().parent == DOCS / "figures", ref


def test_every_figure_of_the_docs_is_drawn_by_the_figures_tool(figures_tool):
    tool = figures_tool
    drawn = set(tool.figure_names())
    used = {Path(ref).name for md in DOCS.rglob("*.md") for ref in _images(md)}
    assert used <= drawn, sorted(used - drawn)


def test_the_docs_cite_no_file_outside_the_repository():
    files = [ROOT / "README.md", ROOT / "mkdocs.yml", *sorted(DOCS.rglob("*.md"))]
    assert len(files) >= 15
    hits = [str(f.relative_to(ROOT)) for f in files
            if re.search(r"INTERFACE\.md|shared/(docs|reference)", f.read_text())]
    assert hits == []


def test_the_home_page_shows_the_readmes_certificate_table(site):
    """One source: docs/index.md includes the README's table, every row of it."""
    readme = (ROOT / "README.md").read_text()
    rows = re.findall(r"^\| `([\w-]+)` \|(.*)\|$", readme, re.M)
    assert len(rows) >= 10
    html = (site.site / "index.html").read_text()
    cells = re.findall(r"<td>(.*?)</td>", html)
    for name, rest in rows:
        want = [f"<code>{name}</code>", *(c.strip() for c in rest.split("|"))]
        i = cells.index(want[0])
        assert cells[i:i + len(want)] == want, name
