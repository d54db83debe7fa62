"""The package's import graph, read from the source (every import statement of every module in
macob/, function-local ones included): no cycle, imports pointing one way, and function-local
imports only where a heavy optional import is deliberately lazy."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import macob

PACKAGE = Path(macob.__file__).parent

# Function-local imports allowed: (module, imported module) -> why it is lazy.
LAZY = {
    ("macob", "importlib"): "importlib.metadata: only for version(), heavier than import macob",
    ("macob.launcher", "macob.cli"): "the start-up imports a Ctrl-C may interrupt",
    ("macob.cli_inputs", "distributed.security"): "distributed: only for a TLS Dask scheduler",
    ("macob.dask_client", "dask"): "distributed: only for a Dask cluster",
    ("macob.dask_client", "distributed"): "distributed: only for a Dask cluster",
    ("macob.sweep", "distributed"): "distributed: only for a Dask cluster",
    ("macob.envs.render", "mujoco.egl"): "the OpenGL backend chosen at run time",
    ("macob.envs.render", "mujoco.osmesa"): "the OpenGL backend chosen at run time",
    ("macob.envs.render", "mujoco.glfw"): "the OpenGL backend chosen at run time",
    ("macob.report.figures", "matplotlib"): "pyplot's backend (Agg) set only to draw a figure",
    ("macob.report.figures", "matplotlib.pyplot"): "pyplot's backend (Agg) set only to draw",
    ("macob.learning.knn.trees", "sklearn.neighbors"): "scikit-learn: only a comparison backend",
}

# The downstream end of the data flow (scene -> env -> explorer -> store -> evaluation -> report
# -> sweep -> cli -> the command's launcher): a module may import one of these only from a module
# later in this list.
DOWNSTREAM = (
    "macob.report",
    "macob.sweep",
    "macob.slurm",
    "macob.cli_sweep",
    "macob.cli",
    "macob.launcher",
)


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _is_type_checking(node) -> bool:
    return (
        isinstance(node, ast.If)
        and isinstance(node.test, ast.Name)
        and node.test.id == "TYPE_CHECKING"
    )


def _import_nodes(node, in_function=False):
    """(import statement, inside a function?) under `node`; imports only for type checkers
    (`if TYPE_CHECKING:`) are skipped: they run at no time."""
    for child in ast.iter_child_nodes(node):
        if _is_type_checking(child):
            for other in child.orelse:
                yield from _import_nodes(ast.Module(body=[other], type_ignores=[]), in_function)
        elif isinstance(child, (ast.Import, ast.ImportFrom)):
            yield child, in_function
        else:
            yield from _import_nodes(
                child,
                in_function
                or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)),
            )


def imports(name: str) -> list[tuple[str, bool]]:
    """(imported module, at module level?) for every import statement of `name`; module level
    includes a `try:` around an optional import.

    `from a import b` imports the module a.b when it is one, else a.
    """
    tree = ast.parse(MODULES[name].read_text())
    package = name if MODULES[name].name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node, in_function in _import_nodes(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, not in_function) for alias in node.names]
        else:
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            for alias in node.names:
                target = f"{base}.{alias.name}"
                found.append((target if target in MODULES else base, not in_function))
    return found


def graph() -> dict[str, set[str]]:
    """Module -> the macob modules it imports (anywhere in it)."""
    return {
        name: {target for target, _ in imports(name) if target in MODULES and target != name}
        for name in MODULES
    }


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the graph as [a, b, ..., a], or None (depth-first search)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node):
        state[node] = 1
        path.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_the_walk_sees_every_module_and_its_imports():
    assert {
        "macob",
        "macob.cli",
        "macob.report",
        "macob.report.write",
        "macob.envs.render",
        "macob.learning.knn.index",
    } <= set(MODULES)
    assert ("macob.report", True) in imports("macob.cli")  # from package import name
    assert ("macob.report.montage", True) in imports("macob.report.video")  # from pkg import mod
    assert ("matplotlib.pyplot", False) in imports("macob.report.figures")  # function-local
    assert "macob.sweep_record" in graph()["macob.sweep"]
    assert "macob.learning.knn.index" not in graph()["macob.learning.knn.neighbourhood"]  # one way
    assert ("numpy.linalg._umath_linalg", True) in imports("macob.learning.internals")  # try: top


def test_the_cycle_finder_finds_cycles():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None
    assert find_cycle({"a": {"a"}}) == ["a", "a"]


def test_the_import_graph_has_no_cycle():
    cycle = find_cycle(graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_function_local_imports_are_deliberately_lazy(name):
    local = {target for target, at_top in imports(name) if not at_top}
    unexplained = sorted(t for t in local if (name, t) not in LAZY)
    assert not unexplained, f"{name} imports {unexplained} inside a function"


def test_every_allowed_lazy_import_still_exists():
    local = {(name, target) for name in MODULES for target, at_top in imports(name) if not at_top}
    assert set(LAZY) <= local, sorted(set(LAZY) - local)


def layer(name: str) -> int:
    """The module's position in DOWNSTREAM (-1: upstream of all of them)."""
    return max(
        (
            i
            for i, prefix in enumerate(DOWNSTREAM)
            if name == prefix or name.startswith(prefix + ".")
        ),
        default=-1,
    )


def test_imports_point_downstream():
    wrong = sorted(
        (name, target)
        for name, targets in graph().items()
        if name not in ("macob", "macob.__main__")
        for target in targets
        if layer(target) > layer(name)
    )
    assert not wrong, f"modules importing from downstream of them: {wrong}"
