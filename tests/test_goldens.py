"""Our own golden images: each case rendered on OSMesa and on EGL, diffed with the default
gates. A failure leaves its HTML report in out/golden-report/PLATFORM/CASE/index.html."""

import pytest

from dodgeshade.testing import assert_frames_match

from golden_cases import GOLDEN, REPORTS, load_cases, render_case

CASES = load_cases()


@pytest.mark.parametrize("platform", ["osmesa", "egl"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_golden(name, platform, tmp_path):
    done = render_case(CASES[name], tmp_path, platform)
    assert done.returncode == 0, done.stderr
    assert_frames_match(GOLDEN / name, tmp_path, report_dir=REPORTS / platform / name)
