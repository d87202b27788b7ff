"""The tree passes ruff's lint and format checks (pyproject.toml's [tool.ruff]), so that style and
bugbear's likely bugs do not creep back between changes."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RUFF = Path(sys.executable).parent / "ruff"


def test_ruff_finds_nothing_to_lint_or_reformat():
    assert RUFF.is_file(), "ruff is missing: the test extra installs it (scripts/bootstrap.sh)"
    for args in (["check", "--output-format", "concise", "."], ["format", "--check", "."]):
        done = subprocess.run([str(RUFF), *args], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, f"ruff {' '.join(args)}:\n{done.stdout}{done.stderr}"
