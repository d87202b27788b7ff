"""`dodgeshade golden approve RESULTS_DIR`: approving a results folder without rendering again.
The command joins the `golden` group of dodgeshade.diff.cli here (the golden suite sits above
the diff), and imports the suite only when it runs, so that --help stays fast."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from dodgeshade.cli_options import echo_json, json_option, quiet_option
from dodgeshade.diff.cli import golden
from dodgeshade.errors import EXIT_MISMATCH, UserError


def approve_command(
    results_dir: Path, root: Path, hash_library: str | None, add_alternate: bool, dry_run: bool
) -> tuple[list[str], bool]:
    from dodgeshade.golden_suite.hashes import HashLibrary
    from dodgeshade.golden_suite.results import Results, approve_results
    from dodgeshade.outputs.policy import overlap

    results = Results.read(results_dir)
    if not root.is_dir():
        raise UserError("is not a folder; --root names the project folder that was pytest's rootdir.", path=root)
    library = None
    if hash_library is not None:
        library = HashLibrary.read(Path(hash_library), may_be_missing=True)
        if overlap(library.path, results_dir) in ("is", "is inside"):
            raise UserError(
                "lies inside the results folder; keep the hash library with the project.", path=library.path
            )
    for check in results.checks.values():
        golden = root / check.golden_from_rootdir
        if overlap(golden, results_dir):
            raise UserError(
                f"the golden folder {golden} of {check.case!r} overlaps the results folder; approve from a results "
                "folder kept apart from the goldens.",
                path=results_dir,
            )
    lines, ok = approve_results(
        results, root.resolve(), hash_library=library, add_alternate=add_alternate, dry_run=dry_run
    )
    n = len(results.checks)
    lines.append(
        f"{n} check{'s' if n != 1 else ''} in {results_dir}: "
        + ("nothing was written (--dry-run)." if dry_run else "approved." if ok else "some frames were refused.")
    )
    return lines, ok


@golden.command()
@click.argument("results_dir", metavar="RESULTS_DIR")
@click.option(
    "--root",
    metavar="DIR",
    default=".",
    show_default=True,
    help="The project folder that was pytest's rootdir when the results were written; golden folders are found "
    "from it.",
)
@click.option(
    "--hash-library",
    metavar="FILE",
    help="Also record the frames' pixel hashes in this hash library (created if missing).",
)
@click.option(
    "--add-alternate",
    is_flag=True,
    help="Approve a frame that differs from another platform's golden as an alternate beside it instead of "
    "refusing it.",
)
@click.option("--dry-run", is_flag=True, help="Say what would be approved; write nothing.")
@quiet_option
@json_option
def approve(results_dir, root, hash_library, add_alternate, dry_run, quiet, as_json):
    """Approve the failing checks of a results folder (pytest --dodgeshade-results=RESULTS_DIR, for
    instance an artifact downloaded from CI) without rendering again: their frames go into their
    golden folders with the rules of `golden update`, and with --hash-library their hashes into
    the library. Exit 1 if a frame was refused (it differs from another platform's golden)."""
    lines, ok = approve_command(Path(results_dir), Path(root), hash_library, add_alternate, dry_run)
    if as_json:
        echo_json({"results": str(results_dir), "ok": ok, "dry_run": dry_run, "lines": lines})
    else:
        click.echo("\n".join(lines))
    if not ok:
        sys.exit(EXIT_MISMATCH)
