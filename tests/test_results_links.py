"""The report (reproduce/RESULTS.md) and its notebook (reproduce/notebook/*.md) link correctly.

Every relative link and image in the report and the notebook pages names a file that exists,
and where it has a ``#anchor``, a heading of the target page makes that anchor (GitHub's slugs:
lowercased, punctuation other than '-' and '_' dropped, spaces to '-', a repeated heading
suffixed -1, -2, ...). The report stays a report (at most 300 lines) and links every notebook
page. The project's other documents are held to the same check for their links into
reproduce/. Reads files only: no training, no package import.
"""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
REPRODUCE = ROOT / "reproduce"
REPORT = REPRODUCE / "RESULTS.md"
NOTEBOOK = sorted((REPRODUCE / "notebook").glob("*.md"))
OTHER_DOCS = [ROOT / "README.md", ROOT / "INTERNALS.md", ROOT / "benchmarks" / "README.md",
              *sorted((ROOT / "docs").glob("*.md"))]
MAX_REPORT_LINES = 300

FENCE = re.compile(r"^\s*(```|~~~)")
HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
CODE_SPAN = re.compile(r"(`+)(?:(?!\1).)+?\1")


def prose_lines(text):
    """The lines outside fenced code blocks."""
    fenced = False
    for line in text.split("\n"):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            yield line


def slug(heading):
    """GitHub's anchor for a heading's text (github-slugger)."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link's text
    text = text.replace("`", "").replace("*", "")
    text = text.strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path):
    """Every anchor the headings of a markdown file make, duplicates suffixed as GitHub does."""
    seen, result = {}, set()
    for line in prose_lines(path.read_text(encoding="utf-8")):
        match = HEADING.match(line)
        if not match:
            continue
        base = slug(match.group(2))
        count = seen.get(base, 0)
        seen[base] = count + 1
        result.add(base if count == 0 else f"{base}-{count}")
    return result


def links(path):
    """(line number, target) of every markdown link and image outside code."""
    found = []
    text = path.read_text(encoding="utf-8")
    fenced = False
    for number, line in enumerate(text.split("\n"), 1):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            continue
        for match in LINK.finditer(CODE_SPAN.sub("", line)):
            found.append((number, match.group(1)))
    return found


def is_external(target):
    return re.match(r"^[a-z][a-z0-9+.-]*:", target, re.IGNORECASE) is not None  # http(s), mailto, ...


def shown(path):
    """A path as the failure names it: relative to the repository where it is inside it."""
    return str(path.relative_to(ROOT)) if ROOT in path.parents else str(path)


def broken(path, only_under=None):
    """The links of a page that do not resolve, as 'page:line: target (why)'."""
    problems = []
    for number, target in links(path):
        if is_external(target):
            continue
        file_part, _, anchor = target.partition("#")
        dest = (path.parent / file_part).resolve() if file_part else path.resolve()
        if only_under is not None and only_under not in (dest, *dest.parents):
            continue
        where = f"{shown(path)}:{number}: {target}"
        if not dest.exists():
            problems.append(f"{where} (no such file)")
        elif anchor:
            if dest.suffix != ".md":
                problems.append(f"{where} (an anchor into a file that is not markdown)")
            elif anchor not in anchors(dest):
                problems.append(f"{where} (no heading makes #{anchor})")
    return problems


def test_slug_follows_github():
    assert slug("Reproducing the paper (`reproduce/`)") == "reproducing-the-paper-reproduce"
    assert slug("ISAC, Discovery, team sizes and the paper's other methods, 3 seeds") == (
        "isac-discovery-team-sizes-and-the-papers-other-methods-3-seeds")
    assert slug("60 environments per worker instead of BenchMARL's 10 (Discovery, IPPO, team of 8)") == (
        "60-environments-per-worker-instead-of-benchmarls-10-discovery-ippo-team-of-8")
    assert slug("The first check (package 405205e): solo phases kept by best return") == (
        "the-first-check-package-405205e-solo-phases-kept-by-best-return")
    assert slug("snake_case and x-y") == "snake_case-and-x-y"


def test_duplicate_headings_are_numbered(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# A\n\n## Notes\n\n```bash\n# Notes\n```\n\n## Notes\n\n## Notes\n")
    assert anchors(page) == {"a", "notes", "notes-1", "notes-2"}


def test_links_skip_code_and_find_images(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("![fig](a.png) and [b](b.md#x) `[c](c.md)`\n```\n[d](d.md)\n```\n"
                    "[e](https://example.org) [f](mailto:someone@example.org)\n")
    assert [target for _, target in links(page)] == [
        "a.png", "b.md#x", "https://example.org", "mailto:someone@example.org"]
    (tmp_path / "b.md").write_text("## Y\n")
    assert broken(page) == [f"{page}:1: a.png (no such file)", f"{page}:1: b.md#x (no heading makes #x)"]


def test_the_notebook_exists():
    assert REPORT.exists()
    assert NOTEBOOK, "reproduce/notebook/ has no page"


@pytest.mark.parametrize("page", [REPORT, *NOTEBOOK], ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_resolves(page):
    assert broken(page) == []


def test_the_report_is_short():
    lines = REPORT.read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_REPORT_LINES, f"RESULTS.md has {lines} lines: move detail into reproduce/notebook/"


def test_the_report_links_every_notebook_page():
    linked = {(REPORT.parent / target.partition("#")[0]).resolve()
              for _, target in links(REPORT) if not is_external(target) and target.partition("#")[0]}
    unlinked = [str(page.relative_to(ROOT)) for page in NOTEBOOK if page.resolve() not in linked]
    assert unlinked == []


def test_every_notebook_page_says_how_its_files_were_made():
    for page in NOTEBOOK:
        assert "commands-that-made-these-files" in anchors(page), page.name


@pytest.mark.parametrize("doc", [d for d in OTHER_DOCS if d.exists()], ids=lambda p: str(p.relative_to(ROOT)))
def test_other_documents_links_into_reproduce_resolve(doc):
    assert broken(doc, only_under=REPRODUCE.resolve()) == []
