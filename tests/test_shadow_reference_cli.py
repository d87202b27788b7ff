"""`dodgeshade reference --shadows imitate|exact` end to end, and the shadow study's tables."""

import json

import numpy as np
from conftest import CONFIGS, run_cli
from PIL import Image

from dodgeshade.accuracy import shadow_study

FRAMES = ("--frames", "0:60:30", "--size", "64x48", "--samples", "1")


def shadowed_config(tmp_path):
    path = tmp_path / "tiny_shadows.toml"
    path.write_text(
        (CONFIGS / "tiny.toml").read_text() + '\n[render]\ntexture_filter = "exact"\n\n[shadows]\nenabled = true\n'
    )
    return path


def test_reference_shadows_in_both_modes_and_the_manifest_says_which(tmp_path):
    config = shadowed_config(tmp_path)
    images = {}
    for mode in ("imitate", "exact"):
        out = tmp_path / mode
        done = run_cli("reference", config, "--out", out, *FRAMES, "--shadows", mode)
        assert done.returncode == 0, done.stderr
        assert json.loads((out / "manifest.json").read_text())["shadows"] == mode
        images[mode] = np.asarray(Image.open(out / "frames" / "frame_000030.png"))
    unshadowed = tmp_path / "plain"
    config.write_text(config.read_text().replace("enabled = true", "enabled = false"))
    assert run_cli("reference", config, "--out", unshadowed, *FRAMES, "--shadows", "exact").returncode == 0
    assert json.loads((unshadowed / "manifest.json").read_text())["shadows"] is None
    plain = np.asarray(Image.open(unshadowed / "frames" / "frame_000030.png"))
    # Shadows only take light away, and both modes find some to take.
    for mode, image in images.items():
        assert (image.astype(int) <= plain.astype(int) + 1).all(), mode
        assert (image.astype(int) < plain.astype(int) - 2).any(), mode


def test_an_unknown_shadow_mode_is_a_located_usage_error(tmp_path):
    result = run_cli("reference", shadowed_config(tmp_path), "--out", tmp_path / "o", *FRAMES, "--shadows", "soft")
    assert result.returncode == 2 and "--shadows" in result.stderr and "Traceback" not in result.stderr


def point(ms, interior, edge, size=1024):
    def m(mean):
        return {"mean_error": mean, "max_error": 3, "over_1": 0.01}

    setting = {"map_size": size, "filter": "pcf", "pcf_kernel": 3, "bias_constant": 0.02, "bias_slope": 1.5}
    return {
        "setting": setting,
        "ms": ms,
        "ms_without": 10.0,
        "interior": m(interior),
        "shadow_edge": m(edge),
        "silhouette": m(0.1),
    }


def study_result(points):
    return {
        "timing_size": [640, 480],
        "samples": 4,
        "repeats": 5,
        "ms_without_shadows": 10.0,
        "error_size": [160, 120],
        "points": points,
    }


def test_the_study_front_keeps_only_settings_nothing_beats():
    points = [point(10, 0.5, 2.0), point(12, 0.6, 1.0), point(15, 0.2, 1.5), point(20, 0.3, 0.5)]
    assert [p["ms"] for p in shadow_study.pareto(points, "interior")] == [10, 15]
    assert [p["ms"] for p in shadow_study.pareto(points, "shadow_edge")] == [10, 12, 20]
    rows = shadow_study.table(study_result(points))[4:]
    assert len(rows) == 4 and rows[0].endswith("| ie |") and rows[1].endswith("| e |") and rows[2].endswith("| i |")
    assert "1024, pcf 3, bias 0.02 + 1.5 texels" in rows[0]


def test_the_study_table_shows_the_near_edge_error_and_its_front():
    def near(mean, over):
        return {"pixels": 100, "mean_error": mean, "max_error": 9, "over_1": over}

    points = [point(10, 0.5, 2.0), point(12, 0.6, 1.0)]
    points[0]["near_640"] = near(0.5, 0.02)
    points[1]["near_640"] = near(0.2, 0.005)
    points[1]["near_160"] = near(0.1, 0.001)
    assert [p["ms"] for p in shadow_study.pareto(points, "near_640")] == [10, 12]
    rows = shadow_study.table(study_result(points))[4:]
    assert "| - | 0.500 / 2.00 |" in rows[0]  # no 160 figure; 640 misses the target
    assert "| 0.100 / 0.10 (met) | 0.200 / 0.50 (met) |" in rows[1] and rows[1].endswith("en |")
    assert shadow_study.meets_target(near(0.3, 0.01)) and not shadow_study.meets_target(near(0.31, 0.0))


def test_the_near_edge_measure_reports_exacts_ties_apart_and_grows_only_from_real_edges():
    """A tie pixel (its exact ray along its receiver's surface) counts in its own class, with its
    error, never in the near-edge figures; a pixel near only a tie is not near an edge; a pixel
    within 2 px of a real shadow edge is, and one 3 px off is not."""
    from types import SimpleNamespace

    h, w = 9, 12
    exact = np.zeros((h, w, 3), np.uint8)
    image = exact.copy()
    shadow_edges = np.zeros((h, w), bool)
    ties = np.zeros((h, w), bool)
    shadow_edges[4, 2] = True  # a real edge
    shadow_edges[:, 10] = ties[:, 10] = True  # a face of ties
    image[:, 10] = 40  # wrong on every tie: their class, not the near-edge one
    image[:, 8] = 30  # 2 px from the ties only: in no class
    image[4, 4] = 3  # 2 px from the real edge: near
    image[4, 5] = 50  # 3 px from it: away
    ref = SimpleNamespace(color=exact, edges=np.zeros((h, w), bool), shadow_edges=shadow_edges, ties=ties)
    near = shadow_study.near_edge([image], [ref])
    assert near["ties"] == {"pixels": h, "mean_error": 40.0, "max_error": 40, "over_1": 1.0}
    assert near["max_error"] == 3 and near["pixels"] == 13  # the edge's 2-px diamond
    assert abs(near["mean_error"] - 3 / 13) < 1e-12 and abs(near["over_1"] - 1 / 13) < 1e-12
