"""The built wheel, installed (not editable) into a fresh venv outside the checkout, renders,
diffs and verifies from another folder exactly as the checkout does; Dask workers started from
such an install, in a folder of their own, render the same bytes with --collect; its pytest
plugin checks a project's golden frames from any folder with no ini file.

The venvs are cached under DODGESHADE_TEST_CACHE (default ~/.cache/dodgeshade-tests), keyed by
the hash of the wheel's contents, so a rerun on unchanged code only builds the wheel (seconds).
pip fetches from the index the bootstrap uses (and its own cache); nothing else is downloaded."""

import fcntl
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
from conftest import ROOT, run_cli

pytestmark = pytest.mark.slow

# What the wheel is built from: the working tree, less what does not go into it.
NOT_BUILT_FROM = shutil.ignore_patterns(
    ".venv",
    ".git",
    "out",
    "build",
    "dist",
    "tests",
    "docs",
    "*.egg-info",
    "__pycache__",
    ".pytest_cache",
    ".hypothesis",
)
RUN = ("--frames", "0:3", "--size", "160x120")


STALE_S = 24 * 3600  # a cached venv of other wheel contents is removed once this old


def cache_dir() -> Path:
    return Path(os.environ.get("DODGESHADE_TEST_CACHE") or Path.home() / ".cache" / "dodgeshade-tests")


