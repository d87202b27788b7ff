"""The README's Python example runs as written, from a checkout, and does what its comments say."""

import re
import subprocess
import sys

from conftest import ROOT


def readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Python", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_python_example_runs_as_written(tmp_path):
    (tmp_path / "tests").symlink_to(ROOT / "tests")  # "from a checkout": its goldens and inputs
    code = readme_example()
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    score_line, run_line = done.stdout.splitlines()[:2]
    assert re.fullmatch(r"\d+ [0-9a-f]{32}", score_line)
    frames, final_hash = run_line.split()
    assert frames == "3" and re.fullmatch(r"[0-9a-f]{32}", final_hash)
    assert sorted(p.name for p in (tmp_path / "out" / "tiny" / "frames").iterdir()) == [
        "frame_000000.png",
        "frame_000010.png",
        "frame_000020.png",
    ]
