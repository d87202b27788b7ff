"""What one golden check came to, in a form that travels between processes (plain JSON types),
so that parallel test workers can hand their outcomes to the process that writes the report."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

PASSED, FAILED, APPROVED, ERROR = "passed", "failed", "approved", "error"
VERDICTS = (FAILED, ERROR, APPROVED, PASSED)  # the order the report lists them in


@dataclass
class CheckOutcome:
    case: str
    test: str  # the pytest node id
    status: str  # one of VERDICTS
    summary: str  # one line
    lines: list[str] = field(default_factory=list)  # the failure text, or what was approved
    brief: str = ""  # what failed, in a few words (the first failing frame's)
    golden_dir: str = ""
    golden_root: str = ""  # the goldens root the case lies under
    platform: str | None = None
    driver: str | None = None  # the GL renderer of the render
    frames_used: list[str] | None = None  # frame names this check rendered; None: unknown (the render failed)
    counts: dict | None = None  # the diff's counts of frames by status
    report: str | None = None  # this check's own diff report page, when it failed
    report_slug: str | None = None  # its folder name under the session report's cases/
    render_key: str | None = None
    render: str | None = None  # the render, the platform aside: one per golden folder
    hashes: dict | None = None  # frame name -> pixel sha256, when a hash library is in use
    hash_key: str | None = None  # the case's key in the hash library
    record_hashes: bool = False  # updating: these hashes go into the hash library
    fallback: bool = False  # the hash library did not match, the golden images were diffed instead
    result_slug: str | None = None  # its folder under the results folder, when it failed
    thumbnails: list[dict] = field(default_factory=list)  # {"caption": str, "png_base64": str}

    @property
    def ok(self) -> bool:
        return self.status in (PASSED, APPROVED)

    def as_dict(self, *, thumbnails: bool = True) -> dict:
        out = asdict(self)
        if not thumbnails:
            out.pop("thumbnails")
        return out

    @classmethod
    def from_dict(cls, data: dict) -> CheckOutcome:
        return cls(**data)
