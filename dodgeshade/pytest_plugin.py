"""Golden frames in pytest (registered as the `dodgeshade` pytest11 entry point, so installing
dodgeshade is enough):

    def test_intro(golden_frames):
        golden_frames.check("intro", "scenes/intro.toml", frames="0:30")

renders the frames (once per distinct render in a session) and checks them against the goldens
in golden/intro/ beside the test file (or <dodgeshade_goldens>/intro/ with that ini option), and
against a hash library when one is given. Relative paths are taken from the test file's folder.
Only pytest and the standard library are imported until a test asks for the fixture."""

from __future__ import annotations

from pathlib import Path

import pytest

PLATFORM_CHOICES = ("auto", "osmesa", "egl")  # dodgeshade.render.platform.PLATFORM_CHOICES (a test checks)
GOLDEN_FOLDER = "golden"  # beside each test file, unless the ini option names one folder for all
REPORT_FRAMES = 5  # frames a failing check's report draws full size (ini dodgeshade_report_frames)
WORKER_KEY = "dodgeshade"
RENDER = pytest.StashKey[object]()  # tests put a stand-in render function here (RenderCache's `render`)


def pytest_addoption(parser):
    group = parser.getgroup("dodgeshade", "dodgeshade golden frames")
    add = group.addoption
    add(
        "--dodgeshade-update",
        action="store_true",
        dest="dodgeshade_update",
        help="Write new and changed goldens (the rules of `dodgeshade golden update`) instead of failing; with a "
        "hash library, record new and changed hashes in it.",
    )
    add(
        "--dodgeshade-add-alternate",
        action="store_true",
        dest="dodgeshade_add_alternate",
        help="With --dodgeshade-update: approve a frame that differs from another platform's golden as an "
        "alternate beside it (NAME.altN.png) instead of refusing it.",
    )
    add(
        "--dodgeshade-from-results",
        metavar="DIR",
        dest="dodgeshade_from_results",
        help="With --dodgeshade-update: approve the frames a results folder holds (--dodgeshade-results) instead "
        "of rendering them again.",
    )
    add(
        "--dodgeshade-report",
        metavar="DIR",
        dest="dodgeshade_report",
        help="Write the session's report here: index.html, summary.json, summary.md, cases/.",
    )
    add(
        "--dodgeshade-results",
        metavar="DIR",
        dest="dodgeshade_results",
        help="Write each failing check's actual frames, the goldens they were compared with and their differences "
        "here (to upload from CI, and to approve with `dodgeshade golden approve DIR`).",
    )
    add(
        "--dodgeshade-hash-library",
        metavar="FILE",
        dest="dodgeshade_hash_library",
        help="Check frames against the SHA-256s of their pixels in FILE; a mismatch is diffed against the golden "
        "images where there are any.",
    )
    add(
        "--dodgeshade-generate-hash-library",
        metavar="FILE",
        dest="dodgeshade_generate_hash_library",
        help="Write the SHA-256s of every passing check's frames to FILE (other platforms' hashes in it are kept).",
    )
    add(
        "--dodgeshade-platform",
        choices=PLATFORM_CHOICES,
        default="auto",
        dest="dodgeshade_platform",
        help="GL platform of checks that name none (default: auto).",
    )
    add(
        "--dodgeshade-prune",
        action="store_true",
        dest="dodgeshade_prune",
        help="With --dodgeshade-update, on a whole session in which every test passed: remove the unused goldens.",
    )
    add(
        "--dodgeshade-strict",
        action="store_true",
        dest="dodgeshade_strict",
        help="Fail a whole session that leaves goldens unused (also the ini option dodgeshade_strict).",
    )
    parser.addini(
        "dodgeshade_goldens",
        f"one folder for every case's goldens (relative to the ini file); default: {GOLDEN_FOLDER}/ beside each "
        "test file",
        default="",
    )
    parser.addini("dodgeshade_strict", "fail a whole session that leaves goldens unused", type="bool", default=False)
    parser.addini(
        "dodgeshade_report_frames",
        f"frames a failing check's report draws full size (default {REPORT_FRAMES}; the rest are listed)",
        default=str(REPORT_FRAMES),
    )


