"""Imports run downward only: every admbench module belongs to a layer and imports nothing from a higher one.

Layers, bottom to top (a module may import its own layer and the ones below it):

0. ground floor: configuration (`config`, `defaults`), errors, geometry, the device rules, and small helpers
   that know no stage (atomic writes, JSON / YAML I/O, time matching, number rows, output ownership, sensor
   and seed-set vocabulary, disk-full reporting, file and JSON digests, the usable CPU count)
1. `store`: the Zarr format, writer and reader
2. `eval`: metrics and tables over trajectories (reads stores for ground truth)
3. `models`: ADM-Fusion and its losses
4. `preprocess`: raw datasets -> stores
5. `train`: training, prediction, run folders
6. applications built on the stages: `experiments`, `demo` (with its `demo_*` modules), `baseline`, `benchmark`, `view`,
   `synth`. `synth` sits here because its ROS-bag writer reuses the preprocessing IMU and reader code
   (`preprocess.transforms.imu`, `preprocess.readers.base`) to write bags the readers accept; `view` reads stores, predictions and
   run folders (`store`, `eval`, `ownership`), so it could sit lower but belongs with the tools a user runs.
7. `cli`: the command line, over everything

Imports inside functions count too: a lazy import is still an arrow.

And no circles: no module reaches itself through imports, inside a layer or a package either, in `admbench`,
`benchmarks`, `scripts` and `tests` alike (a strongly connected component of the import graph with more than
one module is a circle). `from admbench.eval import metrics` is an arrow to the submodule `admbench.eval.metrics`;
`from admbench.eval import evaluate` where `evaluate` is a name is an arrow to the package, so a package whose
`__init__` imports a submodule that takes names from the package is a circle. In the script folders (no
`__init__.py`: `benchmarks/`, `scripts/`, test folders) a bare `import sibling` is the sibling file.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import admbench

PACKAGE = Path(admbench.__file__).parent

LAYERS: list[set[str]] = [
    {"", "config", "defaults", "errors", "geometry", "device", "atomic", "json_io", "yaml_io", "time_match",
     "number_rows", "ownership", "sensor_sets", "seed_sets", "disk_full", "digests", "cpus"},
    {"store"},
    {"eval"},
    {"models"},
    {"preprocess"},
    {"train"},
    {"experiments", "demo", "baseline", "benchmark", "view", "synth"},
    {"cli"},
]


def layer_of(module: str) -> int:
    """The layer of a dotted module name (`admbench.train.run` -> train's)."""
    parts = module.split(".")
    top = parts[1] if len(parts) > 1 else ""
    if top.startswith("demo_"):   # the demo's own helper modules (demo_claims, demo_spec, ...)
        top = "demo"
    for i, names in enumerate(LAYERS):
        if top in names:
            return i
    raise AssertionError(f"{module}: in no layer; add admbench.{top} to LAYERS in tests/test_layers.py")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(path: Path) -> list[tuple[str, int]]:
    """(admbench module imported, line) for every import statement of a package file, relative ones resolved."""
    modules = repo_modules()
    return [(name, line) for name, line in imports_of(path, modules)
            if name == "admbench" or name.startswith("admbench.")]


#: The folders whose modules the circle check covers: the package and the script folders beside it.
FOLDERS = ("admbench", "benchmarks", "scripts", "tests")


def dotted(path: Path, root: Path) -> str:
    """`root/a/b/c.py` -> ``a.b.c``; a package's `__init__.py` is the package."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


@functools.lru_cache(maxsize=None)
def repo_modules(root: Path = PACKAGE.parent, folders=FOLDERS) -> dict[str, Path]:
    """Dotted name -> file of every module under ``folders`` of ``root``."""
    return {dotted(p, root): p for f in folders for p in sorted((root / f).rglob("*.py"))}


def _resolve(name: str, modules: dict[str, Path], script_dir: str | None) -> tuple[str | None, bool]:
    """The module of ``modules`` that importing ``name`` runs (its longest known prefix), and whether it is
    ``name`` itself; a script folder's bare import of a sibling is that sibling. (None, False): not ours."""
    if script_dir is not None and f"{script_dir}.{name.partition('.')[0]}" in modules:
        name = f"{script_dir}.{name}"
    probe = name
    while probe:
        if probe in modules:
            return probe, probe == name
        probe = probe.rpartition(".")[0]
    return None, False


def imports_of(path: Path, modules: dict[str, Path], root: Path = PACKAGE.parent) -> list[tuple[str, int]]:
    """(module of ``modules`` imported, line) for every import statement of ``path``, lazy ones included."""
    here = dotted(path, root)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    script_dir = None if (path.parent / "__init__.py").is_file() else package
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target, _ = _resolve(alias.name, modules, script_dir)
                out += [(target, node.lineno)] if target else []
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target, exact = _resolve(".".join(base + ([node.module] if node.module else [])), modules, None)
            else:
                target, exact = _resolve(node.module or "", modules, script_dir)
            if target is None:
                continue
            for alias in node.names:   # `from pkg import sub` imports the submodule pkg.sub
                sub = f"{target}.{alias.name}"
                out.append((sub if exact and sub in modules else target, node.lineno))
    return [(name, line) for name, line in out if name != here]


def import_graph() -> dict[str, list[tuple[str, int]]]:
    return {module_name(p): imported_modules(p) for p in sorted(PACKAGE.rglob("*.py"))}


def module_graph(root: Path = PACKAGE.parent, folders=FOLDERS) -> dict[str, list[tuple[str, int]]]:
    """Every module of ``folders`` -> (module it imports, line), over the package and the script folders."""
    modules = repo_modules(root, folders)
    return {name: imports_of(path, modules, root) for name, path in modules.items()}


def circles(graph: dict[str, list[tuple[str, int]]]) -> list[frozenset[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[frozenset[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w, _ in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(frozenset(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def one_cycle(graph: dict[str, list[tuple[str, int]]], component: frozenset[str]) -> str:
    """A shortest way round the circle from its first module, with the line of each import."""
    start = min(component)
    came: dict[str, tuple[str, int]] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w, line in graph[v]:
                if w in component and w not in came:
                    came[w] = (v, line)
                    nxt.append(w)
        if start in came:
            break
        frontier = nxt
    path, v = [], start
    while True:
        prev, line = came[v]
        path.append(f"{prev} (line {line}) -> {v}")
        v = prev
        if v == start:
            break
    return "; ".join(reversed(path))


#: Circles left while their files are being moved: the prediction code (`train.run`'s `load_model` /
#: `run_prediction`, and `train.prediction_folder`) is moving into a package of its own, which ends this one.
#: Temporary: that merge empties the list (a listed circle that no longer exists fails the test).
TEMPORARY_CIRCLES: list[frozenset[str]] = [
    frozenset({"admbench.train.prediction_folder", "admbench.train.run"}),
]


def upward_imports(graph: dict[str, list[tuple[str, int]]]) -> list[str]:
    return [f"{source} (layer {layer_of(source)}) imports {target} (layer {layer_of(target)}) at line {line}"
            for source, targets in graph.items() for target, line in targets
            if layer_of(target) > layer_of(source)]


def test_every_module_is_in_a_layer():
    for module in import_graph():
        layer_of(module)


def test_no_import_runs_from_a_lower_layer_to_a_higher_one():
    problems = upward_imports(import_graph())
    assert not problems, "upward imports:\n" + "\n".join(problems)


def test_the_graph_sees_every_kind_of_import(tmp_path):
    """The checker itself: absolute, relative, `from admbench import x` and lazy imports are all arrows."""
    graph = import_graph()
    arrows = {(s, t) for s, targets in graph.items() for t, _ in targets}
    assert ("admbench.cli.train", "admbench.train.run") in arrows            # lazy, inside the command
    assert ("admbench.store.format", "admbench.defaults") in arrows         # from admbench import defaults
    assert upward_imports({"admbench.models.streaming": [("admbench.train.run", 1)]}) == [
        "admbench.models.streaming (layer 3) imports admbench.train.run (layer 5) at line 1"]
    assert upward_imports({"admbench.train.run": [("admbench.models.build", 1)]}) == []


def test_no_module_imports_itself_round_a_circle():
    graph = module_graph()
    found = circles(graph)
    problems = [f"{', '.join(sorted(c))}: {one_cycle(graph, c)}" for c in found if c not in TEMPORARY_CIRCLES]
    assert not problems, "import circles (move the shared part down into a module of its own):\n" + "\n".join(problems)
    gone = [sorted(c) for c in TEMPORARY_CIRCLES if c not in found]
    assert not gone, f"no longer circles, remove them from TEMPORARY_CIRCLES: {gone}"


def test_the_circle_check_sees_packages_submodules_and_script_siblings(tmp_path):
    """The checker itself: a package whose __init__ imports a submodule that takes a name from the package is
    a circle; `from pkg import sub` is an arrow to the submodule (no circle through the package); a script
    folder's bare sibling import and a lazy import are arrows."""
    files = {
        "pkg/__init__.py": "from pkg.inner import helper\n",
        "pkg/inner.py": "def helper():\n    from pkg import NAME\n",                 # lazy, names from pkg
        "pkg/leaf.py": "X = 1\n",
        "pkg/user.py": "from pkg import leaf\n",                                       # the submodule only
        "tools/a.py": "import b\n",
        "tools/b.py": "def f():\n    from a import g\n",
        "tools/c.py": "import os\nfrom pkg import user\n",
    }
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    graph = module_graph(tmp_path, ("pkg", "tools"))
    assert ("pkg.leaf", 1) in graph["pkg.user"] and ("pkg.user", 2) in graph["tools.c"]
    assert sorted(map(sorted, circles(graph))) == [["pkg", "pkg.inner"], ["tools.a", "tools.b"]]
    assert one_cycle(graph, frozenset({"tools.a", "tools.b"})) == "tools.a (line 1) -> tools.b; tools.b (line 2) -> tools.a"
