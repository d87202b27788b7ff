"""The end of a session of golden checks, in the process that reports (the only one, or the
pytest-xdist controller): every check's outcome gathered; one render per golden folder across
processes; unused goldens looked for on a whole session (scope.py), and removed with prune and
update; the hash libraries written; the results index and the session report; the lines for
the terminal, capped; and the exit status failed when the session has problems of its own."""

from __future__ import annotations

import os
from pathlib import Path

from dodgeshade.diff.paths import shown
from dodgeshade.errors import UserError
from dodgeshade.golden_suite.outcome import APPROVED, CheckOutcome
from dodgeshade.golden_suite.renders import Identity

TERMINAL_LINES = 10  # approved, unused and fallback lines shown in the terminal; the report has them all


def finish(state, session) -> None:
    from dodgeshade.golden_suite.scope import facts_of, narrowed
    from dodgeshade.golden_suite.session_report import SessionSummary

    outcomes = state.outcomes()
    asked = state.report_given or state.prune or state.strict or state.paths["results"] or state.paths["generate"]
    roots = sorted({*state.roots(), *(Path(o.golden_root) for o in outcomes if o.golden_root)})
    why = narrowed(facts_of(session.config, session, state))
    if not outcomes and not asked and not (why is None and _any_recorded(roots)):
        return  # a session with no golden checks and no goldens left over says nothing
    summary = SessionSummary(outcomes, state.renders(), [str(r) for r in roots], state.update)
    summary.problems += conflicts(outcomes)
    lines = []
    try:
        unused = _unused(state, summary, roots, why)
        _write_libraries(state, outcomes, why, unused)
    except UserError as exc:
        summary.problems.append(str(exc))
    if state.strict and summary.unused and not summary.unused_removed:
        n = len(summary.unused)
        summary.problems.append(
            f"{n} unused golden entr{'ies' if n != 1 else 'y'} (--dodgeshade-strict): remove them with "
            "--dodgeshade-prune --dodgeshade-update, or give them a check again."
        )
    lines.append(summary.counts_line())
    lines += capped(
        [line for o in outcomes if o.status == APPROVED for line in (o.summary, *o.lines)],
        "... and {n} more approved (see the report)",
    )
    lines += capped(
        [
            f"{shown(o.case)}: the hash library did not match; the golden images were diffed instead"
            for o in outcomes
            if o.fallback
        ],
        "... and {n} more checks diffed against images (see the report)",
    )
    lines += summary.problems
    lines += capped(summary.unused, "... and {n} more unused (every one is in the report)")
    if summary.prune_note:
        lines.append(summary.prune_note)
    results = state.results()
    if results is not None:
        from dodgeshade.golden_suite.results import write_index

        failing = sorted(o.result_slug for o in outcomes if o.result_slug)
        try:
            write_index(results, failing, session.config.rootpath)
            results.merge_workers()
            lines.append(
                f"dodgeshade results: {results.path} ({len(failing)} failing check{'s' if len(failing) != 1 else ''}"
                + (f"; approve them with: dodgeshade golden approve {results.path})" if failing else ")")
            )
        except UserError as exc:
            lines.append(f"dodgeshade results not written: {exc}")
    try:
        from dodgeshade.golden_suite.session_report import write_session_report

        report = state.report()
        report.merge_workers()
        page = write_session_report(report, summary)
        lines.append(f"dodgeshade report: {page}")
    except UserError as exc:
        lines.append(f"dodgeshade report not written: {exc}")
    state.final_lines = lines
    if summary.problems and session.exitstatus == 0:
        session.exitstatus = 1


def _any_recorded(roots: list[Path]) -> bool:
    """Whether any golden folder dodgeshade recorded lies under the roots (then a session whose
    checks were all deleted still reports them unused)."""
    from dodgeshade.golden_suite.prune import recorded_folders

    return any(recorded_folders(root) for root in roots)


def capped(lines: list[str], more: str, keep: int = TERMINAL_LINES) -> list[str]:
    if len(lines) <= keep:
        return lines
    return lines[:keep] + [more.format(n=len(lines) - keep)]


