"""The house rules, checked on the code itself: the layers each package declares and the imports that keep to
them, at most eight top-level modules, no file name repeated across packages, module and function sizes, who
imports pybullet, no import cycles, and a pure core that imports without PyBullet."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "dgrasp"
MAX_TOP_MODULES = 8  # besides __init__ and __main__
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


def packages() -> list[str]:
    return sorted(p.parent.name for p in PACKAGE.glob("*/__init__.py"))


def declared(docstring: str, heading: str) -> list[str]:
    """The names after `heading:` in a docstring, up to the sentence's end ("a, b, and c.")."""
    found = re.search(rf"{heading}[^:]*:(.*?)(?:\.(?:\s|$)|;)", docstring, flags=re.S)
    assert found, f"no {heading!r} in {docstring[:60]!r}…"
    return [w for w in re.split(r"[,\s]+", found.group(1).replace(" and ", " ")) if w]


def top_docstring() -> str:
    return ast.get_docstring(ast.parse((PACKAGE / "__init__.py").read_text()))


SHARED = declared(top_docstring(), "Shared modules")
APPLICATIONS = declared(top_docstring(), "Applications")


def may_import(package: str) -> set[str] | None:
    """What a package's __init__ docstring says it may import (None: any package), shared modules aside."""
    doc = ast.get_docstring(ast.parse((PACKAGE / package / "__init__.py").read_text())) or ""
    words = declared(doc, "May import")
    if words[:2] == ["any", "package"]:
        return None
    return {w for w in words if w in packages()}


def layer_of(module: str) -> str | None:
    """The package (or shared/application module) a dgrasp module belongs to; None for dgrasp itself."""
    parts = module.split(".")
    return parts[1] if parts[0] == "dgrasp" and len(parts) > 1 else None


def layer_imports(path: Path) -> set[str]:
    """The layers a file imports, lazy imports inside functions included."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"dgrasp.{a.name}" for a in node.names] if node.module == "dgrasp" else [node.module]
        out |= {layer for n in names if (layer := layer_of(n)) and layer != "__version__"}
    return out


def test_every_package_declares_what_it_may_import_and_keeps_to_it():
    wrong = {}
    for package in packages():
        allowed = may_import(package)
        if allowed is None:
            continue
        for path in sorted((PACKAGE / package).rglob("*.py")):
            bad = layer_imports(path) - allowed - set(SHARED) - {package}
            if bad:
                wrong[str(path.relative_to(ROOT))] = sorted(bad)
    assert not wrong, f"imports a package's docstring does not allow: {wrong}"


def test_shared_modules_import_only_one_another():
    for name in SHARED:
        assert (PACKAGE / f"{name}.py").is_file(), name
        assert layer_imports(PACKAGE / f"{name}.py") <= set(SHARED), name


def test_the_declared_layers_have_no_cycle():
    graph = {p: may_import(p) for p in packages()}
    graph = {p: deps for p, deps in graph.items() if deps is not None}
    order: list[str] = []
    while graph:
        free = sorted(p for p, deps in graph.items() if not deps & set(graph))
        assert free, f"the declared layers form a cycle among {sorted(graph)}"
        order += free
        graph = {p: deps for p, deps in graph.items() if p not in free}


def test_the_top_of_dgrasp_holds_at_most_eight_modules_each_declared():
    top = sorted(p.stem for p in PACKAGE.glob("*.py") if p.stem not in ("__init__", "__main__"))
    assert len(top) <= MAX_TOP_MODULES, top
    assert set(top) == set(SHARED) | set(APPLICATIONS) - {"__main__"}


def test_no_file_name_repeats_across_packages():
    seen: dict[str, list[str]] = {}
    for path in modules():
        if path.name != "__init__.py":
            seen.setdefault(path.name, []).append(str(path.relative_to(ROOT)))
    assert not {n: ps for n, ps in seen.items() if len(ps) > 1}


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


def test_the_fast_tests_run_with_pybullet_blocked_in_every_process():
    """`make test-fast` (and the first half of `make test`) puts tests/no_pybullet on PYTHONPATH: pybullet then
    fails to import in that process and in every worker it starts."""
    makefile = (ROOT / "Makefile").read_text()
    fast = re.search(r"^test-fast:.*\n((?:\t.*\n)+)", makefile, re.M).group(1)
    assert 'PYTHONPATH=$(NO_PYBULLET) $(BIN)/python -m pytest -m "not sim"' in fast
    assert re.search(r"^NO_PYBULLET := tests/no_pybullet\b", makefile, re.M)
    env = {"PYTHONPATH": str(ROOT / "tests" / "no_pybullet"), "PATH": "/usr/bin:/bin"}
    code = "import subprocess, sys; import dgrasp.spec; " + (
        "r = subprocess.run([sys.executable, '-c', 'import pybullet_data'], capture_output=True, text=True); "
        "print(r.returncode, 'blocked' in r.stderr)"
    )
    blocked = subprocess.run([sys.executable, "-c", "import pybullet"], env=env, capture_output=True, text=True)
    assert blocked.returncode == 1 and "pybullet is blocked" in blocked.stderr
    child = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=ROOT)
    assert child.stdout.split() == ["1", "True"], child.stderr
