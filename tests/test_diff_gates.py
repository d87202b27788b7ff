"""The verdict of two images: the exact path, the three gates on constructed cases, the metrics.
Also holds the small image helpers the other test_diff_* files import."""

import math

import numpy as np
import pytest
from PIL import Image

from dodgeshade.diff import images
from dodgeshade.diff.blobs import largest_blob
from dodgeshade.diff.gates import Gates, compare, parse_fraction
from dodgeshade.diff.metrics import luma, ssim, ssim_map
from dodgeshade.diff.paths import compare_frame

H, W = 480, 640


def base_frame(h=H, w=W, seed=3) -> np.ndarray:
    """A smooth frame with some texture, away from 0 and 255 so that +-counts never clip."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w]
    frame = np.stack([40 + 150 * x / w, 40 + 150 * y / h, 100 + 30 * np.sin(x / 17.0)], axis=2)
    frame += rng.integers(-3, 4, size=frame.shape)
    return np.clip(frame, 10, 245).astype(np.uint8)


def shifted(frame, counts) -> np.ndarray:
    return np.clip(frame.astype(np.int16) + counts, 0, 255).astype(np.uint8)


def save_png(path, pixels, **options):
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.ascontiguousarray(pixels)).save(path, format="PNG", **options)
    return path


def with_sprite(frame, x, y, size=4, counts=40):
    out = frame.copy()
    out[y : y + size, x : x + size] = shifted(frame[y : y + size, x : x + size], counts)
    return out


def scattered(frame, n, counts, spacing=7):
    """`n` isolated pixels (no two touch, even at a corner) changed by `counts`."""
    out = frame.astype(np.int16)
    ys, xs = np.mgrid[2 : H - 2 : spacing, 2 : W - 2 : spacing]
    for y, x in list(zip(ys.ravel(), xs.ravel()))[:n]:
        out[y, x] += counts
    return np.clip(out, 0, 255).astype(np.uint8)


def failed_gates(comparison):
    return [r.gate for r in comparison.failed]


def test_identical_images_pass_the_exact_path():
    a = base_frame()
    c = compare(a, a.copy())
    assert c.identical and c.passed
    assert c.metrics["max_error"] == 0 and c.metrics["psnr_db"] is None and c.metrics["ssim"] == 1.0


def test_identical_files_pass_without_being_decoded(tmp_path, monkeypatch):
    a = base_frame()
    golden, actual = save_png(tmp_path / "g.png", a), save_png(tmp_path / "a.png", a)

    def no_decoding(*args, **kwargs):
        raise AssertionError("identical files were decoded")

    monkeypatch.setattr("dodgeshade.diff.paths.decode_png", no_decoding)
    verdict = compare_frame("f", [golden], actual)
    assert verdict.status == "identical" and verdict.ok


def test_same_pixels_in_other_bytes_are_identical(tmp_path):
    a = base_frame()
    golden = save_png(tmp_path / "g.png", a, compress_level=9)
    actual = save_png(tmp_path / "a.png", a, compress_level=0)
    assert golden.read_bytes() != actual.read_bytes()
    assert compare_frame("f", [golden], actual).status == "identical"


def test_one_count_everywhere_passes():
    a = base_frame()
    c = compare(a, shifted(a, 1))
    assert c.passed and not c.identical
    assert c.metrics["max_error"] == 1 and c.metrics["over_pixels"] == 0
    assert c.metrics["rmse"] == pytest.approx(1.0)
    assert c.metrics["psnr_db"] == pytest.approx(20 * math.log10(255))


def test_a_wrong_4x4_sprite_fails_the_blob_gate_though_its_rmse_is_tiny():
    a = base_frame()
    c = compare(a, with_sprite(a, 300, 200, size=4, counts=40))
    assert failed_gates(c) == ["blob"]
    assert c.metrics["rmse"] < 0.5  # an RMSE threshold would pass it
    assert c.metrics["over_fraction"] < Gates().max_fraction  # and so would a fraction alone
    assert c.blob.pixels == 16 and c.blob.box == (300, 200, 303, 203)
    assert "16 pixels" in c.results[1].why and "x 300-303, y 200-203" in c.results[1].why


def test_scattered_one_pixel_noise_below_the_fraction_passes():
    a = base_frame()
    n = int(0.0008 * H * W)  # 0.08% of the pixels, under the 0.1% default
    c = compare(a, scattered(a, n, 5))
    assert c.passed, [r.why for r in c.failed]
    assert c.metrics["over_pixels"] == n and c.blob.pixels == 1 and c.blob.blobs == n


def test_scattered_noise_above_the_fraction_fails_that_gate_only():
    a = base_frame()
    n = int(0.0015 * H * W)
    c = compare(a, scattered(a, n, 5, spacing=5))
    assert failed_gates(c) == ["fraction"]


def test_one_pixel_beyond_the_hard_cap_fails_that_gate_only():
    a = base_frame()
    b = a.copy()
    b[10, 20, 1] = np.uint8(a[10, 20, 1] + 65 if a[10, 20, 1] < 190 else a[10, 20, 1] - 65)
    c = compare(a, b)
    assert failed_gates(c) == ["hard_cap"] and c.worst == (20, 10) and c.metrics["max_error"] == 65
    assert compare(a, b, Gates(hard_cap=65)).passed


def test_the_threshold_is_exceeded_not_reached():
    a = base_frame()
    assert compare(a, shifted(a, 3)).metrics["over_pixels"] == 0
    assert compare(a, shifted(a, -4)).metrics["over_pixels"] == H * W


def test_blob_limit_boundary_and_eight_connectivity():
    a = base_frame()
    b = a.copy()
    b[50:53, 50:55] = shifted(a[50:53, 50:55], 20)  # 15 pixels
    assert compare(a, b).passed
    assert failed_gates(compare(a, b, Gates(blob_limit=15))) == ["blob"]
    diagonal = a.copy()
    for i in range(16):
        diagonal[100 + i, 100 + i] = shifted(a[100 + i, 100 + i], 20)
    c = compare(a, diagonal)
    assert failed_gates(c) == ["blob"] and c.blob.pixels == 16 and c.blob.blobs == 1


def test_largest_blob_box_and_count():
    mask = np.zeros((40, 50), bool)
    mask[5:7, 5:8] = True  # 6 pixels
    mask[20:25, 30:33] = True  # 15 pixels
    mask[39, 49] = True
    blob = largest_blob(mask)
    assert (blob.pixels, blob.box, blob.blobs) == (15, (30, 20, 32, 24), 3)
    assert largest_blob(np.zeros((4, 4), bool)) is None


@pytest.mark.parametrize("region", [np.s_[200:210, 300:305], np.s_[0:3, 0:640], np.s_[470:480, 630:640], np.s_[:, :]])
def test_ssim_near_the_changes_equals_the_full_computation(region):
    a = base_frame()
    b = a.copy()
    b[region] = shifted(a[region], 25)
    changed = np.any(a != b, axis=2)
    full = float(ssim_map(luma(a), luma(b)).mean(dtype=np.float64))
    assert ssim(a, b, changed) == pytest.approx(full, abs=1e-9)
    assert full < 1.0


def test_ssim_falls_as_the_noise_grows():
    a = base_frame()
    rng = np.random.default_rng(5)
    values = [
        compare(a, shifted(a, rng.integers(-s, s + 1, size=a.shape)), flip=False).metrics["ssim"] for s in (2, 8, 30)
    ]
    assert 1.0 > values[0] > values[1] > values[2]


def test_an_opaque_alpha_channel_changes_nothing_and_alpha_differences_count():
    a = base_frame(40, 40)
    rgba = np.concatenate([a, np.full((40, 40, 1), 255, np.uint8)], axis=2)
    assert compare(a, rgba).identical
    rgba[5, 5, 3] = 100
    c = compare(a, rgba)
    assert failed_gates(c) == ["hard_cap"] and c.metrics["max_error"] == 155


def test_gate_values_are_checked():
    assert (
        parse_fraction("0.1%") == pytest.approx(0.001) and parse_fraction("0.002") == 0.002 and parse_fraction(0) == 0
    )
    for bad in ("abc", "150%", -0.1, True, "nan"):
        with pytest.raises(ValueError):
            parse_fraction(bad)
    with pytest.raises(ValueError):
        Gates(threshold=256)
    with pytest.raises(ValueError):
        Gates(blob_limit=0)
    assert Gates(max_fraction="1%").max_fraction == pytest.approx(0.01)


def test_the_command_line_defaults_are_the_gates_defaults():
    from dodgeshade.diff.cli import DEFAULTS

    assert DEFAULTS == Gates().as_dict()


def test_png_modes_decode_to_rgb_or_rgba(tmp_path):
    grey = np.arange(64, dtype=np.uint8).reshape(8, 8) * 4
    Image.fromarray(grey, "L").save(tmp_path / "l.png")
    assert images.decode_png(tmp_path / "l.png").shape == (8, 8, 3)
    Image.fromarray(np.dstack([grey, grey]), "LA").save(tmp_path / "la.png")
    assert images.decode_png(tmp_path / "la.png").shape == (8, 8, 4)
    Image.fromarray(grey.astype(np.uint16) * 257).save(tmp_path / "i16.png")
    decoded = images.decode_png(tmp_path / "i16.png")
    assert decoded.shape == (8, 8, 3) and np.array_equal(decoded[:, :, 0], grey)
    palette = Image.fromarray(base_frame(8, 8)).convert("P")
    palette.save(tmp_path / "p.png")
    assert images.decode_png(tmp_path / "p.png").shape == (8, 8, 3)


def test_unreadable_pngs_are_user_errors(tmp_path):
    from dodgeshade.errors import UserError

    (tmp_path / "text.png").write_text("hello")
    with pytest.raises(UserError, match="is not a PNG file"):
        images.decode_png(tmp_path / "text.png")
    good = save_png(tmp_path / "good.png", base_frame(64, 64)).read_bytes()
    (tmp_path / "cut.png").write_bytes(good[: len(good) // 2])
    with pytest.raises(UserError, match="cannot be decoded as a PNG"):
        images.decode_png(tmp_path / "cut.png")
    (tmp_path / "empty.png").write_bytes(b"")
    with pytest.raises(UserError, match="empty"):
        images.decode_png(tmp_path / "empty.png")


@pytest.mark.parametrize(
    "key, good, bad",
    [
        ("threshold", (0, 255), (-1, 256)),
        ("hard_cap", (0, 255), (-1, 256)),
        ("blob_limit", (1, 2**31), (0, 2**31 + 1)),
    ],
)
def test_gate_ranges_include_both_ends(key, good, bad):
    from dodgeshade.diff.gates import check_gate_value

    lowest, highest = good
    for value in good:
        assert check_gate_value(key, value) == value
    for value in bad:
        with pytest.raises(ValueError) as caught:
            check_gate_value(key, value)
        assert str(caught.value) == f"expected a whole number from {lowest} to {highest}, found {value}"
    for value in (1.5, "3", True):
        with pytest.raises(ValueError) as caught:
            check_gate_value(key, value)
        assert str(caught.value) == f"expected a whole number from {lowest} to {highest}, found {value!r}"


def test_fraction_messages_and_the_full_range():
    assert parse_fraction(1.0) == 1.0 and parse_fraction("100%") == 1.0 and parse_fraction(" 50% ") == 0.5
    form = 'expected a fraction such as 0.001 or a percentage such as "0.1%", found '
    for bad in (True, "abc", [0.1]):
        with pytest.raises(ValueError) as caught:
            parse_fraction(bad)
        assert str(caught.value) == form + repr(bad)
    for bad in (1.5, "-1%", float("nan")):
        with pytest.raises(ValueError) as caught:
            parse_fraction(bad)
        assert str(caught.value) == f"expected a fraction from 0 to 1 (0% to 100%), found {bad!r}"


def test_percentages_are_written_with_three_significant_digits():
    from dodgeshade.diff.gates import percent

    fractions = (0, 0.001, 0.5, 1 / 3, 1.0, 2.5e-6)
    assert [percent(f) for f in fractions] == ["0%", "0.1%", "50%", "33.3%", "100%", "0.00025%"]


def test_an_identical_comparison_reports_zeros_everywhere():
    from dodgeshade.diff.gates import identical_comparison

    c = identical_comparison(4, 3, Gates(max_fraction=0.01, blob_limit=9, hard_cap=7))
    assert c.as_dict() == {
        "identical": True,
        "passed": True,
        "size": [4, 3],
        "gates": [
            {"gate": "fraction", "passed": True, "value": 0, "limit": 0.01, "why": "identical pixels"},
            {"gate": "blob", "passed": True, "value": 0, "limit": 9, "why": "identical pixels"},
            {"gate": "hard_cap", "passed": True, "value": 0, "limit": 7, "why": "identical pixels"},
        ],
        "metrics": {
            "max_error": 0,
            "mean_error": 0.0,
            "rmse": 0.0,
            "psnr_db": None,
            "ssim": 1.0,
            "flip": None,
            "changed_pixels": 0,
            "over_pixels": 0,
            "over_fraction": 0.0,
            "largest_blob_pixels": 0,
        },
        "largest_blob": None,
        "worst_pixel": None,
    }
    assert c.failed == [] and c.badness() == (0, 0, 0, 0.0)


def test_a_failing_comparison_as_a_record():
    a = base_frame(20, 30)
    b = with_sprite(a, 10, 5, size=4, counts=40)
    b[0, 0] = shifted(a[0:1, 0:1], 100)[0, 0]
    c = compare(a, b, Gates(max_fraction="10%"), flip=False)
    record = c.as_dict()
    assert record["identical"] is False and record["passed"] is False and record["size"] == [30, 20]
    assert record["largest_blob"] == {"pixels": 16, "box": [10, 5, 13, 8], "blobs": 2}
    assert record["worst_pixel"] == [0, 0] and record["metrics"]["max_error"] == 100
    assert [g["gate"] for g in record["gates"]] == ["fraction", "blob", "hard_cap"]
    assert [(g["passed"], g["value"], g["limit"]) for g in record["gates"]] == [
        (True, 17 / 600, 0.1),
        (False, 16, 16),
        (False, 100, 64),
    ]
    assert record["gates"][2]["why"] == (
        "the largest difference is 100 counts, at pixel (0, 0); no pixel may differ by more than 64"
    )
    assert record["gates"][0]["why"] == "17 of 600 pixels (2.83%) differ by more than 3 counts; at most 10% may"
    assert c.badness() == (2, 17, 100, c.metrics["rmse"])
    assert c.blob.describe_box() == "x 10-13, y 5-8"


def test_gates_describe_themselves_and_replace_one_value():
    g = Gates().replace(threshold=5)
    assert (g.threshold, g.max_fraction, g.blob_limit, g.hard_cap) == (5, 0.001, 16, 64)
    assert g.as_dict() == {"threshold": 5, "max_fraction": 0.001, "blob_limit": 16, "hard_cap": 64}
    assert g.describe() == (
        "over = a channel off by more than 5 counts; at most 0.1% over; "
        "blobs under 16 pixels; no pixel off by more than 64"
    )
    with pytest.raises(ValueError):
        Gates().replace(hard_cap=300)


def test_among_one_pixel_blobs_the_first_in_reading_order_is_reported():
    mask = np.zeros((6, 9), bool)
    mask[1, 7] = mask[3, 2] = mask[5, 5] = True
    assert largest_blob(mask) == type(largest_blob(mask))(1, (7, 1, 7, 1), 3)
    mask[4, 3] = True  # touching (3, 2) at a corner: one blob of 2
    blob = largest_blob(mask)
    assert (blob.pixels, blob.box, blob.blobs) == (2, (2, 3, 3, 4), 3)


def test_every_metric_is_reported():
    a = base_frame(24, 32)
    b = with_sprite(a, 4, 4, size=4, counts=40)
    b[20, 30] = shifted(a[20:21, 30:31], 1)[0, 0]  # one more changed pixel, not over
    c = compare(a, b)
    m = c.metrics
    assert set(m) == {
        "max_error",
        "mean_error",
        "rmse",
        "psnr_db",
        "ssim",
        "flip",
        "changed_pixels",
        "over_pixels",
        "over_fraction",
        "largest_blob_pixels",
    }
    assert m["changed_pixels"] == 17 and m["over_pixels"] == 16 and m["largest_blob_pixels"] == 16
    assert m["ssim"] < 1.0 and c.gates == Gates()
    # FLIP needs the optional flip_evaluator package; without it the metric is None, not a failure.
    assert m["flip"] is None or 0.0 < m["flip"] < 1.0
    assert compare(a, b, flip=False).metrics["flip"] is None
    quiet = compare(a, shifted(a, 1))  # changed everywhere by one count: no over pixels, no blob
    assert quiet.metrics["largest_blob_pixels"] == 0 and quiet.results[1].value == 0 and quiet.blob is None
    assert quiet.metrics["ssim"] < 1.0  # one-count changes count for SSIM too
    gates = Gates(threshold=5)
    assert compare(a, b, gates).gates is gates and compare(a, a.copy(), gates).gates is gates
    same = compare(a, a.copy())
    assert (same.width, same.height) == (32, 24)


def test_exactly_the_allowed_fraction_passes():
    a = base_frame(10, 10)
    b = a.copy()
    b[5, 5] = shifted(a[5:6, 5:6], 50)[0, 0]  # 1 of 100 pixels
    assert compare(a, b, Gates(max_fraction=0.01), flip=False).results[0].passed
    assert not compare(a, b, Gates(max_fraction=0.009), flip=False).results[0].passed


def test_images_of_different_sizes_are_refused_naming_both():
    with pytest.raises(ValueError) as caught:
        compare(np.zeros((2, 5, 3), np.uint8), np.zeros((4, 7, 3), np.uint8))
    assert str(caught.value) == "sizes differ: 5x2 and 7x4"
