"""Files that appear under their final name only when complete (write, then rename)."""

from __future__ import annotations

import os
from pathlib import Path


def partial_name(path: Path) -> Path:
    """The temporary name a file is written under, in the same folder (so rename is atomic)."""
    return path.with_name(f".{path.name}.partial")


class AtomicTextFile:
    """A text file written under a temporary name and renamed into place by `close`."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.partial = partial_name(self.path)
        self.file = open(self.partial, "w", encoding="utf-8", newline="\n")

    def write(self, text: str) -> None:
        self.file.write(text)

    def close(self) -> None:
        self.file.close()
        os.replace(self.partial, self.path)

    def abandon(self) -> None:
        self.file.close()
        self.partial.unlink(missing_ok=True)


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    path = Path(path)
    partial = partial_name(path)
    with open(partial, "wb") as handle:
        handle.write(data)
    os.replace(partial, path)


def write_text_atomic(path: str | Path, text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))
