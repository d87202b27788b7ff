"""Reading the files a user names: only regular files, the size cap checked before a byte is
read, text decoded as UTF-8 with the offset of a bad byte, TOML with its nesting bounded."""

from __future__ import annotations

import hashlib
import os
import stat
import tomllib

from dodgeshade.errors import UserError

# Deeper nesting than any dodgeshade file needs; tomllib recurses per level.
MAX_TOML_DEPTH = 32


def mode_kind(mode: int) -> str:
    """What a file of this (l)stat mode is, when it is not a regular file."""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def special_kind(path) -> str:
    """What a path that is not a regular file is ("a named pipe (FIFO)", "a device", ...)."""
    return mode_kind(os.stat(path).st_mode)


def open_user_file(path: str, limit: int, error: type[UserError], what: str):
    """A binary handle on a regular file the user named, of at most `limit` bytes, or a clear
    `error`. Opened without blocking (a FIFO would wait forever) and checked by fstat."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        raise error(f"no such file; give the path of {what}.", path=path) from None
    except IsADirectoryError:
        raise error(f"is a folder; give the path of {what}.", path=path) from None
    except OSError as exc:
        raise error(f"cannot be read: {exc.strerror}.", path=path) from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise error(f"is {mode_kind(info.st_mode)}; give the path of {what} (a regular file).", path=path)
    if info.st_size > limit:
        os.close(fd)
        raise error(f"is {info.st_size} bytes, larger than the {_size(limit)} allowed for {what}.", path=path)
    return os.fdopen(fd, "rb")


def read_user_file(path: str, limit: int, error: type[UserError], what: str) -> bytes:
    """The bytes of a regular file the user named, at most `limit` of them, or a clear `error`
    (opened and checked as `open_user_file` does, before anything is read)."""
    with open_user_file(path, limit, error, what) as handle:
        try:
            raw = handle.read(limit + 1)
        except OSError as exc:
            raise error(f"cannot be read: {exc.strerror}.", path=path) from None
    if len(raw) > limit:  # grew while being read
        raise error(f"is larger than the {_size(limit)} allowed for {what}.", path=path)
    return raw


def _size(limit: int) -> str:
    return f"{limit >> 20} MiB" if limit >= 1 << 20 else f"{limit} bytes"


def decode_text(raw: bytes, path: str, error: type[UserError]) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        bad = raw[exc.start]
        raise error(f"is not UTF-8 text (bad byte 0x{bad:02x} at byte offset {exc.start}).", path=path) from None


def toml_depth(text: str) -> int:
    """The nesting depth of TOML text's arrays and inline tables: brackets and braces outside
    strings and comments (tomllib recurses once per level; dotted keys do not recurse)."""
    depth = deepest = 0
    quote = None
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if quote:
            if c == "\\" and quote == '"':
                i += 2
                continue
            if c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif c == "#":
            while i < n and text[i] != "\n":
                i += 1
            continue
        elif c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth = max(0, depth - 1)
        i += 1
    return deepest


def parse_toml(text: str, path: str, error: type[UserError]) -> dict:
    """TOML text as a dict, refusing nesting deeper than MAX_TOML_DEPTH before parsing."""
    depth = toml_depth(text)
    if depth > MAX_TOML_DEPTH:
        raise error(f"nests tables or arrays {depth} deep; at most {MAX_TOML_DEPTH} levels are allowed.", path=path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"is not valid TOML: {exc}.", path=path) from None
    except RecursionError:
        raise error(f"nests too deeply to parse; at most {MAX_TOML_DEPTH} levels are allowed.", path=path) from None


def bytes_sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def file_sha256(path) -> str:
    """The sha256 of a file's bytes (an input script's identity in manifests and checkpoints)."""
    with open(path, "rb") as handle:
        return hashlib.file_digest(handle, "sha256").hexdigest()


def regular_file(path) -> bool:
    """A regular file, not reached through a symlink at its last step."""
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def regular_file_sha256(path) -> str | None:
    """The sha256 of a regular file's bytes, None for anything else (a link, a folder, a missing or
    unreadable file): how dodgeshade tells a file it wrote, unchanged, from anything else."""
    if not regular_file(path):
        return None
    try:
        return file_sha256(path)
    except OSError:
        return None