def clean_env(venv: Path | None = None) -> dict:
    """The environment of a user's shell: no PYTHONPATH pointing at the checkout, only `venv` active."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    if venv is not None:
        env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
        env["VIRTUAL_ENV"] = str(venv)
    return env


def run_in(venv: Path, *args, cwd, timeout=300):
    return subprocess.run(
        [str(venv / "bin" / "dodgeshade"), *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=clean_env(venv),
    )


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    source = tmp_path_factory.mktemp("source") / "dodgeshade"
    shutil.copytree(ROOT, source, ignore=NOT_BUILT_FROM)
    dist = tmp_path_factory.mktemp("dist")
    command = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(dist), str(source)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600, env=clean_env())
    assert result.returncode == 0, result.stderr
    (path,) = dist.glob("dodgeshade-*.whl")
    return path


def contents_hash(wheel: Path) -> str:
    """A hash of every installed file's own hash (from the wheel's RECORD): unlike the wheel file's,
    free of timestamps, and blind to METADATA, which carries the README."""
    with zipfile.ZipFile(wheel) as archive:
        (record,) = [n for n in archive.namelist() if n.endswith(".dist-info/RECORD")]
        lines = [line for line in archive.read(record).decode().splitlines() if "/METADATA," not in line]
        return hashlib.sha256("\n".join(lines).encode()).hexdigest()[:16]


def installed(wheel: Path, extras: str = "", packages: tuple[str, ...] = ()) -> Path:
    """A venv with `wheel` (and `extras`, and other `packages`) installed, made once per wheel
    contents. Suites of other checkouts may share the cache at the same time: one makes or
    prunes a kind's venvs at a time (a lock file), and a venv of other contents is removed only
    when a day old, so that none is removed under a suite that is using it."""
    kind = "-".join([extras or "base", *packages])
    cache = cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    venv = cache / f"venv-{kind}-{contents_hash(wheel)}"
    with open(cache / f"venv-{kind}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if (venv / ".ready").is_file():
            return venv
        for stale in cache.glob(f"venv-{kind}-*"):
            if stale != venv and time.time() - stale.stat().st_mtime > STALE_S:
                shutil.rmtree(stale, ignore_errors=True)
        shutil.rmtree(venv, ignore_errors=True)  # one left half made
        return _make_venv(venv, wheel, extras, packages)


def _make_venv(venv: Path, wheel: Path, extras: str, packages: tuple[str, ...]) -> Path:
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300, env=clean_env())
    requirement = f"{wheel}[{extras}]" if extras else str(wheel)
    result = subprocess.run(
        [str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", requirement, *packages],
        capture_output=True,
        text=True,
        timeout=900,
        env=clean_env(venv),
    )
    assert result.returncode == 0, result.stderr
    (venv / ".ready").write_text(wheel.name + "\n")
    return venv


@pytest.fixture(scope="module")
def venv(wheel) -> Path:
    return installed(wheel)


@pytest.fixture(scope="module")
def checkout_render(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("checkout") / "out"
    result = run_cli("render", "tiny", "--out", out, *RUN)
    assert result.returncode == 0, result.stderr
    return out


@pytest.fixture
def elsewhere(tmp_path) -> Path:
    folder = tmp_path / "elsewhere"
    folder.mkdir()
    return folder


def frames_bytes(out: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted((out / "frames").iterdir())}


def state_hashes(out: Path) -> list[str]:
    return [json.loads(line)["state_hash"] for line in (out / "metrics.jsonl").read_text().splitlines()]


def test_the_wheel_carries_shaders_assets_configs_and_the_license(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    shipped_kinds = (("shaders", (".glsl", ".vert", ".frag")), ("assets", (".obj", ".png")), ("configs", (".toml",)))
    for folder, suffixes in shipped_kinds:
        shipped = {Path(n).name for n in names if n.startswith(f"dodgeshade/_data/{folder}/")}
        in_checkout = {p.name for p in (ROOT / folder).iterdir() if p.suffix in suffixes}
        assert in_checkout and in_checkout <= shipped, (folder, in_checkout - shipped)
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert not [n for n in names if n.split("/")[0] in ("shaders", "assets", "configs")]


def test_the_install_uses_its_own_files_not_the_checkouts(venv, elsewhere):
    code = "import dodgeshade, dodgeshade.package_data as p; print(dodgeshade.__file__); print(p.data_dir('shaders'))"
    result = subprocess.run(
        [str(venv / "bin" / "python"), "-c", code],
        cwd=elsewhere,
        capture_output=True,
        text=True,
        env=clean_env(venv),
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    package, shaders = result.stdout.split()
    assert Path(package).is_relative_to(venv) and Path(shaders) == Path(package).parent / "_data" / "shaders"


def test_the_base_install_leaves_the_extras_out(venv):
    listed = subprocess.run(
        [str(venv / "bin" / "python"), "-m", "pip", "list", "--format=json"],
        capture_output=True,
        text=True,
        env=clean_env(venv),
        timeout=60,
    ).stdout
    names = {p["name"].lower() for p in json.loads(listed)}
    assert {"pyrender-maintained", "pyopengl", "numpy", "scipy"} <= names
    assert not names & {"dask", "distributed", "matplotlib", "pytest"}, names


def test_the_install_renders_the_checkouts_bytes_from_another_folder(venv, elsewhere, checkout_render):
    result = run_in(venv, "render", "tiny", "--out", "out", *RUN, cwd=elsewhere)
    assert result.returncode == 0, result.stderr
    out = elsewhere / "out"
    assert frames_bytes(out) == frames_bytes(checkout_render) and len(frames_bytes(out)) == 3
    assert state_hashes(out) == state_hashes(checkout_render)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and Path(manifest["config"]).is_relative_to(venv)


def test_diff_works_from_the_install(venv, elsewhere, checkout_render):
    same = run_in(venv, "diff", checkout_render, checkout_render, "--json", cwd=elsewhere)
    assert same.returncode == 0, same.stderr
    changed = elsewhere / "changed"
    shutil.copytree(checkout_render / "frames", changed)
    from PIL import Image

    frame = changed / "frame_000001.png"
    image = Image.open(frame).convert("RGB")
    image.paste((255, 0, 255), (40, 40, 56, 56))
    image.save(frame)
    differs = run_in(venv, "diff", checkout_render / "frames", changed, "--report", "report", cwd=elsewhere)
    assert differs.returncode == 1 and "frame_000001: DIFFERS" in differs.stdout + differs.stderr, differs.stderr
    assert (elsewhere / "report" / "index.html").is_file()


def test_verify_works_from_the_install(venv, elsewhere):
    golden = ROOT / "tests" / "golden" / "inputs" / "tiny.inputs"
    result = run_in(venv, "verify", golden, "--config", "tiny", cwd=elsewhere)
    assert result.returncode == 0, result.stdout + result.stderr
    recorded = run_in(venv, "simulate", "tiny", "--ticks", "120", "--record", "take.inputs", cwd=elsewhere)
    assert recorded.returncode == 0, recorded.stderr
    result = run_in(venv, "verify", "take.inputs", cwd=elsewhere)  # the config found from the script's config_path
    assert result.returncode == 0, result.stdout + result.stderr


def test_a_command_that_needs_an_extra_names_it(venv, elsewhere):
    result = run_in(venv, "render", "tiny", "--out", "out", *RUN, "--scheduler", "tcp://127.0.0.1:9", cwd=elsewhere)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "pip install 'dodgeshade[dask]'" in result.stderr and not (elsewhere / "out").exists()
    result = run_in(venv, "bench", "--out", "bench", "--only", "tradeoff", cwd=elsewhere)
    assert result.returncode == 2 and "pip install 'dodgeshade[bench]'" in result.stderr, result.stderr


def test_dask_workers_from_the_install_in_their_own_folder_give_the_same_bytes(wheel, tmp_path, checkout_render):
    import distributed  # noqa: F401  (the client, this checkout's environment: the test extra has it)

    venv = installed(wheel, "dask")
    worker_folder = tmp_path / "worker"
    worker_folder.mkdir()
    address_file = tmp_path / "scheduler.json"
    env = clean_env(venv)
    scheduler = subprocess.Popen(
        [
            str(venv / "bin" / "dask"),
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(address_file),
        ],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    workers = None
    try:
        address = _scheduler_address(address_file, scheduler)
        worker_command = [
            str(venv / "bin" / "dask"),
            "worker",
            address,
            "--nworkers",
            "2",
            "--nthreads",
            "1",
            "--no-dashboard",
            "--local-directory",
            str(worker_folder),
        ]
        workers = subprocess.Popen(
            worker_command, cwd=worker_folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        _wait_for_workers(address, 2)
        out = tmp_path / "client" / "out"
        result = run_cli("render", "tiny", "--out", out, *RUN, "--scheduler", address, "--workers", "2", "--collect")
        assert result.returncode == 0, result.stderr
        assert frames_bytes(out) == frames_bytes(checkout_render)
        assert state_hashes(out) == state_hashes(checkout_render)
        assert not list(worker_folder.rglob("frame_*")), "the workers wrote frames of their own"
    finally:
        for process in (workers, scheduler):
            if process is not None:
                process.terminate()
                try:
                    process.wait(timeout=60)
                except subprocess.TimeoutExpired:
                    process.kill()


def _scheduler_address(address_file: Path, scheduler: subprocess.Popen) -> str:
    """The address the scheduler wrote, once the file is there and whole (it is written in
    place, so it may be seen half-written)."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        assert scheduler.poll() is None, "the scheduler exited"
        try:
            return json.loads(address_file.read_text())["address"]
        except (OSError, ValueError, KeyError):
            time.sleep(0.2)
    pytest.fail("the scheduler wrote no address within 120 s")


