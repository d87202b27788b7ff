"""The output-folder policy of every run that writes frames (`render`, `batch`, `reference`).

    OUT/manifest.json             the run (runs/manifest.py): what wrote the folder, which frames
    OUT/frames/frame_000123.png   one per frame (six digits or more); .npy with --format npy
    OUT/metrics.jsonl             a render's records, in frame order (when complete)
    OUT/cameras.jsonl             camera, lights and actors of every frame (render --scene-data)
    OUT/contact_sheet.png, OUT/preview.mp4, OUT/preview.gif   render --preview / --preview-gif
    OUT/edges/, OUT/exact/        a reference run's silhouette masks and float32 colours
    OUT/mirror/, OUT/mirror_edges/  its reflective surfaces' masks (reference/surfaces.py)
    OUT/.partial-metrics/         records of a render in progress (runs/records.py)
    OUT/.dodgeshade.lock          held (flock) by the run writing the folder

One writer per folder: a run holds an exclusive flock on the lock file while it writes, so a
second run is refused; a killed run's lock dies with its process and is taken over.
A new run needs an empty folder. With `--force` it removes only the files the previous
manifest names in dodgeshade's naming scheme (regular files, reached without a symbolic link:
dodgeshade.outputs.policy.remove_owned); a user's files survive, and a folder whose manifest
is not dodgeshade's, which holds a file (or a link, a folder) where the new run would write,
or whose frames/ is a link or a file, is refused before anything is removed. `--resume`
counts a frame as done only if its record is whole and its file decodes at the run's size,
and refuses a folder where the resumed run would write over a file the first attempt did not
write (a user's preview.mp4 when only the resumed run asks for --preview).
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import re
import stat
from pathlib import Path

import numpy as np

from dodgeshade import test_hooks
from dodgeshade.errors import UserError
from dodgeshade.image_files import npy_bytes
from dodgeshade.outputs.atomic import partial_base, write_bytes_atomic, write_text_atomic
from dodgeshade.outputs.policy import check_output_folder, remove_owned
from dodgeshade.reference.surfaces import BY_NAME
from dodgeshade.reference.surfaces import FOLDERS as SURFACE_FOLDERS
from dodgeshade.runs.manifest import MANIFEST, Manifest
from dodgeshade.runs.records import (
    PARTIAL_DIR,
    camera_line_whole,
    clear_records,
    read_frame_lines,
    read_records,
    record_problem,
)
from dodgeshade.runs.spec import RESUME_KEYS  # the manifest fields --resume must find unchanged

LOCK_NAME = ".dodgeshade.lock"
SUBFOLDERS = ("frames", "depth", "edges", "shadow_edges", *SURFACE_FOLDERS, "exact", PARTIAL_DIR)


def no_run_to_resume(folder) -> UserError:
    return UserError("holds no manifest.json, so there is no run to resume; render without --resume.", path=folder)


def frame_name(index: int, image_format: str = "png") -> str:
    return f"frame_{index:06d}.{image_format}"


def write_frame_file(out: str | Path, index: int, image_format: str, data: bytes) -> None:
    write_bytes_atomic(Path(out) / "frames" / frame_name(index, image_format), data)


def write_depth_file(out: str | Path, index: int, depth: np.ndarray) -> None:
    folder = Path(out) / "depth"
    folder.mkdir(exist_ok=True)
    write_bytes_atomic(folder / frame_name(index, "npy"), npy_bytes(depth))


_FRAME_FILE = re.compile(r"^frame_([0-9]{6,})\.(png|npy)$")


def top_names(manifest: Manifest) -> set[str]:
    """The files a run with this manifest writes directly in OUT."""
    top = {MANIFEST}
    if manifest.kind == "render":
        top.add("metrics.jsonl")
        if manifest.get("scene_data"):
            top.add("cameras.jsonl")
        if manifest.get("preview"):
            top |= {"contact_sheet.png", "preview.mp4"}
        if manifest.get("preview_gif"):
            top |= {"contact_sheet.png", "preview.gif"}
    return top


def subfolders(manifest: Manifest) -> list[str]:
    """The folders of OUT a run with this manifest writes into."""
    if manifest.kind == "render":
        return ["frames", PARTIAL_DIR] + (["depth"] if manifest.get("depth") else [])
    shadowed = ["shadow_edges"] if manifest.get("shadows") else []
    return ["frames", "edges"] + shadowed + surface_folders(manifest) + (["exact"] if manifest.get("exact") else [])


def surface_folders(manifest: Manifest) -> list[str]:
    """The mask folders of the reflective surfaces a reference run marks (its `surfaces`)."""
    return [f for name in manifest.get("surfaces") or {} if name in BY_NAME for f in BY_NAME[name].folders]


def owns(manifest: Manifest, name: str) -> bool:
    """Whether a run with this manifest writes OUT/`name` (a relative, /-separated name), in
    dodgeshade's naming: decided from the name, so a run of millions of frames costs nothing."""
    folder, _, file = name.rpartition("/")
    if not folder:
        return name in top_names(manifest)
    match = _FRAME_FILE.match(file)
    if not match or int(match[1]) not in manifest.frame_range or file != frame_name(int(match[1]), match[2]):
        return False
    kind = match[2]
    if manifest.kind == "render":
        return (folder == "frames" and kind == manifest.image_format) or (
            folder == "depth" and kind == "npy" and bool(manifest.get("depth"))
        )
    masks = ("frames", "edges", "shadow_edges", *surface_folders(manifest))
    return (folder in masks and kind == "png") or (folder == "exact" and kind == "npy" and bool(manifest.get("exact")))


