"""The docs as a reader finds them: every relative link resolves, pages are named by topic (no heading says when
it was written), no issue numbers, and docs/data/README.md lists every data file. Reads files only (seconds)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted([ROOT / "README.md", *DOCS.rglob("*.md")])
#: where Python may name a docs page by its path (fibersim/ is checked by its own owners' tests)
CODE_DIRS = ("scripts", "benchmarks", "tests", "app")

LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)|!\[[^\]]*\]\(([^)\s]+)\)")
ORDINALS = (
    "first second third fourth fifth sixth seventh eighth ninth tenth eleventh twelfth thirteenth fourteenth "
    "fifteenth sixteenth seventeenth eighteenth nineteenth twentieth"
).split()
#: a heading that says when it was written: an ordinal or "this"/"last" before "session", an ordinal alone, a date
WHEN_WRITTEN = re.compile(
    r"\b(?:" + "|".join(ORDINALS + ["founding", "this", "last", "next", "previous", "earlier"]) + r")\s+sessions?\b"
    r"|\b(?:" + "|".join(ORDINALS[2:]) + r")\b"
    r"|\b\d{4}-\d{2}-\d{2}\b",
    re.IGNORECASE,
)
ISSUE_NUMBER = re.compile(r"\bissues?\s*#?\s*\d+", re.IGNORECASE)


def _prose_lines(path: Path):
    """(line number, line) of a Markdown file outside fenced code blocks."""
    fenced = False
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if not fenced:
            yield number, line


def _relative_links(path: Path):
    for number, line in _prose_lines(path):
        for match in LINK.finditer(re.sub(r"`[^`]*`", "", line)):
            target = match.group(1) or match.group(2)
            if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.IGNORECASE) or target.startswith("#"):
                continue  # http:, mailto:, an anchor on the same page
            yield number, target


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


def test_the_pages_exist():
    names = {_rel(p) for p in PAGES}
    for page in (
        "README.md",
        "docs/model.md",
        "docs/hydrodynamics.md",
        "docs/planes.md",
        "docs/results.md",
        "docs/performance.md",
        "docs/reliability.md",
        "docs/app.md",
        "docs/notebooks.md",
        "docs/testing.md",
        "docs/data/README.md",
    ):
        assert page in names
    assert "docs/status.md" not in names and "docs/validation.md" not in names


@pytest.mark.parametrize("page", PAGES, ids=_rel)
def test_every_relative_link_resolves(page):
    broken = [
        f"{_rel(page)}:{number}: {target}"
        for number, target in _relative_links(page)
        if not (page.parent / target.split("#", 1)[0]).exists()
    ]
    assert not broken, "links to nothing:\n" + "\n".join(broken)


def test_the_link_check_catches_a_broken_link(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("[there](there.md) and [here](page.md) and [web](https://example.org)\n```\n[code](x.md)\n```\n")
    targets = [t for _, t in _relative_links(page)]
    assert targets == ["there.md", "page.md"]


@pytest.mark.parametrize("page", PAGES, ids=_rel)
def test_no_heading_says_when_it_was_written(page):
    dated = [
        f"{_rel(page)}:{number}: {line}"
        for number, line in _prose_lines(page)
        if line.startswith("#") and WHEN_WRITTEN.search(line)
    ]
    assert not dated, "headings named by when they were written:\n" + "\n".join(dated)


def test_the_heading_rule_tells_a_session_from_a_topic():
    for heading in ("### Twelfth: the level", "## Second session", "## Previous session", "## Fixes (2026-12-17)"):
        assert WHEN_WRITTEN.search(heading)
    for heading in ("## 7. The app under load: 8 sessions for 60 s", "## First use", "## Second sides"):
        assert not WHEN_WRITTEN.search(heading)


@pytest.mark.parametrize("page", PAGES, ids=_rel)
def test_no_issue_numbers_in_the_docs(page):
    hits = [
        f"{_rel(page)}:{n}: {line}"
        for n, line in enumerate(page.read_text().splitlines(), 1)
        if ISSUE_NUMBER.search(line)
    ]
    assert not hits, "issue numbers mean nothing to a reader of the repository:\n" + "\n".join(hits)


def test_the_data_readme_lists_every_data_file():
    listed = (DOCS / "data" / "README.md").read_text(encoding="utf-8")
    names = sorted(p.name for p in (DOCS / "data").iterdir() if p.name != "README.md")
    assert names
    missing = [name for name in names if not re.search(r"`" + re.escape(name) + r"/?`", listed)]
    assert not missing, f"docs/data/README.md does not list {missing}"


def test_python_names_only_docs_pages_that_exist():
    mentioned = re.compile(r"docs/[A-Za-z0-9_./-]+\.md")
    missing = []
    for folder in CODE_DIRS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path == Path(__file__).resolve():
                continue  # names the removed pages on purpose
            for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                missing += [f"{_rel(path)}:{number}: {m}" for m in mentioned.findall(line) if not (ROOT / m).exists()]
    assert not missing, "Python names docs pages that do not exist:\n" + "\n".join(missing)
