"""Every text of a user's that the diff report shows is HTML-escaped (dodgeshade/diff/report.py):
the folders' names, the frames' names (in the headings, the captions and alt texts, the frames
listed past --report-limit), the override file's place, sections and reasons, and every key
and value of the manifests. One hostile string stands in each; the page must hold no element
and no attribute the report did not write, and every hostile string must show as text."""

from __future__ import annotations

import json
from html.parser import HTMLParser

import pytest
from test_diff_gates import base_frame, save_png, with_sprite

from dodgeshade.diff.overrides import OVERRIDES_FILE
from dodgeshade.diff.paths import diff_paths
from dodgeshade.diff.report import render_html

HOSTILE = '<x-pwn a=\'1\'>&"x" onerror="y'
# The report's own vocabulary: any other element, or any attribute not listed, came from a name.
TAGS = {
    "html", "head", "meta", "title", "style", "body", "h1", "h2", "p", "br", "code", "table", "tr", "td", "th",
    "section", "span", "div", "figure", "img", "figcaption",
}  # fmt: skip
ATTRIBUTES = {"lang", "charset", "http-equiv", "content", "class", "id", "alt", "src", "colspan"}


class Page(HTMLParser):
    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.tags, self.attributes, self.text = set(), set(), []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        self.tags.add(tag)
        self.attributes |= {name for name, _ in attrs}
        self.text += [value for _, value in attrs if value]

    def handle_data(self, data):
        self.text.append(data)


def frame(seed):
    return base_frame(48, 64, seed=seed)


def hostile_folders(tmp_path):
    """Goldens and actual frames in folders named HOSTILE, frames named with it (one differs,
    one is new, one is missing, one is past a limit of one), an override of a frame of that name
    with that reason, and manifests whose keys and values are it."""
    names = [f"{HOSTILE} {k}" for k in ("differs", "also differs", "new", "missing")]
    a, b = frame(1), frame(2)
    goldens, actual = tmp_path / f"goldens {HOSTILE}", tmp_path / f"actual {HOSTILE}"
    for name, pixels in ((names[0], a), (names[1], b), (names[3], a)):
        save_png(goldens / "frames" / f"{name}.png", pixels)
    for name, pixels in ((names[0], with_sprite(a, 10, 10, 5, 50)), (names[1], with_sprite(b, 4, 4, 6, 90))):
        save_png(actual / "frames" / f"{name}.png", pixels)
    save_png(actual / "frames" / f"{names[2]}.png", b)
    manifest = {"platform": HOSTILE, "gl": {"renderer": HOSTILE}, "packages": {HOSTILE: HOSTILE}}
    for folder in (goldens, actual):
        (folder / "manifest.json").write_text(json.dumps(manifest))
    reason = json.dumps(f"because {HOSTILE}")
    section = f"[frame.{json.dumps(names[0])}]"
    (goldens / OVERRIDES_FILE).write_text(
        f"[gates]\nthreshold = 3\nreason = {reason}\n\n{section}\nblob_limit = 4\nreason = {reason}\n"
    )
    return goldens, actual


@pytest.mark.parametrize("limit", [50, 1])
def test_every_name_and_value_of_a_users_is_escaped_in_the_report(tmp_path, limit):
    goldens, actual = hostile_folders(tmp_path)
    result = diff_paths(goldens, actual)
    assert {f.status for f in result.frames} == {"differ", "new", "missing"}
    assert result.overrides.folder is not None and result.overrides.frames
    page = Page(render_html(result, limit=limit))
    assert page.tags <= TAGS, page.tags - TAGS
    assert page.attributes <= ATTRIBUTES, page.attributes - ATTRIBUTES
    text = "\n".join(page.text)
    for shown in (
        f"goldens {HOSTILE}",  # the folders
        f"actual {HOSTILE}",
        f"{HOSTILE} differs",  # a frame's heading, or its row past the limit
        f"{HOSTILE} also differs",
        f"{HOSTILE} new",
        f"{HOSTILE} missing",
        f"because {HOSTILE}",  # an override's reason
        next(iter(result.overrides.frames.values())).section,  # and its section, as the file spells it
        f"packages.{HOSTILE}",  # a manifest's key (a package's name)
    ):
        assert shown in text, shown


def test_the_page_of_a_plain_diff_uses_only_the_reports_vocabulary(tmp_path):
    """The vocabulary above is the report's own: a page of plain names passes, so the test above
    fails only on what came from a name."""
    a = frame(1)
    for folder, pixels in (("g", a), ("o", with_sprite(a, 10, 10, 5, 50))):
        save_png(tmp_path / folder / "frames" / "frame_000000.png", pixels)
    page = Page(render_html(diff_paths(tmp_path / "g", tmp_path / "o")))
    assert {"img", "figure", "section", "table"} <= page.tags <= TAGS and page.attributes <= ATTRIBUTES
