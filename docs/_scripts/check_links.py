"""Check every internal link of a built HTML site: each ``href`` and ``src`` that is not a URL of
another site must name a file of the site, and each ``#anchor`` an ``id`` (or ``name``) in the page
it points to. External URLs are listed, not fetched (there may be no network).

    python docs/_scripts/check_links.py docs/_build/html     # exit 1 and a list of what is broken
"""

from __future__ import annotations

import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

EXTERNAL = ("http", "https", "mailto", "data", "javascript", "ftp")


class _Page(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.links: list[tuple[str, str]] = []  # (attribute, value)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for key in ("id", "name") if tag == "a" else ("id",):
            if attrs.get(key):
                self.ids.add(attrs[key])
        for key in ("href", "src"):
            hint = tag == "link" and attrs.get("rel") in ("preconnect", "dns-prefetch")  # not a link to follow
            if attrs.get(key) is not None and not hint:
                self.links.append((key, attrs[key]))


def parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8", errors="replace"))
    return page


def broken_links(site: str | Path) -> tuple[list[str], list[str]]:
    """``(broken, external)``: each broken link as ``page: link (why)``, and the external URLs seen."""
    site = Path(site).resolve()
    pages = {path: parse(path) for path in site.rglob("*.html")}
    broken, external = [], set()
    for path, page in pages.items():
        for _attribute, link in page.links:
            parts = urlsplit(link)
            if parts.scheme in EXTERNAL or link.startswith("//"):
                external.add(link)
                continue
            if parts.scheme:
                broken.append(f"{path.relative_to(site)}: {link} (unknown scheme)")
                continue
            target = path if not parts.path else (path.parent / unquote(parts.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            if not target.is_relative_to(site):
                broken.append(f"{path.relative_to(site)}: {link} (outside the site)")
            elif not target.exists():
                broken.append(f"{path.relative_to(site)}: {link} (no such file)")
            elif parts.fragment and target.suffix == ".html":
                ids = pages[target].ids if target in pages else parse(target).ids
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{path.relative_to(site)}: {link} (no anchor #{parts.fragment})")
    return broken, sorted(external)


def main(argv: list[str]) -> int:
    site = Path(argv[0] if argv else "docs/_build/html")
    if not (site / "index.html").is_file():
        print(f"{site}: no built site (index.html)", file=sys.stderr)
        return 2
    broken, external = broken_links(site)
    pages = sum(1 for _ in site.rglob("*.html"))
    for line in broken:
        print(f"broken link: {line}", file=sys.stderr)
    print(f"{pages} pages: {len(broken)} broken internal links; {len(external)} external URLs, not fetched")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
