"""Golden-image assertions for users' own tests.

    from dodgeshade.testing import assert_frames_match

    def test_title_screen(tmp_path):
        render(..., out=tmp_path / "out")
        assert_frames_match("tests/goldens/title", tmp_path / "out", threshold=4)

On a mismatch the AssertionError says what `dodgeshade diff` would say, and where the HTML
report is. Bad input (an unreadable PNG, a size mismatch) raises dodgeshade.errors.UserError.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

__all__ = ["assert_frames_match"]


def assert_frames_match(expected, actual, *, report_dir=None, report_limit: int = 50, **gates):
    """Assert that ACTUAL (a PNG or render output folder) matches EXPECTED (goldens) under the
    gates: threshold, max_fraction (0.001 or "0.1%"), blob_limit, hard_cap, with the same
    defaults, alternates and override file as `dodgeshade diff`. On a mismatch the report is
    written to `report_dir` (default: a new temporary folder). Returns the DiffResult."""
    from dodgeshade.diff.gates import GATE_KEYS, Gates
    from dodgeshade.diff.paths import diff_paths
    from dodgeshade.diff.report import write_report

    unknown = sorted(set(gates) - set(GATE_KEYS))
    if unknown:
        raise TypeError(f"assert_frames_match() got unknown gate {unknown[0]!r}; the gates are {', '.join(GATE_KEYS)}")
    result = diff_paths(expected, actual, Gates(**gates))
    if result.ok:
        return result
    if report_dir is None:
        report_dir = tempfile.mkdtemp(prefix="dodgeshade-diff-")
    write_report(result, Path(report_dir), limit=report_limit)
    raise AssertionError("\n".join(result.lines()))
