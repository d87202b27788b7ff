"""A hash library: one JSON file of the SHA-256s of golden frames' pixels, in place of the PNGs
(on one platform and driver frames are bit-exact, so a hash is a complete golden there).

    {"format": "dodgeshade-hash-library 1",
     "goldens": {"golden/intro": {"frame_000000": [{"sha256": "...", "platform": "osmesa",
                                                    "driver": "llvmpipe (LLVM 15.0.6, 256 bits)"}]}}}

A case is keyed by its golden folder's path relative to the library's folder, so the file means
the same from any current folder or rootdir. Each frame may hold one hash per renderer; a frame
matches when its pixels' hash is any of them."""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.golden_suite.renders import Identity

FORMAT = "dodgeshade-hash-library 1"
MAX_LIBRARY_BYTES = 64 << 20


def pixels_sha256(path: Path) -> str:
    """The SHA-256 of a PNG's decoded 8-bit pixels and their shape (not of its bytes: another
    encoder, or another compression level, gives the same hash)."""
    from dodgeshade.diff.images import decode_png

    pixels = decode_png(Path(path))
    header = "x".join(str(n) for n in pixels.shape).encode("ascii") + b"\n"
    return hashlib.sha256(header + pixels.tobytes()).hexdigest()


def library_key(golden_dir: Path, library: Path) -> str:
    """The case's key: its golden folder relative to the library's folder, /-separated."""
    return Path(os.path.relpath(os.path.abspath(golden_dir), os.path.abspath(Path(library).parent))).as_posix()


@dataclass
class HashCheck:
    """What the library says of a check's frames."""

    matched: list[str] = field(default_factory=list)  # frame names whose hash is in the library
    differ: list[str] = field(default_factory=list)  # recorded, but not this hash
    unknown: list[str] = field(default_factory=list)  # not in the library for this case
    missing: list[str] = field(default_factory=list)  # in the library, not rendered
    notes: list[str] = field(default_factory=list)  # one line per frame that did not match

    @property
    def ok(self) -> bool:
        return bool(self.matched) and not (self.differ or self.unknown or self.missing)


@dataclass
class HashLibrary:
    path: Path
    goldens: dict[str, dict[str, list[dict]]] = field(default_factory=dict)

    @classmethod
    def read(cls, path: Path, *, may_be_missing: bool = False) -> HashLibrary:
        path = Path(path)
        if not os.path.lexists(path):
            if may_be_missing:
                return cls(path)
            raise UserError(
                "no such file; write a hash library first with --dodgeshade-generate-hash-library=FILE.", path=path
            )
        from dodgeshade.userfiles import decode_text, read_user_file

        raw = read_user_file(str(path), MAX_LIBRARY_BYTES, UserError, "a dodgeshade hash library")
        try:
            data = json.loads(decode_text(raw, str(path), UserError))
        except ValueError as exc:
            raise UserError(f"is not JSON ({exc}); it is not a dodgeshade hash library.", path=path) from None
        if not isinstance(data, dict) or data.get("format") != FORMAT or not isinstance(data.get("goldens"), dict):
            raise UserError(
                f'is not a dodgeshade hash library (no "format": "{FORMAT}" and "goldens"); it is left alone.',
                path=path,
            )
        for key, frames in data["goldens"].items():
            good = isinstance(frames, dict) and all(
                isinstance(v, list) and all(isinstance(h, dict) and isinstance(h.get("sha256"), str) for h in v)
                for v in frames.values()
            )
            if not good:
                raise UserError(f"has a malformed entry {key!r}; each frame maps to a list of hashes.", path=path)
        return cls(path, data["goldens"])

    def key(self, golden_dir: Path) -> str:
        return library_key(golden_dir, self.path)

    def check(self, key: str, hashes: dict[str, str], me: Identity) -> HashCheck:
        """Frames (name -> pixel hash) of one check against the library's entries for `key`."""
        recorded = self.goldens.get(key, {})
        out = HashCheck()
        for name, sha in sorted(hashes.items()):
            entries = recorded.get(name)
            if not entries:
                out.unknown.append(name)
                out.notes.append(f"{name}: no hash in the library for {key}")
            elif any(e["sha256"] == sha for e in entries):
                out.matched.append(name)
            else:
                out.differ.append(name)
                mine = [e for e in entries if me.same(Identity.from_dict(e))]
                said = (
                    f"recorded on {me}"
                    if mine
                    else "recorded on " + ", ".join(str(Identity.from_dict(e)) for e in entries) + f", not on {me}"
                )
                out.notes.append(f"{name}: its pixels' hash is not the library's ({said})")
        out.missing = sorted(set(recorded) - set(hashes))
        out.notes += [f"{name}: in the library, but this check rendered no such frame" for name in out.missing]
        return out

    def record(self, key: str, hashes: dict[str, str], me: Identity) -> None:
        """This renderer's hashes of a case's frames: replacing its own earlier ones, keeping
        other renderers', and dropping its own of frames it no longer renders."""
        frames = self.goldens.setdefault(key, {})
        for name in list(frames):
            frames[name] = [e for e in frames[name] if not me.same(Identity.from_dict(e))]
        for name, sha in hashes.items():
            frames.setdefault(name, []).append({"sha256": sha, **me.as_dict()})
        for name in [n for n, entries in frames.items() if not entries]:
            del frames[name]

    def forget(self, keys: list[str]) -> None:
        for key in keys:
            self.goldens.pop(key, None)

    def as_dict(self) -> dict:
        goldens = {
            key: {
                name: sorted(v, key=lambda e: (str(e.get("platform")), str(e.get("driver"))))
                for name, v in sorted(f.items())
            }
            for key, f in sorted(self.goldens.items())
            if f
        }
        return {"format": FORMAT, "goldens": goldens}

    def write(self) -> None:
        from dodgeshade.outputs.atomic import write_text_atomic

        try:
            write_text_atomic(self.path, json.dumps(self.as_dict(), indent=2) + "\n")
        except OSError as exc:
            raise UserError(f"the hash library cannot be written ({exc.strerror or exc}).", path=self.path) from None
