"""Golden-image diffs: compare rendered frames with approved goldens under gates that tell
harmless noise (small, scattered) from a real change (a large error, or a connected blob).

In: two PNG files, or two render output folders (frames matched by name), and the gates.
Out: a verdict per frame and in all, the metrics, the environment fingerprint, Markdown and an
HTML report; golden updates.

Modules:
- gates: `Gates` and `compare`, two pixel arrays judged
- metrics: the error measures every command reports (SSIM, FLIP, counts)
- blobs: the largest connected blob of changed pixels
- images: decoding PNGs to RGB arrays
- folders: where a side's frames are, and a frame's approved alternates
- overrides: per-frame gates from dodgeshade-gates.toml, with reasons
- paths: `diff_paths`, a whole diff (`DiffResult`, `FrameVerdict`)
- environment: where each side was rendered, and the diffing machine
- markdown: the summary and table for a CI job's page
- report: the self-contained HTML report
- visuals: the pictures of a differing frame (amplified difference, mask, zoom)
- goldens: `golden update`'s plan and its application
- cli: the `diff` and `golden update` commands

`diff_paths`, `compare` and `Gates` are importable from here; the command line (`dodgeshade
diff`, `dodgeshade golden update`) and `dodgeshade.testing.assert_frames_match` are thin
layers over them.
"""

from dodgeshade.lazy import lazy_exports

__all__ = ["Comparison", "DiffResult", "FrameVerdict", "Gates", "compare", "diff_paths"]

_HOMES = {
    "Comparison": "gates",
    "Gates": "gates",
    "compare": "gates",
    "DiffResult": "paths",
    "FrameVerdict": "paths",
    "diff_paths": "paths",
}


__getattr__ = lazy_exports(__name__, _HOMES)
