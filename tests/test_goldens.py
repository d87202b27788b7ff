"""Our own golden images: every case of tests/golden/cases.toml rendered on OSMesa (in this
process) and on EGL (in a child process: PyOpenGL fixes one platform per process) and diffed
against tests/golden/<case>/ (golden/ beside this file: the plugin's default) by the
golden_frames fixture with the default gates. A failure
says where its diff report is; --dodgeshade-report=DIR writes the whole session's report."""

import pytest
from golden_cases import ROOT, load_cases

CASES = load_cases()


@pytest.mark.parametrize("platform", ["osmesa", "egl"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_golden(name, platform, golden_frames):
    case = CASES[name]
    golden_frames.check(
        name,
        ROOT / case["config"],
        inputs=ROOT / case["inputs"],
        frames=case["frames"],
        size=case["size"],
        shading=case.get("shading", "auto"),
        platform=platform,
    )
