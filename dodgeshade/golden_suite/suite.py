"""One golden check: render (through the session's cache, or taken from a results folder), then
check the frames against a hash library and/or diff them against <goldens>/<case>/, or, when
updating, approve them (approve.py). A case without goldens fails until it is updated; it never
passes. Relative paths are taken from the test file's folder, so a check means the same from
any current folder and any rootdir."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.diff.markdown import frame_brief
from dodgeshade.diff.paths import PASSING, shown
from dodgeshade.errors import UserError
from dodgeshade.golden_suite import thumbnails
from dodgeshade.golden_suite.outcome import APPROVED, ERROR, FAILED, PASSED, CheckOutcome
from dodgeshade.golden_suite.renders import Render, RenderCache, resolve_platform
from dodgeshade.outputs.owned import OwnedFolder
from dodgeshade.outputs.policy import overlap

UPDATE_HINT = "run with --dodgeshade-update to create them"
TERMINAL_FRAMES = 3  # failing frames a check's failure text names; the rest are counted
RESERVED_PARTS = {"frames"}  # a golden folder's frames/ is part of the folder above (render-output style)


@dataclass
class Place:
    """Where a check's test lives."""

    test: str  # the pytest node id
    folder: Path  # the test file's folder: relative paths given to check() are taken from here
    goldens: Path  # the goldens root its cases are under
    test_file: Path | None = None


@dataclass
class SuiteSettings:
    report: OwnedFolder  # each failing check's diff report goes to report/cases/<slug>/
    rootdir: Path  # what the results folder records paths from
    update: bool = False
    add_alternate: bool = False
    platform: str = "auto"  # the default of checks that name none
    slug_prefix: str = ""  # a parallel worker's id, so that workers never share a folder
    results: OwnedFolder | None = None
    hash_library: object | None = None  # hashes.HashLibrary checked against (and, updating, recorded into)
    generate_hashes: bool = False  # --dodgeshade-generate-hash-library: a check with no goldens records its hashes
    from_results: object | None = None  # results.Results approved from, with update
    report_frames: int = 5  # frames drawn full size in a check's report; the rest are listed
    apart: dict[str, Path] = field(default_factory=dict)  # folders no golden folder may be, be in or hold


@dataclass
class _Claim:
    """The first check of a golden folder in this process: its render, for the one-render rule."""

    folder: Path
    test: str
    render: str
    spec: object


