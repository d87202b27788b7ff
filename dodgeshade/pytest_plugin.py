"""Golden frames in pytest (registered as the `dodgeshade` pytest11 entry point, so installing
dodgeshade is enough):

    def test_intro(golden_frames):
        golden_frames.check("intro", "scenes/intro.toml", frames="0:30")

renders the frames (once per distinct render in a session) and diffs them against
<goldens>/<case>/ (ini option `dodgeshade_goldens`, default tests/golden under the rootdir).
Options: --dodgeshade-update, --dodgeshade-report=DIR, --dodgeshade-platform, --dodgeshade-prune.
Only pytest and the standard library are imported until a test asks for the fixture."""

from __future__ import annotations

from pathlib import Path

import pytest

PLATFORM_CHOICES = ("auto", "osmesa", "egl")  # dodgeshade.render.platform.PLATFORM_CHOICES (a test checks)
DEFAULT_GOLDENS = "tests/golden"
WORKER_REPORT_KEY = "dodgeshade_report"
WORKER_OUTPUT_KEY = "dodgeshade"


def pytest_addoption(parser):
    group = parser.getgroup("dodgeshade", "dodgeshade golden frames")
    group.addoption(
        "--dodgeshade-update",
        action="store_true",
        dest="dodgeshade_update",
        help="Write new and changed goldens (the rules of `dodgeshade golden update`) instead of failing.",
    )
    group.addoption(
        "--dodgeshade-report",
        metavar="DIR",
        dest="dodgeshade_report",
        help="Write the session's report here: index.html, summary.json, summary.md, cases/.",
    )
    group.addoption(
        "--dodgeshade-platform",
        choices=PLATFORM_CHOICES,
        default="auto",
        dest="dodgeshade_platform",
        help="GL platform of checks that name none (default: auto).",
    )
    group.addoption(
        "--dodgeshade-prune",
        action="store_true",
        dest="dodgeshade_prune",
        help="List golden folders and frames no check used; with --dodgeshade-update, remove them.",
    )
    parser.addini(
        "dodgeshade_goldens",
        f"folder of golden frames, one subfolder per case (default: {DEFAULT_GOLDENS})",
        default=DEFAULT_GOLDENS,
    )


class GoldenFrames:
    """The `golden_frames` fixture's value."""

    def __init__(self, state: _State, test: str, tmp_path_factory):
        self._state, self._test, self._tmp = state, test, tmp_path_factory

    def check(self, case, config, *, inputs=None, frames="0:10", size=(160, 120), platform=None, **settings):
        """Render `config` (with the input script `inputs`, or the autopilot) and diff the frames
        against <goldens>/<case>/ under the gates (threshold, max_fraction, blob_limit, hard_cap).
        Any other keyword is a render option a jobs file's [[job]] may set (shading, samples,
        ...: docs/pytest-plugin.md). Fails the test with what `dodgeshade diff` says and where
        the report is."""
        from dodgeshade.diff.gates import GATE_KEYS

        gates = {k: v for k, v in settings.items() if k in GATE_KEYS}
        options = {k: v for k, v in settings.items() if k not in GATE_KEYS}
        suite = self._state.suite(self._tmp)
        outcome = suite.check(
            self._test, case, config, inputs=inputs, frames=frames, size=size, platform=platform, gates=gates, **options
        )
        if not outcome.ok:
            page = self._state.report_root() / "index.html"
            pytest.fail(
                "\n".join(outcome.lines + [f"session report: {page} (written when the session ends)"]), pytrace=False
            )
        return outcome


@pytest.fixture
def golden_frames(request, tmp_path_factory) -> GoldenFrames:
    state = request.config.stash[_STATE]
    return GoldenFrames(state, request.node.nodeid, tmp_path_factory)


class _State:
    """This session's checks, and (in the process that reports) what parallel workers sent."""

    def __init__(self, config):
        self.config = config
        self.update = config.getoption("dodgeshade_update")
        self.prune = config.getoption("dodgeshade_prune")
        self.report_option = config.getoption("dodgeshade_report")
        self.platform = config.getoption("dodgeshade_platform")
        self.workerinput = getattr(config, "workerinput", None)  # set by pytest-xdist in its workers
        self._suite = None
        self._report_root = None
        self.remote = []  # outcomes from workers, as dicts
        self.remote_renders = 0
        self.deselected = 0
        self.not_passed: set[str] = set()  # tests that failed or were skipped
        self.final_lines: list[str] = []

    def goldens(self) -> Path:
        path = Path(self.config.getini("dodgeshade_goldens") or DEFAULT_GOLDENS)
        return path if path.is_absolute() else self.config.rootpath / path

    def report_root(self) -> Path:
        if self._report_root is None:
            if self.workerinput is not None and WORKER_REPORT_KEY in self.workerinput:
                self._report_root = Path(self.workerinput[WORKER_REPORT_KEY])
            elif self.report_option:
                self._report_root = (self.config.invocation_params.dir / self.report_option).resolve()
            else:
                # pytest's own session temporary folder (the object the tmp_path_factory fixture returns)
                self._report_root = self.config._tmp_path_factory.getbasetemp() / "dodgeshade-report"
        return self._report_root

    def suite(self, tmp_path_factory):
        if self._suite is None:
            from dodgeshade.golden_suite.renders import RenderCache
            from dodgeshade.golden_suite.suite import GoldenSuite, SuiteSettings

            worker = self.workerinput.get("workerid", "") if self.workerinput else ""
            settings = SuiteSettings(
                rootdir=self.config.rootpath,
                goldens=self.goldens(),
                report_root=self.report_root(),
                update=self.update,
                platform=self.platform,
                slug_prefix=f"{worker}-" if worker else "",
            )
            self._suite = GoldenSuite(settings, RenderCache(lambda: tmp_path_factory.mktemp("dodgeshade-render")))
        return self._suite

    def outcomes(self) -> list:
        from dodgeshade.golden_suite.outcome import CheckOutcome

        local = self._suite.outcomes if self._suite else []
        return local + [CheckOutcome.from_dict(d) for d in self.remote]

    def renders(self) -> int:
        return (self._suite.cache.count if self._suite else 0) + self.remote_renders

    def worker_output(self) -> dict:
        return {
            "outcomes": [o.as_dict() for o in (self._suite.outcomes if self._suite else [])],
            "renders": self._suite.cache.count if self._suite else 0,
            "deselected": self.deselected,
        }

    def merge(self, data: dict | None) -> None:
        if data:
            self.remote += data["outcomes"]
            self.remote_renders += data["renders"]
            self.deselected += data["deselected"]


