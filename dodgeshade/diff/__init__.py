"""Golden-image diffs: compare rendered frames with approved goldens under gates that tell
harmless noise (small, scattered) from a real change (a large error, or a connected blob).

`diff_paths` runs a whole comparison (files or render folders); `compare` judges two pixel
arrays; `Gates` holds the limits. The command line (`dodgeshade diff`, `dodgeshade golden
update`) and `dodgeshade.testing.assert_frames_match` are thin layers over these.
"""

__all__ = ["Comparison", "DiffResult", "FrameVerdict", "Gates", "compare", "diff_paths"]

_HOMES = {
    "Comparison": "gates",
    "Gates": "gates",
    "compare": "gates",
    "DiffResult": "run",
    "FrameVerdict": "run",
    "diff_paths": "run",
}


def __getattr__(name):
    # Imported on first use: `dodgeshade --help` loads dodgeshade.diff.cli, which must not pull in numpy and scipy.
    if name in _HOMES:
        import importlib

        return getattr(importlib.import_module(f"dodgeshade.diff.{_HOMES[name]}"), name)
    raise AttributeError(f"module 'dodgeshade.diff' has no attribute {name!r}")
