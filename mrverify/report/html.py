"""The report's HTML: one self-contained page, written with the standard library.

``html.escape`` and f-strings are enough for a page of tables and images, so no
template engine is added as a dependency. The page has inline CSS, images as
``data:`` URIs, no script and no reference to anything outside itself. Every claim
row carries ``class="claim"``, ``data-claim`` (the id) and ``data-verdict`` (what
the checker says: ``proved``, ``failed``, ``inconclusive``; for a rejected
certificate ``rejected`` or ``withheld``), so that programs can read the page.
"""

from __future__ import annotations

from html import escape

from mrverify.report.figures import Figure
from mrverify.report.sections import Section

__all__ = ["page", "table", "section", "figure", "CLASS"]

#: CSS class per verdict (neutral names: a rejected page must not carry the word of a status).
CLASS = {"proved": "v-good", "failed": "v-bad", "inconclusive": "v-open", "rejected": "v-rej",
         "withheld": "v-held"}

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0;
       color: #212121; background: #fafafa; line-height: 1.45; }
header { padding: 1.2em 2em; color: #fff; }
header.v-good { background: #2e7d32; } header.v-bad { background: #c62828; }
header.v-open { background: #ef6c00; } header.v-rej { background: #4a148c; }
header h1 { margin: 0 0 .3em 0; font-size: 1.6em; } header p { margin: .2em 0; }
main { padding: 0 2em 2em 2em; max-width: 1200px; }
h2 { border-bottom: 2px solid #cfd8dc; padding-bottom: .2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: .8em 0; font-size: .9em; background: #fff; }
th, td { border: 1px solid #cfd8dc; padding: .3em .6em; text-align: left; vertical-align: top; }
th { background: #eceff1; }
td.v-good { background: #c8e6c9; } td.v-bad { background: #ffcdd2; }
td.v-open { background: #ffecb3; } td.v-rej { background: #d1c4e9; font-weight: bold; }
td.v-held { background: #eeeeee; }
figure { margin: 1em 0; background: #fff; padding: .6em; border: 1px solid #cfd8dc;
         display: inline-block; max-width: 100%; vertical-align: top; }
figure img { max-width: 100%; height: auto; display: block; }
figcaption { font-size: .85em; color: #455a64; max-width: 720px; margin-top: .4em; }
ul.trusted { font-size: .85em; margin: .2em 0; padding-left: 1.2em; }
.note { color: #455a64; font-size: .9em; }
code { background: #eceff1; padding: 0 .2em; }
q.checker { font-family: ui-monospace, monospace; font-size: .95em; }
"""


def table(header: list[str], rows: list[list[str]], cls: str = "",
          row_attrs: list[dict[str, str]] | None = None) -> str:
    """A table of escaped text; ``row_attrs[i]`` are attributes of row i (e.g. ``class``,
    ``data-property``)."""
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    attrs = [("".join(f' {escape(k)}="{escape(v)}"' for k, v in a.items())) for a in row_attrs
             ] if row_attrs else [""] * len(rows)
    body = "".join(f"<tr{a}>" + "".join(f"<td>{escape(c)}</td>" for c in r) + "</tr>"
                   for r, a in zip(rows, attrs, strict=True))
    c = f' class="{escape(cls)}"' if cls else ""
    return f"<table{c}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def figure(f: Figure) -> str:
    """An embedded image with its caption."""
    return (f'<figure><img src="{f.uri}" alt="{escape(f.alt)}">'
            f"<figcaption>{escape(f.caption)}</figcaption></figure>")


def section(s: Section) -> str:
    """One titled part of the report."""
    parts = [f'<section id="{escape(s.anchor)}"><h2>{escape(s.title)}</h2>']
    parts += [f"<p>{escape(p)}</p>" for p in s.paragraphs]
    parts += [table(t[0], t[1], row_attrs=t[2] if len(t) > 2 else None) for t in s.tables]
    parts += [figure(f) for f in s.figures]
    parts.append("</section>")
    return "".join(parts)


def page(title: str, header_class: str, heading: str, lead: list[str], body: list[str],
         data: dict[str, str], lead_html: str = "") -> str:
    """The whole document; ``data`` becomes ``data-*`` attributes of ``<header id="verdict">``;
    ``lead`` are paragraphs of text under the heading, ``lead_html`` markup after them."""
    attrs = "".join(f' data-{escape(k)}="{escape(v)}"' for k, v in data.items())
    leads = "".join(f"<p>{escape(p)}</p>" for p in lead) + lead_html
    return ("<!DOCTYPE html>\n"
            '<html lang="en"><head><meta charset="utf-8">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{escape(title)}</title><style>{CSS}</style></head><body>"
            f'<header id="verdict" class="{header_class}"{attrs}><h1>{escape(heading)}</h1>'
            f"{leads}</header><main>{''.join(body)}</main></body></html>\n")