@dataclass
class GoldenSuite:
    settings: SuiteSettings
    cache: RenderCache
    outcomes: list[CheckOutcome] = field(default_factory=list)
    claims: dict[str, _Claim] = field(default_factory=dict)  # casefolded golden folder -> its first check

    def check(
        self,
        place: Place,
        case,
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
            golden_dir = self.golden_dir(place.goldens, case)
            spec, gate_values = self._spec(place, config, inputs, frames, size, platform, gates or {}, settings)
            self._claim(golden_dir, place.test, spec)
            outcome = self._run(place, case, golden_dir, spec, gate_values)
        except UserError as exc:
            outcome = CheckOutcome(
                case if isinstance(case, str) else repr(case),
                place.test,
                ERROR,
                f"{shown(case)}: bad input",
                [f"{shown(case)}: {exc}"],
                f"bad input: {exc}",
                golden_dir=str(golden_dir or ""),
                golden_root=str(place.goldens),
            )
        self.outcomes.append(outcome)
        return outcome

    def golden_dir(self, root: Path, case) -> Path:
        from dodgeshade.golden_suite.prune import check_root

        if not isinstance(case, str) or not case:
            raise UserError(f"a case is named by a non-empty string (its folder under {root}); found {case!r}.")
        parts = case.split("/")
        bad = [p for p in parts if p in ("", ".", "..") or not p.isprintable() or "\\" in p]
        if case.startswith("/") or bad:
            raise UserError(
                f"the case name {case!r} must be a relative folder name under {root} "
                "(letters, digits and punctuation; no '..', '.', empty parts, backslashes or control characters)."
            )
        reserved = [p for p in parts if p.casefold() in RESERVED_PARTS]
        if reserved:
            raise UserError(
                f"the case name {case!r} has a part named {reserved[0]!r}: a golden folder's frames/ holds the frames "
                "of the case above it, so no case may be named so. Choose another name."
            )
        check_root(root, "the goldens folder")
        folder = root / case
        _no_case_twin(root, parts)
        for option, other in self.settings.apart.items():
            how = overlap(folder, other)
            if how:
                raise UserError(
                    f"the golden folder {folder} {how} the {option} folder {other}; goldens, reports and results "
                    "each need a folder of their own. Choose another folder for one of them."
                )
        return folder

    def _claim(self, folder: Path, test: str, spec) -> None:
        """One golden folder, one render: a second check of the folder with another render (the
        platform aside), or of a folder whose name differs only in case, is refused."""
        key = os.path.normcase(os.path.abspath(folder)).casefold()
        render = render_identity(spec)
        first = self.claims.get(key)
        if first is None:
            self.claims[key] = _Claim(folder, test, render, spec)
            return
        if first.folder != folder:
            raise UserError(
                f"the golden folder {folder} and {first.folder} (checked by {first.test}) differ only in case; on "
                "case-insensitive file systems (macOS, Windows) they are one folder. Rename one of the cases."
            )
        if first.render != render:
            raise UserError(
                f"the case's golden folder {folder} is also checked by {first.test} with another render "
                f"({spec_difference(first.spec, spec)}); a case's goldens come from one render, so give each render "
                "its own case."
            )

    def _spec(self, place: Place, config, inputs, frames, size, platform, gates, settings):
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
            self._path(place, config, "config"),
            None if inputs is None else self._path(place, inputs, "inputs"),
            source="golden_frames.check()",
            frames=frames,
            size=size,
            platform=resolve_platform(platform or self.settings.platform),
            **settings,
        )
        return spec, gate_values

    def _path(self, place: Place, value, what: str) -> Path:
        if not isinstance(value, (str, Path)):
            raise UserError(f"{what} must be a path (a string or pathlib.Path); found {value!r}.")
        path = Path(value)
        if path.is_absolute():
            return path.resolve()
        found = (place.folder / path).resolve()
        if not os.path.lexists(found):
            elsewhere = [base for base in (self.settings.rootdir, Path.cwd()) if (base / path).exists()]
            if elsewhere:
                hint = os.path.relpath(elsewhere[0] / path, place.folder)
                raise UserError(
                    f"no such file; relative paths given to golden_frames.check() are taken from the test file's "
                    f"folder {place.folder} (so that the check means the same from any folder). {path} is "
                    f"{elsewhere[0] / path}: give {Path(hint).as_posix()!r} or an absolute path.",
                    path=found,
                )
        return found

    def _render(self, place: Place, case: str, spec):
        """The check's render, or its frames from the results folder being approved."""
        results = self.settings.from_results
        if results is not None and self.settings.update:
            found = results.find(place.test, case)
            if found is not None:
                slug, check = found
                if check.render != spec.key():
                    return self.cache.get(spec), (
                        f"{shown(case)}: the results in {shown(results.folder)} were rendered from another config or "
                        "other options; rendered again"
                    )
                render = Render(check.render, spec, results.actual_dir(slug))
                render.frames = sorted(check.frames)
                render.driver = check.identity.get("driver")
                render.from_results = check
                return render, f"{shown(case)}: frames taken from {shown(results.folder / slug)} (not rendered again)"
        return self.cache.get(spec), None

    def _run(self, place: Place, case: str, golden_dir: Path, spec, gates) -> CheckOutcome:
        render, note = self._render(place, case, spec)
        base = {
            "golden_dir": str(golden_dir),
            "golden_root": str(place.goldens),
            "platform": spec.platform,
            "driver": render.driver,
            "render_key": render.key,
            "render": render_identity(spec),
        }
        name = shown(case)
        if render.error is not None:
            status = ERROR if isinstance(render.error, UserError) else FAILED
            return CheckOutcome(
                case,
                place.test,
                status,
                f"{name}: the render failed",
                [f"{name}: {render.error}"],
                f"the render failed: {render.error}",
                **base,
            )
        base["frames_used"] = list(render.frames)
        library = self.settings.hash_library
        hashes = self._hashes(render) if library is not None or self.settings.generate_hashes else None
        base["hashes"] = hashes
        if library is not None:
            base["hash_key"] = library.key(golden_dir)
        notes = [note] if note else []
        if self.settings.update:
            return self._approve(place, case, golden_dir, render, gates, base, notes)
        images = has_goldens(golden_dir)
        hash_check = None
        if library is not None:
            hash_check = library.check(base["hash_key"], hashes, render.identity)
            if hash_check.ok:
                n = len(hash_check.matched)
                return CheckOutcome(
                    case,
                    place.test,
                    PASSED,
                    f"{name}: {n} frame{'s' if n != 1 else ''} match the hash library",
                    counts={"hash_matched": n},
                    **base,
                )
            if images:
                notes += [f"{name}: {line}" for line in hash_check.notes[:TERMINAL_FRAMES]]
                more = len(hash_check.notes) - TERMINAL_FRAMES
                if more > 0:
                    notes.append(f"{name}: ... and {more} more frames not as the hash library has them")
                notes.append(f"{name}: the hash library did not match; compared with the golden images instead")
        if not images:
            if library is None and self.settings.generate_hashes:
                n = len(hashes)
                return CheckOutcome(
                    case,
                    place.test,
                    APPROVED,
                    f"{name}: {n} frame hashes recorded (--dodgeshade-generate-hash-library)",
                    [f"{name}: recorded the hashes of {n} frames (no golden images to compare with)"],
                    **base,
                )
            return self._no_goldens(place, case, golden_dir, render, base, hash_check)
        return self._diff(place, case, golden_dir, render, gates, base, notes, hash_check)

    def _hashes(self, render) -> dict[str, str]:
        from dodgeshade.golden_suite.hashes import pixels_sha256

        check = render.from_results
        if check is not None:
            return {n: f["sha256"] for n, f in check.frames.items() if f.get("sha256")}
        return {name: pixels_sha256(render.out / "frames" / f"{name}.png") for name in render.frames}

    def _no_goldens(self, place, case, golden_dir, render, base, hash_check) -> CheckOutcome:
        name = shown(case)
        if hash_check is not None:
            lines = [f"{name}: {line}" for line in hash_check.notes[:TERMINAL_FRAMES]]
            more = len(hash_check.notes) - TERMINAL_FRAMES
            if more > 0:
                lines.append(f"{name}: ... and {more} more frames not as the hash library has them")
            lines.append(
                f"{name}: the hash library does not match and there are no golden images in {shown(golden_dir)} to "
                "compare with; if the frames are right, run with --dodgeshade-update (or approve the results folder)"
            )
            summary, brief = f"{name}: not as the hash library has it", "not as the hash library has it"
            failing = sorted(set(hash_check.differ) | set(hash_check.unknown))
        else:
            lines = [
                f"{name}: no goldens in {shown(golden_dir)}; {UPDATE_HINT} (then look at them and commit the folder)."
            ]
            summary, brief = f"{name}: no goldens; {UPDATE_HINT}", f"no goldens; {UPDATE_HINT}"
            failing = list(render.frames)
        outcome = CheckOutcome(
            case,
            place.test,
            FAILED,
            summary,
            lines,
            brief,
            thumbnails=thumbnails.frame_thumbnails(render.out / "frames", failing),
            **base,
        )
        self._write_result(place, outcome, render, None, failing, {}, baseline_images=False)
        return outcome

    def _diff(self, place, case, golden_dir, render, gates, base, notes, hash_check) -> CheckOutcome:
        from dodgeshade.diff.paths import diff_paths
        from dodgeshade.diff.report import HTML_NAME, report_files

        result = diff_paths(golden_dir, render.out, gates, size_mismatch="differ")
        counts = result.counts()
        name = shown(case)
        if result.ok:
            said = " (the hash library did not match; the golden images passed)" if hash_check is not None else ""
            return CheckOutcome(
                case,
                place.test,
                PASSED,
                f"{name}: {result.summary()}{said}",
                notes,
                counts=counts,
                fallback=hash_check is not None,
                **base,
            )
        slug = self._slug(case)
        folder = self.settings.report
        case_dir = f"cases/{slug}"
        # The plugin's own folder records the case's files (outputs.owned): no record of the diff's inside it.
        result.report = page = folder.path / case_dir / HTML_NAME
        for name, text in report_files(result, limit=self.settings.report_frames).items():
            folder.write(f"{case_dir}/{name}", text.encode("utf-8"))
        failing = [f for f in result.frames if f.status not in PASSING]
        lines = notes + capped(result.lines(), [f.message() for f in failing], TERMINAL_FRAMES, page)
        if counts["new"] or counts["differ"]:
            lines.append("if the new frames are right, approve them: run with --dodgeshade-update")
        if counts["missing"]:
            lines.append(
                "goldens this check no longer renders are listed as unused at the end of a whole session "
                "(removed by --dodgeshade-prune --dodgeshade-update)"
            )
        brief = (
            f"{len(failing)} of {len(result.frames)} frames fail; {shown(failing[0].name)}: {frame_brief(failing[0])}"
        )
        outcome = CheckOutcome(
            case,
            place.test,
            FAILED,
            f"{name}: {result.summary()}",
            lines,
            brief,
            counts=counts,
            fallback=hash_check is not None,
            report=str(page),
            report_slug=slug,
            thumbnails=thumbnails.failing_thumbnails(failing),
            **base,
        )
        actual = {f.name: f.actual for f in failing if f.actual is not None}
        self._write_result(
            place, outcome, render, result, [f.name for f in failing], actual, baseline_images=True, gates=gates
        )
        return outcome

    def _slug(self, case: str) -> str:
        return f"{self.settings.slug_prefix}{len(self.outcomes) + 1:03d}-{_safe(case)}"

    def _write_result(self, place, outcome, render, diff, failing, actual, *, baseline_images, gates=None) -> None:
        folder = self.settings.results
        if folder is None:
            return
        from dodgeshade.diff.gates import Gates
        from dodgeshade.golden_suite.results import CheckResult, relative, write_check

        statuses = {f.name: f.status for f in diff.frames} if diff else {}
        frames = {
            n: {
                "status": statuses.get(n, "failed" if n in failing else "passed"),
                "sha256": (outcome.hashes or {}).get(n),
            }
            for n in render.frames
        }
        for f in diff.frames if diff else []:
            if f.status == "missing":
                frames[f.name] = {"status": "missing"}
        if outcome.hashes is None:
            from dodgeshade.golden_suite.hashes import pixels_sha256

            for n in render.frames:
                frames[n]["sha256"] = pixels_sha256(render.out / "frames" / f"{n}.png")
        check = CheckResult(
            test=outcome.test,
            case=outcome.case,
            golden_dir=outcome.golden_dir,
            golden_from_rootdir=relative(Path(outcome.golden_dir), self.settings.rootdir),
            test_file_from_rootdir=relative(place.test_file, self.settings.rootdir) if place.test_file else None,
            identity=render.identity.as_dict(),
            render=render.key,
            gates=(gates or Gates()).as_dict(),
            baseline_images=baseline_images,
            hash_library=self.settings.hash_library is not None,
            frames=frames,
        )
        slug = outcome.report_slug or self._slug(outcome.case)
        frames_dir = render.out / "frames"
        actual = actual or {n: frames_dir / f"{n}.png" for n in failing}
        write_check(folder, slug, check, diff=diff, actual_frames=actual, failing=failing)
        outcome.result_slug = slug

    def _approve(self, place, case, golden_dir: Path, render, gates, base, notes) -> CheckOutcome:
        from dodgeshade.golden_suite.approve import approve_frames

        name = shown(case)
        library = self.settings.hash_library
        lines = list(notes)
        images = library is None or has_goldens(golden_dir)
        written = 0
        if images:
            approval = approve_frames(
                golden_dir,
                render.out,
                gates,
                render.identity,
                test=place.test,
                case=case,
                render=render_identity(render.spec),
                add_alternate=self.settings.add_alternate,
            )
            if approval.refused:
                return CheckOutcome(
                    case,
                    place.test,
                    FAILED,
                    f"{name}: not approved: another platform's goldens",
                    lines + approval.lines(case),
                    "not approved: the frames differ from another platform's goldens",
                    counts=approval.counts,
                    **base,
                )
            lines += capped_list(approval.lines(case), TERMINAL_FRAMES, f"{name}: ... and {{n}} more files written")
            written = len(approval.written)
        hash_changes = 0
        if library is not None:
            hash_check = library.check(base["hash_key"], base["hashes"], render.identity)
            if not hash_check.ok:
                hash_changes = len(hash_check.differ) + len(hash_check.unknown) + len(hash_check.missing)
                base["record_hashes"] = True
                lines.append(
                    f"{name}: {hash_changes} frame hash{'es' if hash_changes != 1 else ''} to record in "
                    f"{shown(library.path)} ({render.identity})"
                )
        if not written and not hash_changes:
            return CheckOutcome(case, place.test, PASSED, f"{name}: every frame matches its golden", notes, **base)
        summary = f"{name}: approved {written} golden file{'s' if written != 1 else ''}" + (
            f" and {hash_changes} hash{'es' if hash_changes != 1 else ''}" if hash_changes else ""
        )
        if written:
            added = sum(1 for _, what in approval.written if what.startswith("added"))
            summary += f" ({added} added, {written - added} replaced)"
        return CheckOutcome(case, place.test, APPROVED, summary, lines, **base)