def conflicts(outcomes: list[CheckOutcome]) -> list[str]:
    """Golden folders checked with two renders, or spelt two ways that differ only in case, by
    checks in different processes (within one process the second check is refused)."""
    by_folder: dict[str, list[CheckOutcome]] = {}
    for outcome in outcomes:
        if outcome.golden_dir and outcome.render:
            key = os.path.normcase(outcome.golden_dir).casefold()
            by_folder.setdefault(key, []).append(outcome)
    out = []
    for group in by_folder.values():
        spellings = sorted({o.golden_dir for o in group})
        renders = {o.render for o in group}
        if len(spellings) > 1:
            out.append(
                f"the golden folders {', '.join(spellings)} differ only in case (checked by "
                f"{', '.join(sorted({o.test for o in group}))}); on case-insensitive file systems they are one."
            )
        elif len(renders) > 1:
            out.append(
                f"the golden folder {spellings[0]} is checked with {len(renders)} different renders (by "
                f"{', '.join(sorted({o.test for o in group}))}); a case's goldens come from one render."
            )
    return out


def _used(outcomes: list[CheckOutcome]) -> dict[Path, set[str] | None]:
    used: dict[Path, set[str] | None] = {}
    for outcome in outcomes:
        if not outcome.golden_dir:
            continue
        folder = Path(outcome.golden_dir)
        if outcome.frames_used is None or used.get(folder, set()) is None:
            used[folder] = None
        else:
            used[folder] = used.get(folder, set()) | set(outcome.frames_used)
    return used


def _unused(state, summary, roots: list[Path], why: str | None) -> list:
    """Unused goldens, on a whole session; removed with prune and update. Returns the unused
    entries (prune.Unused)."""
    from dodgeshade.golden_suite.prune import find_unused, remove_unused

    if why is not None:
        if state.prune or state.strict:
            summary.prune_note = (
                f"unused goldens not looked for: {why}; they are looked for (and with --dodgeshade-prune "
                "--dodgeshade-update removed) only on a whole session of the suite in which every test passed."
            )
        return []
    unused = find_unused(roots, _used(summary.outcomes))
    library_keys = _unused_library_keys(state, summary.outcomes)
    remove = bool(state.prune and state.update and (unused or library_keys))
    if remove:
        remove_unused(unused, roots)
        if library_keys:
            state.library.forget(library_keys)
            state.library.write()
    summary.unused = [u.line(removed=remove) for u in unused] + [
        f"{'removed' if remove else 'unused'}: {shown(key)} in the hash library {shown(state.library.path)}, "
        "checked by no check"
        for key in library_keys
    ]
    summary.unused_removed = remove
    if summary.unused and not remove:
        summary.prune_note = "run with --dodgeshade-prune --dodgeshade-update to remove the unused goldens."
    elif not summary.unused and state.prune:
        summary.prune_note = f"no unused goldens under {', '.join(shown(r) for r in roots) or 'the goldens folders'}."
    return unused


def _unused_library_keys(state, outcomes) -> list[str]:
    if state.library is None:
        return []
    used = {o.hash_key for o in outcomes if o.hash_key}
    return sorted(set(state.library.goldens) - used)


def _write_libraries(state, outcomes: list[CheckOutcome], why: str | None, unused) -> None:
    """With update, the hashes of approved checks into --dodgeshade-hash-library; and every
    passing check's hashes into --dodgeshade-generate-hash-library."""
    from dodgeshade.golden_suite.hashes import HashLibrary, library_key

    library = state.library
    if library is not None and state.update:
        before = library.as_dict()
        for o in outcomes:
            if o.ok and o.record_hashes and o.hashes is not None:
                library.record(o.hash_key, o.hashes, Identity(o.platform, o.driver))
        if library.as_dict() != before:
            library.write()
    path = state.paths["generate"]
    if path is not None:
        generated = HashLibrary.read(path, may_be_missing=True)
        keys = set()
        for o in outcomes:
            if o.ok and o.hashes is not None:
                key = library_key(Path(o.golden_dir), path)
                generated.record(key, o.hashes, Identity(o.platform, o.driver))
                keys.add(key)
        if why is None:
            generated.forget(sorted(set(generated.goldens) - keys))
        generated.write()
