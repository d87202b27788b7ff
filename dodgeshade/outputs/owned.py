"""A folder that one writer fills with its own files (a diff report, heat maps, a bench or
accuracy table), and the record that says which files those are.

    DIR/.dodgeshade-files.json   {"writer": "diff --report", "files": {"index.html": "<sha256>", ...}}

A writer may use a folder that does not exist, an empty one, or one its own earlier run wrote:
every file there must be named in the record and unchanged since (its sha256), so a user's
file, or one a user edited, is never replaced or deleted; such a folder is refused before the
first effect. The record is written before the files (their sha256s pending) and again after,
so a killed writer's files, and its `.NAME.partial` leftovers, are still known as its own.
Files an earlier run wrote that this one does not are removed at the end (by name and record,
never through a symbolic link), so the folder holds one run's output, not two runs' mixed.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.outputs.atomic import partial_base, write_bytes_atomic
from dodgeshade.outputs.policy import remove_owned

RECORD = ".dodgeshade-files.json"
MAX_RECORD_BYTES = 16 << 20


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _file_sha256(path: Path) -> str | None:
    try:
        with open(path, "rb") as handle:
            return hashlib.file_digest(handle, "sha256").hexdigest()
    except OSError:
        return None


class OwnedFolder:
    """The folder `path` as written by `writer` (say "diff --report": it names the writer in
    messages and in the record); `label` is the option the user gave it as."""

    def __init__(self, path: str | Path, writer: str, names=(), label: str | None = None):
        self.path = Path(path)
        self.writer = writer
        self.names: set[str] = set(names)  # what this run writes (relative, /-separated)
        self.label = label or writer
        self.previous: dict[str, str | None] = {}
        self.written: dict[str, str] = {}

    @property
    def record_path(self) -> Path:
        return self.path / RECORD

    def entries(self) -> dict[str, int]:
        """Every entry under the folder (relative, /-separated) with its lstat mode; the record
        left out; links and what is not a folder are not entered."""
        found: dict[str, int] = {}
        pending = [""]
        while pending:
            prefix = pending.pop()
            try:
                listing = sorted(os.scandir(self.path / prefix) if prefix else os.scandir(self.path), key=str)
            except FileNotFoundError:
                continue
            for entry in listing:
                name = f"{prefix}/{entry.name}" if prefix else entry.name
                if name == RECORD:
                    continue
                mode = entry.stat(follow_symlinks=False).st_mode
                found[name] = mode
                if stat.S_ISDIR(mode):
                    pending.append(name)
        return found

    def read_record(self) -> dict[str, str | None] | None:
        """The files the record names (name -> sha256, None while being written), None without a
        record; a record that is not one is refused (it cannot vouch for anything)."""
        path = self.record_path
        if not os.path.lexists(path):
            return None
        problem = None
        try:
            if not path.is_file() or path.is_symlink():
                raise ValueError("not a regular file")
            if path.stat().st_size > MAX_RECORD_BYTES:
                raise ValueError("too large")
            data = json.loads(path.read_bytes().decode("utf-8"))
            files = data["files"]
            if not isinstance(files, dict) or not all(
                isinstance(k, str) and (v is None or isinstance(v, str)) for k, v in files.items()
            ):
                raise ValueError("its files are not names and sha256s")
            if data.get("writer") != self.writer:
                raise UserError(
                    f"holds the files of `dodgeshade {data.get('writer')}`, not of `dodgeshade {self.writer}`; "
                    f"choose another folder for {self.label}.",
                    path=self.path,
                )
            return files
        except UserError:
            raise
        except (OSError, ValueError, KeyError, TypeError) as exc:
            problem = str(exc) or type(exc).__name__
        raise UserError(
            f"holds {RECORD}, which is not a dodgeshade record ({problem}); dodgeshade cannot tell its own files "
            f"there from yours. Choose another folder for {self.label}.",
            path=self.path,
        )

    def check(self) -> None:
        """Refuse, before anything is written, a folder this writer may not fill: one holding
        anything its record does not vouch for."""
        if not os.path.lexists(self.path):
            return
        entries = self.entries()
        if not entries and not os.path.lexists(self.record_path):
            return
        record = self.read_record()
        if record is None:
            shown = ", ".join(sorted(entries)[:3]) + (", ..." if len(entries) > 3 else "")
            raise UserError(
                f"holds files dodgeshade did not write ({shown}); {self.label} must be a new or empty folder, or "
                f"one an earlier `dodgeshade {self.writer}` wrote. Choose another folder.",
                path=self.path,
            )
        for name, mode in entries.items():
            if stat.S_ISDIR(mode) and any(n.startswith(name + "/") for n in record):
                continue
            base = partial_base(name)
            if base is not None and (base in record or base in self.names) and stat.S_ISREG(mode):
                continue
            why = self._foreign(name, mode, record)
            if why:
                raise UserError(
                    f"holds {name}, which {why}; {self.label} replaces only the files an earlier "
                    f"`dodgeshade {self.writer}` wrote there. Move it away or choose another folder.",
                    path=self.path,
                )
        self.previous = record

    def _foreign(self, name: str, mode: int, record: dict) -> str | None:
        if name not in record:
            return "dodgeshade did not write"
        if not stat.S_ISREG(mode):
            return "is not a regular file dodgeshade wrote"
        expected = record[name]
        if expected is not None and _file_sha256(self.path / name) != expected:
            return "changed since dodgeshade wrote it"
        return None

    def open(self) -> None:
        """Create the folder and record the files about to be written (pending)."""
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._write_record({**self.previous, **{n: None for n in self.names}})
        except OSError as exc:
            raise UserError(f"cannot be written ({exc.strerror or exc}).", path=self.path) from None

    def write(self, name: str, data: bytes | str) -> Path:
        """One file of the folder, written whole (dodgeshade.outputs.atomic); returns its path."""
        if name not in self.names:
            raise ValueError(f"{name!r} was not among the names checked for {self.path}")
        raw = data.encode("utf-8") if isinstance(data, str) else data
        target = self.path / name
        if "/" in name:
            target.parent.mkdir(parents=True, exist_ok=True)
        write_bytes_atomic(target, raw)
        self.written[name] = _sha256(raw)
        return target

    def finish(self) -> None:
        """Remove what an earlier run wrote that this one did not (and killed writers'
        temporary files), then record this run's files."""
        for name in sorted(set(self.previous) - set(self.written), reverse=True):
            remove_owned(self.path / name, self.path)
        for name, mode in self.entries().items():
            base = partial_base(name)
            if base is not None and (base in self.previous or base in self.names) and stat.S_ISREG(mode):
                remove_owned(self.path / name, self.path)
        owned = {*self.previous, *self.names}
        for name, mode in sorted(self.entries().items(), reverse=True):  # inner folders first
            if stat.S_ISDIR(mode) and any(n.startswith(name + "/") for n in owned):
                if not any((self.path / name).iterdir()):
                    (self.path / name).rmdir()
        self._write_record(dict(self.written))

    def _write_record(self, files: dict) -> None:
        text = json.dumps({"writer": self.writer, "files": dict(sorted(files.items()))}, indent=1) + "\n"
        write_bytes_atomic(self.record_path, text.encode("utf-8"))

    def write_all(self, files: dict[str, bytes | str]) -> None:
        """Check, then write `files` (name -> contents) and finish: the whole cycle at once."""
        self.names |= set(files)
        self.check()
        try:
            with self:
                for name, data in files.items():
                    self.write(name, data)
        except OSError as exc:
            raise UserError(f"cannot be written ({exc.strerror or exc}).", path=self.path) from None

    def __enter__(self) -> OwnedFolder:
        self.open()
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.finish()
