"""What each job of scripts/dev needs, and what scripts/bootstrap.sh does about what is missing.

    python3 scripts/bootstrap_plan.py run|quick|test     (scripts/bootstrap.sh runs it)

prints one action a line, for the bootstrap to carry out in order:

    install PKG...      Debian packages to install (only as root, with apt-get)
    warn MESSAGE        something missing that the job can do without (tests that need it skip,
                        or fail under CI=true, naming the package)
    stop MESSAGE        something missing that the job cannot do without: exit 1
    pip EXTRA           install dodgeshade editable into .venv with this extra
    stamp EXTRAS        then write these extras (those installed) into .venv's stamp

The jobs (README, "Install"):
    run    render the default scene with a preview: a GL library (OSMesa or EGL), the base
           package and the preview extra. No browser, no X display, no test tools.
    quick  the fast loop (tests not marked slow or x11): a GL library and the test extra. The
           tests that need chromium, Xvfb or xdotool are all slow or x11, so quick needs none.
    test   the whole suite: a GL library, chromium, Xvfb, xdotool and the test extra.

Standard library only: it runs before .venv exists. `plan` is pure; what it is told about the
machine (`present`, `root`, `apt`, the stamp) is injected, so tests can give it any machine.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Need:
    packages: tuple[str, ...]  # the Debian packages that bring it
    what: str  # what it is for, in a message
    required: bool  # whether the job stops without it


NEEDS = {
    "gl": Need(("libosmesa6",), "a GL library (OSMesa, or EGL) to render with", True),
    "chromium": Need(("chromium",), "chromium, for the diff report's screenshot and the preview test", False),
    "xvfb": Need(("xvfb",), "Xvfb, the virtual display of the play window's tests", False),
    "xdotool": Need(("xdotool",), "xdotool, which types into the play window in its tests", False),
}
JOBS = {
    "run": (("gl",), "preview"),
    "quick": (("gl",), "test"),
    "test": (("gl", "chromium", "xvfb", "xdotool"), "test"),
}
# What each extra brings along (pyproject.toml): an installed "test" covers "preview".
COVERS = {"test": {"test", "preview", "dask", "bench"}, "preview": {"preview"}}


def plan(
    job: str, present, root: bool, apt: bool, installed: set[str] | None, needs=NEEDS, jobs=JOBS
) -> list[tuple[str, str]]:
    """The bootstrap's actions for `job`. `present(name)` says whether a need is met here;
    `installed` is the set of extras .venv was installed with, still current (None: none)."""
    if job not in jobs:
        return [("stop", f"unknown job {job!r}; the jobs are {', '.join(jobs)}")]
    wanted, extra = jobs[job]
    missing = [name for name in wanted if not present(name)]
    actions = []
    if missing and root and apt:
        packages = [p for name in missing for p in needs[name].packages]
        actions.append(("install", " ".join(packages)))
    else:
        for name in missing:
            need = needs[name]
            how = f"apt-get install {' '.join(need.packages)}"
            why = "this user cannot install Debian packages" if not root else "apt-get is not here"
            if need.required:
                actions.append(("stop", f"{job} needs {need.what}, which is missing; {why}: run `{how}` as root."))
            else:
                actions.append(("warn", f"{need.what} is missing ({why}: `{how}` as root); {job} goes on without it."))
    if not any(verb == "stop" for verb, _ in actions):
        covered = set().union(*(COVERS.get(e, {e}) for e in installed)) if installed is not None else set()
        if extra not in covered:
            actions.append(("pip", extra))
            actions.append(("stamp", " ".join(sorted((installed or set()) | {extra}))))
    return actions


def gl_library_loads() -> bool:
    """OSMesa's or EGL's library loads (the platforms dodgeshade renders on)."""
    for name, soname in (("OSMesa", "libOSMesa.so.8"), ("EGL", "libEGL.so.1")):
        try:
            ctypes.CDLL(ctypes.util.find_library(name) or soname)
            return True
        except OSError:
            continue
    return False


PROGRAMS = {
    "chromium": ("chromium", "chromium-browser"),
    "xvfb": ("Xvfb",),
    "xdotool": ("xdotool",),
}  # as the tests look


def present_here(name: str) -> bool:
    if name == "gl":
        return gl_library_loads()
    return any(shutil.which(program) for program in PROGRAMS[name])


STAMP = Path(".venv") / ".dodgeshade-installed"  # the extras installed, one a line


def installed_extras(stamp: Path = STAMP, project: Path = Path("pyproject.toml")) -> set[str] | None:
    """The extras .venv holds, or None when it holds none or the project changed since."""
    try:
        if stamp.stat().st_mtime < project.stat().st_mtime:
            return None
        # an empty stamp is the earlier bootstrap's, which installed the test extra every time
        return set(stamp.read_text().split()) or {"test"}
    except OSError:
        return None


def main(argv: list[str]) -> int:
    job = argv[0] if argv else "test"
    actions = plan(job, present_here, os.geteuid() == 0, shutil.which("apt-get") is not None, installed_extras())
    for verb, text in actions:
        print(f"{verb} {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
