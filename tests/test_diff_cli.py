"""`dodgeshade diff` and `golden update` through the command line: exit codes, messages, the
JSON and HTML report; and the Python API, dodgeshade.testing.assert_frames_match."""

import json
import re

import pytest
from conftest import assert_clean_error, run_cli
from test_diff_gates import base_frame, save_png, shifted, with_sprite
from test_diff_goldens import frame, render_folder

from dodgeshade.diff.overrides import OVERRIDES_FILE
from dodgeshade.testing import assert_frames_match


@pytest.fixture
def run_pair(tmp_path):
    """Goldens and an actual render folder: f0 identical, f1 +1 noise, f2 a wrong sprite (16 of
    19,200 pixels: under the fraction, so that only the blob gate fails)."""
    a, b, c = (base_frame(120, 160, seed=s) for s in (1, 2, 3))
    goldens = render_folder(tmp_path / "goldens", {"frame_000000": a, "frame_000001": b, "frame_000002": c})
    actual = render_folder(
        tmp_path / "out",
        {"frame_000000": a, "frame_000001": shifted(b, 1), "frame_000002": with_sprite(c, 30, 20, 4, 40)},
    )
    return goldens, actual


def test_matching_folders_exit_0(tmp_path):
    goldens = render_folder(tmp_path / "goldens", {"frame_000000": frame(1)})
    actual = render_folder(tmp_path / "out", {"frame_000000": frame(1)})
    result = run_cli("diff", goldens, actual)
    assert result.returncode == 0, result.stderr
    assert "1 identical" in result.stdout and "OK" in result.stdout


def test_differences_exit_1_naming_the_frame_and_the_gate(run_pair):
    goldens, actual = run_pair
    result = run_cli("diff", goldens, actual)
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert re.search(r"frame_000002: DIFFERS .*blob gate failed: .*16 pixels", result.stderr)
    assert "frame_000001" not in result.stderr  # within tolerance: only in the summary
    assert "1 identical, 1 within tolerance, 1 differ" in result.stderr
    # Looser gates on the command line approve it.
    assert run_cli("diff", goldens, actual, "--blob-limit", "17").returncode == 0


def test_a_size_mismatch_exits_2(tmp_path):
    golden = save_png(tmp_path / "g.png", base_frame(60, 80))
    actual = save_png(tmp_path / "a.png", base_frame(61, 80))
    assert_clean_error(run_cli("diff", golden, actual), "80 x 61 pixels but its golden", "80 x 60")


def test_an_unreadable_png_exits_2(tmp_path):
    golden = save_png(tmp_path / "g.png", base_frame(60, 80))
    bad = tmp_path / "a.png"
    bad.write_bytes(golden.read_bytes()[:200])
    assert_clean_error(run_cli("diff", golden, bad), str(bad), "cannot be decoded as a PNG")


def test_an_empty_actual_folder_fails_and_an_absent_one_exits_2(tmp_path):
    goldens = render_folder(tmp_path / "goldens", {"f": frame(1)})
    (tmp_path / "empty").mkdir()
    result = run_cli("diff", goldens, tmp_path / "empty")
    assert result.returncode == 1 and "f: MISSING" in result.stderr  # every golden is missing, not bad input
    assert_clean_error(run_cli("diff", goldens, tmp_path / "absent"), "does not exist")


def test_an_override_without_a_reason_exits_2(tmp_path):
    goldens = render_folder(tmp_path / "goldens", {"f": frame(1)})
    (goldens / OVERRIDES_FILE).write_text("[gates]\nthreshold = 9\n")
    assert_clean_error(run_cli("diff", goldens, goldens), OVERRIDES_FILE, "[gates]", "must carry a reason")


def test_bad_gate_options_exit_2():
    result = run_cli("diff", "a", "b", "--max-fraction", "lots")
    assert result.returncode == 2 and "Traceback" not in result.stderr and "--max-fraction" in result.stderr


