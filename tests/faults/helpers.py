"""What the fault modules share: the command line in a child process, the shape of a clean
error, small scenes, and file systems that are full or read-only (tmpfs, mounted as root)."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "configs" / "tiny.toml"
FAST = ("--frames", "0:3", "--size", "48x36")


def run_cli(*args, timeout=180, **kwargs):
    """conftest's run_cli, with more time: fault cases fill disks and wait on locks."""
    import conftest

    return conftest.run_cli(*args, timeout=timeout, **kwargs)


def start_cli(*args, cwd=ROOT, **kwargs) -> subprocess.Popen:
    from processes import default_sigint

    return subprocess.Popen(
        [sys.executable, "-m", "dodgeshade", *map(str, args)],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=default_sigint,
        **kwargs,
    )


def assert_clean_error(result, *fragments, code=2):
    """conftest's: exit `code`, one paragraph starting "error: " (after any progress lines),
    no traceback, naming every fragment."""
    import conftest

    conftest.assert_clean_error(result, *fragments, code=code)


def copy_config(folder: Path, extra: str = "", name: str = "scene.toml") -> Path:
    """tiny.toml copied into `folder` (its assets are found among the packaged ones)."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(TINY.read_text() + extra)
    return path


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under `folder` (relative name -> bytes), the lock file left out."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != ".dodgeshade.lock"
    }


@contextlib.contextmanager
def tmpfs(size: str = "1m", read_only: bool = False):
    """A small tmpfs mounted for the test (root only), unmounted after."""
    from conftest import require_system

    require_system(os.geteuid() == 0, "root, to mount a tmpfs", "mount (and running as root)")
    point = Path(tempfile.mkdtemp(prefix="dodgeshade-tmpfs-"))
    options = f"size={size}" + (",ro" if read_only else "")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(point)], capture_output=True, text=True)
    if done.returncode != 0:
        point.rmdir()
        require_system(False, f"a tmpfs mount ({done.stderr.strip()})", "mount")
    try:
        yield point
    finally:
        subprocess.run(["umount", "-l", str(point)], check=False)
        point.rmdir()


def fill(folder: Path) -> None:
    """Fill the file system holding `folder` to the last byte."""
    with open(folder / "filler", "wb") as handle:
        with contextlib.suppress(OSError):
            while True:
                handle.write(b"\0" * 65536)
                handle.flush()
    with contextlib.suppress(OSError):
        with open(folder / "filler2", "wb") as handle:
            while True:
                handle.write(b"\0")
                handle.flush()
