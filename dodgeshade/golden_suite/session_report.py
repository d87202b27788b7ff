"""The report of a session of golden checks, in one folder: index.html (self-contained: images
inline, no script, nothing fetched; every check with its verdict, thumbnails of failures and a
link to the failing check's own diff report under cases/), summary.json and summary.md (the
short markdown of dodgeshade.diff.markdown)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.diff.markdown import summary_markdown
from dodgeshade.diff.report import e
from dodgeshade.golden_suite.outcome import APPROVED, ERROR, FAILED, PASSED, VERDICTS, CheckOutcome
from dodgeshade.outputs.owned import OwnedFolder

# Nothing is fetched and nothing runs: images are data: URIs, styles inline.
_CSP = (
    '<meta http-equiv="Content-Security-Policy" '
    "content=\"default-src 'none'; img-src data:; style-src 'unsafe-inline'\">"
)
HTML_NAME, JSON_NAME, MARKDOWN_NAME, CASES = "index.html", "summary.json", "summary.md", "cases"
FORMAT = "dodgeshade-pytest 1"

_STYLE = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 16px; color: #111; background: #fafafa; }
h1 { margin: 0 0 6px; font-size: 22px; } h1.fail { color: #b00020; } h1.ok { color: #1b7f3b; }
table { border-collapse: collapse; margin: 8px 0; background: #fff; }
td, th { border: 1px solid #ccc; padding: 4px 6px; text-align: left; vertical-align: top; }
.failed, .error { color: #b00020; font-weight: bold; } .approved { color: #8a5a00; font-weight: bold; }
.passed { color: #1b7f3b; } .lines { white-space: pre-wrap; font: 12px/1.3 monospace; margin: 4px 0; }
figure { display: inline-block; margin: 2px 6px 2px 0; } figcaption { font-size: 11px; color: #444; }
img { border: 1px solid #999; image-rendering: pixelated; display: block; } code { background: #eee; padding: 0 3px; }
"""


@dataclass
class SessionSummary:
    outcomes: list[CheckOutcome]
    renders: int
    goldens: list[str]  # the goldens roots of the session's checks
    update: bool
    unused: list[str] = field(default_factory=list)  # one line per unused golden folder or frame
    unused_removed: bool = False
    prune_note: str | None = None  # why unused goldens were not looked for, or not removed
    problems: list[str] = field(default_factory=list)  # what fails the session beyond its checks (strict, conflicts)

    @property
    def ok(self) -> bool:
        return all(o.ok for o in self.outcomes) and not self.problems

    def counts(self) -> dict:
        counts = dict.fromkeys(VERDICTS, 0)
        for outcome in self.outcomes:
            counts[outcome.status] += 1
        return counts

    def counts_line(self) -> str:
        c = self.counts()
        n = len(self.outcomes)
        renders = f"{self.renders} render{'s' if self.renders != 1 else ''}"
        return (
            f"{n} golden check{'s' if n != 1 else ''}: {c[PASSED]} passed, {c[FAILED]} failed, {c[ERROR]} errors, "
            f"{c[APPROVED]} approved ({renders})."
        )

    def as_dict(self) -> dict:
        return {
            "format": FORMAT,
            "ok": self.ok,
            "counts": self.counts(),
            "checks": len(self.outcomes),
            "renders": self.renders,
            "goldens": self.goldens,
            "update": self.update,
            "summary": self.counts_line(),
            "unused_goldens": self.unused,
            "unused_removed": self.unused_removed,
            "prune_note": self.prune_note,
            "problems": self.problems,
            "cases": [o.as_dict(thumbnails=False) for o in _ordered(self.outcomes)],
        }


def _ordered(outcomes: list[CheckOutcome]) -> list[CheckOutcome]:
    return sorted(outcomes, key=lambda o: VERDICTS.index(o.status))