class GoldenFrames:
    """The `golden_frames` fixture's value."""

    def __init__(self, state: _State, place, tmp_path_factory):
        self._state, self._place, self._tmp = state, place, tmp_path_factory

    def check(self, case, config, *, inputs=None, frames="0:10", size=(160, 120), platform=None, **settings):
        """Render `config` (with the input script `inputs`, or the autopilot) and check the frames
        against the case's goldens (golden/<case>/ beside the test file) under the gates
        (threshold, max_fraction, blob_limit, hard_cap). Relative paths are taken from the test
        file's folder. Any other keyword is a render option a jobs file's [[job]] may set
        (shading, samples, ...: docs/goldens.md). Fails the test with what `dodgeshade
        diff` says (the first failing frames, a count of the rest) and where the report is."""
        from dodgeshade.diff.gates import GATE_KEYS

        gates = {k: v for k, v in settings.items() if k in GATE_KEYS}
        options = {k: v for k, v in settings.items() if k not in GATE_KEYS}
        suite = self._state.suite(self._tmp)
        outcome = suite.check(
            self._place,
            case,
            config,
            inputs=inputs,
            frames=frames,
            size=size,
            platform=platform,
            gates=gates,
            **options,
        )
        if not outcome.ok:
            page = self._state.report_path() / "index.html"
            pytest.fail(
                "\n".join(outcome.lines + [f"session report: {page} (written when the session ends)"]), pytrace=False
            )
        return outcome


@pytest.fixture
def golden_frames(request, tmp_path_factory) -> GoldenFrames:
    from dodgeshade.golden_suite.suite import Place

    state = request.config.stash[_STATE]
    path = Path(request.path)
    place = Place(request.node.nodeid, path.parent, state.goldens_for(path), path)
    return GoldenFrames(state, place, tmp_path_factory)


def _usage(option: str, exc) -> pytest.UsageError:
    return pytest.UsageError(f"{option}: {exc}")


