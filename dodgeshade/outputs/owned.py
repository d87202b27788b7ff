"""A folder that one writer fills with its own files (a diff report, heat maps, a bench or
accuracy table, the pytest plugin's report and results), and the records that say which files
those are:

    DIR/.dodgeshade-files.json           {"format": "dodgeshade-files 2", "writer": "dodgeshade diff --report",
                                          "files": {"index.html": "<sha256>", "report.json": null}}
    DIR/.dodgeshade-files.<worker>.json  the same, of one parallel pytest worker (workers share no file)

A writer may use a folder that does not exist, an empty one, or one its own earlier runs wrote:
every entry there must be a file a record names, unchanged since (its sha256; null while it is
being written), a folder holding such files, or a killed writer's `.NAME.partial`. Anything else
(a user's file or folder, a file changed since, a symbolic link, another writer's record) and the
folder is refused before the first effect. Deletion takes only a file a record names, still
unchanged, reached without passing a symbolic link (policy.remove_owned), then the folders that
held such files, once empty.

Two ways to fill one:
- a run that knows its names (check, open, write..., finish; or write_all): the record lists them
  before the first is written, and the earlier run's files it did not write again go at the end,
  so the folder holds one run's output, never two runs' mixed;
- a session that writes as it goes (the pytest plugin: claim, clear, write..., merge_workers): an
  earlier session's files go first, and each file is recorded as soon as it is whole.

Records of earlier versions are read: {"writer": W, "files": ...} (W a command without the
"dodgeshade " in front) and {"format": "dodgeshade-files 1", "files": ...} (the plugin's, for
either of its folders).
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.outputs.atomic import partial_base, write_bytes_atomic
from dodgeshade.outputs.policy import remove_owned
from dodgeshade.userfiles import bytes_sha256, regular_file_sha256

RECORD = ".dodgeshade-files.json"
FORMAT = "dodgeshade-files 2"
PLUGIN_FORMAT_1 = "dodgeshade-files 1"  # the plugin's records before format 2: no writer named
PLUGIN = "pytest "  # how the plugin's writers begin ("pytest --dodgeshade-report")
MAX_RECORD_BYTES = 16 << 20


def record_name(worker: str) -> str:
    return f".dodgeshade-files.{worker}.json" if worker else RECORD


def is_record(name: str) -> bool:
    """A record's name (relative, /-separated): records lie at the top of the folder only."""
    return name == RECORD or ("/" not in name and name.startswith(".dodgeshade-files.") and name.endswith(".json"))


def _writer_of(data: dict) -> str | None:
    """The command a record says wrote the folder (None: the plugin, before format 2)."""
    form = data.get("format")
    if form == PLUGIN_FORMAT_1:
        return None
    writer = data.get("writer")
    if form not in (FORMAT, None) or not isinstance(writer, str):
        raise ValueError(f'no "format": "{FORMAT}" and "writer"')
    return writer if form == FORMAT else f"dodgeshade {writer}"


def _files_of(data: dict) -> dict[str, str | None]:
    files = data.get("files")
    if not isinstance(files, dict) or not all(
        isinstance(k, str) and (v is None or isinstance(v, str)) for k, v in files.items()
    ):
        raise ValueError("its files are not names and sha256s")
    return files


