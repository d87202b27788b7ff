"""Goldens no check used: golden folders under <goldens> that no check named, and frames (with
their alternates) in used folders that no check rendered. Removing them deletes only PNG files,
then the folders left empty; anything else in a folder (a dodgeshade-gates.toml) stays."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.diff.folders import FRAMES, group_goldens, open_folder
from dodgeshade.diff.paths import shown


@dataclass
class Unused:
    folder: Path  # the case folder (a render-output-style one: the folder above frames/)
    files: list[Path] = field(default_factory=list)
    whole: bool = False  # no check used the folder at all

    def line(self, *, removed: bool) -> str:
        verb = "removed" if removed else "unused"
        n = len(self.files)
        if self.whole:
            return (
                f"{verb}: golden folder {shown(self.folder)} ({n} frame file{'s' if n != 1 else ''}), used by no check"
            )
        return f"{verb}: {', '.join(shown(p.name) for p in self.files)} in {shown(self.folder)}, rendered by no check"


def golden_folders(root: Path) -> dict[Path, dict[str, list[Path]]]:
    """Every folder under `root` that holds PNGs: case folder -> frame name -> its goldens."""
    found: dict[Path, dict[str, list[Path]]] = {}
    if not root.is_dir():
        return found
    for folder in [root, *sorted(p for p in root.rglob("*") if p.is_dir())]:
        if any(part.startswith(".") for part in folder.relative_to(root).parts):
            continue
        if folder.name == FRAMES and folder != root:
            continue  # a render-output-style golden folder: listed with the folder above
        pngs = open_folder(folder, "golden", allow_empty=True).pngs
        if pngs:
            found[folder.resolve()] = group_goldens(pngs)
    return found


def find_unused(root: Path, used: dict[Path, set[str] | None]) -> list[Unused]:
    """`used`: case folder -> the frame names checks rendered there (None: all of them)."""
    resolved = {Path(folder).resolve(): names for folder, names in used.items()}
    out = []
    for folder, frames in golden_folders(root).items():
        if folder not in resolved:
            out.append(Unused(folder, [p for goldens in frames.values() for p in goldens], whole=True))
            continue
        names = resolved[folder]
        if names is None:
            continue
        files = [p for name, goldens in frames.items() if name not in names for p in goldens]
        if files:
            out.append(Unused(folder, files))
    return out


def remove_unused(unused: list[Unused]) -> None:
    for entry in unused:
        for path in entry.files:
            path.unlink(missing_ok=True)
        for folder in (entry.folder / FRAMES, entry.folder):
            try:
                folder.rmdir()  # only when empty
            except OSError:
                pass
