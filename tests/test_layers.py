"""Imports run downward only: every admbench module belongs to a layer and imports nothing from a higher one.

Layers, bottom to top (a module may import its own layer and the ones below it):

0. ground floor: configuration (`config`, `defaults`), errors, geometry, the device rules, and small helpers
   that know no stage (atomic writes, JSON / YAML I/O, time matching, number rows, output ownership and the
   output path policy, sensor and seed-set vocabulary, disk-full reporting, file and JSON digests, the
   usable CPU count), and `degrade.grammar`, the
   `SENSOR=KIND[:LEVEL]` spelling of sensor faults (the config checks it where a file is read)
1. file formats that a lower stage reads and a higher one writes: `store` (the Zarr format, writer and reader)
   and `predict.folder` (the prediction folder: marker, completion record, hashes, and resolving what `eval` is
   given). The folder's format sits here, not with the rest of `predict`, because both sides need it: `eval`
   (its command and its tables, `eval.tables.build`) reads the folders `predict` writes, and `predict` writes
   them with `eval`'s trajectory I/O and plots. The format imports only the ground floor, so placing it low
   keeps eval's table building in eval (moving that above `predict` would split eval in two) and keeps one home
   for prediction. `admbench/predict/__init__.py` imports nothing, so importing the format runs nothing above
   it (checked below).
2. `eval`: metrics and tables over trajectories (reads stores for ground truth)
3. `models`: ADM-Fusion and its losses
4. `preprocess`: raw datasets -> stores
5. `degrade`: every sensor fault (training's window kinds, the benchmark's conditions); above `preprocess`
   because a LiDAR condition recomputes normals with `preprocess.transforms.normals`
6. what a prediction is made from, each on its own: `windows` (what the model is fed: windows of a store, the
   gyro prior, the mirror, the motion frame, the dataset a config describes) and `checkpoints` (a run's
   checkpoint files and pointers, which ones it keeps)
7. `predict`: a checkpoint's model over whole sequences into a prediction folder. Below `train`, whose
   validation predicts, and above `models`, `windows` and `checkpoints`, which it loads and feeds.
8. `train`: training, validation, run folders and seed sets
9. applications built on the stages: `experiments`, `demo` (with its `demo_*` modules), `baseline`, `benchmark`, `view`,
   `check` (it reads a raw tree with the readers' own parsers), `synth`. `synth` sits here because its ROS-bag
   writer reuses the preprocessing IMU and reader code
   (`preprocess.transforms.imu`, `preprocess.readers.base`) to write bags the readers accept; `view` reads stores,
   predictions and run folders (`store`, `eval`, `ownership`), so it could sit lower but belongs with the tools a
   user runs.
10. `cli`: the command line, over everything

Imports inside functions count too: a lazy import is still an arrow. A dotted name in LAYERS (`predict.folder`,
`degrade.grammar`) places that module apart from its package; the longest listed name wins.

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
     "number_rows", "ownership", "sensor_sets", "seed_sets", "disk_full", "output_paths", "digests", "cpus",
     "degrade.grammar"},
    {"store", "predict.folder"},
    {"eval"},
    {"models"},
    {"preprocess"},
    {"degrade"},
    {"windows", "checkpoints"},
    {"predict"},
    {"train"},
    {"experiments", "demo", "baseline", "benchmark", "view", "synth", "check"},
    {"cli"},
]


def layer_of(module: str) -> int:
    """The layer of a dotted module name (`admbench.train.run` -> train's; the longest name LAYERS lists wins:
    `admbench.predict.folder` -> the formats' layer, `admbench.predict.run` -> predict's)."""
    rest = module.split(".")[1:]
    if rest and rest[0].startswith("demo_"):   # the demo's own helper modules (demo_claims, demo_spec, ...)
        rest[0] = "demo"
    for name in [".".join(rest[:k]) for k in range(len(rest), 0, -1)] or [""]:
        for i, names in enumerate(LAYERS):
            if name in names:
                return i
    raise AssertionError(f"{module}: in no layer; add admbench.{rest[0]} to LAYERS in tests/test_layers.py")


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


@functools.cache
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


#: Circles allowed for now (each names why); a listed circle that no longer exists fails the test.
TEMPORARY_CIRCLES: list[frozenset[str]] = []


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


def test_a_package_holding_a_lower_module_imports_nothing_above_it():
    """Importing `admbench.predict.folder` runs `admbench/predict/__init__.py` first: the packages around a module
    that LAYERS places lower import nothing above that module's layer."""
    graph = import_graph()
    for name in sorted(n for names in LAYERS for n in names if "." in n):
        low, parts = layer_of(f"admbench.{name}"), name.split(".")
        for k in range(1, len(parts)):
            package = "admbench." + ".".join(parts[:k])
            above = [f"{target} at line {line}" for target, line in graph[package] if layer_of(target) > low]
            assert not above, f"{package} (holding admbench.{name}, layer {low}) imports {', '.join(above)}"


def test_the_graph_sees_every_kind_of_import(tmp_path):
    """The checker itself: absolute, relative, `from admbench import x` and lazy imports are all arrows."""
    graph = import_graph()
    arrows = {(s, t) for s, targets in graph.items() for t, _ in targets}
    assert ("admbench.cli.train", "admbench.train.run") in arrows            # lazy, inside the command
    assert ("admbench.store.format", "admbench.defaults") in arrows         # from admbench import defaults
    assert ("admbench.view.source", "admbench.predict.folder") in arrows    # from admbench.predict import folder
    assert upward_imports({"admbench.models.streaming": [("admbench.train.run", 1)]}) == [
        "admbench.models.streaming (layer 3) imports admbench.train.run (layer 8) at line 1"]
    assert upward_imports({"admbench.train.run": [("admbench.models.build", 1)]}) == []
    # a module LAYERS places apart from its package: the prediction folder's format, below eval, which reads it
    assert ("admbench.eval.tables.build", "admbench.predict.folder") in arrows   # lazy, inside row_sources
    assert layer_of("admbench.predict.folder") == layer_of("admbench.store") < layer_of("admbench.eval")
    assert layer_of("admbench.predict") == layer_of("admbench.predict.run") > layer_of("admbench.windows.dataset")
    assert upward_imports({"admbench.eval.tables.build": [("admbench.predict.run", 1)]}) == [
        "admbench.eval.tables.build (layer 2) imports admbench.predict.run (layer 7) at line 1"]
    # and the grammar of sensor faults sits under the config that reads it
    assert ("admbench.config.data", "admbench.degrade.grammar") in arrows
    assert layer_of("admbench.degrade.grammar") == 0 < layer_of("admbench.preprocess") < layer_of("admbench.degrade")
    assert layer_of("admbench.degrade.lidar") == layer_of("admbench.degrade") < layer_of("admbench.windows")
    assert upward_imports({"admbench.degrade.grammar": [("admbench.degrade.window", 1)]}) == [
        "admbench.degrade.grammar (layer 0) imports admbench.degrade.window (layer 5) at line 1"]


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
    assert one_cycle(graph, frozenset({"tools.a", "tools.b"})) == ("tools.a (line 1) -> tools.b; "
                                                                   "tools.b (line 2) -> tools.a")
