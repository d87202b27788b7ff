"""Checks on the paths a command will write, made before anything is written: a folder or
file that can be created and written, on a disk with room, and never one of the run's own
inputs (paths compared resolved, so that symlinks and `..` do not hide a clash)."""

from __future__ import annotations

import os
from pathlib import Path

from dodgeshade.errors import UserError


def resolved(path: str | Path) -> Path:
    return Path(os.path.realpath(os.path.abspath(os.fspath(path))))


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


def check_output_folder(path: str | Path, what: str) -> None:
    """`path` is a folder, or can be created as one, that this process can write into."""
    path = Path(path)
    if os.path.lexists(path) and not path.is_dir():
        raise UserError(f"exists and is not a folder; {what} must be a folder.", path=path)
    base = _nearest_existing(path)
    if not base.is_dir():
        raise UserError(f"cannot be created: {base} is a file, not a folder ({what}).", path=path)
    _check_writable(base, f"{base} {{reason}}; choose a folder you can write to ({what})", what, path)


def check_output_file(path: str | Path, what: str) -> None:
    """`path` names a file (not a folder) whose folder exists and is writable."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"is a folder; {what} names a file to write.", path=path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        raise UserError(f"cannot be written: its folder {parent} does not exist ({what}).", path=path)
    if not parent.is_dir():
        raise UserError(f"cannot be written: {parent} is not a folder ({what}).", path=path)
    _check_writable(parent, f"its folder {parent} {{reason}} ({what})", what, path)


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


def check_apart(
    inputs: dict[str, str | Path | None],
    outputs: dict[str, str | Path | None],
    folders: dict[str, str | Path | None] | None = None,
) -> None:
    """No output file is an input or another output, and no input lies inside an output folder.
    Keys are the options as the user wrote them ("--record", "CONFIG"), values their paths."""
    ins = {label: resolved(p) for label, p in inputs.items() if p is not None}
    outs = {label: resolved(p) for label, p in outputs.items() if p is not None}
    dirs = {label: resolved(p) for label, p in (folders or {}).items() if p is not None}
    for out_label, out in outs.items():
        for in_label, source in ins.items():
            if _same(out, source):
                raise UserError(
                    f"{out_label} {outputs[out_label]} is the same file as {in_label} {inputs[in_label]}; "
                    "an output never replaces an input. Write it somewhere else."
                )
    labels = list(outs)
    for i, a in enumerate(labels):
        for b in labels[i + 1 :]:
            if _same(outs[a], outs[b]):
                raise UserError(f"{a} and {b} both name {outputs[a]}; give each output its own file.")
    for dir_label, folder in dirs.items():
        for label, path in {**ins, **outs}.items():
            given = inputs.get(label, outputs.get(label))
            if path == folder or folder in path.parents:
                role = "input" if label in ins else "output"
                raise UserError(
                    f"{dir_label} {folders[dir_label]} holds the {role} {label} {given}; a run writes into its "
                    f"{dir_label} folder, so keep its inputs and other outputs elsewhere."
                )
        for other_label, other in dirs.items():
            if other_label != dir_label and (other == folder or folder in other.parents):
                raise UserError(
                    f"{dir_label} {folders[dir_label]} and {other_label} {folders[other_label]} overlap; "
                    "give each its own folder."
                )