_STATE = pytest.StashKey[_State]()


def pytest_configure(config):
    state = _State(config)
    config.stash[_STATE] = state
    config.pluginmanager.register(_Hooks(state), "dodgeshade-golden-frames")
    if state.report_option and state.workerinput is None:
        from dodgeshade.errors import UserError
        from dodgeshade.golden_suite.session_report import prepare_folder

        try:
            prepare_folder(state.report_root())
        except UserError as exc:
            raise pytest.UsageError(f"--dodgeshade-report: {exc}") from None


class _Hooks:
    """The session's hooks, bound to its state."""

    def __init__(self, state: _State):
        self.state = state

    @pytest.hookimpl(optionalhook=True)
    def pytest_configure_node(self, node):
        """pytest-xdist: every worker writes its checks' diff reports under the one report folder."""
        node.workerinput[WORKER_REPORT_KEY] = str(self.state.report_root())

    @pytest.hookimpl(optionalhook=True)
    def pytest_testnodedown(self, node, error):
        self.state.merge(getattr(node, "workeroutput", {}).get(WORKER_OUTPUT_KEY))

    def pytest_deselected(self, items):
        self.state.deselected += len(items)

    def pytest_runtest_logreport(self, report):
        if report.failed or report.skipped:
            self.state.not_passed.add(report.nodeid)

    def pytest_sessionfinish(self, session, exitstatus):
        _finish(self.state, session)

    @pytest.hookimpl(trylast=True)
    def pytest_terminal_summary(self, terminalreporter):
        if self.state.final_lines:
            terminalreporter.section("dodgeshade golden frames")
            for line in self.state.final_lines:
                terminalreporter.write_line(line)


def _finish(state: _State, session) -> None:
    if state.workerinput is not None:
        session.config.workeroutput[WORKER_OUTPUT_KEY] = state.worker_output()
        return
    outcomes = state.outcomes()
    if not outcomes and not state.report_option and not state.prune:
        return
    from dodgeshade.errors import UserError
    from dodgeshade.golden_suite.session_report import SessionSummary, write_session_report

    summary = SessionSummary(outcomes, state.renders(), str(state.goldens()), state.update)
    if state.prune:
        _prune(state, session, summary)
    lines = [summary.counts_line()]
    for outcome in outcomes:
        if outcome.status == "approved":
            lines += outcome.lines
    lines += summary.unused
    if summary.prune_note:
        lines.append(summary.prune_note)
    try:
        page = write_session_report(state.report_root(), summary)
        lines.append(f"dodgeshade report: {page}")
    except UserError as exc:
        lines.append(f"dodgeshade report not written: {exc}")
    state.final_lines = lines


def _prune(state: _State, session, summary) -> None:
    from dodgeshade.golden_suite.prune import find_unused, remove_unused

    used: dict[Path, set[str] | None] = {}
    for outcome in summary.outcomes:
        if not outcome.golden_dir:
            continue
        folder = Path(outcome.golden_dir)
        if outcome.frames_used is None or used.get(folder, set()) is None:
            used[folder] = None
        else:
            used[folder] = used.get(folder, set()) | set(outcome.frames_used)
    unused = find_unused(state.goldens(), used)
    narrowed = _narrowed(state, session) if unused else None
    remove = state.update and unused and narrowed is None
    if remove:
        remove_unused(unused)
    summary.unused = [u.line(removed=remove) for u in unused]
    summary.unused_removed = bool(remove)
    if unused and not remove:
        summary.prune_note = (
            f"not removed: {narrowed}; goldens are removed only by --dodgeshade-prune --dodgeshade-update "
            "on a whole run of the suite in which every test passed."
            if state.update and narrowed
            else "run with --dodgeshade-prune --dodgeshade-update to remove them."
        )
    elif not unused:
        summary.unused = []
        summary.prune_note = f"no unused goldens under {state.goldens()}."


def _narrowed(state: _State, session) -> str | None:
    """Why this run may not have used every golden (so none may be removed), or None."""
    config = session.config
    if config.option.keyword:
        return "tests were chosen with -k"
    if config.option.markexpr:
        return "tests were chosen with -m"
    if state.deselected:
        return f"{state.deselected} tests were deselected"
    if state.not_passed:
        return f"{len(state.not_passed)} tests failed or were skipped"
    whole = {config.rootpath.resolve(), *((config.rootpath / p).resolve() for p in config.getini("testpaths"))}
    for arg in config.args:
        path = (config.invocation_params.dir / arg.split("::")[0]).resolve()
        if "::" in arg or path not in whole:
            return f"pytest was started on {arg}, not on the whole suite"
    return None
