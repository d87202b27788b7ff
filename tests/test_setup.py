"""Set-up that needs only what the job needs: scripts/bootstrap_plan.py decides what each job of
scripts/dev needs and what to do about what is missing (any machine, injected), and
scripts/bootstrap.sh carries the decision out; `scripts/dev run` times the render, not the
bootstrap."""

import ast
import importlib.util
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT, SLOW_MODULES, SLOW_TESTS, X11_MODULES

spec = importlib.util.spec_from_file_location("bootstrap_plan", ROOT / "scripts" / "bootstrap_plan.py")
bp = importlib.util.module_from_spec(spec)
sys.modules["bootstrap_plan"] = bp
spec.loader.exec_module(bp)

EVERYTHING = {"gl", "chromium", "xvfb", "xdotool"}


def machine(*present):
    return lambda name: name in present


def verbs(actions):
    return [verb for verb, _ in actions]


@pytest.mark.parametrize("root", [False, True])
def test_run_needs_no_browser_display_or_test_tools(root):
    """A machine with the GL library and nothing else: run installs nothing, warns of nothing,
    and installs the preview extra only."""
    assert bp.plan("run", machine("gl"), root=root, apt=True, installed=None) == [
        ("pip", "preview"),
        ("stamp", "preview"),
    ]


def test_run_without_the_gl_library_installs_only_it_as_root():
    assert bp.plan("run", machine(), root=True, apt=True, installed=None)[0] == ("install", "libosmesa6")


@pytest.mark.parametrize("root, apt", [(False, True), (True, False)])
def test_run_without_the_gl_library_and_no_way_to_install_it_stops_saying_what_to_do(root, apt):
    actions = bp.plan("run", machine("chromium", "xvfb", "xdotool"), root=root, apt=apt, installed=None)
    assert verbs(actions) == ["stop"]
    text = actions[0][1]
    assert "run needs a GL library" in text and "`apt-get install libosmesa6` as root" in text
    assert ("cannot install Debian packages" if not root else "apt-get is not here") in text


def test_test_without_root_warns_of_each_missing_program_and_goes_on():
    actions = bp.plan("test", machine("gl"), root=False, apt=True, installed=None)
    assert verbs(actions) == ["warn", "warn", "warn", "pip", "stamp"]
    for (_, text), package in zip(actions, ("chromium", "xvfb", "xdotool")):
        assert f"`apt-get install {package}` as root" in text and "test goes on without it" in text
    assert actions[3] == ("pip", "test")


def test_test_as_root_installs_what_is_missing_and_only_that():
    assert bp.plan("test", machine("gl", "xvfb"), root=True, apt=True, installed=None)[0] == (
        "install",
        "chromium xdotool",
    )
    assert verbs(bp.plan("test", machine(*EVERYTHING), root=True, apt=True, installed=None)) == ["pip", "stamp"]


def test_quick_needs_the_gl_library_and_the_test_extra_only():
    assert bp.plan("quick", machine("gl"), root=False, apt=False, installed=None) == [
        ("pip", "test"),
        ("stamp", "test"),
    ]
    assert verbs(bp.plan("quick", machine(), root=False, apt=False, installed=None)) == ["stop"]


@pytest.mark.parametrize(
    "job, installed, expected",
    [
        ("run", {"preview"}, []),
        ("run", {"test"}, []),  # the test extra brings the preview extra
        ("test", {"test"}, []),
        ("test", {"preview"}, [("pip", "test"), ("stamp", "preview test")]),
        ("quick", set(), [("pip", "test"), ("stamp", "test")]),
    ],
)
def test_an_extra_already_installed_is_not_installed_again(job, installed, expected):
    assert bp.plan(job, machine(*EVERYTHING), root=False, apt=False, installed=installed) == expected


def test_the_needs_and_jobs_tables_are_injected_too():
    needs = {"gpu": bp.Need(("nvidia-driver",), "a GPU", True), "font": bp.Need(("fonts-x",), "a font", False)}
    jobs = {"draw": (("gpu", "font"), "preview")}
    actions = bp.plan("draw", machine(), root=False, apt=True, installed=None, needs=needs, jobs=jobs)
    assert verbs(actions) == ["stop", "warn"]
    assert bp.plan("draw", machine(), root=True, apt=True, installed=None, needs=needs, jobs=jobs)[0] == (
        "install",
        "nvidia-driver fonts-x",
    )
    assert verbs(bp.plan("run", machine(), False, False, None, needs=needs, jobs=jobs)) == ["stop"]  # unknown job


