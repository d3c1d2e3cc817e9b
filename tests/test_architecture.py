"""The house rules, checked on the code itself: module and function sizes, who imports pybullet, no import cycles,
and a pure core that imports without PyBullet."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "dgrasp"
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 60
PURE = [
    "dgrasp.spec",
    "dgrasp.motion.paths",
    "dgrasp.motion.profiles",
    "dgrasp.predict",
    "dgrasp.planning.trapezoid",
    "dgrasp.planning.interception",
]


def modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_no_module_is_over_the_limit():
    long = {str(p.relative_to(ROOT)): n for p in modules() if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_no_function_is_over_the_limit():
    long = {}
    for path in modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long[f"{path.relative_to(ROOT)}:{node.name}"] = n
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: {long}"


def imports_of(path: Path) -> set[str]:
    """Every dgrasp or pybullet module a file imports (at any level), as dotted names."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


def test_only_sim_imports_pybullet():
    offenders = [
        str(p.relative_to(ROOT))
        for p in modules()
        if "sim" not in p.relative_to(PACKAGE).parts[:1]
        and any(m == "pybullet" or m.startswith(("pybullet.", "pybullet_")) for m in imports_of(p))
    ]
    assert not offenders, f"pybullet imported outside dgrasp/sim/: {offenders}"


def test_no_import_cycles():
    names = {module_name(p): p for p in modules()}
    graph = {name: {m for m in imports_of(p) if m in names and m != name} for name, p in names.items()}
    for name in names:  # a package's __init__ is imported by its submodules implicitly: not a cycle
        graph[name] = {m for m in graph[name] if not name.startswith(m + ".")}
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(node: str, trail: list[str]) -> bool:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle.extend([*trail[trail.index(nxt) :], node, nxt] if nxt in trail else [node, nxt])
                return True
            if state.get(nxt) is None and visit(nxt, [*trail, node]):
                return True
        state[node] = 2
        return False

    for name in sorted(graph):
        if state.get(name) is None and visit(name, []):
            break
    assert not cycle, f"import cycle: {' -> '.join(cycle)}"


@pytest.mark.parametrize("module", PURE)
def test_the_pure_core_imports_without_pybullet(module):
    code = (
        "import sys, builtins\n"
        "real = builtins.__import__\n"
        "def guard(name, *a, **k):\n"
        "    if name == 'pybullet' or name.startswith(('pybullet.', 'pybullet_')):\n"
        "        raise ImportError('pybullet is not allowed here: ' + name)\n"
        "    return real(name, *a, **k)\n"
        "builtins.__import__ = guard\n"
        f"import {module}\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
