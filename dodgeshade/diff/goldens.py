"""Approving frames: `golden update` copies over only the frames that differ or are new, and
lists the goldens no frame uses any more. It is the only thing that creates goldens; a diff
never does (a missing golden is a failure there)."""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.diff.folders import split_alternate
from dodgeshade.diff.gates import Gates
from dodgeshade.diff.images import decode_png, read_bytes
from dodgeshade.diff.paths import DiffResult, FrameVerdict, diff_paths, shown
from dodgeshade.errors import UserError
from dodgeshade.outputs.atomic import write_bytes_atomic


@dataclass
class Copy:
    verdict: FrameVerdict
    source: Path
    destination: Path
    why: str


@dataclass
class UpdatePlan:
    result: DiffResult
    replaced: list[Copy] = field(default_factory=list)  # differing frames
    added: list[Copy] = field(default_factory=list)  # new frames
    unused: list[Path] = field(default_factory=list)  # goldens of frames the actual output no longer has

    @property
    def copies(self) -> list[Copy]:
        return self.replaced + self.added

    def as_dict(self, *, dry_run: bool) -> dict:
        """What was (or, with dry_run, would be) copied, as JSON."""

        def copy(c: Copy) -> dict:
            return {"name": c.verdict.name, "source": str(c.source), "destination": str(c.destination), "why": c.why}

        return {
            "golden_dir": str(self.result.expected),
            "actual_dir": str(self.result.actual),
            "dry_run": dry_run,
            "replaced": [copy(c) for c in self.replaced],
            "added": [copy(c) for c in self.added],
            "kept": sum(1 for f in self.result.frames if f.ok),
            "unused": [str(p) for p in self.unused],
            "gates": self.result.gates.as_dict(),
        }

    def lines(self, *, dry_run: bool) -> list[str]:
        verb = {"replace": "would replace" if dry_run else "replaced", "add": "would add" if dry_run else "added"}
        out = [f"{verb['replace']} {shown(c.destination)} with {shown(c.source)} ({c.why})" for c in self.replaced]
        out += [f"{verb['add']} {shown(c.destination)} ({c.why})" for c in self.added]
        if self.unused:
            out.append(
                f"{len(self.unused)} golden{'s' if len(self.unused) != 1 else ''} that no frame of "
                f"{shown(self.result.actual)} uses any more (delete them if they are obsolete):"
            )
            out += [f"  {shown(p)}" for p in self.unused]
        kept = sum(1 for f in self.result.frames if f.ok)
        out.append(
            f"{len(self.replaced)} replaced, {len(self.added)} added, {kept} kept (identical or within tolerance), "
            f"{len(self.unused)} unused.{' Nothing was written (--dry-run).' if dry_run else ''}"
        )
        return out


def plan_update(
    golden_dir, actual_dir, gates: Gates = Gates(), *, add_alternate: bool = False, progress=None
) -> UpdatePlan:
    """What `golden update` would do; every frame it would copy has been decoded (no corrupt golden)."""
    golden_dir, actual_dir = Path(golden_dir), Path(actual_dir)
    if not golden_dir.is_dir():
        raise UserError(
            "is not a folder; create it first if you mean to start a new golden set (goldens are never created "
            "in a folder that does not exist, so that a mistyped path cannot start one).",
            path=golden_dir,
        )
    if not actual_dir.is_dir():
        raise UserError("is not a folder; expected a render output folder.", path=actual_dir)
    result = diff_paths(golden_dir, actual_dir, gates, size_mismatch="differ", flip=False, progress=progress)
    plan = UpdatePlan(result)
    frames_dir = result.golden_folder.frames_dir
    for verdict in result.frames:
        if verdict.status == "differ":
            if verdict.comparison is None:
                decode_png(verdict.actual)  # only its header was read (a new size)
            if add_alternate:
                destination = _next_alternate(verdict)
            else:
                destination = verdict.golden
            why = _why(verdict)
            plan.replaced.append(Copy(verdict, verdict.actual, destination, why))
        elif verdict.status == "new":
            decode_png(verdict.actual)  # refuse to approve a frame that cannot be read
            plan.added.append(Copy(verdict, verdict.actual, frames_dir / verdict.actual.name, "new"))
        elif verdict.status == "missing":
            plan.unused.extend(verdict.goldens)
    if add_alternate:
        for copy in plan.replaced:
            copy.why += ", as a new alternate"
    return plan


def apply_update(plan: UpdatePlan) -> None:
    """Copy the plan's frames, once every destination is known to be nothing yet or a golden
    (a regular file, not a link or a folder of the same name)."""
    for copy in plan.copies:
        if os.path.lexists(copy.destination) and not stat.S_ISREG(os.lstat(copy.destination).st_mode):
            raise UserError(
                "is not a golden image file (a link, folder or other special file has its name); nothing was "
                "copied. Move it away and run the update again.",
                path=copy.destination,
            )
    for copy in plan.copies:
        try:
            write_bytes_atomic(copy.destination, read_bytes(copy.source))
        except OSError as exc:
            raise UserError(f"cannot be written ({exc.strerror or exc}).", path=copy.destination) from None


def _why(verdict: FrameVerdict) -> str:
    if verdict.comparison is None:
        return f"differed: {verdict.note}"
    return "differed: " + ", ".join(f"{r.gate} gate" for r in verdict.comparison.failed)


def _next_alternate(verdict: FrameVerdict) -> Path:
    numbers = [split_alternate(p.name[:-4])[1] for p in verdict.goldens]
    folder = verdict.goldens[0].parent
    return folder / f"{verdict.name}.alt{max(numbers) + 1}.png"
