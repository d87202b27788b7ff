"""Every shell and Python block of README.md and docs/*.md runs, and where a page shows output,
the output is the page's (tests/docs_blocks.py; docs/testing.md, "The docs run")."""

import pytest
from docs_blocks import PAGES, ROOT, RUN_LANGUAGES, Page, make_workdir

PAGE_BLOCKS = {page: Page(page).blocks() for page in PAGES}
WITH_BLOCKS = [page for page, blocks in PAGE_BLOCKS.items() if any(b.language in RUN_LANGUAGES for b in blocks)]
WITH_SLOW = [page for page, blocks in PAGE_BLOCKS.items() if any(b.slow for b in blocks)]
# Illustrative blocks (Sybil's `<!-- skip: next "why" -->`): few, each with its reason.
MOST_SKIPPED = 6


def run_page(page, tmp_path, slow: bool) -> None:
    """Run the page's blocks (the long ones too when `slow`) and check that each one that should
    run did: none was left out by a directive gone wrong."""
    runner = Page(page, make_workdir(tmp_path / "checkout"), slow=slow)
    runner.run()
    skipped = {line for line, _ in runner.skipped}
    expected = [b.line for b in PAGE_BLOCKS[page] if b.runs and (slow or not b.slow) and b.line not in skipped]
    assert sorted(runner.ran) == sorted(expected)


@pytest.mark.parametrize("page", WITH_BLOCKS, ids=lambda p: p.name)
def test_the_quick_blocks_of_a_page_run(page, tmp_path):
    run_page(page, tmp_path, slow=False)


@pytest.mark.parametrize("page", WITH_SLOW, ids=lambda p: p.name)
def test_every_block_of_a_page_runs(page, tmp_path):
    run_page(page, tmp_path, slow=True)


def test_few_blocks_are_illustrative_only_and_each_says_why():
    skips = []
    for page in PAGES:
        text = page.read_text()
        skips += [(page.name, reason) for reason in _skip_reasons(text)]
    assert len(skips) <= MOST_SKIPPED, skips
    assert all(reason.strip('"') for _, reason in skips), skips


def _skip_reasons(text: str) -> list[str]:
    import re

    return re.findall(r"(?m)^\s*<!--\s*skip:\s*next\s*(.*?)\s*-->", text)


def test_every_page_with_shell_or_python_is_run():
    """No page's blocks go unrun because its language is spelled differently (```bash, ```py)."""
    import re

    for page in PAGES:
        languages = set(re.findall(r"(?m)^```(\w+)", page.read_text()))
        assert not languages & {"bash", "shell", "console", "py", "python3", "pycon"}, (page.name, languages)
    assert ROOT / "README.md" in WITH_BLOCKS


def test_every_code_block_is_fenced_with_its_language():
    """An indented block cannot say what it is, so it would never run: every block is fenced,
    and says its language (text for output, layouts and equations)."""
    from markdown_it import MarkdownIt

    parser = MarkdownIt("commonmark")
    problems = []
    for page in PAGES:
        for token in parser.parse(page.read_text()):
            if token.type == "code_block" or (token.type == "fence" and not token.info.strip()):
                problems.append(f"{page.relative_to(ROOT)}:{token.map[0] + 1}")
    assert not problems, problems
