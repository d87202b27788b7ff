"""The HTML report opens in headless Chromium and shows the failing frame (a screenshot test)."""

import shutil
import subprocess

import numpy as np
from conftest import require_system
from PIL import Image
from test_diff_gates import shifted
from test_diff_goldens import render_folder

from dodgeshade.diff.paths import diff_paths
from dodgeshade.diff.report import write_report

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
MAGENTA = (255, 0, 255)


def screenshot(page, out, tmp_path):
    profile = tmp_path / f"profile-{out.stem}"
    command = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        f"--screenshot={out}",
        "--window-size=1280,1400",
        page.resolve().as_uri(),
    ]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert out.is_file(), f"chromium wrote no screenshot (exit {done.returncode}): {done.stderr[-2000:]}"
    return np.asarray(Image.open(out).convert("RGB"))


def magenta_pixels(shot):
    r, g, b = (shot[:, :, i].astype(int) for i in range(3))
    return int(np.count_nonzero((r > 230) & (g < 40) & (b > 230)))


def test_the_report_opens_in_chromium_and_shows_the_failing_frame(tmp_path):
    require_system(CHROMIUM is not None, "chromium, for the report's screenshot", "chromium")
    grey = np.full((240, 320, 3), 128, np.uint8)
    wrong = grey.copy()
    wrong[100:124, 150:174] = MAGENTA  # a pure magenta sprite: nothing else in the page has that colour
    goldens = render_folder(tmp_path / "goldens", {"frame_000007": grey})
    failing = diff_paths(goldens, render_folder(tmp_path / "bad", {"frame_000007": wrong}))
    assert not failing.ok
    page = write_report(failing, tmp_path / "report-bad")
    shot = screenshot(page, tmp_path / "bad.png", tmp_path)
    assert magenta_pixels(shot) > 2000, "the failing frame's magenta sprite is not in the screenshot"

    # The same page for a frame that only changed by one count has no magenta: the test can fail.
    changed = diff_paths(goldens, render_folder(tmp_path / "near", {"frame_000007": shifted(grey, 1)}))
    assert changed.ok
    shot = screenshot(write_report(changed, tmp_path / "report-near"), tmp_path / "near.png", tmp_path)
    assert magenta_pixels(shot) == 0


def test_the_zoom_holds_the_blob_even_when_it_is_a_long_edge():
    from dodgeshade.diff import visuals
    from dodgeshade.diff.blobs import largest_blob

    delta = np.zeros((200, 300), np.uint8)
    delta[20:24, 40:44] = 50  # a 4 x 4 sprite: the zoom is centred on it
    over = delta > 3
    x0, y0, x1, y1 = visuals.worst_region(delta, over, largest_blob(over), None)
    assert (x0, y0, x1 - x0, y1 - y0) == (25, 5, 32, 32) and over[y0:y1, x0:x1].sum() == 16
    edge = np.zeros((200, 300), np.uint8)
    for x in range(10, 290):  # a diagonal edge 280 pixels long: its box's middle is empty
        edge[10 + x * 170 // 290, x] = 20
    edge[150, 250] = 90
    over = edge > 3
    blob = largest_blob(over)
    x0, y0, x1, y1 = visuals.worst_region(edge, over, blob, (250, 150))
    assert x1 - x0 == 128 and over[y0:y1, x0:x1].any()


def test_the_difference_is_amplified_so_that_the_threshold_shows():
    from dodgeshade.diff import visuals

    absdiff = np.zeros((4, 4, 3), np.uint8)
    absdiff[0, 0] = (1, 0, 0)
    absdiff[1, 1] = (4, 4, 4)
    picture, gain = visuals.amplified_difference(absdiff, threshold=3)
    assert gain == 48 and tuple(picture[0, 0]) == (48, 0, 0) and tuple(picture[1, 1]) == (192, 192, 192)
