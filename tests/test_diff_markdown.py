"""The short markdown summary (dodgeshade.diff.markdown): hostile names come out as text, never as
HTML, links, emphasis or extra table cells, whether through `diff --markdown` or the plugin's
summary.md. The markdown is rendered by markdown-it with raw HTML allowed (GitHub's worst case)."""

import html
from html.parser import HTMLParser

import markdown_it  # the test extra installs it
import pytest
from conftest import run_cli
from test_diff_goldens import frame, render_folder

from dodgeshade.diff.markdown import escape, summary_markdown
from dodgeshade.diff.paths import shown
from dodgeshade.golden_suite.outcome import CheckOutcome
from dodgeshade.golden_suite.session_report import SessionSummary, render_html, session_markdown

HOSTILE = [
    "<img src=x onerror=alert(1)>",
    "<script>alert('x')</script>",
    "[click](javascript:alert(1))",
    "![pic](http://example.invalid/p.png)",
    "a|b|c",
    "*bold* _em_ **x** ~~gone~~",
    "`code` ``more``",
    "# heading",
    "- item",
    "1. item",
    "> quote",
    "&amp; &lt;b&gt;",
    "back\\slash\\",
    "line\nbreak\ttab",
    "<!-- comment",
]


class Cells(HTMLParser):
    """The tags of a rendered page, and the text of its table cells."""

    def __init__(self):
        super().__init__()
        self.tags, self.cells, self._cell = [], [], None

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "td":
            self._cell = []

    def handle_endtag(self, tag):
        if tag == "td":
            self.cells.append("".join(self._cell))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def rendered(markdown: str) -> Cells:
    page = markdown_it.MarkdownIt("commonmark").enable("table").enable("strikethrough").render(markdown)
    cells = Cells()
    cells.feed(page)
    return cells


def flat(text: str) -> str:
    """A name as the summary shows it: control characters escaped as diff prints them, on one line."""
    return " ".join(shown(text).split())


@pytest.mark.parametrize("name", HOSTILE)
def test_a_hostile_name_is_shown_as_text(name):
    page = rendered(escape(name))
    assert set(page.tags) <= {"p"}, page.tags
    text = markdown_it.MarkdownIt("commonmark").render(escape(name))
    assert html.unescape(text.removeprefix("<p>").removesuffix("</p>\n")) == flat(name)


def test_hostile_names_in_a_table_stay_in_their_cells():
    markdown = summary_markdown("t", False, "counts", ("case", "what"), [(name, name) for name in HOSTILE])
    page = rendered(markdown)
    assert set(page.tags) <= {"h3", "p", "table", "thead", "tbody", "tr", "th", "td"}, page.tags
    assert page.cells == [flat(name) for name in HOSTILE for _ in range(2)]


def test_the_session_summary_escapes_case_and_test_names_in_markdown_and_html(tmp_path):
    outcomes = [
        CheckOutcome(
            name, f"test_x.py::test[{name}]", "failed", f"{name}: differs", [f"{name}: DIFFERS"], f"{name} differs"
        )
        for name in HOSTILE
    ]
    summary = SessionSummary(outcomes, renders=1, goldens="tests/golden", update=False)
    page = rendered(session_markdown(summary, tmp_path / "index.html"))
    assert set(page.tags) <= {"h3", "p", "table", "thead", "tbody", "tr", "th", "td"}, page.tags
    assert page.cells[:4] == [
        flat(HOSTILE[0]),
        flat(f"test_x.py::test[{HOSTILE[0]}]"),
        "failed",
        flat(f"{HOSTILE[0]} differs"),
    ]
    assert len(page.cells) == 4 * 15 and len(session_markdown(summary, None)) < 8000
    html_page = render_html(summary, tmp_path)
    assert (
        "<img src=x" not in html_page
        and "<script>" not in html_page
        and "&lt;img src=x onerror=alert(1)&gt;" in html_page
    )


def test_only_the_first_rows_are_listed():
    markdown = summary_markdown("t", False, "counts", ("case",), [(f"case{i}",) for i in range(50)], limit=20)
    assert rendered(markdown).cells == [f"case{i}" for i in range(20)]
    assert "and 30 more (see the report)." in markdown


def test_diff_markdown_writes_the_summary(tmp_path):
    goldens = render_folder(tmp_path / "goldens", {"frame_000000": frame(1), "frame_<b>|1": frame(2)})
    actual = render_folder(tmp_path / "out", {"frame_000000": frame(1), "frame_<b>|1": frame(3)})
    summary = tmp_path / "summary.md"
    result = run_cli("diff", goldens, actual, "--markdown", summary, "--report", tmp_path / "report")
    assert result.returncode == 1, result.stderr
    text = summary.read_text()
    assert text.startswith("### ❌ dodgeshade diff: FAILED")
    page = rendered(text)
    assert page.cells[:2] == ["frame_<b>|1", "differ"] and "gate" in page.cells[2] and len(page.cells) == 3
    assert f"report: {tmp_path / 'report' / 'index.html'}" in text.replace("\\", "")

    same = run_cli("diff", goldens, goldens, "--markdown", summary)
    assert same.returncode == 0 and summary.read_text().startswith("### ✅ dodgeshade diff: PASSED")
    assert not list(tmp_path.glob(".*.partial"))


def test_diff_markdown_into_a_missing_folder_is_a_clear_error(tmp_path):
    goldens = render_folder(tmp_path / "goldens", {"frame_000000": frame(1)})
    result = run_cli("diff", goldens, goldens, "--markdown", tmp_path / "no" / "such" / "summary.md")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.startswith(f"error: {tmp_path / 'no' / 'such' / 'summary.md'}: cannot be written: its folder")
