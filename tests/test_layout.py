"""The architecture as the import graph: controllers/ never imports the plant side, subpackages of
cooparm_mj import only downward (the layers below), nothing imports in a cycle, and every package of
the tree is one the wheel installs."""

import ast
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# cooparm_mj's layers, bottom to top: a module may import its own layer and the ones below
# (gym_ids: the suite's Gymnasium ids, a top-level module so that registering them imports no dm_control)
LAYERS = ["provenance|configs|files", "models", "plant", "closedloop", "experiments|suite|gym_ids", "bench", "cli"]


def _modules(package: str) -> dict[str, Path]:
    base = ROOT / package
    out = {}
    for path in base.rglob("*.py"):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        out[".".join(parts)] = path
    return out


def _imports(path: Path) -> set[str]:
    """Every absolute module an import statement in ``path`` names (inside functions too)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
    return names


MODULES = {**_modules("controllers"), **_modules("cooparm_mj")}


def _project_imports(module: str) -> set[str]:
    return {m for m in _imports(MODULES[module]) if m in MODULES and m != module}


def _layer(module: str) -> int:
    parts = module.split(".")
    if parts[0] != "cooparm_mj" or len(parts) == 1:
        return -1  # controllers (below everything) or the package root (the API, above everything)
    return next(i for i, names in enumerate(LAYERS) if parts[1] in names.split("|"))


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("controllers")))
def test_controllers_never_import_the_plant_side(module):
    banned = ("mujoco", "dm_control", "cooparm_mj", "rerun")
    hits = {m for m in _imports(MODULES[module]) if m.split(".")[0] in banned}
    assert not hits, f"{module} imports {sorted(hits)}"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.count(".") >= 1 and m.startswith("cooparm_mj")))
def test_subpackages_import_only_downward(module):
    mine = _layer(module)
    up = {m for m in _project_imports(module) if m.startswith("cooparm_mj.") and _layer(m) > mine}
    assert not up, f"{module} (layer {LAYERS[mine]}) imports from layers above it: {sorted(up)}"


def test_no_import_cycle():
    graph = {m: _project_imports(m) for m in MODULES}
    # a package imports its own submodules to re-export them: that edge is not a dependency
    graph = {m: {d for d in deps if not d.startswith(m + ".")} for m, deps in graph.items()}
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " -> ".join([*path[path.index(d) :], d]))
            if d not in state:
                visit(d, [*path, d])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])


def test_every_package_is_installed_by_the_wheel():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {m for m, p in MODULES.items() if p.name == "__init__.py"} | {"cooparm_mj.models"}
    assert found == listed, f"pyproject.toml lists {sorted(listed - found)}, misses {sorted(found - listed)}"
