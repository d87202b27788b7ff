"""The short markdown summary of a diff or of a session of golden checks: a verdict line, the
counts, and a table of what failed, sized for a pull-request comment or $GITHUB_STEP_SUMMARY.
`dodgeshade diff --markdown` and the pytest plugin both write it through `summary_markdown`.

Every name comes from a user's folders or tests, so it is escaped twice: HTML entities for
`& < > " '` (GitHub renders raw HTML in markdown), then a backslash before every other
markdown punctuation mark, so a name can neither open a tag nor a link, emphasis or a table cell."""

from __future__ import annotations

import html
import re

from dodgeshade.diff.gates import percent
from dodgeshade.diff.paths import PASSING, DiffResult, FrameVerdict, shown
from dodgeshade.outputs.policy import FileKind

# An earlier summary (its verdict line), which --markdown may replace; any other file is refused.
MARKDOWN_FILE = FileKind(
    "a dodgeshade markdown summary",
    lambda head: head.startswith("### ✅ ".encode()) or head.startswith("### ❌ ".encode()),
)
DEFAULT_ROWS = 20  # failing rows listed; GitHub caps a step summary at 1 MiB and a comment at 64 KiB
MAX_CELL = 300  # characters of one cell; a longer message is cut
# Backslashed anywhere; & < > " ' become entities instead (a backslash before an entity would show it).
_PUNCTUATION = set("\\`*_{}[]()#!|~$")
_LEADING = set("-+=")  # start a list or a heading underline only at the start of a line (">" is an entity)
_NUMBERED = re.compile(r"^([0-9]+)([.)])")


def escape(text: object) -> str:
    """Text that markdown and HTML show literally, on one line."""
    flat = " ".join(shown(text).split())
    marked = "".join("\\" + c if c in _PUNCTUATION else c for c in flat)
    if marked[:1] in _LEADING:
        marked = "\\" + marked
    marked = _NUMBERED.sub(lambda m: m[1] + "\\" + m[2], marked)
    return html.escape(marked, quote=True)


def frame_brief(verdict: FrameVerdict) -> str:
    """What failed in one frame, in a few words (the full sentence is in `FrameVerdict.message`)."""
    if verdict.status == "new":
        return "new: no golden yet"
    if verdict.status == "missing":
        return "missing: a golden this render no longer has"
    if verdict.comparison is None:
        return f"differs: {verdict.note}" if verdict.note else verdict.status.replace("_", " ")
    m = verdict.comparison.metrics
    gates = ", ".join(r.gate for r in verdict.comparison.failed)
    return (
        f"{gates} gate{'s' if len(verdict.comparison.failed) != 1 else ''} failed (max error {m['max_error']}, "
        f"{percent(m['over_fraction'])} over {verdict.gates.threshold} counts, "
        f"largest blob {m['largest_blob_pixels']} px)"
    )


def _cell(text: object) -> str:
    flat = " ".join(shown(text).split())
    if len(flat) > MAX_CELL:
        flat = flat[: MAX_CELL - 3] + "..."
    return escape(flat)


def summary_markdown(
    title: str,
    ok: bool,
    counts: str,
    header: tuple[str, ...],
    rows: list[tuple],
    *,
    notes: list[str] = (),
    limit: int = DEFAULT_ROWS,
) -> str:
    """The summary: `title` and `counts` are ours (not escaped); every cell of `rows` and every
    note is escaped. Only the first `limit` rows are listed."""
    mark = "PASSED" if ok else "FAILED"
    lines = [f"### {'✅' if ok else '❌'} {title}: {mark}", "", counts, ""]
    if rows:
        lines.append("| " + " | ".join(header) + " |")
        lines.append("|" + "---|" * len(header))
        lines += ["| " + " | ".join(_cell(value) for value in row) + " |" for row in rows[:limit]]
        if len(rows) > limit:
            lines += ["", f"and {len(rows) - limit} more (see the report)."]
        lines.append("")
    for note in notes:
        lines += [escape(note), ""]
    return "\n".join(lines).rstrip("\n") + "\n"


def diff_markdown(result: DiffResult, *, limit: int = DEFAULT_ROWS) -> str:
    """`dodgeshade diff --markdown`: the frames that failed, with what diff says of each."""
    failing = [f for f in result.frames if f.status not in PASSING]
    rows = [(f.name, f.status.replace("_", " "), frame_brief(f)) for f in failing]
    notes = [f"expected {shown(result.expected)}, actual {shown(result.actual)}"]
    if result.report is not None:
        notes.append(f"report: {shown(result.report)}")
    return summary_markdown(
        "dodgeshade diff",
        result.ok,
        escape(result.summary()),
        ("frame", "verdict", "what failed"),
        rows,
        notes=notes,
        limit=limit,
    )


def write_markdown(path, text: str) -> None:
    """Write a summary file atomically (over nothing, an empty file or an earlier summary), or
    say clearly why it cannot be written."""
    from dodgeshade.errors import UserError
    from dodgeshade.outputs.atomic import write_text_atomic
    from dodgeshade.outputs.policy import replace_problem

    if problem := replace_problem(path, MARKDOWN_FILE):
        raise UserError(f"{problem}; a summary replaces only an earlier summary (or an empty file).", path=path)
    try:
        write_text_atomic(path, text)
    except OSError as exc:
        raise UserError(f"the markdown summary cannot be written ({exc.strerror or exc}).", path=path) from None
