"""The docs stay true: generated tables are current, links resolve, and every command and
option the README and docs/ name in code exists (checked against click's own parameters)."""

import re

import pytest
from conftest import ROOT

from dodgeshade.bench.records import load_runs
from dodgeshade.doc_tables import TABLES, commands, current_block, option_names

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

# Pages the README links to that are written alongside this one; each must exist once merged.
PENDING_PAGES = {
    "docs/layout.md",
    "docs/testing.md",
    "docs/reliability.md",
    "docs/determinism.md",
    "docs/watching.md",
}

# Options of other programs the docs show: dask's worker, curl, and pytest's own.
FOREIGN_OPTIONS = {
    *("--nthreads", "--nworkers", "--no-dashboard", "--data-urlencode", "--durations", "--lf"),
    *("--deselect", "--ignore", "--stepwise", "--collect-only"),
}


def plugin_options() -> set[str]:
    """The options the pytest plugin adds, asked of its own pytest_addoption."""
    from dodgeshade import pytest_plugin

    names: set[str] = set()

    class Group:
        def addoption(self, *opts, **_):
            names.update(opts)

    class Parser:
        def getgroup(self, *_, **__):
            return Group()

        def addini(self, *_, **__):
            pass

        addoption = Group.addoption

    pytest_plugin.pytest_addoption(Parser())
    return names


COMMAND = re.compile(r"(?<![\w./-])dodgeshade\s+([a-z][a-z-]*)((?:\s+[^\s;&#]+)*)")
OPTION = re.compile(r"(?<![\w-])(--?[a-zA-Z][\w-]*)")


def code_snippets(text: str) -> list[str]:
    """Inline code spans and the lines of fenced code blocks."""
    snippets = []
    fenced = re.findall(r"(?ms)^```[^\n]*\n(.*?)^```", text)
    for block in fenced:
        snippets += [re.sub(r"(^|\s)#.*", "", line) for line in block.splitlines()]  # shell comments
    prose = re.sub(r"(?ms)^```[^\n]*\n.*?^```", "", text)
    snippets += re.findall(r"`([^`\n]+)`", prose)
    return snippets


def named_commands(snippet: str):
    """(command name, options given) for each `dodgeshade COMMAND ...` in a snippet."""
    for match in COMMAND.finditer(snippet.replace("\\|", "|")):
        name, rest = match.group(1), match.group(2)
        rest = rest.split(" dodgeshade ")[0]
        yield name, rest


@pytest.mark.parametrize("name", sorted(TABLES))
def test_generated_tables_are_current(name):
    relative, generate = TABLES[name]
    text = (ROOT / relative).read_text()
    assert current_block(text, name) == generate(), f"{relative}: run `python -m dodgeshade.doc_tables`"


@pytest.mark.parametrize("page", DOCS, ids=lambda p: p.name)
def test_links_resolve(page):
    text = page.read_text()
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+://", target) or target.startswith("#"):
            continue
        path = (page.parent / target.split("#")[0]).resolve()
        if path.relative_to(ROOT).as_posix() in PENDING_PAGES:
            continue
        assert path.exists(), f"{page.name} links to {target}, which does not exist"


@pytest.mark.parametrize("page", DOCS, ids=lambda p: p.name)
def test_every_command_and_option_the_docs_name_exists(page):
    known = commands()
    all_options = set().union(*(option_names(c) for c in known.values())) | {"--version"} | plugin_options()
    problems = []
    for snippet in code_snippets(page.read_text()):
        for name, rest in named_commands(snippet):
            words = rest.split()
            full = f"{name} {words[0]}" if words and f"{name} {words[0]}" in known else name
            if full not in known:
                if not (name == "" or snippet.lstrip().startswith(("pip", "python -m pip"))):
                    problems.append(f"`{snippet}`: no command {name!r}")
                continue
            for option in OPTION.findall(rest):
                if option not in option_names(known[full]):
                    problems.append(f"`{snippet}`: {full} has no option {option}")
        standalone = re.fullmatch(r"(--[a-z][\w-]*)(?:[ =].*)?", snippet.strip())
        if standalone and standalone.group(1) not in all_options | FOREIGN_OPTIONS:
            problems.append(f"`{snippet}`: no command has the option {standalone.group(1)}")
    assert not problems, f"{page.name}:\n" + "\n".join(problems)