def _wait_for_workers(address: str, count: int, timeout: float = 120) -> None:
    from distributed import Client

    with Client(address, timeout=120) as client:
        client.wait_for_workers(count, timeout=timeout)


def test_the_installed_plugin_checks_a_project_without_an_ini_file_from_any_folder(wheel, tmp_path):
    """A user's project outside the checkout: scenes/, tests/test_scenes.py, no ini file; the
    goldens go beside the test file and the config is found from it, wherever pytest starts."""
    venv = installed(wheel, packages=("pytest",))
    project = tmp_path / "project"
    (project / "scenes").mkdir(parents=True)
    shutil.copy(ROOT / "configs" / "tiny.toml", project / "scenes" / "intro.toml")
    tests = project / "tests"
    tests.mkdir()
    (tests / "test_scenes.py").write_text(
        "def test_intro(golden_frames):\n"
        '    golden_frames.check("intro", "../scenes/intro.toml", frames="0:2", size=(48, 36))\n'
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()

    def pytest_in(cwd, *args):
        command = [str(venv / "bin" / "python"), "-m", "pytest", "-p", "no:cacheprovider", *map(str, args)]
        return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=300, env=clean_env(venv))

    update = pytest_in(tests, "--dodgeshade-update")  # inside tests/: the rootdir is tests/
    assert update.returncode == 0, update.stdout + update.stderr
    assert sorted(p.name for p in (tests / "golden" / "intro").glob("*.png")) == [
        "frame_000000.png",
        "frame_000001.png",
    ]
    for cwd, args in [(elsewhere, [tests / "test_scenes.py"]), (project, ["tests"]), (tests, ["test_scenes.py"])]:
        result = pytest_in(cwd, *args)
        assert result.returncode == 0 and "1 golden check: 1 passed" in result.stdout, (cwd, result.stdout)
    assert not (elsewhere / "golden").exists() and not (project / "golden").exists()