def session_markdown(summary: SessionSummary, page: Path | None) -> str:
    rows = [(o.case, o.test, o.status, o.brief or o.summary) for o in _ordered(summary.outcomes) if not o.ok]
    notes = []
    approved = summary.counts()[APPROVED]
    if approved:
        notes.append(
            f"{approved} check{'s' if approved != 1 else ''} approved new goldens (--dodgeshade-update); commit them."
        )
    notes += summary.problems
    if summary.unused:
        notes.append(
            f"{len(summary.unused)} unused golden entr{'ies' if len(summary.unused) != 1 else 'y'} "
            f"({'removed' if summary.unused_removed else 'listed in the report'})."
        )
    if page is not None:
        notes.append(f"report: {page}")
    return summary_markdown(
        "dodgeshade golden frames",
        summary.ok,
        summary.counts_line(),
        ("case", "test", "verdict", "what failed"),
        rows,
        notes=notes,
    )


def write_session_report(folder: OwnedFolder, summary: SessionSummary) -> Path:
    """The session's files, each recorded as dodgeshade's (outputs.owned)."""
    page = folder.path / HTML_NAME
    folder.write(JSON_NAME, (json.dumps(summary.as_dict(), indent=2) + "\n").encode())
    folder.write(MARKDOWN_NAME, session_markdown(summary, page).encode())
    folder.write(HTML_NAME, render_html(summary, folder.path).encode())
    return page


def render_html(summary: SessionSummary, folder: Path) -> str:
    verdict = "OK: every golden check passed" if summary.ok else "FAILED: golden checks failed"
    parts = [
        "<!doctype html>",
        '<html lang="en"><head><meta charset="utf-8">',
        _CSP,
        f"<title>dodgeshade golden frames: {e(verdict)}</title><style>{_STYLE}</style></head><body>",
        f'<h1 class="{"ok" if summary.ok else "fail"}">{e(verdict)}</h1>',
        f"<p>{e(summary.counts_line())}<br>goldens: "
        + ", ".join(f"<code>{e(g)}</code>" for g in summary.goldens)
        + (" (updated with --dodgeshade-update)" if summary.update else "")
        + "</p>",
        "<table><tr><th>case</th><th>test</th><th>platform</th><th>verdict</th><th>details</th></tr>",
    ]
    parts += [_row(o, folder) for o in _ordered(summary.outcomes)]
    parts.append("</table>")
    if summary.problems:
        parts.append("<h2>Problems</h2><ul>" + "".join(f"<li>{e(line)}</li>" for line in summary.problems) + "</ul>")
    if summary.unused:
        parts.append(f"<h2>Unused goldens{' (removed)' if summary.unused_removed else ''}</h2>")
        if summary.prune_note:
            parts.append(f"<p>{e(summary.prune_note)}</p>")
        parts.append("<ul>" + "".join(f"<li>{e(line)}</li>" for line in summary.unused) + "</ul>")
    parts.append("</body></html>\n")
    return "\n".join(parts)


def _row(outcome: CheckOutcome, folder: Path) -> str:
    details = [f"<div>{e(outcome.brief or outcome.summary)}</div>"]
    if outcome.lines:
        said = "what dodgeshade diff says" if outcome.status == FAILED else "details"
        details.append(
            f'<details><summary>{said}</summary><div class="lines">'
            + "".join(f"<div>{e(line)}</div>" for line in outcome.lines)
            + "</div></details>"
        )
    if outcome.report_slug:
        link = f"{CASES}/{outcome.report_slug}/index.html"
        if (folder / link).is_file():
            details.append(f'<div><a href="{e(link)}">diff report of this check</a></div>')
    for thumb in outcome.thumbnails:
        details.append(
            f'<figure><img alt="{e(thumb["caption"])}" src="data:image/png;base64,{thumb["png_base64"]}">'
            f"<figcaption>{e(thumb['caption'])}</figcaption></figure>"
        )
    return (
        f"<tr><td>{e(outcome.case)}</td><td>{e(outcome.test)}</td><td>{e(outcome.platform or '')}</td>"
        f'<td class="{outcome.status}">{e(outcome.status)}</td><td>{"".join(details)}</td></tr>'
    )
