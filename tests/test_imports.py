"""The package's import graph has no cycles, and every stage imports only the stages below it
(docs/layout.md's layering rule, the order of dodgeshade.layout.LEVELS). The graph is read with
ast from the source, imports inside functions included, so that a lazy import cannot hide a
circle. Every folder's docstring says what comes in, what goes out and its modules."""

import pytest

from dodgeshade.layout import (
    ORDER,
    PACKAGE,
    cycles,
    folder_modules,
    import_graph,
    is_folder,
    stage_doc,
    stage_graph,
    upward_imports,
)


def test_every_stage_imports_only_stages_below_it():
    found = upward_imports(stage_graph(import_graph(PACKAGE)))
    assert not found, "imports that go up (or stages not placed): " + "; ".join(found)


def test_the_package_has_no_import_cycles():
    found = cycles(import_graph(PACKAGE))
    assert not found, "import cycles: " + "; ".join(" -> ".join(c) for c in found)


@pytest.mark.parametrize("stage", [s for s in ORDER if is_folder(s)])
def test_every_stage_says_what_comes_in_what_goes_out_and_its_modules(stage):
    doc = stage_doc(stage)
    assert doc["in"] and doc["out"], f"dodgeshade/{stage}/__init__.py: its docstring needs In: and Out: parts"
    listed, present = set(doc["modules"]), set(folder_modules(stage))
    assert listed == present, (
        f"dodgeshade/{stage}/__init__.py's Modules: lacks {sorted(present - listed)}, names {sorted(listed - present)}"
    )


def test_the_graph_holds_lazy_relative_and_from_imports(tmp_path):
    (tmp_path / "pkg" / "sub").mkdir(parents=True)
    files = {
        "pkg/__init__.py": "",
        "pkg/a.py": "from pkg.sub import b\n",
        "pkg/sub/__init__.py": "",
        "pkg/sub/b.py": "def f():\n    from . import c\n",
        "pkg/sub/c.py": "import pkg.a\n",
        "pkg/d.py": "from pkg.a import something\nimport os\n",
    }
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    graph = import_graph(tmp_path / "pkg")
    assert graph["pkg.a"] == {"pkg.sub.b"}
    assert graph["pkg.sub.b"] == {"pkg.sub.c"}
    assert graph["pkg.d"] == {"pkg.a"}
    assert cycles(graph) == [["pkg.a", "pkg.sub.b", "pkg.sub.c", "pkg.a"]]


def test_stages_fold_modules_onto_their_package():
    graph = {
        "d": set(),
        "d.cli": {"d.render.run"},
        "d.render.run": {"d.render.shard", "d.sim.state"},
        "d.render.shard": set(),
        "d.sim.state": {"d.errors"},
        "d.errors": set(),
    }
    assert stage_graph(graph) == {"d": set(), "cli": {"render"}, "render": {"sim"}, "sim": {"errors"}, "errors": set()}


def test_a_graph_without_cycles_has_none_and_two_circles_are_both_named():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
    found = cycles({"a": {"b"}, "b": {"a"}, "c": {"d"}, "d": {"e"}, "e": {"c"}})
    assert sorted(found) == [["a", "b", "a"], ["c", "d", "e", "c"]]


def test_an_import_of_a_stage_above_or_beside_is_named_and_so_is_a_stage_not_placed():
    stages = {"errors": set(), "sim": {"errors"}, "render": {"sim", "runs"}, "runs": {"render"}, "new": set()}
    assert upward_imports(stages, ["errors", "sim", "render", "runs"]) == [
        "new: not placed in dodgeshade.layout.LEVELS",
        "render -> runs",
    ]
    assert upward_imports({"a": {"a2"}, "a2": set()}, ["a2", "a"]) == []


def test_a_stage_docstring_is_read_into_in_out_and_modules(tmp_path):
    (tmp_path / "stage").mkdir()
    (tmp_path / "stage" / "__init__.py").write_text(
        '"""A stage.\n\nIn: a thing,\nwrapped.\nOut: another.\n\n'
        'Modules:\n- one: the first,\n  wrapped\n- two: the second\n"""\n'
    )
    doc = stage_doc("stage", tmp_path)
    assert doc == {
        "summary": "A stage.",
        "in": "a thing, wrapped.",
        "out": "another.",
        "modules": {"one": "the first, wrapped", "two": "the second"},
    }


@pytest.mark.parametrize("package", ["dodgeshade.diff", "dodgeshade.runs"])
def test_every_name_a_package_offers_lazily_is_there(package):
    import importlib

    module = importlib.import_module(package)
    for name in module.__all__:
        assert getattr(module, name) is not None, f"{package}.{name}"
    with pytest.raises(AttributeError):
        module.no_such_name  # noqa: B018
