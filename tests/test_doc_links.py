"""Every relative link of the committed markdown (README, CHANGELOG, docs/ with the committed
reports, examples/) points to a file or directory that is committed beside it."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted(
    [
        ROOT / "README.md",
        ROOT / "CHANGELOG.md",
        *(ROOT / "docs").rglob("*.md"),
        *(ROOT / "examples").rglob("*.md"),
    ]
)
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def relative_links(text: str) -> list[str]:
    """The targets of a page's markdown links and images outside code (fenced or inline), less
    external ones (a scheme such as https:) and in-page anchors, without their #fragment."""
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    text = re.sub(r"`[^`\n]*`", "", text)
    targets = (m.group(1) for m in LINK.finditer(text))
    return [t.split("#")[0] for t in targets if not re.match(r"[a-z]+:|#", t)]


def test_the_link_reader_skips_code_external_links_and_anchors():
    text = (
        "[a](a.md) ![f](fig.png) [s](https://x.org/a.md) [h](#top) [p](b.md#part)\n"
        "`[c](code.md)`\n```\n[d](fenced.md)\n```\n"
    )
    assert relative_links(text) == ["a.md", "fig.png", "b.md"]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(page):
    missing = [t for t in relative_links(page.read_text()) if not (page.parent / t).exists()]
    assert not missing, missing
