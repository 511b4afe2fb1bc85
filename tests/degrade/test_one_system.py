"""One degradation system: every sensor fault is defined in `admbench.degrade` and nowhere else, and the
spellings of both former vocabularies (training's ``SENSOR=KIND[:LEVEL]``, the benchmark's condition names)
reach the same operations."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import admbench
from admbench.config.data import Augment
from admbench.degrade import camera, conditions, imu, lidar, radar
from admbench.degrade.grammar import KINDS, normalise_degradations
from admbench.degrade.window import OPERATIONS, Degradation
from admbench.errors import ConfigError
from tests.benchmark.helpers import context, window

PACKAGE = Path(admbench.__file__).parent
REPO = PACKAGE.parent
DEGRADE = PACKAGE / "degrade"
SENSOR_MODULES = (camera, lidar, imu, radar)
#: names only the degradation package may define: the tables of faults and the types holding them
DEFINITIONS = {"KINDS", "OPERATIONS", "CONDITIONS", "FAULTS", "SEVERITIES", "SENSOR_SPELLINGS",
               "Condition", "Degradation", "SequenceContext"}
FRAMES = np.arange(1, 12)


def operation_functions() -> set[str]:
    """Every function the sensor modules define: the operations (window and condition) and their helpers."""
    names = set()
    for module in SENSOR_MODULES:
        tree = ast.parse(Path(module.__file__).read_text())
        names |= {n.name for n in tree.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")}
    return names


def fault_definitions(path: Path, functions: set[str]) -> list[str]:
    """What a file defines that is a fault: an operation's name, a fault table or type, a condition built."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and node.name in functions | DEFINITIONS:
            found.append(f"defines {node.name} (line {node.lineno})")
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            found += [f"assigns {t.id} (line {node.lineno})" for t in targets
                      if isinstance(t, ast.Name) and t.id in DEFINITIONS]
        elif isinstance(node, ast.Call) and isinstance(node.func, (ast.Name, ast.Attribute)):
            name = node.func.id if isinstance(node.func, ast.Name) else node.func.attr
            if name == "Condition":
                found.append(f"builds a Condition (line {node.lineno})")
    return found


def sources_outside_the_package() -> list[Path]:
    files = [p for p in PACKAGE.rglob("*.py") if DEGRADE not in p.parents]
    return files + sorted((REPO / "benchmarks").rglob("*.py")) + sorted((REPO / "scripts").rglob("*.py"))


def test_no_module_outside_the_degradation_package_defines_a_fault():
    functions = operation_functions()
    problems = [f"{p.relative_to(REPO)}: {what}" for p in sources_outside_the_package()
                for what in fault_definitions(p, functions)]
    assert not problems, "faults defined outside admbench/degrade:\n" + "\n".join(problems)


def test_the_scan_finds_the_package_s_own_definitions():
    """The checker itself: run on the package, it sees the tables, the registrations and the operations."""
    functions = operation_functions()
    assert {"dark", "range_limit", "bias_all_axes", "bias_direction", "clutter", "range_cut"} <= functions
    found = {p.name: fault_definitions(p, functions) for p in DEGRADE.glob("*.py")}
    assert any("assigns KINDS" in f for f in found["grammar.py"])
    assert any("assigns OPERATIONS" in f for f in found["window.py"])
    assert sum("builds a Condition" in f for f in found["conditions.py"]) == len(conditions.CONDITIONS)
    assert any("defines SequenceContext" in f for f in found["context.py"])


def test_the_former_modules_are_gone_not_shims():
    for old in ("train/degrade.py", "config/degradations.py", "benchmark/conditions.py", "benchmark/context.py",
                "benchmark/camera_ops.py", "benchmark/imu_ops.py", "benchmark/lidar_ops.py"):
        assert not (PACKAGE / old).exists(), old


def test_every_kind_of_the_grammar_has_its_operation():
    assert {s: set(k) for s, k in OPERATIONS.items()} == {s: set(k) for s, k in KINDS.items()}
    for sensor, kinds in KINDS.items():
        for kind in kinds:
            assert Degradation.parse(f"{sensor}={kind}").operation is OPERATIONS[sensor][kind]


def test_training_spellings_keep_their_meaning_and_camera_names_the_rgb_sensor():
    assert Degradation.parse("rgb=dark:0.25") == Degradation("rgb", "dark", 0.25)
    assert Degradation.parse("camera=dark:0.25") == Degradation("rgb", "dark", 0.25)
    assert normalise_degradations(["camera=noise", "imu=bias"]) == ("rgb=noise:60", "imu=bias:0.3")
    assert Augment.from_config({"degrade": ["camera=black"], "degrade_prob": 0.5}).degrade == ("rgb=black",)
    with pytest.raises(ConfigError, match="more than once"):
        normalise_degradations(["camera=noise", "rgb=dark"])