class OwnedFolder:
    """The folder `path` as `writer` (the command, as a user would type it) fills it; `names` are
    the files this run will write (relative, /-separated), `label` the option the user named the
    folder with, `worker` a parallel worker's id (its own record)."""

    def __init__(self, path: str | Path, writer: str, names=(), label: str | None = None, worker: str = ""):
        self.path = Path(path)
        self.writer = writer
        self.names: set[str] = set(names)
        self.label = label or writer
        self.worker = worker
        self.previous: dict[str, str | None] = {}  # what the records named when checked
        self.written: dict[str, str] = {}  # what this process wrote: name -> sha256

    @classmethod
    def session(cls, path: str | Path, option: str, worker: str = "") -> OwnedFolder:
        """A folder of the pytest plugin's (`option`: --dodgeshade-report or --dodgeshade-results)."""
        return cls(path, PLUGIN + option, label=option, worker=worker)

    @property
    def record_path(self) -> Path:
        return self.path / record_name(self.worker)

    # --- reading ---------------------------------------------------------------------------

    def entries(self) -> dict[str, int]:
        """Every entry under the folder (relative, /-separated) with its lstat mode, the main
        record left out; links are not followed."""
        found: dict[str, int] = {}
        pending = [""]
        while pending:
            prefix = pending.pop()
            try:
                listing = sorted(os.scandir(self.path / prefix), key=lambda entry: entry.name)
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

    def record_names(self) -> list[str]:
        """The records at the top of the folder: the main one first, then the workers'."""
        try:
            names = sorted(n for n in os.listdir(self.path) if is_record(n))
        except (FileNotFoundError, NotADirectoryError):
            return []
        return sorted(names, key=lambda n: n != RECORD)

    def read_record(self, name: str = RECORD) -> dict[str, str | None]:
        """The files one record names (name -> sha256, None while being written); a record that
        is not one, or another writer's, is refused (it cannot vouch for anything here)."""
        path = self.path / name
        try:
            info = os.lstat(path)
            if not stat.S_ISREG(info.st_mode):
                raise ValueError("not a regular file")
            if info.st_size > MAX_RECORD_BYTES:
                raise ValueError("too large")
            data = json.loads(path.read_bytes().decode("utf-8"))
            if not isinstance(data, dict):
                raise ValueError("not a JSON object")
            files, writer = _files_of(data), _writer_of(data)
        except (OSError, ValueError) as exc:
            problem = (exc.strerror if isinstance(exc, OSError) else None) or str(exc) or type(exc).__name__
            raise UserError(
                f"holds {name}, which is not a record dodgeshade wrote ({problem}); "
                f"dodgeshade cannot tell its own files there from yours. Choose another folder for {self.label}.",
                path=self.path,
            ) from None
        if writer != self.writer and not (writer is None and self.writer.startswith(PLUGIN)):
            whose = f"`{writer}`" if writer else "the pytest plugin"
            raise UserError(
                f"holds the files of {whose} ({name}), not of `{self.writer}`; choose another folder for {self.label}.",
                path=self.path,
            )
        return files

    def records(self) -> dict[str, str | None]:
        """The files every record in the folder names."""
        found: dict[str, str | None] = {}
        for name in self.record_names():
            found.update(self.read_record(name))
        return found

    def _ours(self, name: str, mode: int, record: dict[str, str | None]) -> bool:
        if stat.S_ISDIR(mode):
            return any(n.startswith(name + "/") for n in record)
        if not stat.S_ISREG(mode):
            return False
        base = partial_base(name)
        if is_record(name) or (base is not None and (base in record or base in self.names or is_record(base))):
            return True
        return name in record and (record[name] is None or regular_file_sha256(self.path / name) == record[name])

    # --- before the first effect ------------------------------------------------------------

    def check(self) -> None:
        """Refuse, before anything is written, a folder this writer may not fill: one holding
        anything its records do not vouch for."""
        self.previous = {}
        if not os.path.lexists(self.path):
            return
        if os.path.islink(self.path) or not self.path.is_dir():
            kind = "a symbolic link" if os.path.islink(self.path) else "not a folder"
            raise UserError(f"is {kind}; {self.label} needs a folder of its own.", path=self.path)
        record = self.records()
        strangers = [name for name, mode in self.entries().items() if not self._ours(name, mode, record)]
        if strangers:
            shown = ", ".join(strangers[:5]) + (f" and {len(strangers) - 5} more" if len(strangers) > 5 else "")
            raise UserError(
                f"holds files dodgeshade did not write there, or that changed since ({shown}); {self.label} writes "
                f"only into a new or empty folder, or one holding what an earlier `{self.writer}` wrote and nothing "
                "else, so that no file of yours is replaced. Move them away or choose another folder.",
                path=self.path,
            )
        self.previous = record

    def claim(self) -> None:
        """Check, then create the folder (a session's, before it writes as it goes)."""
        self.check()
        self._mkdir()

    def _mkdir(self) -> None:
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"cannot be created ({exc.strerror or exc}; {self.label}).", path=self.path) from None

    # --- writing ----------------------------------------------------------------------------

    def open(self) -> None:
        """Create the folder and record the files about to be written (pending)."""
        self._mkdir()
        self.save()

    def write(self, name: str, data: bytes | str) -> Path:
        """One file of the folder (relative, /-separated), written whole (outputs.atomic) and
        recorded at once; returns its path."""
        raw = data.encode("utf-8") if isinstance(data, str) else data
        target = self.path / name
        if name not in self.names and name not in self.written:
            self.names.add(name)  # recorded before it exists: a killed writer's file is still known
            self.save()
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            write_bytes_atomic(target, raw)
        except OSError as exc:
            raise UserError(f"cannot be written ({exc.strerror or exc}; {self.label}).", path=target) from None
        self.written[name] = bytes_sha256(raw)
        self.save()
        return target

    def save(self) -> None:
        """This process's record: what it wrote, and until `finish` what the earlier run left and
        what this one is about to write."""
        files = {**self.previous, **{n: None for n in self.names - set(self.written)}, **self.written}
        text = json.dumps({"format": FORMAT, "writer": self.writer, "files": dict(sorted(files.items()))}, indent=1)
        try:
            write_bytes_atomic(self.record_path, (text + "\n").encode("utf-8"))
        except OSError as exc:
            raise UserError(f"cannot be written ({exc.strerror or exc}; {self.label}).", path=self.path) from None

    # --- removing ---------------------------------------------------------------------------

    def _remove(self, files: dict[str, str | None]) -> None:
        """Remove the files named (each only if still as recorded), killed writers' temporary
        files of owned names, then the owned folders left empty."""
        for name in sorted(files, reverse=True):
            expected = files[name]
            if expected is None or regular_file_sha256(self.path / name) == expected:
                remove_owned(self.path / name, self.path)
        owned = {*files, *self.previous, *self.names}
        entries = self.entries()
        for name, mode in entries.items():
            base = partial_base(name)
            if base is not None and (base in owned or is_record(base)) and stat.S_ISREG(mode):
                remove_owned(self.path / name, self.path)
        for name, mode in sorted(entries.items(), reverse=True):  # inner folders first
            if stat.S_ISDIR(mode) and any(n.startswith(name + "/") for n in owned):
                try:
                    (self.path / name).rmdir()  # only when empty
                except OSError:
                    pass

    def finish(self) -> None:
        """Remove what the earlier run wrote that this one did not, then record this run's files."""
        self._remove({n: v for n, v in self.previous.items() if n not in self.written})
        self.previous, self.names = {}, set(self.written)
        self.save()

    def clear(self) -> None:
        """Remove an earlier session's files (each still as recorded) and its records. Claim
        first: what no record vouches for stays."""
        self.previous = self.records()
        self._remove(self.previous)
        for name in self.record_names():
            remove_owned(self.path / name, self.path)
        self.previous, self.written = {}, {}

    def merge_workers(self) -> None:
        """Fold the workers' records into this (the main process's) one."""
        for name in self.record_names():
            if name != RECORD:
                files = self.read_record(name)
                self.written.update({k: v for k, v in files.items() if v is not None})
                self.names |= {k for k, v in files.items() if v is None}  # a killed worker's file, if any
                remove_owned(self.path / name, self.path)
        self.save()

    # --- the whole cycle --------------------------------------------------------------------

    def write_all(self, files: dict[str, bytes | str]) -> None:
        """Check, then write `files` (name -> contents) and finish."""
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
