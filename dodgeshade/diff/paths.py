"""A whole diff: frames matched by name, each compared with its approved goldens under the
gates in force for it; the verdicts, their one-line wording and their JSON form."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.diff import folders
from dodgeshade.diff.gates import Comparison, Gates, compare, identical_comparison, percent
from dodgeshade.diff.images import decode_png, png_size, read_bytes
from dodgeshade.diff.overrides import Override, Overrides, find_overrides, read_overrides
from dodgeshade.errors import UserError
from dodgeshade.userfiles import special_kind

PASSING = ("identical", "within_tolerance")
STATUSES = ("identical", "within_tolerance", "differ", "missing", "new")


def shown(text: object) -> str:
    """A name as it may be printed: undecodable bytes and control characters escaped."""
    text = str(text).encode("utf-8", "surrogateescape").decode("utf-8", "replace")
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


@dataclass
class FrameVerdict:
    name: str
    status: str  # one of STATUSES
    goldens: list[Path]  # the approved goldens of this frame, plain first
    actual: Path | None
    golden: Path | None = None  # the golden it matched, or (if it differs) the one it came closest to
    gates: Gates = field(default_factory=Gates)
    overrides: list[Override] = field(default_factory=list)
    comparison: Comparison | None = None
    note: str | None = None

    @property
    def ok(self) -> bool:
        return self.status in PASSING

    def message(self) -> str:
        """What `diff` says about this frame, in one line."""
        name = shown(self.name)
        alt = (
            f" (matched the alternate {shown(self.golden.name)})"
            if self.golden and self.goldens and self.golden != self.goldens[0]
            else ""
        )
        if self.status == "identical":
            return f"{name}: identical{alt}"
        if self.status == "missing":
            return f"{name}: MISSING: {shown(self.note)} (its golden is {shown(self.goldens[0])})"
        if self.status == "new":
            return (
                f"{name}: NEW: {shown(self.note)} for {shown(self.actual)}; if the frame is right, "
                "approve it with `dodgeshade golden update GOLDEN_DIR ACTUAL_DIR`"
            )
        if self.note:
            return f"{name}: DIFFERS: {self.note}"
        c = self.comparison
        m = c.metrics
        figures = (
            f"max error {m['max_error']}, {percent(m['over_fraction'])} over {c.gates.threshold} counts, "
            f"largest blob {m['largest_blob_pixels']} px, RMSE {m['rmse']:.3g}, SSIM {m['ssim']:.4f}"
        )
        if self.status == "within_tolerance":
            return f"{name}: within tolerance{alt}: {figures}"
        against = f" from {shown(self.golden.name)}" + (
            f" (closest of {len(self.goldens)} goldens)" if len(self.goldens) > 1 else ""
        )
        failed = "; ".join(f"{r.gate} gate failed: {r.why}" for r in c.failed)
        return f"{name}: DIFFERS{against}: {failed} ({figures})"

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "status": self.status,
            "ok": self.ok,
            "actual": None if self.actual is None else str(self.actual),
            "goldens": [str(p) for p in self.goldens],
            "golden": None if self.golden is None else str(self.golden),
            "gates_in_force": self.gates.as_dict(),
            "overrides": [o.as_dict() for o in self.overrides],
            "comparison": None if self.comparison is None else self.comparison.as_dict(),
            "note": self.note,
            "message": self.message(),
        }


@dataclass
class DiffResult:
    expected: Path
    actual: Path
    kind: str  # "files" or "folders"
    gates: Gates  # the defaults, before overrides
    frames: list[FrameVerdict]
    overrides: Overrides
    environment: dict
    golden_folder: folders.Folder | None = None
    actual_folder: folders.Folder | None = None
    report: Path | None = None  # the HTML page, once written

    @property
    def ok(self) -> bool:
        return all(f.ok for f in self.frames)

    def counts(self) -> dict:
        counts = dict.fromkeys(STATUSES, 0)
        for frame in self.frames:
            counts[frame.status] += 1
        return counts

    def unused_overrides(self) -> list[str]:
        return self.overrides.unused(f.name for f in self.frames)

    def summary(self) -> str:
        c = self.counts()
        n = len(self.frames)
        text = (
            f"{n} frame{'s' if n != 1 else ''}: {c['identical']} identical, {c['within_tolerance']} within tolerance, "
            f"{c['differ']} differ, {c['missing']} missing, {c['new']} new."
        )
        return text + (" OK: every frame matches a golden." if self.ok else " FAILED: differences found.")

    def lines(self, verbose: bool = False) -> list[str]:
        """What `diff` prints (the report path is added by whoever wrote the report)."""
        out = [
            f"diff {shown(self.expected)} (expected) with {shown(self.actual)} (actual); gates: {self.gates.describe()}"
        ]
        if self.overrides.path is not None:
            for override in [self.overrides.folder, *self.overrides.frames.values()]:
                if override is not None:
                    changes = ", ".join(f"{k} = {v}" for k, v in override.changes.items())
                    out.append(
                        f"override {shown(override.section)} from {shown(self.overrides.path)}: {changes} "
                        f"(reason: {shown(override.reason)})"
                    )
        for side, path in (("actual", self.actual), ("expected", self.expected)):
            if (self.environment.get(side) or {}).get("complete") is False:
                out.append(
                    f"note: the manifest of {shown(path)} says its render is not complete (it stopped early or is "
                    f"still running)"
                )
        for name in self.unused_overrides():
            out.append(
                f"note: {shown(self.overrides.path)} has an override for {shown(name)}, which is not a frame of "
                f"this diff"
            )
        for frame in self.frames:
            if verbose or frame.status not in PASSING:
                out.append(frame.message())
        out.append(self.summary())
        if self.report is not None:
            out.append(f"report: {shown(self.report)}")
        return out

    def as_dict(self) -> dict:
        return {
            "format": "dodgeshade-diff 1",
            "ok": self.ok,
            "expected": str(self.expected),
            "actual": str(self.actual),
            "kind": self.kind,
            "gates": self.gates.as_dict(),
            "overrides_file": None if self.overrides.path is None else str(self.overrides.path),
            "unused_overrides": self.unused_overrides(),
            "counts": self.counts(),
            "summary": self.summary(),
            "report": None if self.report is None else str(self.report),
            "environment": self.environment,
            "frames": [f.as_dict() for f in self.frames],
        }


def diff_paths(
    expected,
    actual,
    gates: Gates = Gates(),
    *,
    size_mismatch: str = "error",
    flip: bool = True,
    allow_empty_goldens: bool = True,
    progress=None,
) -> DiffResult:
    """Compare EXPECTED with ACTUAL: two PNG files, or two folders (render output or plain PNGs).

    `size_mismatch="error"` refuses frames of another size than their goldens (a UserError);
    "differ" counts them as differing (what `golden update` needs to approve a new size).
    `progress(total)` makes a dodgeshade.progress.Progress over the frames of two folders."""
    from dodgeshade.diff.environment import fingerprint

    expected, actual = Path(expected), Path(actual)
    for path, role in ((expected, "expected"), (actual, "actual")):
        if not path.exists():
            raise UserError(f"does not exist; the {role} side must be a PNG file or a render output folder.", path=path)
        if not path.is_file() and not path.is_dir():
            raise UserError(
                f"is {special_kind(path)}; the {role} side must be a PNG file or a render output folder.", path=path
            )
    if expected.is_file() and actual.is_file():
        return _diff_files(expected, actual, gates, size_mismatch, flip, fingerprint)
    if expected.is_dir() and actual.is_dir():
        return _diff_folders(expected, actual, gates, size_mismatch, flip, fingerprint, allow_empty_goldens, progress)
    kinds = {True: "a folder", False: "a file"}
    raise UserError(
        f"expected two PNG files or two folders, found {kinds[expected.is_dir()]} (expected side) and "
        f"{kinds[actual.is_dir()]} ({actual}, actual side).",
        path=expected,
    )


def _diff_files(expected, actual, gates, size_mismatch, flip, fingerprint) -> DiffResult:
    name = folders.split_alternate(expected.name[:-4] if expected.name.lower().endswith(".png") else expected.stem)[0]
    goldens = folders.alternates_of(expected)
    place = [expected.parent] + ([expected.parent.parent] if expected.parent.name == folders.FRAMES else [])
    overrides = read_overrides(find_overrides(place))
    frame_gates, applied = overrides.for_frame(name, gates)
    verdict = compare_frame(name, goldens, actual, frame_gates, size_mismatch=size_mismatch, flip=flip)
    verdict.overrides = applied
    env = fingerprint(folders.manifest_near(expected), folders.manifest_near(actual))
    return DiffResult(expected, actual, "files", gates, [verdict], overrides, env)


def _diff_folders(expected, actual, gates, size_mismatch, flip, fingerprint, allow_empty, progress=None) -> DiffResult:
    golden_folder = folders.open_folder(expected, "expected", allow_empty=allow_empty)
    # An empty actual folder is not bad input when there are goldens: every golden is missing.
    actual_folder = folders.open_folder(actual, "actual", allow_empty=folders.is_empty(actual))
    overrides = read_overrides(find_overrides([golden_folder.root, golden_folder.frames_dir]))
    goldens = folders.group_goldens(golden_folder.pngs)
    names = sorted(set(goldens) | set(actual_folder.pngs), key=folders.natural_key)
    if not names:
        raise UserError(
            f"nothing to compare: neither {golden_folder.frames_dir} (expected) nor "
            f"{actual_folder.frames_dir} (actual) holds a frame PNG. A diff never passes on nothing; "
            "check the step that should have written the frames."
        )
    verdicts = []
    bar = progress(len(names)) if progress else None
    try:
        for name in names:
            verdicts.append(
                _folder_verdict(name, goldens, actual_folder, golden_folder, overrides, gates, size_mismatch, flip)
            )
            if bar is not None:
                bar.update(len(verdicts))
    finally:
        if bar is not None:
            bar.close(failed=sys.exc_info()[0] is not None)
    env = fingerprint(
        (golden_folder.manifest, golden_folder.manifest_problem),
        (actual_folder.manifest, actual_folder.manifest_problem),
    )
    return DiffResult(expected, actual, "folders", gates, verdicts, overrides, env, golden_folder, actual_folder)


def _folder_verdict(name, goldens, actual_folder, golden_folder, overrides, gates, size_mismatch, flip) -> FrameVerdict:
    """One frame of two folders: missing, new, or compared with its goldens."""
    frame_gates, applied = overrides.for_frame(name, gates)
    actual_png = actual_folder.pngs.get(name)
    if actual_png is None:
        verdict = FrameVerdict(
            name,
            "missing",
            goldens[name],
            None,
            goldens[name][0],
            frame_gates,
            note=f"no {name}.png in {actual_folder.frames_dir}",
        )
    elif name not in goldens:
        verdict = FrameVerdict(
            name, "new", [], actual_png, None, frame_gates, note=f"no golden {name}.png in {golden_folder.frames_dir}"
        )
    else:
        verdict = compare_frame(name, goldens[name], actual_png, frame_gates, size_mismatch=size_mismatch, flip=flip)
    verdict.overrides = applied
    return verdict


def compare_frame(
    name: str,
    goldens: list[Path],
    actual: Path,
    gates: Gates = Gates(),
    *,
    size_mismatch: str = "error",
    flip: bool = True,
) -> FrameVerdict:
    """One frame against its approved goldens: it passes if it matches any of them."""
    actual_bytes = read_bytes(actual)
    width, height = png_size(actual, actual_bytes)
    candidates = []
    for golden in goldens:
        data = read_bytes(golden)
        size = png_size(golden, data)
        if size != (width, height):
            if size_mismatch == "error":
                raise UserError(
                    f"is {width} x {height} pixels but its golden {golden} is {size[0]} x {size[1]}; frames are "
                    f"compared "
                    "at the same size only (render at the golden's size, or approve the new size with "
                    "`dodgeshade golden update`).",
                    path=actual,
                )
            continue
        if data == actual_bytes:  # equal bytes: equal pixels, nothing to decode
            return FrameVerdict(
                name, "identical", goldens, actual, golden, gates, comparison=identical_comparison(width, height, gates)
            )
        candidates.append((golden, data))
    if not candidates:
        sizes = ", ".join(sorted({"{} x {}".format(*png_size(g, read_bytes(g))) for g in goldens}))
        return FrameVerdict(
            name,
            "differ",
            goldens,
            actual,
            goldens[0],
            gates,
            note=f"{width} x {height} pixels, its goldens are {sizes}",
        )
    actual_pixels = decode_png(actual, actual_bytes)
    best = None
    for golden, data in candidates:
        comparison = compare(decode_png(golden, data), actual_pixels, gates, flip=flip)
        if comparison.passed:
            status = "identical" if comparison.identical else "within_tolerance"
            return FrameVerdict(name, status, goldens, actual, golden, gates, comparison=comparison)
        if best is None or comparison.badness() < best[1].badness():
            best = (golden, comparison)
    return FrameVerdict(name, "differ", goldens, actual, best[0], gates, comparison=best[1])