def test_every_condition_names_its_fault_and_both_spellings_choose_it():
    for name, cond in conditions.CONDITIONS.items():
        if name == conditions.CLEAN or cond.scene:
            assert not cond.kinds
            continue
        assert set(cond.kinds) == set(cond.sensors), name
        for sensor, kind in cond.kinds.items():
            assert conditions.canonical(f"{sensor}={kind}") == name
            assert conditions.parse_conditions(f"{sensor}={kind}") == conditions.parse_conditions(name)
    assert conditions.canonical("camera=blur") == "camera-blur"
    assert conditions.parse_conditions("rgb=dark,imu-noise,lidar=beams") == \
        [conditions.CLEAN, "camera-dark", "imu-noise", "lidar-beams"]
    with pytest.raises(ConfigError, match="levels are its severities"):
        conditions.canonical("lidar=fog:20")
    with pytest.raises(ConfigError, match="training / predict --degrade fault"):
        conditions.canonical("imu=bias")
    with pytest.raises(ConfigError, match="a condition is given twice"):
        conditions.parse_conditions("camera-dark,rgb=dark")


def test_window_kinds_and_condition_kinds_share_only_the_one_common_operation():
    """Same name, same operation: rgb=dark is the only fault both apply; the others are distinct kinds."""
    window_kinds = {(s, k) for s, kinds in KINDS.items() for k in kinds}
    assert window_kinds & set(conditions.FAULTS) == {("rgb", "dark")}


@pytest.mark.parametrize("severity", conditions.SEVERITIES)
def test_camera_dark_is_rgb_dark(severity):
    level = conditions.get("camera-dark").level(severity)
    raw = window(FRAMES)["rgb"]
    bench = conditions.apply("camera-dark", severity, "rgb", raw.copy(), FRAMES, context())
    train = Degradation.parse(f"rgb=dark:{level}").apply(raw.copy(), np.random.default_rng(0))
    assert bench.dtype == train.dtype == np.float32
    np.testing.assert_array_equal(bench, train)


def test_camera_black_at_every_frame_is_rgb_black():
    raw = window(FRAMES)["rgb"]
    assert conditions.get("camera-black").level("heavy") == 1.0
    bench = conditions.apply("camera-black", "heavy", "rgb", raw.copy(), FRAMES, context())
    np.testing.assert_array_equal(bench, Degradation.parse("rgb=black").apply(raw.copy(), np.random.default_rng(0)))


def test_the_two_imu_biases_are_two_named_kinds():
    """imu=bias (training, predict --degrade): +B on all six axes of every sample. imu-bias = imu=bias_direction
    (the benchmark): a constant vector of the given gyro / accelerometer norms, direction drawn per sequence,
    valid samples only."""
    raw = window(FRAMES)["imu"]
    offset = Degradation.parse("imu=bias:0.2").apply(raw.copy(), np.random.default_rng(0)) - raw
    np.testing.assert_allclose(offset, 0.2, rtol=1e-5)
    ctx = context()
    assert conditions.get("imu-bias").kinds == {"imu": "bias_direction"}
    moved = conditions.apply("imu-bias", "moderate", "imu", raw.copy(), FRAMES, ctx) - raw
    vector = moved[0, 0]
    np.testing.assert_allclose(moved, np.broadcast_to(vector, moved.shape), atol=1e-5)   # constant
    gyro, accel = conditions.get("imu-bias").level("moderate")
    assert np.linalg.norm(vector[:3]) == pytest.approx(gyro, rel=1e-4)
    assert np.linalg.norm(vector[3:]) == pytest.approx(accel, rel=1e-4)
    assert not np.allclose(vector[:3], vector[0])                                         # not all axes alike


def test_register_asks_every_condition_for_a_fault_of_its_own():
    op = {"imu": lambda raw, frames, level, ctx, name: raw}
    levels = dict.fromkeys(conditions.SEVERITIES, 1.0)
    with pytest.raises(ValueError, match="kind of fault"):
        conditions.register(conditions.Condition("imu-new", "", levels, "", op))
    with pytest.raises(ValueError, match="already 'imu-bias'"):
        conditions.register(conditions.Condition("imu-new", "", levels, "", op, kinds={"imu": "bias_direction"}))
    assert "imu-new" not in conditions.CONDITIONS
