"""The memory bounds `render` and `reference` check up front hold above what those commands
took, measured in fresh processes (docs/measurements/memory-bounds.json, docs/reliability.md)."""

import json

import pytest
from conftest import ROOT

from dodgeshade.bench.memory_bounds import CASES, BoundCase, bound_table, case_of, predicted

RECORD = ROOT / "docs" / "measurements" / "memory-bounds.json"


def record() -> dict:
    return json.loads(RECORD.read_text())


@pytest.mark.parametrize("entry", record()["cases"], ids=lambda e: case_of(e).name)
def test_the_bound_computed_now_is_above_every_recorded_peak(entry):
    bound = predicted(case_of(entry))
    assert bound >= max(entry["peaks"]), f"{case_of(entry).name}: bound {bound} below a peak of {max(entry['peaks'])}"
    assert bound == entry["predicted"], "the bound changed since the record: measure again (bench/memory_bounds.py)"


def test_the_record_measures_every_case_three_times_in_one_install():
    data = record()
    assert [case_of(e) for e in data["cases"]] == list(CASES)
    assert all(len(e["peaks"]) >= 3 and min(e["peaks"]) > 0 for e in data["cases"])
    assert data["machine"]["packages"]["numpy"] and data["load_average"]["before"]


def test_the_table_shows_bound_over_the_highest_peak():
    data = {
        "command": "c",
        "date": "d",
        "machine": {"cpus": 2, "python": "3", "packages": {"numpy": "1", "PyOpenGL": "2"}},
        "load_average": {"before": [0.5, 0, 0]},
        "cases": [
            {
                **BoundCase("render", "tiny", (8, 6), 1).__dict__,
                "predicted": 300 << 20,
                "peaks": [100 << 20, 200 << 20, 150 << 20],
            }
        ],
    }
    row = bound_table(data)[2]
    assert row == "| render, tiny, 8x6, 1 sample | 300 MiB | 150 MiB (100 - 200) | 1.50 |"
