"""The rules every writer follows, checked before its first effect: a path that can be written,
never one of the command's inputs, never a user's file, and deletion only of what the command
owns (docs/reliability.md, "Outputs").

A command names everything it reads and everything it will write, then asks once:

    outputs = Outputs({"CONFIG": config.path, "--inputs": script_path, **asset_paths(config)})
    outputs.file("--record", record, SCRIPT_FILE)   # replaced only if it is an earlier script
    outputs.folder("--save-checkpoints", folder)    # a folder it writes its own named files into
    outputs.owned("--report", report)               # a folder only it writes (an OwnedFolder)
    outputs.check()                                 # the first rule broken, as a UserError

`may_write(path, inputs)` and `may_delete(path, root)` answer the same questions for one path
(None: allowed; else why not), for callers that decide path by path (the pytest plugin).

Paths are compared resolved (symlinks and `..` do not hide a clash; hard links are caught too).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.userfiles import mode_kind

HEAD_BYTES = 4096  # what a FileKind's recogniser is shown of an existing file


def resolved(path: str | Path) -> Path:
    return Path(os.path.realpath(os.path.abspath(os.fspath(path))))


@dataclass(frozen=True)
class FileKind:
    """What an output file is ("an input script"), and how an earlier one is recognised from
    its first HEAD_BYTES bytes: only such a file (or an empty one) is ever replaced."""

    name: str
    recognise: Callable[[bytes], bool]


def _nearest_existing(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if os.path.lexists(candidate):
            return candidate
    return Path("/")


def _check_room(folder: Path, what: str, path: Path) -> None:
    try:
        info = os.statvfs(folder)
    except OSError:
        return
    if info.f_bavail == 0 or (info.f_favail == 0 and info.f_files):
        raise UserError(f"cannot be written: the disk holding {folder} is full; free some space ({what}).", path=path)


def _name_problem(path: Path) -> str | None:
    """Why the system cannot make this name (too long), before anything tries."""
    try:
        limit = os.pathconf(_nearest_existing(path.parent) if str(path.parent) else ".", "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    for part in path.parts:
        if len(os.fsencode(part)) > limit:
            return f"has a name part of {len(os.fsencode(part))} bytes; this file system allows {limit}"
    if len(os.fsencode(os.path.abspath(path))) >= 4096:
        return "is longer than the 4096 bytes a path may have"
    return None


def check_output_folder(path: str | Path, what: str) -> None:
    """`path` is a folder, or can be created as one, that this process can write into."""
    path = Path(path)
    if problem := _name_problem(path):
        raise UserError(f"cannot be used: it {problem} ({what}).", path=_short(path))
    if os.path.lexists(path) and not path.is_dir():
        raise UserError(f"exists and is not a folder; {what} must be a folder.", path=path)
    base = _nearest_existing(path)
    if not base.is_dir():
        what_it_is = "a file, not a folder" if base.is_file() else "not a folder"
        raise UserError(f"cannot be created: {base} is {what_it_is} ({what}).", path=path)
    _check_writable(base, f"{base} {{reason}}; choose a folder you can write to ({what})", what, path)


def check_output_file(path: str | Path, what: str) -> None:
    """`path` names a file (not a folder) whose folder exists and is writable."""
    path = Path(path)
    if problem := _name_problem(path):
        raise UserError(f"cannot be used: it {problem} ({what}).", path=_short(path))
    if path.is_dir():
        raise UserError(f"is a folder; {what} names a file to write.", path=path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        raise UserError(f"cannot be written: its folder {parent} does not exist ({what}).", path=path)
    if not parent.is_dir():
        raise UserError(f"cannot be written: {parent} is not a folder ({what}).", path=path)
    _check_writable(parent, f"its folder {parent} {{reason}} ({what})", what, path)


def _short(path: Path) -> str:
    text = str(path)
    return text if len(text) <= 120 else f"{text[:60]}...{text[-40:]} ({len(text)} characters)"


def _check_writable(folder: Path, problem: str, what: str, path: Path) -> None:
    """`folder` can be written into and has room; else a UserError about `path` that says
    `problem` (with "{reason}" filled in)."""
    if not os.access(folder, os.W_OK | os.X_OK):
        reason = "is on a read-only file system" if _read_only(folder) else "is not writable"
        raise UserError("cannot be written: " + problem.format(reason=reason) + ".", path=path)
    _check_room(folder, what, path)


def _read_only(path: Path) -> bool:
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except OSError:
        return False


def _same(a: Path, b: Path) -> bool:
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)  # hard links, bind mounts
    except OSError:
        return False


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def overlap(a: str | Path, b: str | Path) -> str | None:
    """How two folders overlap ("is", "is inside", "holds"), or None: compared resolved."""
    ra, rb = resolved(a), resolved(b)
    if ra == rb:
        return "is"
    if rb in ra.parents:
        return "is inside"
    if ra in rb.parents:
        return "holds"
    return None


def check_apart(
    inputs: dict[str, str | Path | None],
    outputs: dict[str, str | Path | None],
    folders: dict[str, str | Path | None] | None = None,
) -> None:
    """No output is an input or another output, no output lies inside an input folder, and no
    input lies inside an output folder. Keys are the options as the user wrote them
    ("--record", "CONFIG"), values their paths (None: not given)."""
    ins = {label: resolved(p) for label, p in inputs.items() if p is not None}
    outs = {label: resolved(p) for label, p in outputs.items() if p is not None}
    dirs = {label: resolved(p) for label, p in (folders or {}).items() if p is not None}
    given = {**{k: v for k, v in inputs.items()}, **outputs, **(folders or {})}
    for out_label, out in outs.items():
        for in_label, source in ins.items():
            if _same(out, source):
                raise UserError(
                    f"{out_label} {given[out_label]} is the same file as {in_label} {given[in_label]}; "
                    "an output never replaces an input. Write it somewhere else."
                )
    labels = list(outs)
    for i, a in enumerate(labels):
        for b in labels[i + 1 :]:
            if _same(outs[a], outs[b]):
                raise UserError(f"{a} and {b} both name {given[a]}; give each output its own file.")
    for dir_label, folder in dirs.items():
        for label, path in {**ins, **outs}.items():
            if _inside(path, folder):
                role = "input" if label in ins else "output"
                raise UserError(
                    f"{dir_label} {given[dir_label]} holds the {role} {label} {given[label]}; a run writes into its "
                    f"{dir_label} folder, so keep its inputs and other outputs elsewhere."
                )
        for other_label, other in dirs.items():
            if other_label != dir_label and _inside(other, folder):
                raise UserError(
                    f"{dir_label} {given[dir_label]} and {other_label} {given[other_label]} overlap; "
                    "give each its own folder."
                )
    for in_label, source in ins.items():
        if not source.is_dir():
            continue
        for label, path in {**outs, **dirs}.items():
            if _inside(path, source):
                raise UserError(
                    f"{label} {given[label]} is inside {in_label} {given[in_label]}, a folder this command reads; "
                    "an output never goes among its inputs. Write it somewhere else."
                )


def replace_problem(path: str | Path, kind: FileKind) -> str | None:
    """Why an output file of `kind` may not be written at `path`, or None: nothing is there, an
    empty regular file, or a regular file that `kind` recognises as an earlier one."""
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"cannot be inspected ({exc.strerror})"
    if not stat.S_ISREG(info.st_mode):
        return f"is {mode_kind(info.st_mode)}, not {kind.name} dodgeshade wrote"
    if info.st_size == 0:
        return None
    try:
        with open(path, "rb") as handle:
            head = handle.read(HEAD_BYTES)
    except OSError as exc:
        return f"cannot be read to see what it is ({exc.strerror})"
    if kind.recognise(head):
        return None
    return f"exists and is not {kind.name}"


def may_write(path: str | Path, inputs: dict[str, str | Path | None], kind: FileKind | None = None) -> str | None:
    """None if a command whose inputs are `inputs` may write the file `path` (of `kind`: an
    existing file there must be an earlier one), else why not."""
    try:
        check_apart(inputs, {"the output": path})
    except UserError as exc:
        return str(exc)
    if kind is not None:
        problem = replace_problem(path, kind)
        if problem:
            return f"{path} {problem}; dodgeshade replaces only a file it wrote."
    return None


def may_delete(path: str | Path, root: str | Path) -> str | None:
    """None if `path` may be deleted as a file of the folder `root`: a regular file (never a
    link, never a folder) inside `root`, reached from it without passing a symbolic link.
    Whether the file is the caller's own (by its name and its record) is the caller's to say."""
    root, path = Path(root), Path(path)
    try:
        relative = path.relative_to(root)
    except ValueError:
        return f"{path} is not inside {root}"
    if not relative.parts or ".." in relative.parts:
        return f"{path} is not a file inside {root}"
    step = root
    for part in relative.parts[:-1]:
        step = step / part
        if os.path.islink(step) or not step.is_dir():
            return f"{step} is {'a symbolic link' if os.path.islink(step) else 'not a folder'}"
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return f"{path} does not exist"
    if not stat.S_ISREG(mode):
        return f"{path} is {mode_kind(mode)}"
    return None


def remove_owned(path: str | Path, root: str | Path) -> bool:
    """Delete `path`, a file the caller owns in `root`, if `may_delete` allows; returns whether
    it was deleted (a link, folder or missing file is left alone)."""
    if may_delete(path, root) is not None:
        return False
    try:
        os.unlink(path)
    except FileNotFoundError:
        return False
    return True


class Outputs:
    """Everything one command will write, checked together against its inputs before the
    first effect (`check`)."""

    def __init__(self, inputs: dict[str, str | Path | None]):
        self.inputs = dict(inputs)
        self.files: dict[str, tuple[str | Path, FileKind | None]] = {}
        self.folders: dict[str, str | Path] = {}
        self.owned_folders: dict[str, object] = {}

    def file(self, label: str, path: str | Path | None, kind: FileKind | None) -> Outputs:
        """A file to write (None: the option was not given); `kind` recognises an earlier one."""
        if path is not None:
            self.files[label] = (path, kind)
        return self

    def folder(self, label: str, path: str | Path | None) -> Outputs:
        """A folder to write named files into, beside whatever else it holds."""
        if path is not None:
            self.folders[label] = path
        return self

    def owned(self, label: str, folder) -> Outputs:
        """A folder only this command writes (a dodgeshade.outputs.owned.OwnedFolder)."""
        if folder is not None:
            self.owned_folders[label] = folder
        return self

    def check(self) -> None:
        for label, (path, _) in self.files.items():
            check_output_file(path, label)
        for label, path in self.folders.items():
            check_output_folder(path, label)
        for label, folder in self.owned_folders.items():
            check_output_folder(folder.path, label)
        check_apart(
            self.inputs,
            {label: path for label, (path, _) in self.files.items()},
            {**self.folders, **{label: f.path for label, f in self.owned_folders.items()}},
        )
        for label, (path, kind) in self.files.items():
            problem = replace_problem(path, kind) if kind is not None else None
            if problem:
                raise UserError(
                    f"{problem}; {label} replaces only {kind.name} dodgeshade wrote (or an empty file). Move it "
                    "away or choose another name.",
                    path=path,
                )
        for folder in self.owned_folders.values():
            folder.check()
