import os
import subprocess
import zlib
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from dodgeshade.render.platform import select_platform

# GL tests in this process render on OSMesa (PyOpenGL fixes its platform once per process);
# EGL is exercised in child processes.
select_platform("osmesa")

from dodgeshade.config import parse_config  # noqa: E402
from dodgeshade.sim.game import Game  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "configs"


def make_config(map_text: str, extra: str = "", path: str = "test.toml"):
    """A scene config from a map and extra TOML, checked by the real loader."""
    text = f"[arena]\nmap = '''\n{textwrap.dedent(map_text).strip(chr(10))}\n'''\n" + textwrap.dedent(extra)
    return parse_config(text.encode(), path)


def make_game(map_text: str, extra: str = "", seed: int = 1) -> Game:
    return Game(make_config(map_text, extra), seed)


def run_cli(*args, cwd=ROOT, timeout=120, env=None):
    """Run the dodgeshade command line in a separate process (with extra environment `env`)."""
    return subprocess.run(
        [sys.executable, "-m", "dodgeshade", *map(str, args)], cwd=cwd, capture_output=True, text=True,
        timeout=timeout, env=dict(os.environ, **env) if env else None,
    )  # fmt: skip


@pytest.fixture
def configs():
    return CONFIGS


@pytest.fixture
def rng(request):
    """A generator of the test's own, seeded from its id: the same data whichever tests run
    before it, so `pytest -k` reproduces a failure."""
    return np.random.default_rng(zlib.crc32(request.node.nodeid.encode()))


def require_system(available: bool, what: str, package: str) -> None:
    """Every test that needs a system dependency calls this: without it the test is skipped,
    except under CI=true, where it fails naming the Debian package (CI must not pass by skipping)."""
    if available:
        return
    message = f"needs {what} (Debian package {package}: apt-get install {package})"
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"{message}; under CI=true a missing system dependency is an error, not a skip", pytrace=False)
    pytest.skip(message)
