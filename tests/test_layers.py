"""Imports run downward only: every admbench module belongs to a layer and imports nothing from a higher one.

Layers, bottom to top (a module may import its own layer and the ones below it):

0. ground floor: configuration (`config`, `defaults`), errors, geometry, the device rules, and small helpers
   that know no stage (atomic writes, JSON / YAML I/O, time matching, number rows, output ownership and the
   output path policy, sensor and seed-set vocabulary, disk-full reporting), and `degrade.grammar`, the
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
   `synth`. `synth` sits here because its ROS-bag writer reuses the preprocessing IMU and reader code
   (`preprocess.transforms.imu`, `preprocess.readers.base`) to write bags the readers accept; `view` reads stores, predictions and
   run folders (`store`, `eval`, `ownership`), so it could sit lower but belongs with the tools a user runs.
10. `cli`: the command line, over everything

Imports inside functions count too: a lazy import is still an arrow. A dotted name in LAYERS (`predict.folder`,
`degrade.grammar`) places that module apart from its package; the longest listed name wins.
"""

from __future__ import annotations

import ast
from pathlib import Path

import admbench

PACKAGE = Path(admbench.__file__).parent

LAYERS: list[set[str]] = [
    {"", "config", "defaults", "errors", "geometry", "device", "atomic", "json_io", "yaml_io", "time_match",
     "number_rows", "ownership", "sensor_sets", "seed_sets", "disk_full", "output_paths", "degrade.grammar"},
    {"store", "predict.folder"},
    {"eval"},
    {"models"},
    {"preprocess"},
    {"degrade"},
    {"windows", "checkpoints"},
    {"predict"},
    {"train"},
    {"experiments", "demo", "baseline", "benchmark", "view", "synth"},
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
            # `from admbench import errors` imports admbench.errors, `from admbench.predict import folder`
            # admbench.predict.folder (which LAYERS may place apart from its package)
            out += [(f"{target}.{alias.name}" if _is_module(f"{target}.{alias.name}") else target, node.lineno)
                    for alias in node.names]
    return [(name, line) for name, line in out if name == "admbench" or name.startswith("admbench.")]


def _is_module(dotted: str) -> bool:
    path = PACKAGE.parent.joinpath(*dotted.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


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