def _regular(path: Path) -> bool:
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def _what(path: Path) -> str:
    if path.is_symlink():
        return f"a symbolic link (to {os.readlink(path)})"
    return "a folder" if path.is_dir() else "not a regular file"


def present_names(folder: Path) -> list[str]:
    """The files in OUT and in its frame folders, as relative names (what --force weighs)."""
    names = []
    for entry in folder.iterdir():
        if entry.name == LOCK_NAME:
            continue
        if entry.is_dir() and not entry.is_symlink() and entry.name in SUBFOLDERS:
            names += [f"{entry.name}/{inner.name}" for inner in entry.iterdir()]
        else:
            names.append(entry.name)
    return sorted(names)


def _partial_of(manifest: Manifest, name: str) -> bool:
    """A temporary file (.NAME.partial) of a file the run owns, left by a killed writer."""
    base = partial_base(name)
    return base is not None and owns(manifest, base)


class FolderLock:
    """An exclusive flock on OUT/.dodgeshade.lock, held while this process writes OUT."""

    def __init__(self, folder: Path):
        self.path = folder / LOCK_NAME
        self.fd: int | None = None

    def acquire(self) -> None:
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
            os.close(fd)
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
                raise
            raise UserError(
                f"is being written by another dodgeshade run (process {holder or 'unknown'}); one run writes a folder "
                "at a time, --force included. Wait for it to finish, or choose another --out.",
                path=self.path.parent,
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self.fd = fd
        test_hooks.stop_at("lock")

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing drops the flock; the file stays (unlinking it would race)
            self.fd = None


def _entries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name != LOCK_NAME)


def frame_decodes(path: Path, image_format: str, width: int, height: int) -> bool:
    """Whether a frame file holds a whole image of the run's size (a crash can leave a torn one)."""
    try:
        if image_format == "npy":
            array = np.load(path, mmap_mode="r", allow_pickle=False)
            return array.shape == (height, width, 3) and array.dtype == np.uint8
        from PIL import Image

        with Image.open(path) as image:
            if image.size != (width, height):
                return False
            image.load()
        return True
    except Exception:  # any file that does not decode is simply not done
        return False


