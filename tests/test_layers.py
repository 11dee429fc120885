"""pw_ray's modules form layers, and every import points down or stays in its layer.

An AST walk over every module of the package collects its imports of pw_ray modules: top-level
ones, those inside functions (deferred so that MuJoCo or Ray load late), and those under ``if
TYPE_CHECKING:``. A name a package exports lazily (``pw_ray._lazy``) counts as an import of the
module that defines it, made by whoever imports the name, so ``from pw_ray import ParallelWorld``
is an import of ``pw_ray.client``. Two rules hold:

- no module imports one of a higher layer (type-only imports included: a type is a dependency);
- no import cycle among the modules, counting every import that runs (an ``if TYPE_CHECKING:``
  import never runs, so it cannot close a cycle).

The layers, bottom to top, as the package has them (``LAYERS``): the errors and the plain helpers
beside them (lazy exports, the heap trim, keeping Ray actors alive), the config, the world (MuJoCo; its plain types import without it), the tasks (records,
answers, the suite), the model API client (``vlm``: requests, retries, the shared rate limit, which
the VLM agents call through), the agents, the search drivers (ParallelWorld and the baselines,
against the world and agent interfaces), the methods (one registry of Passive, Active and
ParallelWorld over those drivers), the cluster (the world on Ray actors), the client
(``ParallelWorld``, which puts them together), the benchmark, and the command line with its config
tools and the package's lazy facade on top.
"""

from __future__ import annotations

import ast
import shutil
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "pw_ray"

#: Bottom to top: a layer's name and its modules (a name ending in ``.*`` is a package and
#: everything in it). A module may import its own layer and those below.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("base", ("pw_ray", "pw_ray.errors", "pw_ray._lazy", "pw_ray._memory", "pw_ray._actors")),
    ("config", ("pw_ray.config",)),
    ("world", ("pw_ray.world.*",)),
    ("tasks", ("pw_ray.tasks.*",)),
    ("vlm", ("pw_ray.vlm.*",)),
    ("agents", ("pw_ray.agents.*",)),
    ("search", ("pw_ray.search.*",)),
    ("methods", ("pw_ray.methods.*",)),
    ("cluster", ("pw_ray.cluster.*",)),
    ("client", ("pw_ray.client", "pw_ray._calls")),
    ("bench", ("pw_ray.bench.*",)),
    ("cli", ("pw_ray.cli", "pw_ray.__main__", "pw_ray.overrides", "pw_ray.config_reference")),
)
"""``pw_ray`` itself is its ``__init__.py``: the EGL default, the version and the lazy exports,
which it imports only when they are read (and then on the reader's behalf, as above)."""


@dataclass(frozen=True)
class Import:
    importer: str
    imported: str
    line: int
    type_only: bool

    def __str__(self) -> str:
        kind = " (type only)" if self.type_only else ""
        return f"{self.importer}:{self.line} imports {self.imported}{kind}"


def modules(root: Path) -> dict[str, Path]:
    """Every module of the package at ``root``, by dotted name (a package is its ``__init__``)."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _walk(node: ast.AST, type_only: bool = False) -> Iterator[tuple[ast.AST, bool]]:
    """Every node below ``node``, and whether it sits under ``if TYPE_CHECKING:``."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.If) and _is_type_checking(child.test):
            for stmt in child.body:
                yield stmt, True
                yield from _walk(stmt, True)
            for stmt in child.orelse:
                yield stmt, type_only
                yield from _walk(stmt, type_only)
        else:
            yield child, type_only
            yield from _walk(child, type_only)


def lazy_exports(tree: ast.Module) -> dict[str, str]:
    """A package's ``lazy_exports(__name__, {name: module})`` map, if it has one."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "lazy_exports":
            exports = node.args[1]
            assert isinstance(exports, ast.Dict), "lazy_exports takes a dict literal (this test reads it)"
            return {
                k.value: v.value
                for k, v in zip(exports.keys, exports.values, strict=True)
                if isinstance(k, ast.Constant) and isinstance(v, ast.Constant)
            }
    return {}


def imports(root: Path) -> list[Import]:
    """Every import of one of the package's modules by another, as the AST has them."""
    mods = modules(root)
    trees = {name: ast.parse(path.read_text(encoding="utf-8"), str(path)) for name, path in mods.items()}
    lazy = {name: lazy_exports(tree) for name, tree in trees.items()}
    top = root.name

    def target(module: str, name: str | None) -> str | None:
        """What ``from module import name`` (or ``import module``) loads: a submodule, the module
        behind a lazy export, or the module itself."""
        if name is not None:
            if f"{module}.{name}" in mods:
                return f"{module}.{name}"
            if name in lazy.get(module, {}):
                where = lazy[module][name]
                return where if where in mods else None
        return module if module in mods else None

    found = []
    for importer, tree in trees.items():
        package = importer if mods[importer].name == "__init__.py" else importer.rpartition(".")[0]
        for node, type_only in _walk(tree):
            pairs: list[tuple[str, str | None]] = []
            if isinstance(node, ast.Import):
                pairs, line = [(alias.name, None) for alias in node.names], node.lineno
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: from the importer's package, one level up per dot past the first
                    parts = package.split(".")
                    base = ".".join([*parts[: len(parts) - node.level + 1], *([node.module] if node.module else [])])
                pairs, line = [(base, alias.name) for alias in node.names], node.lineno
            for module, name in pairs:
                if module != top and not module.startswith(top + "."):
                    continue
                if type_only and lazy[importer] and (name or module.rpartition(".")[2]) in lazy[importer]:
                    continue  # the type of a lazy export: the export's reader imports it, as above
                imported = target(module, name)
                assert imported is not None, f"{importer}:{line}: cannot resolve {module} {name}"
                if imported != importer:
                    found.append(Import(importer, imported, line, type_only))
    return found


