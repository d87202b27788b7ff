"""The guard: the modules whose numbers reach the game state or the frame description use only
IEEE-exact maths (the rules and their reasons are in dodgeshade/sim/detmath.py)."""

import ast
import math
from pathlib import Path

import pytest

from dodgeshade.sim import detmath

ROOT = Path(__file__).resolve().parent.parent


def _aliases(tree: ast.AST) -> tuple[set[str], set[str]]:
    """The names a module binds to the math module and to numpy."""
    math_names, numpy_names = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "math":
                    math_names.add(alias.asname or "math")
                elif alias.name.split(".")[0] == "numpy":
                    numpy_names.add(alias.asname or "numpy")
    return math_names, numpy_names


def violations(tree: ast.AST, numpy_ok: bool, nodes=None) -> list[tuple[int, str]]:
    """(line, what) for each construct the rules forbid, in `nodes` (default: the whole tree)."""
    math_names, numpy_names = _aliases(tree)
    found = []
    for root in nodes if nodes is not None else [tree]:
        for node in ast.walk(root):
            found += _check(node, math_names, numpy_names, numpy_ok)
    return sorted(found)


def _is_int_literal(node: ast.AST) -> bool:
    return isinstance(node, ast.Constant) and type(node.value) is int


def _check(node, math_names, numpy_names, numpy_ok) -> list[tuple[int, str]]:
    line = getattr(node, "lineno", 0)
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        modules = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
        out = []
        for module in modules:
            top = module.split(".")[0]
            if top == "numpy" and numpy_ok:
                if isinstance(node, ast.ImportFrom):
                    kept = detmath.NUMPY_CONTAINERS
                    out += [(line, f"from numpy import {a.name}") for a in node.names if a.name not in kept]
            elif top in detmath.FORBIDDEN_MODULES:
                out.append((line, f"imports {module}: {detmath.FORBIDDEN_MODULES[top]}"))
            elif top == "math" and isinstance(node, ast.ImportFrom):
                out += [(line, f"from math import {a.name}") for a in node.names if a.name not in detmath.ALLOWED_MATH]
        return out
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
        if node.value.id in math_names and node.attr not in detmath.ALLOWED_MATH:
            return [(line, f"math.{node.attr}")]
        if node.value.id in numpy_names and node.attr not in detmath.NUMPY_CONTAINERS:
            return [(line, f"numpy.{node.attr} (numpy may only hold numbers here)")]
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
        if not (_is_int_literal(node.left) and _is_int_literal(node.right) and node.right.value >= 0):
            return [(line, "** on a non-literal (float powers go to the C library's pow())")]
    if isinstance(node, ast.AugAssign) and isinstance(node.op, (ast.Pow, ast.MatMult)):
        return [(line, "**= or @= (pow() or BLAS)")]
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult):
        return [(line, "@ (numpy sends matrix products to BLAS)")]
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in detmath.FORBIDDEN_BUILTINS:
        return [(line, f"{node.func.id}(): {detmath.FORBIDDEN_BUILTINS[node.func.id]}")]
    return []


def guarded_files() -> list[Path]:
    files = []
    for entry in detmath.GUARDED:
        path = ROOT / entry
        files += sorted(path.glob("*.py")) if path.is_dir() else [path]
    return files


def test_the_guard_covers_the_state_modules():
    names = {p.relative_to(ROOT).as_posix() for p in guarded_files()}
    for module in (
        "sim/rules.py",
        "sim/collision.py",
        "sim/params.py",
        "sim/lights.py",
        "sim/camera.py",
        "inputs/autopilot.py",
        "inputs/sources.py",
        "frame/builder.py",
    ):
        assert f"dodgeshade/{module}" in names


@pytest.mark.parametrize("path", guarded_files(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_state_modules_use_only_ieee_exact_maths(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    numpy_ok = path.parent.name == "frame"
    found = violations(tree, numpy_ok)
    assert not found, "\n".join(f"{path.relative_to(ROOT)}:{line}: {what}" for line, what in found)


@pytest.mark.parametrize("module, functions", detmath.GUARDED_FUNCTIONS.items())
def test_frame_matrix_helpers_use_only_ieee_exact_maths(module, functions):
    tree = ast.parse((ROOT / module).read_text(encoding="utf-8"))
    defs = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert set(functions) <= set(defs), f"{module} no longer defines {set(functions) - set(defs)}"
    found = violations(tree, True, [defs[name] for name in functions])
    assert not found, "\n".join(f"{module}:{line}: {what}" for line, what in found)


FORBIDDEN_SNIPPETS = {
    "math.sin": "import math\ny = math.sin(x)\n",
    "math.hypot": "import math as m\ny = m.hypot(x, z)\n",
    "from math import exp": "from math import exp, sqrt\n",
    "half power": "y = x ** 0.5\n",
    "float square": "y = (x - z) ** 2\n",
    "power assignment": "x **= 2\n",
    "numpy": "import numpy as np\n",
    "random": "from random import random\n",
    "pow": "y = pow(x, 2)\n",
    "sum": "y = sum(values)\n",
    "matrix product": "y = a @ b\n",
}


@pytest.mark.parametrize("name", FORBIDDEN_SNIPPETS)
def test_the_guard_reports_each_forbidden_construct(name):
    assert violations(ast.parse(FORBIDDEN_SNIPPETS[name]), numpy_ok=False), name


def test_the_guard_lets_numpy_hold_numbers_in_frame_modules_only():
    code = "import numpy as np\nm = np.array([1.0])\nn = np.linalg.norm(m)\n"
    assert [what for _, what in violations(ast.parse(code), numpy_ok=True)] == [
        "numpy.linalg (numpy may only hold numbers here)"
    ]


def test_the_guard_passes_exact_maths():
    code = "import math\ny = math.sqrt(x * x + z * z) + math.floor(x) + math.fmod(x, 1.0)\nbig = 2 ** 63 - 1\n"
    assert violations(ast.parse(code), numpy_ok=False) == []


def test_the_allowed_set_is_real_and_holds_no_transcendental():
    for name in detmath.ALLOWED_MATH:
        assert hasattr(math, name), name
    for name in (
        "sin",
        "cos",
        "tan",
        "exp",
        "expm1",
        "log",
        "log1p",
        "pow",
        "hypot",
        "dist",
        "atan2",
        "radians",
        "fsum",
        "prod",
        "sumprod",
        "cbrt",
        "exp2",
    ):
        assert name not in detmath.ALLOWED_MATH