class _State:
    """This session's options and checks, and (in the process that reports) what parallel
    workers sent."""

    def __init__(self, config):
        self.config = config
        get = config.getoption
        self.update = get("dodgeshade_update")
        self.add_alternate = get("dodgeshade_add_alternate")
        self.prune = get("dodgeshade_prune")
        self.strict = get("dodgeshade_strict") or config.getini("dodgeshade_strict")
        self.platform = get("dodgeshade_platform")
        self.workerinput = getattr(config, "workerinput", None)  # set by pytest-xdist in its workers
        here = config.invocation_params.dir
        given = {
            "report": get("dodgeshade_report"),
            "results": get("dodgeshade_results"),
            "library": get("dodgeshade_hash_library"),
            "generate": get("dodgeshade_generate_hash_library"),
            "from_results": get("dodgeshade_from_results"),
        }
        if self.workerinput is not None:
            given.update(self.workerinput.get(WORKER_KEY, {}))
        self.paths = {k: None if v is None else (here / v).resolve() for k, v in given.items()}
        self.report_given = given["report"] is not None
        self._suite = None
        self._report = None
        self._results = None
        self.library = None
        self.from_results = None
        self.remote: list[dict] = []  # outcomes from workers, as dicts
        self.remote_renders = 0
        self.deselected = 0
        self.collection_errors = 0
        self.not_passed: set[str] = set()  # tests that failed or were skipped
        self.modules: set[Path] = set()  # the collected test files
        self.cleared = False
        self.final_lines: list[str] = []

    # --- where things are -------------------------------------------------------------------

    def central(self) -> Path | None:
        """The one goldens folder of the ini option, or None: golden/ beside each test file."""
        value = self.config.getini("dodgeshade_goldens")
        if not value:
            return None
        base = self.config.inipath.parent if self.config.inipath else self.config.invocation_params.dir
        return (base / value).absolute()

    def goldens_for(self, test_file: Path) -> Path:
        return self.central() or Path(test_file).parent / GOLDEN_FOLDER

    def roots(self) -> list[Path]:
        return sorted({self.goldens_for(m) for m in self.modules})

    def report_path(self) -> Path:
        if self.paths["report"] is None:
            # pytest's own session temporary folder (the object the tmp_path_factory fixture returns)
            self.paths["report"] = self.config._tmp_path_factory.getbasetemp() / "dodgeshade-report"
        return self.paths["report"]

    def worker(self) -> str:
        return self.workerinput.get("workerid", "") if self.workerinput else ""

    def report(self):
        from dodgeshade.outputs.owned import OwnedFolder

        if self._report is None:
            self._report = OwnedFolder.session(self.report_path(), "--dodgeshade-report", self.worker())
            if not self.report_given and self.workerinput is None:
                self._report.claim()  # the temporary default: new
        return self._report

    def results(self):
        from dodgeshade.outputs.owned import OwnedFolder

        if self._results is None and self.paths["results"] is not None:
            self._results = OwnedFolder.session(self.paths["results"], "--dodgeshade-results", self.worker())
        return self._results

    def apart(self) -> dict[str, Path]:
        """The folders the user named for the report and the results (the default report folder,
        in pytest's temporary folder, cannot hold goldens)."""
        out = {"--dodgeshade-report": self.paths["report"]} if self.report_given else {}
        if self.paths["results"] is not None:
            out["--dodgeshade-results"] = self.paths["results"]
        return out

    # --- before any check -------------------------------------------------------------------

    def configure(self) -> None:
        """Every option checked before anything is written (the main process only)."""
        from dodgeshade.errors import UserError
        from dodgeshade.outputs.policy import overlap

        if self.add_alternate and not self.update:
            raise pytest.UsageError("--dodgeshade-add-alternate approves frames: use it with --dodgeshade-update.")
        if self.paths["from_results"] is not None and not self.update:
            raise pytest.UsageError("--dodgeshade-from-results approves frames: use it with --dodgeshade-update.")
        folders = self.apart()
        names = list(folders)
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                how = overlap(folders[a], folders[b])
                if how:
                    raise pytest.UsageError(f"{a} {folders[a]} {how} {b} {folders[b]}; give each its own folder.")
        for option, key in (
            ("--dodgeshade-hash-library", "library"),
            ("--dodgeshade-generate-hash-library", "generate"),
        ):
            path = self.paths[key]
            for folder_option, folder in folders.items():
                if path is not None and overlap(path, folder) in ("is", "is inside"):
                    raise pytest.UsageError(f"{option} {path} is inside the {folder_option} folder {folder}.")
        try:
            for option in folders:
                self._owned(option).claim()
        except UserError as exc:
            raise _usage(option, exc) from None
        central = self.central()
        if central is not None:
            self.check_roots([central])
        self.load_inputs()

    def _owned(self, option: str):
        return self.report() if option == "--dodgeshade-report" else self.results()

    def load_inputs(self) -> None:
        """The hash libraries and the results folder given (read in every process that checks)."""
        from dodgeshade.errors import UserError
        from dodgeshade.golden_suite.hashes import HashLibrary
        from dodgeshade.golden_suite.results import Results

        try:
            if self.paths["library"] is not None:
                option = "--dodgeshade-hash-library"
                self.library = HashLibrary.read(self.paths["library"], may_be_missing=self.update)
            if self.paths["generate"] is not None:
                option = "--dodgeshade-generate-hash-library"
                HashLibrary.read(self.paths["generate"], may_be_missing=True)  # never replaces another file
            if self.paths["from_results"] is not None:
                option = "--dodgeshade-from-results"
                self.from_results = Results.read(self.paths["from_results"])
        except UserError as exc:
            raise _usage(option, exc) from None

    def check_roots(self, roots: list[Path]) -> None:
        """No goldens folder is a symlink loop, or is, lies in or holds the report or results folder."""
        from dodgeshade.errors import UserError
        from dodgeshade.golden_suite.prune import check_root
        from dodgeshade.outputs.policy import overlap

        for root in roots:
            try:
                check_root(root, "the goldens folder")
            except UserError as exc:
                raise pytest.UsageError(f"dodgeshade goldens: {exc}") from None
            for option, folder in self.apart().items():
                how = overlap(folder, root)
                if how:
                    raise pytest.UsageError(
                        f"{option} {folder} {how} the goldens folder {root}; the report and results are cleared "
                        "and written by every session, so they need folders of their own, apart from the goldens."
                    )

    def collected(self, modules: set[Path]) -> None:
        """After collection, before any check runs: the goldens folders are known, so they are
        checked against the report and results folders, and then an earlier session's files go."""
        self.modules |= modules
        if self.cleared:
            return
        self.check_roots(self.roots())
        for folder in (self.report() if self.report_given else None, self.results()):
            if folder is not None:
                folder.clear()
        self.cleared = True

    # --- checks ------------------------------------------------------------------------------

    def suite(self, tmp_path_factory):
        if self._suite is None:
            from dodgeshade.golden_suite.renders import RenderCache
            from dodgeshade.golden_suite.suite import GoldenSuite, SuiteSettings

            if self.workerinput is not None:
                self.load_inputs()
            worker = self.worker()
            settings = SuiteSettings(
                report=self.report(),
                rootdir=self.config.rootpath,
                update=self.update,
                add_alternate=self.add_alternate,
                platform=self.platform,
                slug_prefix=f"{worker}-" if worker else "",
                results=self.results(),
                hash_library=self.library,
                generate_hashes=self.paths["generate"] is not None,
                from_results=self.from_results,
                report_frames=_report_frames(self.config),
                apart=self.apart(),
            )
            render = self.config.stash.get(RENDER, None)
            cache = RenderCache(lambda: tmp_path_factory.mktemp("dodgeshade-render"), render)
            self._suite = GoldenSuite(settings, cache)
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
            "collection_errors": self.collection_errors,
            "modules": sorted(str(m) for m in self.modules),
        }

    def merge(self, data: dict | None) -> None:
        if data:
            self.remote += data["outcomes"]
            self.remote_renders += data["renders"]
            # every worker collects (and deselects) the whole suite: the most any saw
            self.deselected = max(self.deselected, data["deselected"])
            self.collection_errors = max(self.collection_errors, data["collection_errors"])
            self.modules |= {Path(m) for m in data["modules"]}


