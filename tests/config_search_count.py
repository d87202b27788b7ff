"""The config search as a count (docs/accuracy.md, "Every config the schema accepts"): draw
configs from the same strategy as tests/test_config_search.py for a stretch of wall time, run
each through the same checks, and go on past a failure, so that a run says how many configs it
tried, loaded, refused and failed.
Failing configs are written to DIR/failures/ (with their toggles and sample count), one JSON line
per config to DIR/log.jsonl; nothing is shrunk (pytest's search does that).

    DODGESHADE_SEARCH=deep nice -n 19 .venv/bin/python tests/config_search_count.py DIR --minutes 60
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
sys.path.insert(0, str(Path(__file__).parent))

from config_search import BUDGET, PROFILE, check_config  # noqa: E402
from config_strategies import configs, to_toml  # noqa: E402
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from test_config_search import taps_of  # noqa: E402

from dodgeshade.sim.keys import TOGGLE_KEYS  # noqa: E402


def key_names(bits: int) -> str:
    """Toggle bits as a case header names them (f, p, c, space joined by +)."""
    return "+".join(name for name, bit in TOGGLE_KEYS.items() if bits & bit)


class TimeUp(Exception):
    pass


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--minutes", type=float, default=60.0)
    args = parser.parse_args()
    (args.out / "failures").mkdir(parents=True, exist_ok=True)
    log = (args.out / "log.jsonl").open("a")
    end = time.monotonic() + 60.0 * args.minutes
    counts = {"tried": 0, "passed": 0, "refused": 0, "failed": 0}

    @settings(
        max_examples=10**9,
        deadline=None,
        database=None,
        phases=(Phase.generate,),
        suppress_health_check=list(HealthCheck),
    )
    @given(configs(), taps_of(BUDGET.ticks), st.sampled_from(BUDGET.samples))
    def draw(tree, taps, samples):
        if time.monotonic() > end:
            raise TimeUp
        text = to_toml(tree)
        start = time.monotonic()
        record = {"n": counts["tried"], "samples": samples, "taps": {str(k): v for k, v in taps.items()}}
        try:
            outcome = check_config(text, "drawn.toml", taps, BUDGET, samples)
            record["outcome"] = "refused" if outcome.refused else "passed"
        except Exception as error:  # an assertion of the checks, or a traceback: both are findings
            record["outcome"], record["error"] = "failed", f"{type(error).__name__}: {error}"[:2000]
            taps_line = " ".join(f"{k}={key_names(v)}" for k, v in sorted(taps.items()))
            name = args.out / "failures" / f"{counts['tried']:05d}.toml"
            name.write_text(
                f"# {record['error'][:300]}\n# taps: {taps_line}\n# profile: {PROFILE}\n# samples: {samples}\n" + text
            )
        record["seconds"] = round(time.monotonic() - start, 3)
        counts["tried"] += 1
        counts[record["outcome"]] += 1
        log.write(json.dumps(record) + "\n")
        log.flush()

    began = time.monotonic()
    try:
        draw()
    except TimeUp:
        pass
    counts["minutes"] = round((time.monotonic() - began) / 60.0, 1)
    counts["profile"] = PROFILE
    print(json.dumps(counts))
    (args.out / "summary.json").write_text(json.dumps(counts) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
