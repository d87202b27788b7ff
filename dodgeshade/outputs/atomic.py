"""Files that appear under their final name only when complete: written under a temporary
name in the same folder, fsynced, renamed, and the folder fsynced, so that a crash or a power
cut leaves either the old file or the whole new one, never a torn or empty one."""

from __future__ import annotations

import os
from pathlib import Path


def partial_name(path: Path) -> Path:
    """The temporary name a file is written under, in the same folder (so rename is atomic)."""
    return path.with_name(f".{path.name}.partial")


def partial_base(name: str) -> str | None:
    """The name a temporary file (`.NAME.partial`, a relative /-separated name) stands for, or
    None if `name` is not one: a killed writer leaves such files, and they are its own."""
    folder, _, file = name.rpartition("/")
    if not (file.startswith(".") and file.endswith(".partial")) or len(file) <= len("..partial"):
        return None
    return f"{folder}/{file[1:-8]}" if folder else file[1:-8]


def sync_folder(folder: str | Path) -> None:
    """Make a rename in `folder` durable (where the system allows opening a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems do not sync folders; the rename is still atomic
    finally:
        os.close(fd)


def _commit(partial: Path, path: Path) -> None:
    os.replace(partial, path)
    sync_folder(path.parent)


class AtomicTextFile:
    """A text file written under a temporary name and renamed into place by `close`."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.partial = partial_name(self.path)
        self.file = open(self.partial, "w", encoding="utf-8", newline="\n")

    def write(self, text: str) -> None:
        self.file.write(text)

    def close(self) -> None:
        try:
            self.file.flush()
            os.fsync(self.file.fileno())
            self.file.close()
            _commit(self.partial, self.path)
        except BaseException:
            self.abandon()
            raise

    def abandon(self) -> None:
        try:
            self.file.close()
        except OSError:
            pass  # a full disk fails the final flush too; the partial file goes either way
        self.partial.unlink(missing_ok=True)


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    path = Path(path)
    partial = partial_name(path)
    try:
        with open(partial, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        _commit(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | Path, text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))
