"""Goldens no check used. A golden folder is a folder under a goldens root that holds
dodgeshade's record (records.py); other folders, whatever PNGs they hold (a logo in docs/, a
screenshot in tests/fixtures/), are not goldens and are never listed or touched. Unused are
recorded folders no check named, and recorded frames (with their alternates) that no check of
a used folder rendered. Removing deletes only files the record lists with their recorded bytes,
named as frames, reached without a symlink; then their entries, the record when nothing is left
in it, and the folders left empty. A file the record does not own is listed as kept."""

from __future__ import annotations

import errno
import os
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.diff.folders import FRAMES, split_alternate
from dodgeshade.diff.paths import shown
from dodgeshade.errors import UserError
from dodgeshade.golden_suite.records import RECORD_NAME, GoldenRecord
from dodgeshade.userfiles import regular_file


@dataclass
class Unused:
    folder: Path  # the case folder (the record's)
    files: list[Path] = field(default_factory=list)  # owned: what removal deletes
    kept: list[Path] = field(default_factory=list)  # unused too, but not dodgeshade's to delete
    whole: bool = False  # no check used the folder at all

    def line(self, *, removed: bool) -> str:
        verb = "removed" if removed else "unused"
        n = len(self.files)
        kept = ""
        if self.kept:
            names = ", ".join(shown(p.name) for p in self.kept[:3]) + (", ..." if len(self.kept) > 3 else "")
            kept = (
                f"; {len(self.kept)} more file{'s' if len(self.kept) != 1 else ''} ({names}) not in its record or "
                "changed since: not dodgeshade's to remove, delete by hand if obsolete"
            )
        if self.whole:
            return (
                f"{verb}: golden folder {shown(self.folder)} ({n} frame file{'s' if n != 1 else ''}), used by no "
                f"check{kept}"
            )
        if not self.files:
            return f"unused: frames in {shown(self.folder)} rendered by no check{kept}"
        names = ", ".join(shown(p.name) for p in self.files)
        return f"{verb}: {names} in {shown(self.folder)}, rendered by no check{kept}"


def check_root(root: Path, what: str) -> None:
    """A goldens root that can be used: absent, or a folder; never a symlink loop or a file."""
    try:
        os.stat(root)
    except FileNotFoundError:
        if os.path.lexists(root):
            raise UserError(
                f"is a symlink to nothing (it points to {os.readlink(root)}); {what} must be a folder.", path=root
            ) from None
        return
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise UserError(f"is a symlink loop ({exc.strerror}); {what} must be a folder.", path=root) from None
        raise UserError(f"cannot be read ({exc.strerror or exc}); {what} must be a folder.", path=root) from None
    if not root.is_dir():
        raise UserError(f"is not a folder; {what} must be a folder.", path=root)


def recorded_folders(root: Path) -> list[Path]:
    """Every folder under `root` (and `root` itself) that holds a golden record, symlinks not followed."""
    if not root.is_dir():
        return []
    found = []
    for top, dirs, names in os.walk(root, followlinks=False):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        if RECORD_NAME in names and regular_file(Path(top) / RECORD_NAME):
            found.append(Path(top))
    return found


def _frame_files(folder: Path) -> dict[str, list[Path]]:
    """Frame name -> its PNG goldens (plain and alternates) in a case folder or its frames/."""
    out: dict[str, list[Path]] = {}
    for place in (folder, folder / FRAMES):
        if not place.is_dir() or place.is_symlink():
            continue
        for entry in sorted(place.iterdir()):
            if entry.name.lower().endswith(".png") and not entry.name.startswith("."):
                out.setdefault(split_alternate(entry.name[:-4])[0], []).append(entry)
    return out


def find_unused(roots: list[Path], used: dict[Path, set[str] | None]) -> list[Unused]:
    """`used`: case folder -> the frame names checks rendered there (None: all of them)."""
    resolved = {Path(os.path.realpath(folder)): names for folder, names in used.items()}
    out = []
    seen = set()
    for root in roots:
        for folder in recorded_folders(root):
            real = Path(os.path.realpath(folder))
            if real in seen:
                continue
            seen.add(real)
            record = GoldenRecord.read(folder)
            frames = _frame_files(folder)
            whole = real not in resolved
            names = set() if whole else resolved[real]
            if names is None:
                continue  # a check used it, rendering frames not known: all of it is used
            stale = [p for name, files in frames.items() if whole or name not in names for p in files]
            entry = Unused(
                folder,
                [p for p in stale if record.owns(p)],
                [p for p in stale if not record.owns(p)],
                whole,
            )
            if entry.files or entry.kept:
                out.append(entry)
    return out


def _reached_directly(root: Path, path: Path) -> bool:
    """`path` lies under `root` with no symlink on the way (the root itself may be one)."""
    try:
        rel = path.relative_to(root)
    except ValueError:
        return False
    here = root
    for part in rel.parts:
        here = here / part
        if here.is_symlink():
            return False
    return True


def remove_unused(unused: list[Unused], roots: list[Path]) -> list[Path]:
    """Delete the owned unused files; returns what was deleted."""
    deleted = []
    for entry in unused:
        root = next((r for r in roots if _reached_directly(r, entry.folder)), None)
        if root is None:
            continue
        record = GoldenRecord.read(entry.folder)
        for path in entry.files:
            if _reached_directly(root, path) and record.owns(path):
                path.unlink()
                record.forget(path)
                deleted.append(path)
        present = {name for name in record.files if os.path.lexists(entry.folder / name)}
        record.files = {name: record.files[name] for name in present}
        if record.files:
            record.write()
        elif entry.whole:
            record.path.unlink()
        for folder in (entry.folder / FRAMES, entry.folder):
            try:
                folder.rmdir()  # only when empty
            except OSError:
                pass
    return deleted