def capped(lines: list[str], frame_lines: list[str], keep: int, page: Path | None) -> list[str]:
    """`lines` with only the first `keep` of `frame_lines` (the failing frames' messages) and a
    count of the rest, pointing at the report that lists them all."""
    dropped = set(frame_lines[keep:])
    out = [line for line in lines if line not in dropped]
    if dropped:
        where = f": every frame is in {shown(page)}" if page is not None else ""
        at = out.index(frame_lines[keep - 1]) + 1 if keep else 1
        out.insert(at, f"... and {len(frame_lines) - keep} more failing frames{where}")
    return out


def capped_list(lines: list[str], keep: int, more: str) -> list[str]:
    if len(lines) <= keep:
        return lines
    return lines[:keep] + [more.format(n=len(lines) - keep)]


def render_identity(spec) -> str:
    """The render a golden folder's frames come from, the platform aside (one case may be
    checked on several platforms)."""
    return spec.but(platform="any").key()


def spec_difference(a, b) -> str:
    """The first option two specs differ in, said as "shading 'phong' against 'flat'"."""
    from dataclasses import fields

    for f in fields(a):
        if f.name == "platform":
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if x != y:
            if f.name in ("config", "inputs"):
                x, y = (None if v is None else v.path for v in (x, y))
                if x == y:
                    return f"{f.name} {shown(x)} changed between the two checks"
            return f"{f.name} {x!r} against {y!r}"
    return "other options"


def has_goldens(folder: Path) -> bool:
    if not folder.is_dir():
        return False
    from dodgeshade.diff.folders import open_folder

    return bool(open_folder(folder, "golden", allow_empty=True).pngs)


def _no_case_twin(root: Path, parts: list[str]) -> None:
    """No folder on the way to the case has a sibling whose name differs only in case (on a
    case-sensitive file system both can exist, and a checkout on macOS or Windows merges them)."""
    here = root
    for part in parts:
        try:
            siblings = os.listdir(here)
        except OSError:
            return  # not there yet: nothing to collide with
        twins = [s for s in siblings if s != part and s.casefold() == part.casefold()]
        if twins:
            raise UserError(
                f"the case folder {here / part} and the existing {here / twins[0]} differ only in case; on "
                "case-insensitive file systems (macOS, Windows) they are one folder. Rename one of the cases."
            )
        here = here / part


def _safe(case: str) -> str:
    """A folder name for a case's report: its letters and digits, the rest as _."""
    return re.sub(r"[^A-Za-z0-9_-]+", "_", case)[:60] or "case"
