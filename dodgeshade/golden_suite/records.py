"""The record of a golden folder: `dodgeshade-goldens.json` beside its frames, written by every
update. It lists each golden file dodgeshade wrote or approved there, with the sha256 of its
bytes and who rendered it (platform and driver; none for a golden that was there before and
that a check passed against). Two decisions are taken from it alone:
- which files are dodgeshade's: named as a frame, listed, and unchanged since (prune deletes
  nothing else);
- whose frames a golden holds: an update replaces only its own platform's goldens (or ones of
  no recorded platform), never another's."""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.golden_suite.renders import Identity
from dodgeshade.outputs.atomic import write_text_atomic
from dodgeshade.userfiles import bytes_sha256, regular_file, regular_file_sha256

RECORD_NAME = "dodgeshade-goldens.json"
FORMAT = "dodgeshade-goldens 1"
MAX_RECORD_BYTES = 16 << 20
# The names an update writes: a render's frame, or an approved alternate of one.
FRAME_FILE = re.compile(r"^frame_[0-9]{6,}(\.alt[0-9]+)?\.png$")


@dataclass
class Entry:
    sha256: str  # of the file's bytes, as written or approved
    platform: str | None = None  # who rendered it; None: approved by a passing check, rendered by whom is unknown
    driver: str | None = None
    test: str | None = None  # the check that wrote or approved it

    @property
    def identity(self) -> Identity:
        return Identity(self.platform, self.driver)

    def as_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if v is not None}


@dataclass
class GoldenRecord:
    folder: Path  # the case folder (names are relative to it)
    files: dict[str, Entry] = field(default_factory=dict)
    case: str | None = None
    render: str | None = None  # the render the goldens last written came from (its key, platform aside)

    @property
    def path(self) -> Path:
        return self.folder / RECORD_NAME

    @classmethod
    def read(cls, folder: Path) -> GoldenRecord:
        """The folder's record; an empty one when it has none. A record that is not dodgeshade's
        is refused rather than trusted."""
        path = Path(folder) / RECORD_NAME
        if not os.path.lexists(path):
            return cls(Path(folder))
        if not regular_file(path):
            raise UserError("is not a regular file; a golden folder's record must be one.", path=path)
        try:
            if path.stat().st_size > MAX_RECORD_BYTES:
                raise UserError(f"is larger than {MAX_RECORD_BYTES >> 20} MiB; it is not a golden record.", path=path)
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise UserError(
                f"cannot be read as dodgeshade's golden record ({exc}); fix or delete it.", path=path
            ) from None
        if not isinstance(data, dict) or data.get("format") != FORMAT or not isinstance(data.get("files"), dict):
            raise UserError(f'is not a golden record (no "format": "{FORMAT}" and "files").', path=path)
        files = {}
        for name, entry in data["files"].items():
            if not isinstance(entry, dict) or not isinstance(entry.get("sha256"), str):
                raise UserError(f"has no sha256 for {name!r}; it is not a golden record dodgeshade wrote.", path=path)
            files[name] = Entry(**{k: entry.get(k) for k in Entry.__dataclass_fields__})
        return cls(Path(folder), files, data.get("case"), data.get("render"))

    def name_of(self, path: Path) -> str:
        return Path(path).relative_to(self.folder).as_posix()

    def entry(self, path: Path) -> Entry | None:
        return self.files.get(self.name_of(path))

    def owner(self, path: Path) -> Identity | None:
        """Who rendered the golden `path`, as recorded; None when nothing says (an unrecorded file,
        one changed since it was recorded, or one approved without a known renderer)."""
        entry = self.entry(path)
        if entry is None or entry.platform is None or regular_file_sha256(path) != entry.sha256:
            return None
        return entry.identity

    def owns(self, path: Path) -> bool:
        """dodgeshade wrote or approved `path` and nobody changed it since: its name is a frame's,
        the record lists it, and its bytes are the ones recorded."""
        entry = self.entry(path)
        return (
            bool(FRAME_FILE.match(Path(path).name)) and entry is not None and regular_file_sha256(path) == entry.sha256
        )

    def note(self, path: Path, data: bytes, identity: Identity | None, test: str) -> None:
        who = identity or Identity(None)
        self.files[self.name_of(path)] = Entry(bytes_sha256(data), who.platform, who.driver, test)

    def forget(self, path: Path) -> None:
        self.files.pop(self.name_of(path), None)

    def as_dict(self) -> dict:
        return {
            "format": FORMAT,
            "case": self.case,
            "render": self.render,
            "files": {name: self.files[name].as_dict() for name in sorted(self.files)},
        }

    def write(self) -> None:
        try:
            write_text_atomic(self.path, json.dumps(self.as_dict(), indent=2) + "\n")
        except OSError as exc:
            raise UserError(f"cannot be written ({exc.strerror or exc}).", path=self.path) from None