def test_the_stamp_names_the_extras_and_goes_stale_with_the_project(tmp_path):
    stamp, project = tmp_path / "stamp", tmp_path / "pyproject.toml"
    project.write_text("")
    assert bp.installed_extras(stamp, project) is None  # no stamp
    stamp.write_text("preview\ntest\n")
    os.utime(project, (time.time() - 60, time.time() - 60))
    assert bp.installed_extras(stamp, project) == {"preview", "test"}
    stamp.write_text("")
    assert bp.installed_extras(stamp, project) == {"test"}  # the earlier bootstrap's empty stamp
    os.utime(project, (time.time() + 60, time.time() + 60))
    assert bp.installed_extras(stamp, project) is None  # the requirements changed since


def test_the_checks_find_what_the_tests_look_for():
    """The bootstrap and the tests agree on what 'present' is: the program names the tests look
    up, and the GL library as the platforms load it."""
    assert bp.PROGRAMS == {"chromium": ("chromium", "chromium-browser"), "xvfb": ("Xvfb",), "xdotool": ("xdotool",)}
    from dodgeshade.render.platform import library_loads

    assert bp.gl_library_loads() == (library_loads("osmesa") is None or library_loads("egl") is None)


def test_every_test_that_needs_a_browser_or_a_display_is_left_out_of_the_fast_loop():
    """What makes `scripts/dev quick` need only the GL library: each function that requires
    chromium, Xvfb or xdotool is in a slow or x11 module, or is a slow test itself."""
    found = []
    for path in sorted((ROOT / "tests").rglob("test_*.py")):
        if path.name == "test_no_silent_skips.py":  # calls require_system to test it
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.FunctionDef):
                continue
            calls = [
                c for c in ast.walk(node) if isinstance(c, ast.Call) and getattr(c.func, "id", "") == "require_system"
            ]
            packages = {a.value for c in calls for a in c.args if isinstance(a, ast.Constant)}
            if packages & {"chromium", "xvfb", "xdotool"}:
                found.append((path.stem, node.name))
    assert len(found) >= 3
    for module, name in found:
        assert module in SLOW_MODULES | X11_MODULES or f"{module}::{name}" in SLOW_TESTS, (module, name)


def fake_tree(tmp_path, plan_lines: str) -> tuple[Path, Path]:
    """A checkout holding the real bootstrap.sh, a plan that prints `plan_lines`, and fakes of
    apt-get and of .venv's python that log their arguments."""
    tree, bin_dir, log = tmp_path / "tree", tmp_path / "bin", tmp_path / "log"
    (tree / "scripts").mkdir(parents=True)
    shutil.copy(ROOT / "scripts" / "bootstrap.sh", tree / "scripts" / "bootstrap.sh")
    (tree / "scripts" / "bootstrap_plan.py").write_text(f"print({plan_lines!r}, end='')\n")
    bin_dir.mkdir()
    for name in ("apt-get",):
        (bin_dir / name).write_text(f'#!/bin/sh\necho "{name} $*" >> {log}\n')
        (bin_dir / name).chmod(0o755)
    (tree / ".venv" / "bin").mkdir(parents=True)
    (tree / ".venv" / "bin" / "python").write_text(f'#!/bin/sh\necho "venv-python $*" >> {log}\n')
    (tree / ".venv" / "bin" / "python").chmod(0o755)
    return tree, log


def bootstrap(tree, tmp_path, job="run"):
    env = dict(os.environ, PATH=f"{tmp_path / 'bin'}:{os.environ['PATH']}", PYTHON=sys.executable)
    return subprocess.run(
        ["bash", str(tree / "scripts" / "bootstrap.sh"), job], capture_output=True, text=True, env=env, timeout=60
    )


