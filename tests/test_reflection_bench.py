"""The bench's reflections section (dodgeshade/bench/reflections.py): the frame-rate ratio of the
reflections config against the same scene without reflections, in its table, against the 0.5x target in
the targets table, and in the record's tables, which a record made before the section still
generates (synthetic timings: the arithmetic only; the one measuring run is slow)."""

from dodgeshade.bench import records
from dodgeshade.bench.reflections import WITH, WITHOUT, reflections_table
from dodgeshade.bench.report import SECTIONS, targets_table
from dodgeshade.bench.timing import run_child


def result(off, on, mirrored=8):
    ms = {WITHOUT: [off, off + 2.0, off - 2.0], WITH: [on, on + 4.0, on - 4.0]}
    return {"ms_per_frame": ms, "cpu_ms_per_frame": ms, "frames_per_round": 8, "frames_with_mirror": mirrored}


def test_the_section_is_in_the_bench():
    assert SECTIONS["reflections"] == ("reflections", "bench_reflections", "reflections_table")


def test_the_table_gives_the_frame_rate_ratio_per_platform_and_a_failed_child_says_so():
    lines = reflections_table({"osmesa": result(50.0, 80.0), "egl": {"error": "no EGL device"}})
    assert "| osmesa | 50.0 | 80.0 | 0.62x | 50.0 | 80.0 | 8 of 8 |" in lines
    assert any(line.startswith("| egl | failed: no EGL device") for line in lines)


def test_the_target_is_met_at_0_5x_and_missed_below():
    rows = targets_table({"reflections": {"osmesa": result(50.0, 100.0), "egl": result(40.0, 81.0)}})
    mirror_rows = [r for r in rows if "with reflections" in r]
    assert any("osmesa" in r and "at least 0.5x" in r and "0.50x | met" in r for r in mirror_rows)
    assert any("egl" in r and "0.49x | missed" in r for r in mirror_rows)
    assert not [r for r in targets_table({"sim": {"cases": [{"rate_median": 1e5}]}}) if "mirror" in r]


def test_the_records_table_takes_each_runs_ratio_and_a_record_without_the_section_says_so():
    runs = [{"reflections": {"osmesa": result(off, on)}} for off, on in ((50.0, 100.0), (60.0, 80.0), (40.0, 90.0))]
    assert records.reflections_table(runs)[2] == (
        "| osmesa | 50.0 (40.0 - 60.0) | 90.0 (80.0 - 100.0) | 0.50x (0.44x - 0.75x) |"
    )
    older = records.reflections_table(runs[:2] + [{"sim": {}}])
    assert len(older) == 1 and "predates the bench's reflections section" in older[0]
    judged = records.targets_table(runs)
    assert any("with reflections" in r and "2 of 3 runs" in r for r in judged), judged


def test_the_committed_records_generate_their_tables():
    """The main record (which predates the section) generates every bench table, and the
    reflections table comes from the section's own record (doc_tables.RECORD_OF)."""
    from dodgeshade.doc_tables import REFLECTIONS_RECORD, SPEED_RECORD, TABLES

    _, runs = records.load_runs(SPEED_RECORD)
    assert "predates" in records.reflections_table(runs)[0] or all("reflections" in run for run in runs)
    for name, (_, generate) in TABLES.items():
        if name.startswith("bench-"):
            assert generate(), name
    page, generate = TABLES["bench-reflections"]
    assert page == "docs/reflections.md"
    _, own = records.load_runs(REFLECTIONS_RECORD)
    assert generate() == records.reflections_table(own) and generate()[2].startswith("| osmesa |")


def test_one_quick_measurement_draws_the_mirror_in_one_scene_only():
    """The child process the section runs (its own GL platform): the mirror in every frame of one
    scene (the other, with reflectivity 0, refuses to have one), 4 samples, a sample per round."""
    data = run_child("dodgeshade.bench.reflections", "osmesa", "--quick")
    assert "error" not in data, data
    assert data["frames_with_mirror"] == data["frames_per_round"] == 8 and data["samples"] == 4
    assert data["size"] == [640, 480] and set(data["ms_per_frame"]) == {WITH, WITHOUT}
    assert all(len(v) == data["rounds"] for v in data["ms_per_frame"].values())