def _report_frames(config) -> int:
    value = config.getini("dodgeshade_report_frames")
    try:
        frames = int(value)
    except (TypeError, ValueError):
        frames = -1
    if frames < 0:
        raise pytest.UsageError(f"dodgeshade_report_frames: expected a whole number of frames, found {value!r}.")
    return frames


_STATE = pytest.StashKey[_State]()


def pytest_configure(config):
    state = _State(config)
    config.stash[_STATE] = state
    config.pluginmanager.register(_Hooks(state), "dodgeshade-golden-frames")
    if state.workerinput is None:
        _report_frames(config)
        state.configure()


class _Hooks:
    """The session's hooks, bound to its state."""

    def __init__(self, state: _State):
        self.state = state

    @pytest.hookimpl(optionalhook=True)
    def pytest_configure_node(self, node):
        """pytest-xdist: the workers write under the one report and results folder."""
        paths = {k: None if v is None else str(v) for k, v in self.state.paths.items()}
        paths["report"] = str(self.state.report_path())
        node.workerinput[WORKER_KEY] = paths

    @pytest.hookimpl(optionalhook=True)
    def pytest_xdist_node_collection_finished(self, node, ids):
        root = self.state.config.rootpath
        self.state.collected({(root / i.split("::")[0]).resolve() for i in ids})

    @pytest.hookimpl(optionalhook=True)
    def pytest_testnodedown(self, node, error):
        self.state.merge(getattr(node, "workeroutput", {}).get(WORKER_KEY))

    def pytest_collection_finish(self, session):
        modules = {Path(item.path).resolve() for item in session.items}
        if self.state.workerinput is not None:
            self.state.modules |= modules
        else:
            self.state.collected(modules)

    def pytest_collectreport(self, report):
        if report.failed:
            self.state.collection_errors += 1

    def pytest_deselected(self, items):
        self.state.deselected += len(items)

    def pytest_runtest_logreport(self, report):
        if report.failed or report.skipped:
            self.state.not_passed.add(report.nodeid)

    def pytest_sessionfinish(self, session, exitstatus):
        if self.state.workerinput is not None:
            session.config.workeroutput[WORKER_KEY] = self.state.worker_output()
            return
        from dodgeshade.golden_suite.finish import finish

        finish(self.state, session)

    @pytest.hookimpl(trylast=True)
    def pytest_terminal_summary(self, terminalreporter):
        if self.state.final_lines:
            terminalreporter.section("dodgeshade golden frames")
            for line in self.state.final_lines:
                terminalreporter.write_line(line)
