"""docs/speed.md's tables from several bench runs (dodgeshade/bench/records.py): each figure is a
statistic of one run, shown as the median over the runs with the runs' min - max."""

import json

from dodgeshade.bench import records


def sim_run(rate: float) -> dict:
    return {"sim": {"cases": [{"name": "step", "rate_median": rate, "rate_min": rate / 2, "rate_max": rate * 2}]}}


def render_run(render_ms: float, raw_ms: float) -> dict:
    cases = {}
    for method in records.SHADINGS:
        cases[f"render {method}"] = [render_ms, render_ms + 100]  # median of the rounds: +50
        cases[f"raw GL {method}"] = [raw_ms]
        cases[f"end to end {method}"] = [2 * render_ms]
    cases["stock pyrender"] = [400.0]
    return {"render": {"osmesa": {"ms_per_frame": {"640x480": cases}}}}


def test_a_figure_is_the_median_of_the_runs_with_their_spread():
    assert records.across([3.0, 1.0, 2.0]) == "2.0 (1.0 - 3.0)"
    assert records.across([20000.0, 27142.0, 26000.0], 0, thousands=True) == "26,000 (20,000 - 27,142)"
    assert records.across([1.234], 2, "x") == "1.23x"


def test_the_simulation_table_takes_each_runs_median_not_its_rounds_spread():
    rows = records.sim_table([sim_run(100.0), sim_run(300.0), sim_run(200.0)])
    assert rows[2] == "| step | 200 (100 - 300) |"


def test_a_ratio_is_taken_within_each_run_then_across_runs():
    # run medians: render 60, 70, 80 against raw 30, 70, 20: ratios 2, 1, 4, median 2
    runs = [render_run(10.0, 30.0), render_run(20.0, 70.0), render_run(30.0, 20.0)]
    row = records.render_table(runs)[2]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:2] == ["osmesa", "auto"]
    assert cells[2] == "70.0 (60.0 - 80.0)"  # render ms
    assert cells[4] == "2.00 (1.00 - 4.00)"  # ours / raw, per run
    assert cells[8] == "5.7x (5.0x - 6.7x)"  # stock / ours: 400/70, 400/80, 400/60


def test_targets_are_counted_run_by_run():
    runs = [sim_run(25000.0), sim_run(15000.0), sim_run(30000.0)]
    rows = records.targets_table(runs)
    assert rows[2] == "| at least 20,000 ticks/s (slowest case) | 25,000, 15,000, 30,000 | 2 of 3 runs |"


def test_the_record_is_read_in_the_order_record_toml_names_the_runs(tmp_path):
    (tmp_path / "record.toml").write_text(
        'runs = ["b", "a"]\ncommand = "dodgeshade bench --out DIR"\ncommit = "abc1234"\nconditions = "quiet"\n'
    )
    for name, rate in (("a", 1.0), ("b", 2.0)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "bench.json").write_text(json.dumps(sim_run(rate)))
    record, runs = records.load_runs(tmp_path)
    assert record["runs"] == ["b", "a"]
    assert [r["sim"]["cases"][0]["rate_median"] for r in runs] == [2.0, 1.0]
