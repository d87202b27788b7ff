"""Whether a pytest session ran the whole suite, every test to a pass: only then can a golden
that no check used be called unused, and only then may prune delete it. Anything that narrows
the tests (-k, -m, node ids or paths other than the suite's, --ignore, --deselect, --lf,
--stepwise, --collect-only), a collection error, a failed or skipped test, or a session that
did not end in success may leave goldens unreached."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class SessionFacts:
    args: list[str]  # the test arguments as given (paths and node ids)
    invocation_dir: Path
    whole: set[Path]  # the folders that mean "the whole suite": the rootdir and testpaths
    keyword: str = ""
    markexpr: str = ""
    ignored: list[str] = field(default_factory=list)  # --ignore, --ignore-glob, --deselect
    last_failed: bool = False
    stepwise: bool = False
    collect_only: bool = False
    deselected: int = 0
    not_passed: int = 0  # tests that failed, errored or were skipped
    collection_errors: int = 0
    exitstatus: int = 0


def narrowed(facts: SessionFacts) -> str | None:
    """Why this session may not have reached every golden, or None when it did."""
    if facts.collect_only:
        return "the session only collected tests (--collect-only)"
    if facts.collection_errors:
        return f"{facts.collection_errors} error{'s' if facts.collection_errors != 1 else ''} during collection"
    if facts.keyword:
        return "tests were chosen with -k"
    if facts.markexpr:
        return "tests were chosen with -m"
    if facts.ignored:
        return f"tests were left out with {facts.ignored[0]}"
    if facts.last_failed:
        return "tests were chosen with --lf"
    if facts.stepwise:
        return "tests were chosen with --stepwise"
    if facts.deselected:
        return f"{facts.deselected} test{'s were' if facts.deselected != 1 else ' was'} deselected"
    whole = {Path(os.path.realpath(p)) for p in facts.whole}
    for arg in facts.args:
        path = Path(os.path.realpath(facts.invocation_dir / arg.split("::")[0]))
        if "::" in arg or path not in whole:
            return f"pytest was started on {arg}, not on the whole suite"
    if facts.not_passed:
        n = facts.not_passed
        return f"{n} test{'s' if n != 1 else ''} failed or {'were' if n != 1 else 'was'} skipped"
    if facts.exitstatus != 0:
        return f"the session ended with exit status {facts.exitstatus}"
    return None


def facts_of(config, session, state) -> SessionFacts:
    """The facts of a pytest session (its config, and what the plugin saw happen)."""
    option = config.option
    ignored = [
        f"{flag} {value}"
        for flag, values in (
            ("--ignore", option.ignore),
            ("--ignore-glob", option.ignore_glob),
            ("--deselect", option.deselect),
        )
        for value in values or []
    ]
    root = config.rootpath
    return SessionFacts(
        args=list(config.args),
        invocation_dir=config.invocation_params.dir,
        whole={root, *(root / p for p in config.getini("testpaths"))},
        keyword=option.keyword or "",
        markexpr=option.markexpr or "",
        ignored=ignored,
        last_failed=bool(getattr(option, "lf", False)),
        stepwise=bool(getattr(option, "stepwise", False)),
        collect_only=bool(option.collectonly),
        deselected=state.deselected,
        not_passed=len(state.not_passed),
        collection_errors=state.collection_errors,
        exitstatus=int(session.exitstatus),
    )
