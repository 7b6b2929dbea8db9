"""The package's layering (README "Layout"), checked on every test run.

``lint-imports`` enforces the layer order written in ``pyproject.toml``
(``[tool.importlinter]``): each layer imports only from the layers below it,
so there are no cycles between packages. import-linter can only forbid whole
external packages, so the finer rules on Drake are checked here from the
source: the pure layers import nothing from ``pydrake.systems``, and the
foundations use Drake only for its math types.
"""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import drake_push

PACKAGE = Path(drake_push.__file__).resolve().parent
PURE = ("core", "plant", "mechanics", "capture", "estimation", "planning")
#: The Drake modules the foundations may import (RigidTransform and friends).
CORE_DRAKE = ("pydrake.math", "pydrake.common")


def _imports(path: Path) -> list[tuple[str, int, bool]]:
    """(module, line, inside a function) for every import in a file."""
    tree = ast.parse(path.read_text())
    inner: set[int] = set()
    typing_only = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If)
                   and ast.unparse(node.test).endswith("TYPE_CHECKING") for n in ast.walk(node)}
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            inner.update(id(n) for n in ast.walk(node) if isinstance(n, ast.Import | ast.ImportFrom))
    out = []
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno, id(node) in inner) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.module, node.lineno, id(node) in inner))
    return out


def _files(*packages: str) -> list[Path]:
    return sorted(p for pkg in packages for p in (PACKAGE / pkg).rglob("*.py"))


def test_import_contracts_hold():
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which("lint-imports")
    if exe is None:
        pytest.fail("lint-imports is not installed (it comes with the test extra: pip install -e '.[test]')")
    proc = subprocess.run([exe, "--no-cache"], cwd=PACKAGE.parent, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]


@pytest.mark.parametrize("path", _files(*PURE), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_pure_layers_import_no_drake_systems(path):
    bad = [(m, line) for m, line, _ in _imports(path)
           if m == "pydrake.all" or m.startswith(("pydrake.systems", "pydrake.visualization"))]
    assert not bad, f"{path.name} imports Drake systems: {bad}"


@pytest.mark.parametrize("path", _files("core"), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_foundations_use_only_drake_math(path):
    bad = [(m, line) for m, line, _ in _imports(path)
           if m.split(".")[0] == "pydrake" and not m.startswith(CORE_DRAKE)]
    assert not bad, f"{path.name} imports more of Drake than its math types: {bad}"


def test_imports_inside_functions_say_why():
    """An import inside a function (outside the CLI, whose commands import lazily to start fast)
    carries a comment on its line giving the reason."""
    missing = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.parent.name == "cli":
            continue
        lines = path.read_text().splitlines()
        for module, line, inside in _imports(path):
            if inside and "#" not in lines[line - 1]:
                missing.append(f"{path.relative_to(PACKAGE)}:{line} {module}")
    assert not missing, "imports inside functions without a reason:\n" + "\n".join(missing)


def test_no_cycles_between_packages():
    """At every level of nesting, the subpackages of a package import each other without cycles."""
    import grimp  # comes with import-linter; only this test needs it

    graph = grimp.build_graph("drake_push", exclude_type_checking_imports=True)
    packages = sorted(m for m in graph.modules if (PACKAGE.parent / m.replace(".", "/")).is_dir())
    for parent in packages:
        children = [c for c in sorted(graph.find_children(parent)) if c in packages]
        edges = {a: {b for b in children if b != a and graph.direct_import_exists(
            importer=a, imported=b, as_packages=True)} for a in children}
        state: dict[str, int] = {}

        def visit(node: str, path: list[str], edges=edges, state=state) -> None:
            state[node] = 1
            for nxt in edges[node]:
                assert state.get(nxt) != 1, "package cycle: " + " -> ".join([*path, node, nxt])
                if nxt not in state:
                    visit(nxt, [*path, node])
            state[node] = 2

        for child in children:
            if child not in state:
                visit(child, [])
