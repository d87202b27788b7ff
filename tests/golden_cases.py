"""The golden-image cases of tests/golden/cases.toml (diffed by tests/test_goldens.py), and how
scripts/make-goldens renders each for review."""

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "golden"


def load_cases() -> dict[str, dict]:
    spec = tomllib.loads((GOLDEN / "cases.toml").read_text())
    return {name: {**spec["defaults"], **case} for name, case in spec["cases"].items()}


def render_case(case: dict, out: Path, platform: str) -> subprocess.CompletedProcess:
    args = [
        sys.executable,
        "-m",
        "dodgeshade",
        "render",
        case["config"],
        "--inputs",
        case["inputs"],
        "--out",
        str(out),
        "--frames",
        case["frames"],
        "--size",
        case["size"],
        "--platform",
        platform,
        "--force",
    ]
    if "shading" in case:
        args += ["--shading", case["shading"]]
    return subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=300)


if __name__ == "__main__":
    # scripts/make-goldens: render every case into tests/golden/<case>/ for review by eye.
    import shutil
    import tempfile

    platform = sys.argv[1] if len(sys.argv) > 1 else "osmesa"
    wanted = set(sys.argv[2:])  # case names: only those (default: every case)
    for name, case in load_cases().items():
        if wanted and name not in wanted:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            done = render_case(case, Path(tmp), platform)
            if done.returncode:
                sys.exit(f"{name}: {done.stderr.strip()}")
            target = GOLDEN / name
            if target.exists():
                shutil.rmtree(target)
            target.mkdir()
            for frame in sorted((Path(tmp) / "frames").glob("*.png")):
                shutil.copy(frame, target / frame.name)
            print(f"{name}: {len(list(target.glob('*.png')))} frames in {target.relative_to(ROOT)}")
