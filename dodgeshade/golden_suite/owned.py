"""Folders only the plugin writes (the session report, the results folder): every file written
there is recorded, by name and sha256, in a record beside it (`.dodgeshade-files.json`, and one
`.dodgeshade-files.<worker>.json` per parallel worker, so that workers never share a file).

A folder may be used when it is new, empty, or holds only files its records list, unchanged;
anything else there (a user's file, a file changed since, a symlink) and it is refused before
anything is written. Clearing it removes only the recorded files (never through a symlink), then
the folders left empty."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.golden_suite.records import bytes_sha256, file_bytes_sha256
from dodgeshade.outputs.atomic import write_bytes_atomic

RECORD = ".dodgeshade-files.json"
FORMAT = "dodgeshade-files 1"
MAX_RECORD_BYTES = 16 << 20


def _record_name(worker: str) -> str:
    return f".dodgeshade-files.{worker}.json" if worker else RECORD


def _is_record(name: str) -> bool:
    return name == RECORD or (name.startswith(".dodgeshade-files.") and name.endswith(".json"))


def _walk(folder: Path) -> tuple[list[str], list[str]]:
    """Every file and every folder under `folder` (relative, /-separated), symlinks not followed;
    a symlink or a special file is listed as a file (so that it is never taken for ours)."""
    files, folders = [], []
    for top, dirs, names in os.walk(folder, followlinks=False):
        rel = Path(top).relative_to(folder)
        for name in dirs:
            path = Path(top) / name
            (files if path.is_symlink() else folders).append((rel / name).as_posix())
        files += [(rel / name).as_posix() for name in names]
    return sorted(files), sorted(folders, reverse=True)


class OwnedFolder:
    def __init__(self, path: Path, option: str, worker: str = ""):
        self.path = Path(path)
        self.option = option  # the command-line option that named it, for the errors
        self.worker = worker
        self.files: dict[str, str] = {}  # name -> sha256, what this process wrote

    def _records(self) -> dict[str, str]:
        found: dict[str, str] = {}
        if not self.path.is_dir():
            return found
        for name in sorted(os.listdir(self.path)):
            if not _is_record(name):
                continue
            record = self.path / name
            try:
                if not stat.S_ISREG(os.lstat(record).st_mode) or record.stat().st_size > MAX_RECORD_BYTES:
                    raise ValueError("not a regular file of a record's size")
                data = json.loads(record.read_text(encoding="utf-8"))
                if data.get("format") != FORMAT or not isinstance(data.get("files"), dict):
                    raise ValueError(f'no "format": "{FORMAT}"')
            except (OSError, UnicodeDecodeError, ValueError, AttributeError) as exc:
                raise UserError(
                    f"holds {name}, which is not a record dodgeshade wrote ({exc}); give {self.option} a new or "
                    "empty folder.",
                    path=self.path,
                ) from None
            found.update({k: v for k, v in data["files"].items() if isinstance(v, str)})
        return found

    def strangers(self) -> list[str]:
        """The files in the folder that no record lists with their present bytes."""
        if not self.path.is_dir():
            return []
        recorded = self._records()
        files, _ = _walk(self.path)
        return [
            name
            for name in files
            if not _is_record(name) and (name not in recorded or file_bytes_sha256(self.path / name) != recorded[name])
        ]

    def claim(self) -> None:
        """Refuse the folder unless it is new, empty, or holds only what dodgeshade recorded there."""
        if os.path.lexists(self.path) and (self.path.is_symlink() or not self.path.is_dir()):
            kind = "a symlink" if self.path.is_symlink() else "not a folder"
            raise UserError(f"is {kind}; {self.option} needs a folder of its own.", path=self.path)
        strangers = self.strangers()
        if strangers:
            shown = ", ".join(strangers[:5]) + (f" and {len(strangers) - 5} more" if len(strangers) > 5 else "")
            raise UserError(
                f"holds files dodgeshade did not write there, or that changed since ({shown}); {self.option} writes "
                "only into a new or empty folder, or one holding an earlier session's files and nothing else, so "
                "that no file of yours is replaced. Give it another folder (a session that was interrupted may "
                "leave unrecorded files: look, then delete the folder).",
                path=self.path,
            )
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"cannot be created ({exc.strerror or exc}; {self.option}).", path=self.path) from None

    def clear(self) -> None:
        """Remove an earlier session's files (each still as recorded), its records, and the folders
        left empty. Claim first: what is not recorded stays."""
        recorded = self._records()
        files, folders = _walk(self.path)
        for name in files:
            path = self.path / name
            if not _is_record(name) and name in recorded and file_bytes_sha256(path) == recorded[name]:
                path.unlink()
        for name in folders:
            try:
                (self.path / name).rmdir()  # only when empty
            except OSError:
                pass
        for name in files:
            if _is_record(name) and "/" not in name:
                (self.path / name).unlink()
        self.files = {}

    def write(self, name: str, data: bytes) -> Path:
        """Write `name` (relative, /-separated) atomically and record it."""
        path = self.path / name
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            write_bytes_atomic(path, data)
        except OSError as exc:
            raise UserError(f"cannot be written ({exc.strerror or exc}; {self.option}).", path=path) from None
        self.files[name] = bytes_sha256(data)
        self.save()
        return path

    def save(self) -> None:
        data = {"format": FORMAT, "files": dict(sorted(self.files.items()))}
        try:
            write_bytes_atomic(self.path / _record_name(self.worker), (json.dumps(data, indent=1) + "\n").encode())
        except OSError as exc:
            raise UserError(f"cannot be written ({exc.strerror or exc}; {self.option}).", path=self.path) from None

    def merge_workers(self) -> None:
        """Fold the workers' records into this (the main process's) one."""
        for name in sorted(os.listdir(self.path)) if self.path.is_dir() else []:
            if _is_record(name) and name != RECORD:
                self.files.update(self._read_one(self.path / name))
                (self.path / name).unlink()
        self.save()

    def _read_one(self, path: Path) -> dict[str, str]:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            return {k: v for k, v in data.get("files", {}).items() if isinstance(v, str)}
        except (OSError, UnicodeDecodeError, ValueError, AttributeError):
            return {}


def overlap(a: Path, b: Path) -> str | None:
    """How two folders overlap ("is", "is inside", "holds"), or None: compared resolved."""
    ra, rb = Path(os.path.realpath(a)), Path(os.path.realpath(b))
    if ra == rb:
        return "is"
    if rb in ra.parents:
        return "is inside"
    if ra in rb.parents:
        return "holds"
    return None
