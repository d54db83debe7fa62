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
    ("macob.cli", "distributed.security"): "distributed: only for a TLS Dask scheduler",
    ("macob.sweep", "dask"): "distributed: only for a Dask cluster",
    ("macob.sweep", "distributed"): "distributed: only for a Dask cluster",
    ("macob.envs.render", "mujoco.egl"): "the OpenGL backend chosen at run time",
    ("macob.envs.render", "mujoco.osmesa"): "the OpenGL backend chosen at run time",
    ("macob.envs.render", "mujoco.glfw"): "the OpenGL backend chosen at run time",
    ("macob.report.figures", "matplotlib"): "pyplot's backend (Agg) set only to draw a figure",
    ("macob.report.figures", "matplotlib.pyplot"): "pyplot's backend (Agg) set only to draw",
    # Temporary, until branch `speed` rewrites macob/learning (issue 13, item 4):
    ("macob.learning._blas", "threadpoolctl"): "branch speed",
    ("macob.learning.index", "scipy.spatial"): "branch speed",
    ("macob.learning.index", "sklearn.neighbors"): "branch speed",
    ("macob.learning.lbfgs", "scipy.optimize"): "branch speed",
    ("macob.learning.lbfgs", "scipy.optimize._lbfgsb_py"): "branch speed",
}

# The downstream end of the data flow (scene -> env -> explorer -> store -> evaluation -> report
# -> sweep -> cli -> the command's launcher): a module may import one of these only from a module
# later in this list.
DOWNSTREAM = ("macob.report", "macob.sweep", "macob.cli", "macob.launcher")


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports(name: str) -> list[tuple[str, bool]]:
    """(imported module, at the top of the module?) for every import statement of `name`.

    `from a import b` imports the module a.b when it is one, else a.
    """
    tree = ast.parse(MODULES[name].read_text())
    top = {id(node) for node in tree.body}
    package = name if MODULES[name].name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, id(node) in top) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            for alias in node.names:
                target = f"{base}.{alias.name}"
                found.append((target if target in MODULES else base, id(node) in top))
    return found


def graph() -> dict[str, set[str]]:
    """Module -> the macob modules it imports (anywhere in it)."""
    return {name: {target for target, _ in imports(name) if target in MODULES and target != name}
            for name in MODULES}


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the graph as [a, b, ..., a], or None (depth-first search)."""
    state: dict[str, int] = {}   # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node):
        state[node] = 1
        path.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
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
    assert {"macob", "macob.cli", "macob.report", "macob.report.write", "macob.envs.render",
            "macob.learning.index"} <= set(MODULES)
    assert ("macob.report", True) in imports("macob.cli")         # from package import name
    assert ("macob.report.montage", True) in imports("macob.report.video")   # from pkg import mod
    assert ("matplotlib.pyplot", False) in imports("macob.report.figures")   # function-local
    assert "macob.sweep_record" in graph()["macob.sweep"]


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
    local = {(name, target) for name in MODULES for target, at_top in imports(name)
             if not at_top}
    assert set(LAZY) <= local, sorted(set(LAZY) - local)


def layer(name: str) -> int:
    """The module's position in DOWNSTREAM (-1: upstream of all of them)."""
    return max((i for i, prefix in enumerate(DOWNSTREAM)
                if name == prefix or name.startswith(prefix + ".")), default=-1)


def test_imports_point_downstream():
    wrong = sorted((name, target) for name, targets in graph().items()
                   if name not in ("macob", "macob.__main__")
                   for target in targets if layer(target) > layer(name))
    assert not wrong, f"modules importing from downstream of them: {wrong}"
