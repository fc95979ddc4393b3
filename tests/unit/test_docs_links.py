"""Every relative link in README.md and docs/*.md names a file or folder of the repository, and an
anchor into a Markdown page names one of its headings (as GitHub makes heading ids)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# [text](target) and ![alt](target); a target ends at whitespace (an optional "title" follows) or ")".
LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)


def links(page: Path) -> list[str]:
    text = FENCE.sub("", page.read_text(encoding="utf-8"))  # code blocks hold no links
    text = re.sub(r"`[^`\n]*`", "", text)  # nor does inline code
    return LINK.findall(text)


def relative(target: str) -> bool:
    return not re.match(r"[a-zA-Z][a-zA-Z0-9+.-]*:", target) and not target.startswith(("#", "//"))


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_relative_links_resolve(page):
    missing = []
    for target in links(page):
        if not relative(target):
            continue
        path = (page.parent / target.split("#", 1)[0]).resolve()
        if not path.exists():
            missing.append(target)
    assert not missing, f"{page.relative_to(ROOT)}: links to missing files: {missing}"


def anchors(page: Path) -> set[str]:
    """The ids GitHub gives the headings of a page: lowercase, punctuation dropped, spaces to hyphens."""
    found: set[str] = set()
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    for heading in re.findall(r"^#{1,6}\s+(.*?)\s*#*$", text, re.M):
        base = re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")
        slug, n = base, 0
        while slug in found:
            n += 1
            slug = f"{base}-{n}"
        found.add(slug)
    return found


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_anchors_name_headings(page):
    wrong = []
    for target in links(page):
        if not relative(target) and not target.startswith("#"):
            continue
        file, _, anchor = target.partition("#")
        path = (page.parent / file).resolve() if file else page
        if anchor and path.suffix == ".md" and path.exists() and anchor not in anchors(path):
            wrong.append(target)
    assert not wrong, f"{page.relative_to(ROOT)}: anchors that name no heading: {wrong}"


def test_the_link_pattern_finds_links():
    sample = ROOT / "docs" / "index.md"
    found = links(sample)
    assert "csv-format.md" in found and "../README.md" in found
    assert links(ROOT / "README.md"), "README has no links"


def test_every_docs_page_is_in_the_index():
    index = set(links(ROOT / "docs" / "index.md"))
    for page in sorted((ROOT / "docs").glob("*.md")):
        if page.name != "index.md":
            assert page.name in index, f"docs/index.md does not link {page.name}"
