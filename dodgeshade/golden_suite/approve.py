"""Approving a check's frames into its golden folder (what --dodgeshade-update, --from-results
and `dodgeshade golden approve` do): the rules of `golden update` (a frame within the gates is
left alone, a differing one replaces the golden it came closest to, a new one is added, nothing
that does not decode), and one more: a golden belongs to the platform that rendered it, so a
frame replaces only its own platform's golden (or one of no recorded platform). A frame that
differs from another platform's golden is refused, or with `add_alternate` approved beside it
as the next NAME.altN.png. A check either writes all its frames or, refused, none."""

from __future__ import annotations

import fcntl
import os
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.diff.folders import split_alternate
from dodgeshade.diff.paths import FrameVerdict, shown
from dodgeshade.errors import UserError
from dodgeshade.golden_suite.records import GoldenRecord
from dodgeshade.golden_suite.renders import Identity

ALTERNATE_HINT = (
    "to keep both, run with --dodgeshade-add-alternate (it approves this frame beside the other as an alternate), "
    'or give each platform its own case (golden_frames.check(f"{case}-{platform}", ...))'
)


@dataclass
class Approval:
    written: list[tuple[Path, str]] = field(default_factory=list)  # (golden file, what was done and why)
    refused: list[str] = field(default_factory=list)  # one line per frame that may not be approved
    kept: int = 0  # frames within the gates, left alone
    counts: dict = field(default_factory=dict)

    def lines(self, case: str) -> list[str]:
        name = shown(case)
        if self.refused:
            return [f"{name}: {line}" for line in self.refused] + [f"{name}: nothing was written for this check."]
        return [f"{name}: {what}" for _, what in self.written]


@contextmanager
def folder_lock(folder: Path):
    """An exclusive flock on the golden folder itself while it is read and written, so that two
    parallel workers approving one case take turns (no file is created for it)."""
    fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing drops the lock


def next_alternate(goldens: list[Path]) -> Path:
    numbers = [split_alternate(p.name[:-4])[1] for p in goldens]
    return goldens[0].parent / f"{split_alternate(goldens[0].name[:-4])[0]}.alt{max(numbers) + 1}.png"


def destination(verdict: FrameVerdict, record: GoldenRecord, me: Identity, add_alternate: bool) -> Path | str:
    """Where a differing frame goes, or (a str) why it may not go anywhere."""
    closest = verdict.golden
    owner = record.owner(closest)
    if owner is None or owner.same(me):
        return closest
    mine = [g for g in verdict.goldens if (o := record.owner(g)) is not None and o.same(me)]
    if mine:
        return mine[0]
    if add_alternate:
        return next_alternate(verdict.goldens)
    return (
        f"{shown(verdict.name)} differs from {shown(closest.name)}, which {owner} rendered; this check renders on "
        f"{me}, and an update never replaces another platform's golden"
    )


def approve_frames(
    golden_dir: Path,
    actual_dir: Path,
    gates,
    me: Identity,
    *,
    test: str,
    case: str,
    render: str | None,
    add_alternate: bool = False,
) -> Approval:
    """Approve the frames of `actual_dir` into `golden_dir` (created if needed) and record them."""
    from dodgeshade.diff.goldens import plan_update
    from dodgeshade.diff.images import read_bytes
    from dodgeshade.outputs.atomic import write_bytes_atomic

    try:
        golden_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot be created as the golden folder ({exc.strerror or exc}).", path=golden_dir) from None
    with folder_lock(golden_dir):
        record = GoldenRecord.read(golden_dir)
        before = record.as_dict()
        plan = plan_update(golden_dir, actual_dir, gates)
        approval = Approval(kept=sum(1 for f in plan.result.frames if f.ok), counts=plan.result.counts())
        copies = []
        for copy in plan.replaced:
            where = destination(copy.verdict, record, me, add_alternate)
            if isinstance(where, str):
                approval.refused.append(where)
            elif where in copy.verdict.goldens:
                copies.append((copy.source, where, f"replaced {shown(where)} ({copy.why})"))
            else:
                copies.append((copy.source, where, f"added {shown(where)} ({copy.why}, as a new alternate)"))
        copies += [(c.source, c.destination, f"added {shown(c.destination)} (new)") for c in plan.added]
        if approval.refused:
            approval.refused.append(ALTERNATE_HINT.replace("{case}", shown(case)))
            return approval
        for source, target, what in copies:
            data = read_bytes(source)
            try:
                write_bytes_atomic(target, data)
            except OSError as exc:
                raise UserError(f"cannot be written ({exc.strerror or exc}).", path=target) from None
            record.note(target, data, me, test)
            approval.written.append((target, what))
        for verdict in plan.result.frames:
            if verdict.ok and not record.owns(verdict.golden):
                # a golden a check passed against is a golden: recorded, rendered by no one known
                record.note(verdict.golden, read_bytes(verdict.golden), None, test)
        record.case = case
        if copies:
            record.render = render
        if record.as_dict() != before:  # an update that changes nothing leaves the record alone
            record.write()
    return approval
