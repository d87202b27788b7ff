"""The package's import graph has no cycles, between modules nor between stages (the top-level
modules and sub-packages of dodgeshade: docs/layout.md's layering rule, each stage imports only
the stages below it). The graph is read with ast from the source, imports inside functions
included, so that a lazy import cannot hide a circle."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "dodgeshade"


def module_names(package: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every .py file of `package` (a package is its __init__)."""
    names = {}
    for path in sorted(package.rglob("*.py")):
        parts = path.relative_to(package.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names[".".join(parts)] = path
    return names


def _absolute(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph(package: Path) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (`from a import b` counts as a.b when b is a module)."""
    modules = module_names(package)
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _absolute(node, name, path.name == "__init__.py")
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            for target in targets:
                if target in modules and target != name:
                    graph[name].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (as a path that returns to its start) per strongly connected group of modules."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[set[str]] = []

    def visit(v: str) -> None:  # Tarjan's algorithm
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.add(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(group)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return [_path_within(graph, group) for group in groups]


def _path_within(graph: dict[str, set[str]], group: set[str]) -> list[str]:
    """A shortest cycle through the group's first module, staying inside the group."""
    start = min(group)
    paths = {start: [start]}
    frontier = [start]
    while frontier:
        following = []
        for v in frontier:
            for w in sorted(graph[v] & group):
                if w == start:
                    return paths[v] + [start]
                if w not in paths:
                    paths[w] = paths[v] + [w]
                    following.append(w)
        frontier = following
    raise AssertionError(f"{sorted(group)} is not a cycle")


def stage_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The module graph folded onto stages: dodgeshade.runs.render -> "runs", dodgeshade.cli -> "cli"."""

    def stage(module: str) -> str:
        parts = module.split(".")
        return parts[1] if len(parts) > 1 else parts[0]

    stages: dict[str, set[str]] = {stage(m): set() for m in graph}
    for module, targets in graph.items():
        stages[stage(module)] |= {stage(t) for t in targets} - {stage(module)}
    return stages


def test_the_stages_import_one_way():
    found = cycles(stage_graph(import_graph(PACKAGE)))
    assert not found, "stages importing each other: " + "; ".join(" -> ".join(c) for c in found)


def test_the_package_has_no_import_cycles():
    found = cycles(import_graph(PACKAGE))
    assert not found, "import cycles: " + "; ".join(" -> ".join(c) for c in found)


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