def test_json_output_and_the_report_hold_the_same_verdicts(run_pair, tmp_path):
    goldens, actual = run_pair
    result = run_cli("diff", goldens, actual, "--json", "--report", tmp_path / "report")
    assert result.returncode == 1
    printed = json.loads(result.stdout)
    saved = json.loads((tmp_path / "report" / "report.json").read_text())
    assert printed == saved
    assert printed["ok"] is False and printed["counts"]["differ"] == 1
    wrong = next(f for f in printed["frames"] if f["name"] == "frame_000002")
    assert wrong["status"] == "differ"
    gates = {g["gate"]: g["passed"] for g in wrong["comparison"]["gates"]}
    assert gates == {"fraction": True, "blob": False, "hard_cap": True}
    assert wrong["comparison"]["largest_blob"]["box"] == [30, 20, 33, 23]
    assert printed["environment"]["actual"]["platform"] == "osmesa"
    assert printed["report"].endswith("index.html")


def test_the_report_is_self_contained_and_escapes_names(tmp_path):
    hostile = "<img src=x onerror=alert(1)>&'\""
    a = frame(1)
    goldens = render_folder(tmp_path / "goldens", {hostile: a})
    actual = render_folder(tmp_path / "out", {hostile: with_sprite(a, 10, 10, 5, 50)})
    (actual / "manifest.json").write_text(
        json.dumps({"platform": "<b>egl</b>", "gl": {"renderer": "<script>x</script>"}})
    )
    result = run_cli("diff", goldens, actual, "--report", tmp_path / "report")
    assert result.returncode == 1, result.stderr
    page = (tmp_path / "report" / "index.html").read_text()
    assert "<img src=x" not in page and "&lt;img src=x onerror=alert(1)&gt;&amp;&#x27;&quot;" in page
    assert "<script" not in page and "&lt;script&gt;" in page and "<b>egl" not in page
    assert "http:" not in page and "https:" not in page
    sources = re.findall(r'src="([^"]*)"', page)
    assert len(sources) == 7 and all(s.startswith("data:image/png;base64,") for s in sources)
    assert "Content-Security-Policy" in page


def test_golden_update_through_the_command_line(run_pair):
    goldens, actual = run_pair
    dry = run_cli("golden", "update", goldens, actual, "--dry-run")
    assert dry.returncode == 0 and "would replace" in dry.stdout and "Nothing was written" in dry.stdout
    assert run_cli("diff", goldens, actual).returncode == 1
    done = run_cli("golden", "update", goldens, actual)
    assert done.returncode == 0 and "1 replaced, 0 added, 2 kept" in done.stdout
    assert run_cli("diff", goldens, actual).returncode == 0


def test_assert_frames_match_passes_and_fails_like_diff(run_pair, tmp_path):
    goldens, actual = run_pair
    assert assert_frames_match(goldens, actual, blob_limit=17).ok
    with pytest.raises(AssertionError) as info:
        assert_frames_match(goldens, actual, report_dir=tmp_path / "rep")
    message = str(info.value)
    assert "frame_000002: DIFFERS" in message and "blob gate failed" in message
    assert f"report: {tmp_path / 'rep' / 'index.html'}" in message
    assert (tmp_path / "rep" / "index.html").is_file()
    with pytest.raises(TypeError, match="blob_size"):
        assert_frames_match(goldens, actual, blob_size=3)


def test_assert_frames_match_reports_to_a_temporary_folder_by_default(run_pair):
    goldens, actual = run_pair
    with pytest.raises(AssertionError) as info:
        assert_frames_match(goldens, actual)
    path = re.search(r"report: (.+)$", str(info.value)).group(1)
    assert path.endswith("index.html") and "frame_000002" in open(path).read()


def test_the_diff_benchmark_runs_and_checks_its_cases():
    from dodgeshade.bench.diff import bench_diff, diff_table

    result = bench_diff(quick=True)
    names = [c["name"] for c in result["cases"]]
    assert names == [
        "identical files",
        "identical pixels, other bytes",
        "differing: a wrong 4 x 4 sprite",
        "differing: +1 count everywhere",
    ]
    assert all(len(c["samples_s"]) == result["repeats"] for c in result["cases"])
    table = diff_table(result)
    assert len(table) == 4 + len(names) and all(name in "\n".join(table) for name in names)


def test_listing_the_commands_does_not_import_the_diff_machinery():
    import subprocess
    import sys

    code = "import sys, dodgeshade.diff.cli; print(sorted(m for m in ('numpy', 'scipy', 'PIL') if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.strip() == "[]", (done.stdout, done.stderr)