def layer_of(module: str) -> int | None:
    """The index of ``module``'s layer in ``LAYERS``; ``None`` when no layer holds it."""
    for index, (_, members) in enumerate(LAYERS):
        for member in members:
            if module == member or (member.endswith(".*") and (module + ".").startswith(member[:-1])):
                return index
    return None


def upward(found: list[Import]) -> list[str]:
    out = []
    for imp in found:
        low, high = layer_of(imp.importer), layer_of(imp.imported)
        if low is not None and high is not None and high > low:  # a module with no layer: the test above
            out.append(f"{imp} (layer {LAYERS[low][0]} imports layer {LAYERS[high][0]})")
    return out


def cycles(found: list[Import]) -> list[list[str]]:
    """The import cycles (strongly connected components of more than one module) among the
    imports that run."""
    graph: dict[str, set[str]] = {}
    for imp in found:
        if not imp.type_only:
            graph.setdefault(imp.importer, set()).add(imp.imported)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_every_module_has_a_layer() -> None:
    homeless = [m for m in modules(PACKAGE) if layer_of(m) is None]
    assert homeless == [], f"add these modules to a layer in LAYERS: {homeless}"


def test_no_module_imports_from_a_higher_layer() -> None:
    found = imports(PACKAGE)
    # the walk sees imports in functions and under TYPE_CHECKING
    seen = {(i.importer, i.imported, i.type_only) for i in found}
    assert ("pw_ray.tasks.records", "pw_ray.tasks.scenes", False) in seen  # deferred: MuJoCo loads late
    assert ("pw_ray.tasks.scenes", "pw_ray.tasks.records", True) in seen
    assert upward(found) == []


def test_no_import_cycle() -> None:
    assert cycles(imports(PACKAGE)) == []


def test_config_imports_nothing_above_it() -> None:
    found = {i.imported for i in imports(PACKAGE) if i.importer == "pw_ray.config"}
    assert found == {"pw_ray.errors"}


def _plant(tmp_path: Path, module: str, code: str) -> Path:
    copy = tmp_path / "pw_ray"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    path = copy / (module.replace(".", "/") + ".py")
    path.write_text(path.read_text(encoding="utf-8") + "\n" + code, encoding="utf-8")
    return copy


@pytest.mark.parametrize(
    ("module", "code", "expected"),
    [
        # in a function, as a deferred import would be
        (
            "world.camera",
            "def _f():\n    from pw_ray.client import ParallelWorld\n",
            "pw_ray.world.camera:",
        ),
        # a lazy export counts as the module that defines it
        (
            "tasks.answers",
            "from pw_ray import ParallelWorld\n",
            "imports pw_ray.client (layer tasks imports layer client)",
        ),
        # a type is a dependency too
        (
            "config",
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pw_ray.world.observation import Needs\n",
            "imports pw_ray.world.observation (type only) (layer config imports layer world)",
        ),
        # relative imports resolve
        ("search.tree", "from ..bench import runner\n", "imports pw_ray.bench.runner"),
    ],
)
def test_a_planted_upward_import_is_found(tmp_path: Path, module: str, code: str, expected: str) -> None:
    found = upward(imports(_plant(tmp_path, module, code)))
    assert len(found) == 1 and expected in found[0], found


def test_a_planted_cycle_is_found_and_a_type_only_one_is_not(tmp_path: Path) -> None:
    copy = _plant(tmp_path, "world.actions", "def _f():\n    import pw_ray.world.simulator\n")
    (cycle,) = cycles(imports(copy))
    assert {"pw_ray.world.actions", "pw_ray.world.simulator"} <= set(cycle)
    copy = _plant(
        tmp_path / "typed",
        "world.actions",
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pw_ray.world.simulator import Simulator\n",
    )
    assert cycles(imports(copy)) == []
