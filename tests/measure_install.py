"""The base install's size, as the README quotes it (docs/measurements/install.json).

Run with the python of a venv that has the wheel installed and nothing else:
    python tests/measure_install.py --write docs/measurements/install.json   # record
    python tests/measure_install.py --check docs/measurements/install.json   # still so?
The README's install block runs the check in the fresh venv it makes (tests/test_docs_run.py).
"""

import argparse
import datetime
import json
import os
import platform
import sys
import sysconfig
from importlib import metadata
from pathlib import Path

TOOLS = {"pip", "setuptools", "wheel"}  # the venv's own, not what dodgeshade brings
SIZE_SLACK = 0.05  # a new patch release of numpy or scipy moves the size a little


def measure() -> dict:
    site = Path(sysconfig.get_paths()["purelib"])
    names = sorted({d.metadata["Name"].lower() for d in metadata.distributions()} - TOOLS - {"dodgeshade"})
    size = sum(f.stat().st_size for f in site.rglob("*") if f.is_file() and not f.is_symlink())
    return {"packages": len(names), "names": names, "site_packages_mb": round(size / 1e6)}


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", type=Path)
    group.add_argument("--check", type=Path)
    args = parser.parse_args(argv)
    found = measure()
    if args.write:
        record = {
            "command": (
                "pip install dist/dodgeshade-0.1.0-py3-none-any.whl into a fresh venv; "
                "python tests/measure_install.py --write"
            ),
            "when": datetime.date.today().isoformat(),
            "machine": {"system": platform.system(), "machine": platform.machine(), "cpus": os.cpu_count()},
            "python": platform.python_version(),
            "versions": {name: metadata.version(name) for name in found["names"]},
            "base": {"packages": found["packages"], "site_packages_mb": found["site_packages_mb"]},
        }
        args.write.write_text(json.dumps(record, indent=2) + "\n")
        return 0
    recorded = json.loads(args.check.read_text())["base"]
    problems = []
    if found["packages"] != recorded["packages"]:
        problems.append(
            f"{found['packages']} packages besides dodgeshade ({found['names']}), recorded {recorded['packages']}"
        )
    if abs(found["site_packages_mb"] - recorded["site_packages_mb"]) > SIZE_SLACK * recorded["site_packages_mb"]:
        problems.append(f"{found['site_packages_mb']} MB of site-packages, recorded {recorded['site_packages_mb']}")
    for problem in problems:
        print(f"{args.check}: {problem}; measure again with --write", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
