"""The bench's shadow figures: the frame-rate ratio of the default scene with shadows against
without, in its table and against the 0.7x target (synthetic timings: the arithmetic only)."""

from dodgeshade.bench.render import shadow_table
from dodgeshade.bench.report import targets_table


def result(off, on):
    ms = {
        "render auto": [off, off + 2.0, off - 2.0],
        "raw GL auto": [off, off, off],
        "end to end auto": [off + 5.0] * 3,
        "PNG encode": [7.0] * 3,
        "shadows render auto": [on, on + 4.0, on - 4.0],
        "shadows render auto, walls in maps": [on + 10.0] * 3,
    }
    return {"ms_per_frame": {"640x480": ms}, "cpu_ms_per_frame": {"640x480": ms}, "cpus": 2}


def test_the_shadow_table_gives_the_frame_rate_ratio_per_platform():
    lines = shadow_table({"osmesa": result(50.0, 80.0), "egl": result(40.0, 100.0)})
    assert "| osmesa | 50.0 | 80.0 | 0.62 | 50.0 | 80.0 | 90.0 | 0.56 |" in lines
    assert "| egl | 40.0 | 100.0 | 0.40 | 40.0 | 100.0 | 110.0 | 0.36 |" in lines


def test_the_shadow_target_is_met_at_0_7x_and_missed_below():
    rows = targets_table({"render": {"osmesa": result(50.0, 70.0), "egl": result(40.0, 58.0)}})
    shadow_rows = [r for r in rows if "with shadows" in r]
    assert any("osmesa" in r and "at least 0.7x" in r and "0.71x | met" in r for r in shadow_rows)
    assert any("egl" in r and "0.69x | missed" in r for r in shadow_rows)
