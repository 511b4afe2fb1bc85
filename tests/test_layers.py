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
"""

from __future__ import annotations

import ast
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
    """(admbench module imported, line) for every import statement of a file, relative ones resolved."""
    here = module_name(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target == "admbench":   # `from admbench import errors` imports admbench.errors
                out += [(f"admbench.{alias.name}" if _is_module(alias.name) else "admbench", node.lineno)
                        for alias in node.names]
            else:
                out.append((target, node.lineno))
    return [(name, line) for name, line in out if name == "admbench" or name.startswith("admbench.")]


def _is_module(name: str) -> bool:
    return (PACKAGE / f"{name}.py").is_file() or (PACKAGE / name / "__init__.py").is_file()


def import_graph() -> dict[str, list[tuple[str, int]]]:
    return {module_name(p): imported_modules(p) for p in sorted(PACKAGE.rglob("*.py"))}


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
