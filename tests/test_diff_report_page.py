"""What the diff report's page says (dodgeshade/diff/report.py), read back as a reader of the
page would: the verdict, the gates, one section per frame that is not identical (worst first:
differ, new, missing, within tolerance) with its pictures and its gates and metrics tables,
the frames past the limit listed in one table, the overrides, the environment; and the report
folder written whole, its JSON the result's."""

from __future__ import annotations

import base64
import json
from html.parser import HTMLParser

import pytest
from test_diff_gates import base_frame, save_png, shifted, with_sprite

from dodgeshade.diff.overrides import OVERRIDES_FILE
from dodgeshade.diff.paths import diff_paths
from dodgeshade.diff.report import HTML_NAME, JSON_NAME, render_html, report_files, report_folder, write_report
from dodgeshade.errors import UserError

ENVIRONMENT = {
    "diffed_on": {"system": "Linux-x", "python": "3.11.7", "packages": {"numpy": "2.4.6"}},
    "expected": {"platform": "osmesa", "gl": {"renderer": "llvmpipe", "version": "4.5"}},
    "actual": None,
}


class Page(HTMLParser):
    """The page as nested facts: the title, h1, paragraphs, sections (id, heading, status class),
    tables (rows of cell texts), figures (alt, class, caption, picture kind)."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.title, self.h1, self.h1_class = "", "", None
        self.paragraphs, self.sections, self.tables, self.figures = [], [], [], []
        self.h2s, self.divs, self.row_classes, self.cell_classes, self.stray = [], [], [], [], ""
        self.stack: list[tuple[str, str | None]] = []
        self.feed(text)
        self.close()
        assert self.stack == [], self.stack  # every element closed, in order
        assert not self.stray.strip(), self.stray

    @property
    def tags(self) -> list[str]:
        return [tag for tag, _ in self.stack]

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag in ("br", "img", "meta"):
            if tag == "img":
                self.figures.append([attrs.get("alt"), attrs.get("class"), "", attrs["src"].split(",")[0]])
                assert self.tags[-2:] == ["div", "figure"] and self.stack[-2][1] == "pictures", self.stack
            return
        self.stack.append((tag, attrs.get("class")))
        if tag == "h1":
            self.h1_class = attrs.get("class")
        elif tag == "h2":
            self.h2s.append("")
        elif tag == "section":
            self.sections.append([attrs.get("id"), "", None])
        elif tag == "span" and self.sections and "h2" in self.tags:
            self.sections[-1][2] = attrs.get("class")
        elif tag == "div":
            self.divs.append(attrs.get("class"))
        elif tag == "table":
            self.tables.append([])
            self.row_classes.append([])
        elif tag == "tr":
            self.tables[-1].append([])
            self.row_classes[-1].append(attrs.get("class"))
        elif tag in ("td", "th"):
            self.tables[-1][-1].append("")
            self.cell_classes.append(attrs.get("class"))
        elif tag == "p":
            self.paragraphs.append("")

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1][0] == tag, (tag, self.stack)
        self.stack.pop()

    def handle_data(self, data):
        tags = self.tags
        if "h2" in tags:
            self.h2s[-1] += data
        if "title" in tags:
            self.title += data
        elif "h1" in tags:
            self.h1 += data
        elif "h2" in tags and "section" in tags:
            self.sections[-1][1] += data
        elif "figcaption" in tags:
            self.figures[-1][2] += data
        elif "td" in tags or "th" in tags:
            self.tables[-1][-1][-1] += data
        elif "p" in tags:
            self.paragraphs[-1] += data
        elif not tags or tags[-1] not in ("style", "h2"):
            self.stray += data  # text outside any element that holds text: none belongs there


def frame(seed):
    return base_frame(40, 60, seed=seed)


@pytest.fixture
def result(tmp_path):
    """A diff with a frame of every kind but identical: two differ, one new, one missing, one
    within tolerance; an override for the folder."""
    a, b, c = frame(1), frame(2), frame(3)
    goldens, actual = tmp_path / "goldens", tmp_path / "actual"
    for name, pixels in (("f1", a), ("f2", b), ("f3", c), ("f4", a), ("f5", b)):
        save_png(goldens / f"{name}.png", pixels)
    for name, pixels in (("f1", with_sprite(a, 10, 10, 5, 50)), ("f2", with_sprite(b, 4, 4, 3, 90))):
        save_png(actual / f"{name}.png", pixels)
    save_png(actual / "f3.png", shifted(c, 1))
    save_png(actual / "f4.png", a)
    save_png(actual / "f6.png", c)
    (goldens / OVERRIDES_FILE).write_text(
        '[gates]\nthreshold = 3\nblob_limit = 4\nreason = "small sparks"\n\n'
        '[frame.f2]\nhard_cap = 200\nreason = "a flash"\n'
    )
    diffed = diff_paths(goldens, actual)
    diffed.environment = ENVIRONMENT
    return diffed


def test_the_verdict_the_folders_and_the_gates_head_the_page(result):
    page = Page(render_html(result))
    assert page.title == "dodgeshade diff: FAILED: differences found"
    assert (page.h1, page.h1_class) == ("FAILED: differences found", "fail")
    assert page.paragraphs[0] == (
        f"{result.summary()}expected {result.expected}, actual {result.actual}gates: {result.gates.describe()}"
    )
    assert page.paragraphs[1] == f"Overrides from {result.overrides.path}:"
    assert page.tables[0] == [
        ["section", "gates", "reason"],
        ["[gates]", "threshold = 3, blob_limit = 4", "small sparks"],
        ["[frame.f2]", "hard_cap = 200", "a flash"],
    ]
    assert page.h2s[-1] == "Environment"


def test_one_section_per_frame_that_is_not_identical_worst_first(result):
    page = Page(render_html(result))
    verdicts = {f.name: f for f in result.frames}
    assert [s[1:] for s in page.sections] == [
        ["f1 differ", "status differ"],
        ["f2 differ", "status differ"],
        ["f6 new", "status new"],
        ["f5 missing", "status missing"],
        ["f3 within tolerance", "status within_tolerance"],
    ]
    assert [s[0] for s in page.sections] == [f"frame-{i}" for i in range(5)]
    messages = [p for p in page.paragraphs if p.split(":")[0] in verdicts]
    assert messages == [verdicts[n].message() for n in ("f1", "f2", "f6", "f5", "f3")]
    environment = [p for p in page.paragraphs if p.startswith("Environment: ")]
    assert (
        environment
        == [
            "Environment: actual rendered with no manifest; goldens with osmesa, llvmpipe, 4.5; "
            "diffed on Linux-x, Python 3.11.7"
        ]
        * 5
    )
    overrides = [p for p in page.paragraphs if p.startswith("Overrides in force")]
    assert (
        overrides
        == ["Overrides in force: [gates] (small sparks)"]
        + ["Overrides in force: [gates] (small sparks); [frame.f2] (a flash)"]
        + ["Overrides in force: [gates] (small sparks)"] * 3
    )
    assert page.divs == ["pictures"] * 6 + ["pictures"] * 2  # f1 and f2: two rows each; new, missing; f3: two


def test_a_differing_frame_shows_its_pictures_gates_and_metrics(result):
    page = Page(render_html(result))
    f1 = next(f for f in result.frames if f.name == "f1")
    assert [(alt, cls, caption, kind) for alt, cls, caption, kind in page.figures[:7]] == [
        ("expected: f1.png", None, "expected: f1.png", "data:image/png;base64"),
        ("actual: f1.png", None, "actual: f1.png", "data:image/png;base64"),
        (f"difference x{page.figures[2][0].rpartition('x')[2]}", None, page.figures[2][0], "data:image/png;base64"),
        (
            f"over {f1.gates.threshold} counts (red), largest blob boxed",
            None,
            f"over {f1.gates.threshold} counts (red), largest blob boxed",
            "data:image/png;base64",
        ),
        ("expected, zoom of x 0-31, y 0-31", "zoom", "expected, zoom of x 0-31, y 0-31", "data:image/png;base64"),
        ("actual, zoom of x 0-31, y 0-31", "zoom", "actual, zoom of x 0-31, y 0-31", "data:image/png;base64"),
        (page.figures[6][0], "zoom", page.figures[6][0], "data:image/png;base64"),
    ]
    assert page.figures[6][0].startswith("difference x") and page.figures[6][0].endswith(", zoom")
    gates = page.tables[1]
    assert page.row_classes[1] == [None] + [None if r.passed else "fail-gate" for r in f1.comparison.results]
    assert gates[0] == ["gate", "verdict", "why"]
    assert gates[1:] == [[r.gate, "pass" if r.passed else "FAIL", r.why] for r in f1.comparison.results]
    assert "FAIL" in [row[1] for row in gates[1:]]
    m = f1.comparison.metrics
    assert page.tables[2] == [
        ["max error", f"{m['max_error']} counts"],
        ["mean error", f"{m['mean_error']:.4g} counts"],
        ["RMSE", f"{m['rmse']:.4g} counts"],
        ["PSNR", f"{m['psnr_db']:.2f} dB"],
        ["SSIM", f"{m['ssim']:.5f}"],
        ["FLIP", "not installed" if m["flip"] is None else f"{m['flip']:.5f}"],
        ["changed pixels", "25"],
        ["over threshold", f"25 ({m['over_fraction'] * 100:.3g}%)"],
        ["largest blob", "25 pixels"],
        ["size", "60 x 40"],
    ]
    assert m["max_error"] == 50


def test_new_and_missing_frames_show_the_one_picture_there_is(result):
    page = Page(render_html(result))
    captions = [caption for _, _, caption, _ in page.figures]
    new = next(f for f in result.frames if f.name == "f6")
    missing = next(f for f in result.frames if f.name == "f5")
    assert f"actual (no golden): {new.actual}" in captions
    assert f"golden (no actual frame): {missing.golden}" in captions


def test_frames_past_the_limit_are_listed_in_one_table(result):
    page = Page(render_html(result, limit=2))
    assert [s[1] for s in page.sections] == ["f1 differ", "f2 differ"]
    verdicts = {f.name: f for f in result.frames}
    rest = page.tables[-2]
    assert rest == [[verdicts[n].status, verdicts[n].message()] for n in ("f6", "f5", "f3")]
    assert f"status {verdicts['f6'].status}" in page.cell_classes
    text = render_html(result, limit=2)
    assert "<h2>3 more frames not shown with pictures (raise --report-limit)</h2>" in text


def test_the_environment_of_both_sides_and_of_the_diff(result):
    table = Page(render_html(result)).tables[-1]
    assert table == [
        ["actual", "no manifest"],
        ["expected", "platform", "osmesa"],
        ["expected", "gl.renderer", "llvmpipe"],
        ["expected", "gl.version", "4.5"],
        ["diffed on", "system", "Linux-x"],
        ["diffed on", "python", "3.11.7"],
        ["diffed on", "packages.numpy", "2.4.6"],
    ]


def test_a_passing_diff_says_so(tmp_path):
    a = frame(1)
    save_png(tmp_path / "g" / "f.png", a)
    save_png(tmp_path / "o" / "f.png", a)
    result = diff_paths(tmp_path / "g", tmp_path / "o")
    result.environment = {"diffed_on": {}, "expected": None, "actual": None}
    page = Page(render_html(result))
    assert (page.h1, page.h1_class) == ("OK: every frame matches a golden", "ok")
    assert page.sections == [] and "Every frame is identical to a golden." in page.paragraphs
    assert page.tables[-1] == [["actual", "no manifest"], ["expected", "no manifest"]]
    assert "Overrides" not in render_html(result)


def test_a_manifest_without_platform_or_gl_is_said_to_be_so(result):
    result.environment = {**ENVIRONMENT, "actual": {"packages": {"x": "1"}}, "expected": {"problem": "not JSON"}}
    line = next(p for p in Page(render_html(result)).paragraphs if p.startswith("Environment: "))
    assert line.startswith("Environment: actual rendered with manifest without platform or GL; goldens with not JSON;")


def test_the_report_folder_holds_the_page_and_the_results_json(result, tmp_path):
    out = tmp_path / "report"
    page = write_report(result, out, limit=1)
    assert page == out / HTML_NAME == result.report
    assert page.read_text() == render_html(result, limit=1)
    assert (out / JSON_NAME).read_text() == json.dumps(result.as_dict(), indent=2) + "\n"
    assert set(report_files(result)) == {HTML_NAME, JSON_NAME}
    folder = report_folder(out)
    assert (folder.writer, folder.label, folder.names) == (
        "dodgeshade diff --report",
        "--report",
        {HTML_NAME, JSON_NAME},
    )
    (out / "mine.txt").write_text("mine")
    with pytest.raises(UserError, match="mine.txt"):
        write_report(result, out)


def test_pictures_are_inline_pngs(result):
    text = render_html(result)
    for _, _, _, kind in Page(text).figures:
        assert kind == "data:image/png;base64"
    first = text.split('src="data:image/png;base64,')[1].split('"')[0]
    assert base64.b64decode(first).startswith(b"\x89PNG\r\n\x1a\n")


def test_a_frame_of_another_size_shows_both_pictures(tmp_path):
    save_png(tmp_path / "g" / "f.png", frame(1))
    save_png(tmp_path / "o" / "f.png", base_frame(30, 50, seed=1))
    result = diff_paths(tmp_path / "g", tmp_path / "o", size_mismatch="differ")
    (verdict,) = result.frames
    assert verdict.comparison is None and verdict.status == "differ"
    page = Page(render_html(result))
    assert [(alt, caption) for alt, _, caption, _ in page.figures] == [
        (f"expected: {verdict.golden}", f"expected: {verdict.golden}"),
        (f"actual: {verdict.actual}", f"actual: {verdict.actual}"),
    ]
    assert page.divs == ["pictures"] and len(page.tables) == 1  # no gates or metrics: only the environment


def test_the_mask_shows_the_pixels_over_the_threshold_and_boxes_the_largest_blob(result):
    import io

    import numpy as np
    from PIL import Image

    from dodgeshade.diff.visuals import BOX_COLOUR, OVER_COLOUR

    text = render_html(result)
    sources = [s.split('"')[0] for s in text.split('src="data:image/png;base64,')[1:]]
    mask = np.asarray(Image.open(io.BytesIO(base64.b64decode(sources[3]))).convert("RGB"))  # f1's fourth picture
    f1 = next(f for f in result.frames if f.name == "f1")
    assert (mask == OVER_COLOUR).all(axis=2).sum() == f1.comparison.metrics["over_pixels"] == 25
    assert (mask == BOX_COLOUR).all(axis=2).sum() > 0


def test_a_diff_without_the_diffing_machine_noted_still_reports(result):
    result.environment = {"expected": None, "actual": None}
    page = Page(render_html(result))
    assert page.tables[-1] == [["actual", "no manifest"], ["expected", "no manifest"]]
    line = next(p for p in page.paragraphs if p.startswith("Environment: "))
    assert (
        line == "Environment: actual rendered with no manifest; goldens with no manifest; diffed on None, Python None"
    )
