"""Where frames are: a render output folder (frames/ and manifest.json), a plain folder of
PNGs, or single PNG files; and how goldens group into a frame's approved variants."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.runs.manifest import MANIFEST, MAX_MANIFEST_BYTES

FRAMES = "frames"
# frame_000010.alt1.png is an approved alternate of frame_000010.png.
_ALTERNATE = re.compile(r"^(?P<frame>.+)\.alt(?P<n>[0-9]+)$")


@dataclass
class Folder:
    root: Path  # the folder the user named
    frames_dir: Path  # where its PNGs are (root/frames in a render output folder, else root)
    pngs: dict[str, Path]  # file stem -> path, hidden and partial files left out
    manifest: dict | None = None
    manifest_problem: str | None = None
    render_output: bool = field(default=False)


def natural_key(name: str):
    """frame_9 before frame_10, whatever the padding."""
    return [(0, int(part), "") if part.isdigit() else (1, 0, part) for part in re.split(r"([0-9]+)", name)]


def open_folder(path: Path, role: str, *, allow_empty: bool = False) -> Folder:
    """The frames of a folder; `role` ("expected", "actual", "golden") words the errors."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"does not exist; the {role} side must be a PNG file or a render output folder.", path=path)
    if not path.is_dir():
        raise UserError(f"is not a folder; the {role} side must be a folder here.", path=path)
    frames = path / FRAMES
    render_output = frames.is_dir()
    frames_dir = frames if render_output else path
    pngs = _list_pngs(frames_dir)
    if not render_output and not pngs and not allow_empty:
        raise UserError(
            f"is not a render output folder: expected a {FRAMES}/ folder of frame PNGs (and a {MANIFEST}) "
            "or a folder of PNG files, found neither.",
            path=path,
        )
    manifest, problem = read_manifest(path / MANIFEST)
    return Folder(path, frames_dir, pngs, manifest, problem, render_output)


def is_empty(folder: Path) -> bool:
    """A folder with nothing in it but hidden files (what a render step that wrote nothing leaves)."""
    try:
        return not any(not entry.name.startswith(".") for entry in Path(folder).iterdir())
    except OSError:
        return False


def _list_pngs(folder: Path) -> dict[str, Path]:
    try:
        entries = list(folder.iterdir())
    except OSError as exc:
        raise UserError(f"cannot be listed ({exc.strerror or exc}).", path=folder) from None
    found: dict[str, Path] = {}
    folded: dict[str, Path] = {}
    arrays = set()
    for entry in sorted(entries):
        name = entry.name
        if name.startswith(".") or not entry.is_file():
            continue  # .frame.png.partial and the like are files still being written
        if name.lower().endswith(".npy"):
            arrays.add(name[:-4].casefold())
        if not name.lower().endswith(".png"):
            continue
        stem = name[:-4]
        twin = folded.get(stem.casefold())
        if twin is not None:
            raise UserError(
                f"holds both {twin.name} and {name}, names that differ only in case; a frame is matched "
                "by name, so keep one of them.",
                path=folder,
            )
        folded[stem.casefold()] = entry
        found[stem] = entry
    both = sorted(stem for stem in found if stem.casefold() in arrays)
    if both:
        raise UserError(
            f"holds both {both[0]}.png and {both[0]}.npy; it is not clear which is the frame. Keep PNG "
            "frames and .npy arrays in separate folders.",
            path=folder,
        )
    return dict(sorted(found.items(), key=lambda item: natural_key(item[0])))


def read_manifest(path: Path) -> tuple[dict | None, str | None]:
    """A render folder's manifest, or (None, why not): it only feeds the environment fingerprint."""
    if not path.is_file():
        return None, None
    try:
        if path.stat().st_size > MAX_MANIFEST_BYTES:
            return None, f"{path} is larger than {MAX_MANIFEST_BYTES} bytes; not read"
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return None, f"{path} cannot be read as JSON ({exc})"
    if not isinstance(data, dict):
        return None, f"{path} does not hold a JSON object"
    return data, None


def manifest_near(png: Path) -> tuple[dict | None, str | None]:
    """The manifest of the render folder a single frame PNG sits in (OUT/frames/x.png -> OUT/manifest.json)."""
    parent = png.parent
    candidates = [parent / MANIFEST] + ([parent.parent / MANIFEST] if parent.name == FRAMES else [])
    for candidate in candidates:
        if candidate.is_file():
            return read_manifest(candidate)
    return None, None


def split_alternate(stem: str) -> tuple[str, int]:
    """("frame_000010", 0) for frame_000010, ("frame_000010", 1) for frame_000010.alt1."""
    match = _ALTERNATE.match(stem)
    if match:
        return match["frame"], int(match["n"])
    return stem, 0


def group_goldens(pngs: dict[str, Path]) -> dict[str, list[Path]]:
    """Frame name -> its approved goldens, the plain one first, then alt1, alt2, ..."""
    groups: dict[str, list[tuple[int, Path]]] = {}
    for stem, path in pngs.items():
        frame, n = split_alternate(stem)
        groups.setdefault(frame, []).append((n, path))
    return {
        frame: [p for _, p in sorted(v, key=lambda item: item[0])]
        for frame, v in sorted(groups.items(), key=lambda item: natural_key(item[0]))
    }


def alternates_of(png: Path) -> list[Path]:
    """A golden file and the approved alternates next to it (for a diff of two single files)."""
    frame, n = split_alternate(png.name[:-4] if png.name.lower().endswith(".png") else png.stem)
    if n:
        return [png]  # an alternate named on its own is compared on its own
    siblings = _list_pngs(png.parent) if png.parent.is_dir() else {}
    alternates = sorted(
        (split_alternate(stem)[1], path)
        for stem, path in siblings.items()
        if split_alternate(stem)[0] == frame and split_alternate(stem)[1]
    )
    return [png] + [path for _, path in alternates]
