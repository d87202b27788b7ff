"""The results folder (--dodgeshade-results=DIR): for each failing check, what a CI job uploads
and what approves it later without rendering again.

    DIR/results.json                  the session's failing checks (format "dodgeshade-results 1")
    DIR/NNN-CASE/check.json           one check: test, case, golden folder (from the rootdir),
                                      platform and driver, gates, render key, every frame's
                                      status and pixel hash
    DIR/NNN-CASE/actual/frame_*.png   the frames that failed (differ, new, or not in the hash library)
    DIR/NNN-CASE/golden/frame_*.png   the golden each was compared with (the closest)
    DIR/NNN-CASE/diff/frame_*.png     their difference, amplified as in the diff report

`dodgeshade golden approve DIR` (or `pytest --dodgeshade-update --dodgeshade-from-results DIR`)
copies the actual frames into the golden folders with the update's rules, and with a hash
library records their hashes."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.diff.paths import DiffResult, shown
from dodgeshade.errors import UserError
from dodgeshade.golden_suite.renders import Identity
from dodgeshade.outputs.owned import OwnedFolder

INDEX = "results.json"
CHECK = "check.json"
FORMAT = "dodgeshade-results 1"
CHECK_FORMAT = "dodgeshade-result 1"
MAX_JSON_BYTES = 64 << 20


def relative(path: Path, root: Path) -> str:
    return Path(os.path.relpath(os.path.abspath(path), os.path.abspath(root))).as_posix()


def _png(array) -> bytes:
    from dodgeshade.image_files import encode_png

    return encode_png(array)


def difference_png(golden: Path, actual: Path, threshold: int) -> bytes | None:
    """The amplified difference of two frames of one size (as the diff report draws it), or None."""
    from dodgeshade.diff import visuals
    from dodgeshade.diff.images import align_channels, decode_png
    from dodgeshade.diff.metrics import abs_difference

    expected, got = align_channels(decode_png(golden), decode_png(actual))
    if expected.shape != got.shape:
        return None
    amplified, _ = visuals.amplified_difference(abs_difference(expected, got), threshold)
    return _png(amplified)


@dataclass
class CheckResult:
    """One failing check, as check.json holds it."""

    test: str
    case: str
    golden_dir: str  # absolute, on the machine that ran the check
    golden_from_rootdir: str
    test_file_from_rootdir: str | None
    identity: dict
    render: str  # the render's key
    gates: dict
    baseline_images: bool  # the golden folder held PNG goldens
    hash_library: bool  # the check was compared with a hash library
    frames: dict = field(default_factory=dict)  # name -> {"status", "sha256", "actual", "golden", "diff"}

    def as_dict(self) -> dict:
        return {"format": CHECK_FORMAT, **self.__dict__}

    @classmethod
    def from_dict(cls, data: dict, path: Path) -> CheckResult:
        if not isinstance(data, dict) or data.get("format") != CHECK_FORMAT:
            raise UserError(f'is not a dodgeshade check result (no "format": "{CHECK_FORMAT}").', path=path)
        try:
            return cls(**{k: data[k] for k in cls.__dataclass_fields__})
        except KeyError as exc:
            raise UserError(f"has no {exc.args[0]!r}; it is not a check result dodgeshade wrote.", path=path) from None


def write_check(
    folder: OwnedFolder,
    slug: str,
    result: CheckResult,
    *,
    diff: DiffResult | None,
    actual_frames: dict[str, Path],
    failing: list[str],
) -> None:
    """The check's folder: check.json, and the actual frame, its golden and their difference
    for every failing frame."""
    from dodgeshade.diff.images import read_bytes

    verdicts = {v.name: v for v in diff.frames} if diff else {}
    for name in failing:
        entry = result.frames.setdefault(name, {})
        verdict = verdicts.get(name)
        actual = actual_frames.get(name)
        if actual is not None:
            entry["actual"] = f"actual/{name}.png"
            folder.write(f"{slug}/{entry['actual']}", read_bytes(actual))
        if verdict is not None and verdict.golden is not None:
            entry["golden"] = f"golden/{verdict.golden.name}"
            folder.write(f"{slug}/{entry['golden']}", read_bytes(verdict.golden))
            if verdict.actual is not None and verdict.comparison is not None:
                picture = difference_png(verdict.golden, verdict.actual, verdict.gates.threshold)
                if picture is not None:
                    entry["diff"] = f"diff/{name}.png"
                    folder.write(f"{slug}/{entry['diff']}", picture)
    folder.write(f"{slug}/{CHECK}", (json.dumps(result.as_dict(), indent=2) + "\n").encode())


def write_index(folder: OwnedFolder, slugs: list[str], rootdir: Path) -> None:
    data = {"format": FORMAT, "rootdir": str(rootdir), "checks": sorted(slugs)}
    folder.write(INDEX, (json.dumps(data, indent=2) + "\n").encode())


def _read_json(path: Path, what: str) -> dict:
    from dodgeshade.userfiles import decode_text, read_user_file

    raw = read_user_file(str(path), MAX_JSON_BYTES, UserError, what)
    try:
        return json.loads(decode_text(raw, str(path), UserError))
    except ValueError as exc:
        raise UserError(f"is not JSON ({exc}).", path=path) from None


@dataclass
class Results:
    """A results folder, read back."""

    folder: Path
    rootdir: str
    checks: dict[str, CheckResult]  # slug -> check

    @classmethod
    def read(cls, folder) -> Results:
        folder = Path(folder)
        index = folder / INDEX
        if not folder.is_dir():
            raise UserError(
                "is not a folder; give the results folder a session wrote (--dodgeshade-results).", path=folder
            )
        if not index.is_file():
            raise UserError(
                f"holds no {INDEX}: it is not a results folder, or its session did not finish (rerun it).",
                path=folder,
            )
        data = _read_json(index, "a results index")
        if not isinstance(data, dict) or data.get("format") != FORMAT or not isinstance(data.get("checks"), list):
            raise UserError(f'is not a dodgeshade results index (no "format": "{FORMAT}").', path=index)
        checks = {}
        for slug in data["checks"]:
            if not isinstance(slug, str) or "/" in slug or slug in ("", ".", ".."):
                raise UserError(f"names the check folder {slug!r}, which is not a folder name.", path=index)
            path = folder / slug / CHECK
            checks[slug] = CheckResult.from_dict(_read_json(path, "a check result"), path)
        return cls(folder, str(data.get("rootdir", "")), checks)

    def find(self, test: str, case: str) -> tuple[str, CheckResult] | None:
        for slug, check in self.checks.items():
            if check.test == test and check.case == case:
                return slug, check
        return None

    def actual_dir(self, slug: str) -> Path:
        return self.folder / slug / "actual"


def approve_results(
    results: Results,
    root: Path,
    *,
    hash_library=None,
    add_alternate: bool = False,
    dry_run: bool = False,
) -> tuple[list[str], bool]:
    """Approve every check of `results` into the golden folders under `root` (the project's
    folder that was pytest's rootdir). Returns the lines to print and whether all was approved."""
    from dodgeshade.diff.gates import Gates
    from dodgeshade.golden_suite.approve import approve_frames

    lines, ok = [], True
    plans = []
    for slug, check in sorted(results.checks.items()):
        if check.test_file_from_rootdir and not (root / check.test_file_from_rootdir).is_file():
            raise UserError(
                f"holds no {check.test_file_from_rootdir}, the test file of {check.test}; run from the folder that "
                f"was pytest's rootdir ({results.rootdir}) or give it with --root.",
                path=root,
            )
        images = check.baseline_images or not check.hash_library
        if not images and hash_library is None:
            raise UserError(
                f"{shown(check.case)} ({check.test}) was compared with a hash library and has no golden images; "
                "give the library with --hash-library FILE to record its new hashes.",
                path=results.folder / slug,
            )
        plans.append((slug, check, root / check.golden_from_rootdir, images))
    for slug, check, golden_dir, images in plans:
        me = Identity.from_dict(check.identity)
        name = shown(check.case)
        approved = True
        if images:
            actual = results.actual_dir(slug)
            frames = sorted(actual.glob("*.png")) if actual.is_dir() else []
            if dry_run:
                lines.append(f"{name}: would approve {len(frames)} frames into {shown(golden_dir)} ({me})")
            elif frames:
                try:
                    gates = Gates(**check.gates)
                except (TypeError, ValueError) as exc:
                    raise UserError(
                        f"has gates that are not dodgeshade's ({exc}).", path=results.folder / slug
                    ) from None
                approval = approve_frames(
                    golden_dir,
                    actual,
                    gates,
                    me,
                    test=check.test,
                    case=check.case,
                    render=check.render,
                    add_alternate=add_alternate,
                )
                lines += approval.lines(check.case)
                approved = not approval.refused
            else:
                lines.append(f"{name}: no frames to approve in {shown(actual)}")
        ok = ok and approved
        if hash_library is not None and approved:
            hashes = {
                n: f["sha256"] for n, f in check.frames.items() if f.get("sha256") and f.get("status") != "missing"
            }
            if not dry_run:
                hash_library.record(hash_library.key(golden_dir), hashes, me)
            verb = "would record" if dry_run else "recorded"
            lines.append(f"{name}: {verb} {len(hashes)} frame hashes in {shown(hash_library.path)} ({me})")
    if hash_library is not None and not dry_run:
        hash_library.write()
    return lines, ok