def test_the_checker_catches_a_wrong_option_and_a_wrong_command():
    known = commands()
    found = dict(named_commands("dodgeshade render default --out o --frame 0:3"))
    assert "--frame" not in option_names(known["render"]) and "--frame" in OPTION.findall(found["render"])
    assert "rendre" not in known and dict(named_commands("dodgeshade rendre x"))


def test_the_readme_stays_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 300


def test_the_docs_name_every_bundled_config():
    """The README and docs/config.md list the bundled configs by name: all of them, no others."""
    bundled = {path.stem for path in (ROOT / "configs").glob("*.toml")}
    readme = (ROOT / "README.md").read_text()
    listed = re.search(r"the name of a bundled config \(([^;)]*)", readme).group(1)
    assert set(re.findall(r"`(\w+)`", listed)) == bundled
    config_page = (ROOT / "docs" / "config.md").read_text()
    count_word = re.search(r"TOML file\. (\w+) ship with dodgeshade", config_page).group(1)
    words = {3: "Three", 4: "Four", 5: "Five", 6: "Six"}
    assert count_word == words.get(len(bundled)), (count_word, sorted(bundled))
    intro = config_page.split("ship with dodgeshade", 1)[1].split("A CONFIG argument", 1)[0]
    assert {name for name in bundled if f"`{name}`" in intro} == bundled


def test_the_readmes_install_size_is_the_measured_one():
    """The README quotes docs/measurements/install.json, which the README's install block checks
    in the venv it makes (tests/measure_install.py --check)."""
    import json

    base = json.loads((ROOT / "docs" / "measurements" / "install.json").read_text())["base"]
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert f"base install is {base['packages']} packages besides dodgeshade and {base['site_packages_mb']} MB" in readme


# Bench sections added after the committed record was made: the next record measures them (in
# every run, as every other section), and their tables say so until then.
SECTIONS_AFTER_RECORD = {"reflections"}


def test_the_speed_record_is_whole_runs_of_one_install():
    """docs/speed.md's tables come from at least three bench runs of one command, every section
    measured, made with the same machine and the same package versions, each with the load it
    ran under, and the record names its commit."""
    from dodgeshade.bench.report import SECTIONS
    from dodgeshade.doc_tables import SPEED_RECORD

    record, runs = load_runs(SPEED_RECORD)
    assert len(runs) >= 3
    assert all(re.sub(r"--out \S+", "--out DIR", run["command"]) == record["command"] for run in runs)
    assert re.fullmatch(r"[0-9a-f]{7,40}", record["commit"])
    for name, run in zip(record["runs"], runs, strict=True):
        assert run["quick"] == runs[0]["quick"], name
        for section in SECTIONS:
            if section in SECTIONS_AFTER_RECORD and not any(section in r for r in runs):
                continue  # its table says the record predates it (bench/records.py)
            assert section in run and "error" not in run[section], f"{name}: {section}"
        assert run["machine"] == runs[0]["machine"], name
        assert set(run["load_average"]) == {"before", "after"}, name


def test_the_reflections_record_is_whole_runs_of_one_install():
    """docs/reflections.md's cost table comes from at least three runs of the bench's reflections
    section, one command, both platforms measured, one machine, each with its load."""
    from dodgeshade.doc_tables import REFLECTIONS_RECORD

    record, runs = load_runs(REFLECTIONS_RECORD)
    assert len(runs) >= 3 and re.fullmatch(r"[0-9a-f]{7,40}", record["commit"])
    for name, run in zip(record["runs"], runs, strict=True):
        assert re.sub(r"--out \S+", "--out DIR", run["command"]) == record["command"], name
        assert set(run["reflections"]) == {"osmesa", "egl"}, name
        assert not any("error" in r for r in run["reflections"].values()), name
        assert run["machine"] == runs[0]["machine"] and set(run["load_average"]) == {"before", "after"}, name