def test_bootstrap_carries_out_the_plan_in_order(tmp_path):
    tree, log = fake_tree(tmp_path, "install libosmesa6\nwarn chromium is missing\npip preview\nstamp preview\n")
    done = bootstrap(tree, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "bootstrap: chromium is missing" in done.stderr
    assert log.read_text().splitlines() == [
        "apt-get update -qq",
        "apt-get install -y -qq --no-install-recommends libosmesa6",
        "venv-python -m pip install --quiet --upgrade pip",
        "venv-python -m pip install --quiet -e .[preview]",
    ]
    assert (tree / ".venv" / ".dodgeshade-installed").read_text() == "preview\n"


def test_bootstrap_stops_before_touching_anything_when_the_plan_says_stop(tmp_path):
    tree, log = fake_tree(tmp_path, "stop run needs a GL library\npip preview\nstamp preview\n")
    done = bootstrap(tree, tmp_path)
    assert done.returncode == 1 and "bootstrap: run needs a GL library" in done.stderr
    assert not log.exists() and not (tree / ".venv" / ".dodgeshade-installed").exists()


def test_bootstrap_with_nothing_to_do_does_nothing(tmp_path):
    tree, log = fake_tree(tmp_path, "")
    done = bootstrap(tree, tmp_path)
    assert done.returncode == 0 and done.stdout == "" and done.stderr == "" and not log.exists()


def test_the_real_plan_here_runs_and_says_nothing_to_stop_for():
    """This machine has the GL library (the GL tests need it): no job stops here."""
    for job in ("run", "quick", "test"):
        done = subprocess.run(
            [sys.executable, "scripts/bootstrap_plan.py", job], cwd=ROOT, capture_output=True, text=True, timeout=60
        )
        assert done.returncode == 0 and "stop" not in verbs(line.split(" ", 1) for line in done.stdout.splitlines())


def test_dev_run_times_the_render_from_its_own_start_not_the_bootstraps(tmp_path):
    """scripts/dev run with a bootstrap that takes 4 s: the summary's wall time (from the
    render process's start) leaves those 4 s out."""
    tree = tmp_path / "tree"
    (tree / "scripts").mkdir(parents=True)
    shutil.copy(ROOT / "scripts" / "dev", tree / "scripts" / "dev")
    (tree / "scripts" / "bootstrap.sh").write_text("#!/bin/sh\nsleep 4\n")
    (tree / "scripts" / "bootstrap.sh").chmod(0o755)
    (tree / ".venv").symlink_to(ROOT / ".venv")
    (tree / "configs").symlink_to(ROOT / "configs")
    started = time.monotonic()
    done = subprocess.run(
        ["bash", str(tree / "scripts" / "dev"), "run", "--frames", "0:1", "--size", "64x48"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    elapsed = time.monotonic() - started
    assert done.returncode == 0, done.stderr
    summary = (done.stdout + done.stderr).split(" s wall from process start")[0].rsplit("\n", 1)[-1]
    assert float(summary) < elapsed - 2.0, (summary, elapsed)
    assert (tree / "out" / "default" / "frames" / "frame_000000.png").is_file()


def test_the_quick_starts_recordings_are_ignored_by_git_and_the_goldens_are_not():
    """The README's quick start records take.inputs (and play's mine.inputs) in the checkout's root."""
    names = ["take.inputs", "mine.inputs", "tests/golden/inputs/default.inputs", "tests/golden/hashes/x.inputs"]
    done = subprocess.run(["git", "check-ignore", *names], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.stdout.split() == ["take.inputs", "mine.inputs"], done.stderr


def test_the_readmes_table_of_jobs_is_the_plans():
    rows = {}
    for line in (ROOT / "README.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 3 and cells[0].strip("`") in bp.JOBS:
            rows[cells[0].strip("`")] = cells
    assert set(rows) == set(bp.JOBS)
    for job, (needs, extra) in bp.JOBS.items():
        packages = {p for name in needs for p in bp.NEEDS[name].packages}
        named = {word.strip("`,") for word in rows[job][1].split() if word.startswith("`")}
        if "GL library" in rows[job][1]:
            named |= set(bp.NEEDS["gl"].packages)
        assert named == packages, (job, named)
        assert f"`{extra}` extra" in rows[job][2], job