class OutputFolder:
    """A run's output folder: checked, locked, prepared (new, replaced, resumed), finished."""

    def __init__(self, path: str | Path, kind: str = "render", image_format: str = "png"):
        self.path = Path(path)
        self.kind = kind
        self.image_format = image_format
        self.lock = FolderLock(self.path)

    @property
    def manifest_path(self) -> Path:
        return self.path / MANIFEST

    def check(self) -> None:
        """Every check that creates nothing: a folder that is or can be made, writable, with room."""
        check_output_folder(self.path, "--out")

    def open(self) -> None:
        """Create the folder and take its lock (before it is inspected, so two runs started at
        once cannot both see it empty)."""
        self.check()
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self.lock.acquire()
        except OSError as exc:
            raise UserError(f"cannot be created or locked: {exc.strerror or exc}.", path=self.path) from None

    def close(self) -> None:
        self.lock.release()

    def __enter__(self) -> OutputFolder:
        self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def inspect(self, manifest: Manifest, force: bool = False, resume: bool = False) -> list[str]:
        """Every check of the folder that removes nothing: what a new run (with `force`: one
        replacing a previous run) or a resumed one would find there. Returns the names a
        forced run removes; raises a UserError when the run must not touch the folder."""
        if not self.path.is_dir():
            if resume:
                raise no_run_to_resume(self.path)
            return []
        existing = _entries(self.path)
        if resume:
            previous = Manifest.read(self.path)
            if previous is None:
                raise no_run_to_resume(self.path)
            self._same_run(previous, manifest)
        elif existing and not force:
            shown = ", ".join(existing[:5]) + (", ..." if len(existing) > 5 else "")
            raise UserError(
                f"is not empty (it holds {shown}); choose an empty folder, pass --force to replace a previous "
                "run there (only dodgeshade's own files are removed), or --resume to finish an interrupted one.",
                path=self.path,
            )
        else:
            previous = Manifest.read(self.path) if existing else None  # refuses a manifest it cannot trust
            if previous is not None and previous.kind != self.kind:
                raise UserError(
                    f"holds a {previous.kind} run, not a {self.kind} run; --force replaces only a run of the "
                    "same kind. Choose another folder.",
                    path=self.path,
                )
        self._check_layout(manifest)
        present = present_names(self.path)
        ours = [n for n in present if previous is not None and owns(previous, n) and _regular(self.path / n)]
        clashes = [name for name in present if owns(manifest, name) and name not in ours]
        if clashes:
            which = "the run being resumed did not write it" if resume else "no dodgeshade manifest names it"
            raise UserError(
                f"holds {clashes[0]}"
                + (f" and {len(clashes) - 1} more files" if len(clashes) > 1 else "")
                + f" where this run would write, and {which}; dodgeshade replaces only files a previous "
                "dodgeshade run wrote. Move them away or choose another folder.",
                path=self.path,
            )
        if resume:
            return []
        temporary = [name for name in present if previous is not None and _partial_of(previous, name)]
        return ours + temporary

    def _same_run(self, previous: Manifest, manifest: Manifest) -> None:
        different = [k for k in RESUME_KEYS if previous.get(k) != manifest.get(k)]
        if different or previous.kind != self.kind:
            k = different[0] if different else "kind"
            raise UserError(
                f"holds a different run ({k} was {previous.get(k)!r}, this command's is {manifest.get(k)!r}); "
                "resume with the same command, or render into another folder.",
                path=self.manifest_path,
            )

    def _check_layout(self, manifest: Manifest) -> None:
        """Every folder the run writes into is a folder of OUT's own (not a link to elsewhere,
        not a file), and every file it writes in OUT is nothing yet or a regular file."""
        for sub in subfolders(manifest):
            folder = self.path / sub
            if os.path.lexists(folder) and (folder.is_symlink() or not folder.is_dir()):
                raise UserError(
                    f"holds {sub}, which is {_what(folder)}; a run writes its {sub} only into a folder of its own "
                    "there. Move it away or choose another folder.",
                    path=self.path,
                )
        for name in sorted(top_names(manifest)):
            path = self.path / name
            if os.path.lexists(path) and not _regular(path):
                raise UserError(
                    f"holds {name}, which is {_what(path)}, where this run writes a file of that name. Move it "
                    "away or choose another folder.",
                    path=self.path,
                )

    def start_new(self, manifest: Manifest, force: bool) -> None:
        """An empty folder, or (with force) one whose previous run's own files are removed:
        everything is checked (`inspect`) before the first file goes."""
        for name in self.inspect(manifest, force):
            remove_owned(self.path / name, self.path)
        clear_records(self.path)
        for sub in SUBFOLDERS:
            folder = self.path / sub
            if folder.is_dir() and not folder.is_symlink() and not any(folder.iterdir()):
                folder.rmdir()
        (self.path / "frames").mkdir(exist_ok=True)

    def resume(self, manifest: Manifest) -> dict[int, dict]:
        """Check that the folder holds an earlier attempt at this very run; return the records
        of the frames it finished: a whole record (dodgeshade.runs.records.record_problem), a
        frame file that decodes at the run's size and, with --scene-data, a whole camera line."""
        self.inspect(manifest, resume=True)
        previous = Manifest.read(self.path)
        (self.path / "frames").mkdir(exist_ok=True)
        done = read_records(self.path)
        metrics = self.path / "metrics.jsonl"
        if previous.get("complete") and metrics.is_file():
            done.update(read_frame_lines(metrics))  # a damaged line: its frame is rendered again
        tpf = manifest["ticks_per_frame"]
        done = {i: r for i, r in done.items() if record_problem(r, tpf) is None}
        if manifest.get("scene_data"):
            cameras = self._cameras()
            done = {i: r for i, r in done.items() if "scene" in r or camera_line_whole(cameras.get(i), r)}
        width, height = manifest["size"]
        wanted = set(manifest.frame_range)
        frames, image_format = self.path / "frames", self.image_format
        return {
            i: r
            for i, r in done.items()
            if i in wanted and frame_decodes(frames / frame_name(i, image_format), image_format, width, height)
        }

    def write_manifest(self, manifest: Manifest) -> None:
        manifest.write(self.path)

    def finish(self, records: list[dict], scene_data: bool = False) -> list[str]:
        """The merged metrics, in frame order (and with `scene_data` the cameras, which the
        records carry as "scene" until here), then the partial logs go. Returns the names written."""
        ordered = sorted(records, key=lambda r: r["frame"])
        metrics = [{k: v for k, v in r.items() if k != "scene"} for r in ordered]
        write_text_atomic(self.path / "metrics.jsonl", "".join(json.dumps(r) + "\n" for r in metrics))
        written = ["metrics.jsonl"]
        if scene_data:
            earlier = self._cameras()  # frames a resumed run did not render again
            cameras = [
                {"frame": r["frame"], "tick": r["tick"], **r["scene"]} if "scene" in r else earlier[r["frame"]]
                for r in ordered
                if "scene" in r or r["frame"] in earlier
            ]
            write_text_atomic(self.path / "cameras.jsonl", "".join(json.dumps(c) + "\n" for c in cameras))
            written.append("cameras.jsonl")
        clear_records(self.path)
        return written

    def _cameras(self) -> dict[int, dict]:
        return read_frame_lines(self.path / "cameras.jsonl")  # a damaged line: rendered again on the next resume
