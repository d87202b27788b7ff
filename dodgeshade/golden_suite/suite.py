"""One golden check: render (through the session's cache), then diff against <goldens>/<case>/,
or, when updating, approve with the rules of `golden update` (dodgeshade.diff.goldens).
A case without goldens fails until it is updated; it never passes."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.diff.markdown import frame_brief
from dodgeshade.diff.paths import PASSING, shown
from dodgeshade.errors import UserError
from dodgeshade.golden_suite import thumbnails
from dodgeshade.golden_suite.outcome import APPROVED, ERROR, FAILED, PASSED, CheckOutcome
from dodgeshade.golden_suite.renders import RenderCache, resolve_platform

UPDATE_HINT = "run with --dodgeshade-update to create them"


@dataclass
class SuiteSettings:
    rootdir: Path  # relative config and inputs paths are taken from here
    goldens: Path  # <goldens>/<case>/ holds a case's approved frames
    report_root: Path  # each failing check's diff report goes to report_root/cases/<slug>/
    update: bool = False
    platform: str = "auto"  # the default of checks that name none
    slug_prefix: str = ""  # a parallel worker's id, so that workers never share a folder


@dataclass
class GoldenSuite:
    settings: SuiteSettings
    cache: RenderCache
    outcomes: list[CheckOutcome] = field(default_factory=list)

    def check(
        self,
        test: str,
        case: str,
        config,
        *,
        inputs=None,
        frames: str = "0:10",
        size=(160, 120),
        platform: str | None = None,
        gates: dict | None = None,
        **settings,
    ) -> CheckOutcome:
        """`settings`: any other option a jobs file's [[job]] may set (shading, samples, ...;
        dodgeshade.runs.spec), checked as a jobs file's would be."""
        golden_dir = None
        try:
            golden_dir = self.golden_dir(case)
            spec, gate_values = self._spec(config, inputs, frames, size, platform, gates or {}, settings)
            outcome = self._run(test, case, golden_dir, spec, gate_values)
        except UserError as exc:
            outcome = CheckOutcome(
                case,
                test,
                ERROR,
                f"{shown(case)}: bad input",
                [f"{shown(case)}: {exc}"],
                f"bad input: {exc}",
                golden_dir=str(golden_dir or ""),
            )
        self.outcomes.append(outcome)
        return outcome

    def golden_dir(self, case) -> Path:
        if not isinstance(case, str) or not case:
            raise UserError(
                f"a case is named by a non-empty string (its folder under {self.settings.goldens}); found {case!r}."
            )
        parts = case.split("/")
        bad = [p for p in parts if p in ("", ".", "..") or not p.isprintable() or "\\" in p]
        if case.startswith("/") or bad:
            raise UserError(
                f"the case name {case!r} must be a relative folder name under {self.settings.goldens} "
                "(letters, digits and punctuation; no '..', '.', empty parts, backslashes or control characters)."
            )
        return self.settings.goldens / case

    def _spec(self, config, inputs, frames, size, platform, gates, settings):
        """The check's render spec and gates; every keyword is a gate or an option a [[job]] may set."""
        import difflib

        from dodgeshade.diff.gates import GATE_KEYS, Gates
        from dodgeshade.runs.spec import RenderSpec, job_options

        options = sorted(set(job_options()) - {"out", "inputs", "frames", "size"})
        for name in [*gates, *settings]:
            if name not in (*GATE_KEYS, *options):
                close = difflib.get_close_matches(name, [*GATE_KEYS, *options], n=1)
                raise UserError(
                    f"golden_frames.check() got the unknown keyword {name!r}; the gates are {', '.join(GATE_KEYS)}, "
                    f"the render options {', '.join(options)}." + (f' Did you mean "{close[0]}"?' if close else "")
                )
        try:
            gate_values = Gates(**gates)
        except ValueError as exc:
            raise UserError(f"a gate of golden_frames.check() is out of range: {exc}.") from None
        if settings.get("format", "png") != "png":
            raise UserError(
                f"golden frames are PNG files; golden_frames.check() cannot diff format={settings['format']!r}."
            )
        spec = RenderSpec.load(
            self._path(config, "config"),
            None if inputs is None else self._path(inputs, "inputs"),
            source="golden_frames.check()",
            frames=frames,
            size=size,
            platform=resolve_platform(platform or self.settings.platform),
            **settings,
        )
        return spec, gate_values

    def _path(self, value, what: str) -> Path:
        if not isinstance(value, (str, Path)):
            raise UserError(f"{what} must be a path (a string or pathlib.Path); found {value!r}.")
        path = Path(value)
        return (path if path.is_absolute() else self.settings.rootdir / path).resolve()

    def _run(self, test, case, golden_dir: Path, spec, gates) -> CheckOutcome:
        render = self.cache.get(spec)
        base = {"golden_dir": str(golden_dir), "platform": spec.platform, "render_key": render.key}
        name = shown(case)
        if render.error is not None:
            status = ERROR if isinstance(render.error, UserError) else FAILED
            return CheckOutcome(
                case,
                test,
                status,
                f"{name}: the render failed",
                [f"{name}: {render.error}"],
                f"the render failed: {render.error}",
                **base,
            )
        base["frames_used"] = list(render.frames)
        if self.settings.update:
            return self._approve(test, case, golden_dir, render, gates, base)
        if not _has_goldens(golden_dir):
            lines = [
                f"{name}: no goldens in {shown(golden_dir)}; {UPDATE_HINT} (then look at them and commit the folder)."
            ]
            return CheckOutcome(
                case,
                test,
                FAILED,
                f"{name}: no goldens; {UPDATE_HINT}",
                lines,
                f"no goldens; {UPDATE_HINT}",
                thumbnails=thumbnails.frame_thumbnails(render.out / "frames", render.frames),
                **base,
            )
        return self._diff(test, case, golden_dir, render, gates, base)

    def _diff(self, test, case, golden_dir, render, gates, base) -> CheckOutcome:
        from dodgeshade.diff.paths import diff_paths
        from dodgeshade.diff.report import write_report

        result = diff_paths(golden_dir, render.out, gates, size_mismatch="differ")
        counts = result.counts()
        if result.ok:
            return CheckOutcome(case, test, PASSED, f"{shown(case)}: {result.summary()}", counts=counts, **base)
        slug = f"{self.settings.slug_prefix}{len(self.outcomes) + 1:03d}-{_safe(case)}"
        page = write_report(result, self.settings.report_root / "cases" / slug)
        lines = result.lines()
        if counts["new"] or counts["differ"]:
            lines.append("if the new frames are right, approve them: run with --dodgeshade-update")
        if counts["missing"]:
            lines.append(
                "goldens this check no longer renders are listed by --dodgeshade-prune "
                "(removed with --dodgeshade-update)"
            )
        failing = [f for f in result.frames if f.status not in PASSING]
        brief = (
            f"{len(failing)} of {len(result.frames)} frames fail; {shown(failing[0].name)}: {frame_brief(failing[0])}"
        )
        return CheckOutcome(
            case,
            test,
            FAILED,
            f"{shown(case)}: {result.summary()}",
            lines,
            brief,
            counts=counts,
            report=str(page),
            report_slug=slug,
            thumbnails=thumbnails.failing_thumbnails(failing),
            **base,
        )

    def _approve(self, test, case, golden_dir: Path, render, gates, base) -> CheckOutcome:
        from dodgeshade.diff.goldens import apply_update, plan_update

        try:
            golden_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(
                f"cannot be created as the golden folder ({exc.strerror or exc}).", path=golden_dir
            ) from None
        plan = plan_update(golden_dir, render.out, gates)
        apply_update(plan)
        counts = plan.result.counts()
        if not plan.copies:
            return CheckOutcome(case, test, PASSED, f"{shown(case)}: {plan.result.summary()}", counts=counts, **base)
        lines = [f"{shown(case)}: {line}" for line in plan.lines(dry_run=False)]
        summary = f"{shown(case)}: approved {len(plan.replaced)} replaced, {len(plan.added)} added"
        return CheckOutcome(case, test, APPROVED, summary, lines, counts=counts, **base)


def _has_goldens(folder: Path) -> bool:
    if not folder.is_dir():
        return False
    from dodgeshade.diff.folders import open_folder

    return bool(open_folder(folder, "golden", allow_empty=True).pngs)


def _safe(case: str) -> str:
    """A folder name for a case's report: its letters and digits, the rest as _."""
    return re.sub(r"[^A-Za-z0-9_-]+", "_", case)[:60] or "case"
