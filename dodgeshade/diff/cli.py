"""`dodgeshade diff` and `dodgeshade golden update`: thin click commands over dodgeshade.diff.
Only click is imported here, so that `dodgeshade --help` stays fast."""

from __future__ import annotations

import sys

import click

from dodgeshade.cli_options import echo_json, json_option, quiet_option
from dodgeshade.errors import EXIT_MISMATCH

MAX_REPORT_LIMIT = 100_000  # frames with pictures in one page; more would make a page no browser opens

# The defaults of dodgeshade.diff.gates.Gates, repeated so that --help does not import numpy;
# a test checks that they agree.
DEFAULTS = {"threshold": 3, "max_fraction": 0.001, "blob_limit": 16, "hard_cap": 64}


class Fraction(click.ParamType):
    name = "FRACTION"

    def convert(self, value, param, ctx):
        from dodgeshade.diff.gates import parse_fraction

        if isinstance(value, float):
            return value
        try:
            return parse_fraction(value)
        except ValueError as exc:
            self.fail(str(exc), param, ctx)


def gate_options(command):
    options = [
        click.option(
            "--threshold",
            type=click.IntRange(0, 255),
            default=DEFAULTS["threshold"],
            show_default=True,
            help="Counts: a pixel is over when its largest channel difference exceeds this.",
        ),
        click.option(
            "--max-fraction",
            type=Fraction(),
            default=DEFAULTS["max_fraction"],
            show_default=True,
            help='Largest share of over pixels, as a fraction (0.001) or a percentage ("0.1%").',
        ),
        click.option(
            "--blob-limit",
            type=click.IntRange(1, 2**31),  # the gate's own range (diff.gates)
            default=DEFAULTS["blob_limit"],
            show_default=True,
            help="A connected blob of this many over pixels fails (16: a 4 x 4 sprite).",
        ),
        click.option(
            "--hard-cap",
            type=click.IntRange(0, 255),
            default=DEFAULTS["hard_cap"],
            show_default=True,
            help="No pixel may differ by more than this many counts.",
        ),
    ]
    for option in reversed(options):
        command = option(command)
    return command


def _gates(threshold, max_fraction, blob_limit, hard_cap):
    from dodgeshade.diff.gates import Gates

    return Gates(threshold=threshold, max_fraction=max_fraction, blob_limit=blob_limit, hard_cap=hard_cap)


@click.command(short_help="Compare frames with approved goldens; exit 0 match, 1 differences, 2 bad input.")
@click.argument("expected", metavar="EXPECTED")
@click.argument("actual", metavar="ACTUAL")
@click.option("--report", "report_dir", type=click.Path(file_okay=False), help="Write index.html and report.json here.")
@click.option("--json", "as_json", is_flag=True, help="Print the verdicts as JSON (what report.json holds).")
@click.option(
    "--markdown",
    "markdown_path",
    type=click.Path(dir_okay=False),
    help="Also write a short markdown summary here (for a pull-request comment or $GITHUB_STEP_SUMMARY).",
)
@gate_options
@click.option(
    "--report-limit",
    type=click.IntRange(1, MAX_REPORT_LIMIT),
    default=50,
    show_default=True,
    help="Frames shown with pictures in the report; the rest are listed.",
)
@click.option("-v", "--verbose", is_flag=True, help="List every frame, not only those that fail.")
@quiet_option
def diff(
    expected,
    actual,
    report_dir,
    as_json,
    markdown_path,
    threshold,
    max_fraction,
    blob_limit,
    hard_cap,
    report_limit,
    verbose,
    quiet,
):
    """Compare frames with approved goldens: two PNG files, or two render output folders
    (frames matched by name). Exit 0 if every frame matches a golden, 1 if any differs, is
    missing or is new, 2 on bad input. The gates are in docs/goldens.md; a dodgeshade-gates.toml
    next to the goldens overrides them per test, with a reason."""
    from dodgeshade.diff.markdown import MARKDOWN_FILE
    from dodgeshade.diff.paths import diff_paths
    from dodgeshade.diff.report import report_folder
    from dodgeshade.outputs import Outputs
    from dodgeshade.progress import reporter

    outputs = Outputs({"EXPECTED": expected, "ACTUAL": actual})  # before the diff, which can take minutes
    outputs.file("--markdown", markdown_path, MARKDOWN_FILE)
    outputs.owned("--report", report_folder(report_dir) if report_dir else None).check()
    result = diff_paths(
        expected, actual, _gates(threshold, max_fraction, blob_limit, hard_cap), progress=reporter("diff", quiet)
    )
    if report_dir:
        from dodgeshade.diff.report import write_report

        write_report(result, report_dir, limit=report_limit)
    if markdown_path:
        from dodgeshade.diff.markdown import diff_markdown, write_markdown

        write_markdown(markdown_path, diff_markdown(result))
    if as_json:
        echo_json(result.as_dict())
    else:
        click.echo("\n".join(result.lines(verbose=verbose)), err=not result.ok)
    if not result.ok:
        sys.exit(EXIT_MISMATCH)


@click.group()
def golden():
    """Manage approved golden frames."""


@golden.command()
@click.argument("golden_dir", metavar="GOLDEN_DIR")
@click.argument("actual_dir", metavar="ACTUAL_DIR")
@gate_options
@click.option(
    "--add-alternate",
    is_flag=True,
    help="Approve a differing frame as a new alternate (NAME.altN.png) instead of replacing its closest golden.",
)
@click.option("--dry-run", is_flag=True, help="Say what would be copied; write nothing.")
@quiet_option
@json_option
def update(
    golden_dir, actual_dir, threshold, max_fraction, blob_limit, hard_cap, add_alternate, dry_run, quiet, as_json
):
    """Copy the frames of ACTUAL_DIR that differ from their goldens, or have none, into
    GOLDEN_DIR (which must exist), and list the goldens no frame uses any more. Frames that
    pass the gates are left alone."""
    from dodgeshade.diff.goldens import apply_update, plan_update
    from dodgeshade.outputs.policy import check_apart, check_output_folder
    from dodgeshade.progress import reporter

    check_apart({"ACTUAL_DIR": actual_dir}, {}, {"GOLDEN_DIR": golden_dir})
    if not dry_run:
        check_output_folder(golden_dir, "GOLDEN_DIR")

    plan = plan_update(
        golden_dir,
        actual_dir,
        _gates(threshold, max_fraction, blob_limit, hard_cap),
        add_alternate=add_alternate,
        progress=reporter("golden update: comparing", quiet),
    )
    if not dry_run:
        apply_update(plan)
    if as_json:
        echo_json(plan.as_dict(dry_run=dry_run))
    else:
        click.echo("\n".join(plan.lines(dry_run=dry_run)))