def measured_figures(text: str) -> list[str]:
    """Times, rates, sizes, shares and ratios written as numbers."""
    unit = r"\b\d[\d,]*(?:\.\d+)?\s?(?:ms|MiB|KiB|frames/s|ticks/s)\b|\b\d[\d,]*(?:\.\d+)?%|\b\d+(?:\.\d+)?x\b"
    return re.findall(unit, text)


def test_the_speed_page_has_no_figure_outside_its_generated_tables():
    """Every figure on docs/speed.md is in a table generated from the record, or in a paragraph
    that says its figures are examples."""
    text = (ROOT / "docs" / "speed.md").read_text()
    assert "<!-- bench-render:start -->" in text
    prose = re.sub(r"(?s)<!-- (bench-[a-z]+):start -->.*?<!-- \1:end -->", "", text)
    paragraphs = [p for p in prose.split("\n\n") if "**figures in this paragraph are examples**" not in p]
    assert measured_figures("\n\n".join(paragraphs)) == []
    assert measured_figures("0.56 counts in 1.1 ms, 4.2x, 92%") == ["1.1 ms", "4.2x", "92%"]


EXAMPLE_FIGURES = "**Figures on this page are examples**"
# Pages whose measured figures all come from a file a test checks, or that carry none.
FIGURES_EXEMPT = {
    "README.md": "its one measured figure, the install size, is docs/measurements/install.json's (tested above)",
    "game.md": "its visibility counts are docs/measurements/player-visibility.json's (tests/test_follow_camera.py)",
    "layout.md": "generated from the source",
    "speed.md": "its tables are generated from its bench record (tested current), and it has no figure outside them",
}


@pytest.mark.parametrize("page", DOCS, ids=lambda p: p.name)
def test_a_page_that_quotes_measurements_says_they_are_examples(page):
    """Part of 'figures with their source': a page with measured figures (a median, a spread,
    "measured") either says on it that they are examples, or takes them from a checked file."""
    text = page.read_text()
    measures = re.search(
        r"(?i)\bmedians?\b|min - max|\bmeasured\b", re.sub(r"(?s)<!-- commands:start.*?commands:end -->", "", text)
    )
    if page.name in FIGURES_EXEMPT or not measures:
        return
    assert EXAMPLE_FIGURES in text or "**Every figure on this page is an example**" in text, page.name


def test_the_frame_sizes_goldens_md_quotes_are_the_measured_ones():
    import json

    kib = json.loads((ROOT / "docs" / "measurements" / "frame-sizes.json").read_text())["kib"]
    page = " ".join((ROOT / "docs" / "goldens.md").read_text().split())
    assert f"PNGs of {kib['min']} - {kib['max']} KiB at `--png-level 1`, {kib['mean']} KiB on average" in page


def test_testing_md_counts_the_markers_pyproject_registers():
    import tomllib

    markers = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]["markers"]
    words = {3: "Three", 4: "Four", 5: "Five", 6: "Six"}
    page = (ROOT / "docs" / "testing.md").read_text()
    assert f"{words[len(markers)]} pytest markers, registered in `pyproject.toml`" in page
    for marker in markers:
        assert f"| `{marker.split(':')[0]}` |" in page


def shown_default(spec) -> str:
    """A key's default as docs/shadows.md's Settings table writes it (TOML's spelling)."""
    value = spec.default_value()
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, tuple):
        return "`[" + ", ".join(f'"{v}"' for v in value) + "]`"
    return str(value)


def test_the_shadow_settings_table_is_the_schemas():
    """Every [shadows] key is a row of shadows.md's Settings table, with the schema's default
    and, for numbers, its range: a changed default or bound fails here."""
    from dodgeshade.config.keys import SHADOWS

    text = (ROOT / "docs" / "shadows.md").read_text()
    section = text.split("## Settings", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0].startswith("`"):
            rows[cells[0].strip("`")] = cells
    assert set(rows) == set(SHADOWS.fields), sorted(set(rows) ^ set(SHADOWS.fields))
    for key, spec in SHADOWS.fields.items():
        _, default, bounds, _ = rows[key]
        assert default == shown_default(spec), (key, default)
        if hasattr(spec, "lo"):
            assert re.fullmatch(rf"(odd, )?{spec.lo:g} - {spec.hi:g}", bounds), (key, bounds)
