"""The registry of input file kinds the fuzzer mutates: one `FileKind` entry per kind.

Each kind names a clean workspace (built once, copied per input), the file in it to mutate, the
admbench command that reads it, the words a clear error must contain, and ``damage``: given the
workspace after the command exited 0, a description of what is wrong with the result (None when
the result is correct). Damage is judged against an independent strict reading of the mutated file.
Adding a kind (ROS bags, ...) is one more entry in `KINDS`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

DRIVE = "2011_10_03_drive_0001"
ODO = Path("k/odometry/dataset")
SEQ = ODO / "sequences/00"
EXTRACT = Path(f"k/raw/2011_10_03/{DRIVE}_extract/oxts")
SYNC_VELO = Path(f"k/raw/2011_10_03/{DRIVE}_sync/velodyne_points")
SMALL_MODEL = {"d_model": 16, "expert_hidden": 16, "ffn_hidden": 16, "head_hidden": 16, "router_hidden": 16,
               "imu_hidden": 16, "lidar_channels": [4, 8, 8], "lidar_motion_channels": [8, 8]}


@dataclass(frozen=True)
class FileKind:
    name: str
    base: str  #: which clean workspace (see `build_base`)
    target: str  #: the mutated file, relative to the workspace
    binary: bool
    argv: Callable[[Path], list[str]]
    damage: Callable[[Path], str | None]
    names: tuple[str, ...] = ()  #: a clear error names one of these (default: the target's file name)

    def error_names(self) -> tuple[str, ...]:
        return self.names or (Path(self.target).name,)


# ---------------------------------------------------------------- clean workspaces


def build_base(name: str, root: Path) -> Path:
    """Create the clean workspace ``name`` under ``root`` (once per fuzzing session)."""
    from admbench.cli.main import main

    ws = root / name
    ws.mkdir(parents=True)
    if name == "kitti":
        assert main(["synth", "kitti", str(ws / "k"), "--frames", "4", "--image-size", "64x20", "--lidar-beams", "8",
                     "--lidar-columns", "64", "--no-progress", "--workers", "1"]) == 0
    elif name == "carla":
        from tests.preprocess.carla_fake_town import make_fake_carla

        make_fake_carla(ws / "c", towns=("Town05",), n_frames=6, channels=8)
    elif name == "eval":
        from admbench.eval.trajectory_io import write_kitti, write_tum
        from tests.train.fake_store import curving_poses

        gt, _, _ = curving_poses(40, seed=3)
        rng = np.random.default_rng(1)
        est = gt.copy()
        est[:, :3, 3] += np.cumsum(rng.normal(0, 0.02, (len(gt), 3)), axis=0)
        write_kitti(ws / "gt" / "00.txt", gt)
        write_kitti(ws / "kitti" / "00.txt", est)
        write_tum(ws / "tum" / "00.txt", est, np.arange(len(gt)) * 0.1)
        for seq in ("05", "07", "10"):  # the sequences of the paper's KITTI table
            write_kitti(ws / "poses" / f"{seq}.txt", gt)
            write_kitti(ws / "orb" / f"{seq}.txt", est)
        (ws / "spec.yaml").write_text("spec_version: 1\ngt: poses\nrows:\n"
                                      "  - {table: kitti_drift, method: Mine, config: LIO, predictions: orb}\n")
    elif name == "train":
        from tests.train.fake_store import make_fake_store

        make_fake_store(ws / "store.zarr", sequences={"a": "train", "c": "test"}, frames=20)
        cfg = yaml.safe_load((Path(__file__).parents[2] / "admbench/configs/tiny.yaml").read_text())
        cfg["model"].update(SMALL_MODEL)
        cfg["train"].update({"window": 4, "stride": 2, "epochs": 1})
        (ws / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
        (ws / "overrides.txt").write_text("train.lr=0.002\nmodel.heads=2\ntrain.batch_size=2\n")
        assert main(["train", str(ws / "config.yaml"), "--store", str(ws / "store.zarr"), "--out", str(ws / "run"),
                     "--quiet"]) == 0
        assert main(["predict", str(ws / "run"), str(ws / "store.zarr"), str(ws / "clean_pred"), "--no-plots",
                     "--sequences", "c"]) == 0
    else:
        raise KeyError(name)
    return ws


# ---------------------------------------------------------------- commands


def _preprocess_kitti(ws: Path) -> list[str]:
    return ["preprocess", "kitti", str(ws / ODO), "--raw", str(ws / "k/raw"), "-o", str(ws / "out.zarr"),
            "--no-progress", "--workers", "1", "--lidar-height", "8", "--lidar-width", "32", "--rgb-height", "8",
            "--rgb-width", "16", "--shard-frames", "2"]


def _preprocess_carla(ws: Path) -> list[str]:
    return ["preprocess", "carla-loc", str(ws / "c"), "--out", str(ws / "out.zarr"), "--rgb-height", "6",
            "--rgb-width", "8", "--radar-resolution", "4", "--no-progress", "-j", "1", "--lidar-width", "32"]


def _eval(folder: str) -> Callable[[Path], list[str]]:
    return lambda ws: ["eval", str(ws / folder), "--gt", str(ws / "gt"), "--json", str(ws / "results.json")]


def _train(ws: Path, overrides: list[str] | None = None) -> list[str]:
    sets = [f"--set={o}" for o in (overrides or [])]
    return ["train", str(ws / "config.yaml"), "--store", str(ws / "store.zarr"), "--out", str(ws / "run2"),
            "--quiet", "--epochs", "1", *sets]


def _train_with_overrides(ws: Path) -> list[str]:
    text = (ws / "overrides.txt").read_bytes().decode("utf-8", errors="surrogateescape")
    return _train(ws, [line for line in text.split("\n") if line])


def _predict(ws: Path) -> list[str]:
    return ["predict", str(ws / "run/checkpoints/epoch_0001.pt"), str(ws / "store.zarr"), str(ws / "pred"),
            "--no-plots", "--sequences", "c"]


# ---------------------------------------------------------------- strict reference readers


def strict_rows(path: Path, width: int) -> np.ndarray | None:
    """Rows of exactly ``width`` finite numbers (blank lines ignored), or None where the file is not that."""
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        return None
    rows = []
    for line in text.splitlines():
        if not line.strip():
            continue
        try:
            vals = [float(v) for v in line.replace(",", " ").split()]
        except ValueError:
            return None
        if len(vals) != width or not all(math.isfinite(v) for v in vals):
            return None
        rows.append(vals)
    return np.array(rows) if rows else None


def _orthonormal(rot: np.ndarray, atol: float = 1e-4) -> bool:
    eye = np.eye(3)
    return bool((np.abs(np.swapaxes(rot, -1, -2) @ rot - eye).max(axis=(-2, -1)) <= atol).all()
                and (np.abs(np.linalg.det(rot) - 1) <= atol).all())


# ---------------------------------------------------------------- damage checks


def _store_damage(ws: Path) -> str | None:
    """A complete store that passes the checker, with finite data in every valid frame."""
    from admbench.store import check_store, open_store

    problems = check_store(ws / "out.zarr")
    if problems:
        return f"exit 0 but the store fails its check: {problems[0]}"
    store = open_store(ws / "out.zarr")
    for name in store.sequences():
        view = store[name]
        valid = view.read("frame_valid").astype(bool)
        if not valid.any():
            return f"exit 0 with no valid frame in {name}"
        for array in view.arrays:
            values = view.read(array)
            if values.dtype.kind != "f":
                continue
            mask = valid
            if array == "imu" and "imu_valid" in view:
                mask = valid & view.read("imu_valid").astype(bool)
            if not np.isfinite(values[mask]).all():
                return f"exit 0 with non-finite {array} in a valid frame of {name}"
        poses = view.read("pose")[valid]
        if not _orthonormal(poses[:, :3, :3]):
            return f"exit 0 with a non-rotation ground-truth pose in {name}"
        times = view.read("time")[valid]
        if (np.diff(times) <= 0).any():
            return f"exit 0 with non-increasing times in {name}"
    return None


def _kitti_damage(check: Callable[[Path, object], str | None] | None = None) -> Callable[[Path], str | None]:
    def damage(ws: Path) -> str | None:
        found = _store_damage(ws)
        if found is None and check is not None:
            from admbench.store import open_store

            found = check(ws, open_store(ws / "out.zarr"))
        return found
    return damage


def _poses_match(ws: Path, store) -> str | None:
    ref = strict_rows(ws / ODO / "poses/00.txt", 12)
    if ref is None:
        return "exit 0 although poses/00.txt is not N lines of 12 finite numbers"
    if not np.array_equal(store.read("00", "pose")[:, :3, :].reshape(len(ref), 12), ref):
        return "stored poses differ from poses/00.txt"
    return None


def _times_valid(ws: Path, store) -> str | None:
    ref = strict_rows(ws / SEQ / "times.txt", 1)
    if ref is None or len(ref) != len(store["00"]) or (np.diff(ref[:, 0]) <= 0).any():
        return "exit 0 although times.txt is not one increasing time per frame"
    return None


def _calib_match(ws: Path, store) -> str | None:
    text = (ws / SEQ / "calib.txt").read_bytes().decode("utf-8", errors="replace")
    entries = {}
    for line in text.splitlines():
        if ":" in line:
            key, vals = line.split(":", 1)
            try:
                entries[key.strip()] = np.array([float(v) for v in vals.split()])
            except ValueError:
                return "exit 0 although calib.txt has a non-numeric entry"
    tr = entries.get("Tr")
    if tr is None or tr.size != 12 or not np.isfinite(tr).all():
        return "exit 0 although calib.txt has no usable Tr"
    stored = np.asarray(store["00"].attrs["T_cam0_velo"])[:3].reshape(12)
    if not np.array_equal(stored, tr):
        return "stored T_cam0_velo differs from calib.txt"
    for key in ("P0", "P1", "P2", "P3"):
        if key not in entries or entries[key].size != 12 or not np.isfinite(entries[key]).all():
            return f"exit 0 although calib.txt {key} is not 12 finite numbers"
    return None


def _png_decodes(ws: Path, store) -> str | None:
    from PIL import Image

    try:
        with Image.open(ws / SEQ / "image_2/000002.png") as img:
            img.load()
    except Exception as exc:  # noqa: BLE001 - any failure of the reference decoder
        return f"exit 0 although PIL cannot decode the PNG fully ({type(exc).__name__})"
    return None


def _mapping_match(ws: Path, store) -> str | None:
    raw = store["00"].attrs.get("raw") or {}
    for line in (ws / "k/odometry/mapping.txt").read_bytes().decode("utf-8", errors="replace").splitlines():
        parts = line.split()
        if parts and parts[0] == "00:":
            if len(parts) == 4 and parts[1] == raw.get("drive") and parts[2].isdigit() and parts[3].isdigit() \
                    and (int(parts[2]), int(parts[3])) == (raw.get("start"), raw.get("end")):
                return None
            return f"stored raw mapping {raw} differs from the mapping line {line.strip()!r}"
    return None if raw.get("start") == 0 else "exit 0 with a raw mapping the mapping file does not give"


def _eval_damage(folder: str, width: int) -> Callable[[Path], str | None]:
    def damage(ws: Path) -> str | None:
        ref = strict_rows(ws / folder / "00.txt", width)
        if ref is None:
            return f"exit 0 although {folder}/00.txt is not lines of {width} finite numbers"
        if width == 12 and not _orthonormal(ref.reshape(-1, 3, 4)[:, :, :3]):
            return "exit 0 although a rotation is not orthonormal"
        if width == 8:
            if (np.abs(np.linalg.norm(ref[:, 4:], axis=1) - 1) > 1e-3).any():
                return "exit 0 although a quaternion is not unit"
            if (np.diff(ref[:, 0]) <= 0).any():
                return "exit 0 although timestamps are not increasing"
        try:
            result = json.loads((ws / "results.json").read_text(), parse_constant=lambda c: 1 / 0)
        except (OSError, ValueError, ZeroDivisionError):
            return "exit 0 without a valid results.json (or one holding NaN)"
        seq = result["sequences"]["00"]
        if seq["n_poses"] + seq["unmatched_pred_poses"] != len(ref):
            return f"scored {seq['n_poses']} + {seq['unmatched_pred_poses']} poses of {len(ref)}"
        if not all(math.isfinite(v) for v in _numbers(seq["ate_aligned"])):
            return "non-finite ATE"
        return None
    return damage


def _numbers(obj) -> list[float]:
    if isinstance(obj, dict):
        return [v for x in obj.values() for v in _numbers(x)]
    if isinstance(obj, list):
        return [v for x in obj for v in _numbers(x)]
    return [float(obj)] if isinstance(obj, (int, float)) and not isinstance(obj, bool) else []


def _spec_damage(ws: Path) -> str | None:
    try:
        spec = yaml.safe_load((ws / "spec.yaml").read_text(encoding="utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError):
        return "exit 0 although spec.yaml is not YAML"
    if not isinstance(spec, dict) or spec.get("spec_version") != 1:
        return "exit 0 although spec_version is not 1"
    csv = ws / "tables" / "kitti_drift.csv"
    rows = spec.get("rows") or []
    if rows and not csv.is_file():
        return "exit 0 without the table file"
    if csv.is_file():
        measured = [line for line in csv.read_text().splitlines() if ",measured," in line]
        if len(measured) != len(rows):
            return f"{len(measured)} measured rows for {len(rows)} spec rows"
        if any(word in line.lower() for line in measured for word in ("nan", "inf")):
            return "a measured row holds NaN or inf"
    return None


def _leaves(tree, prefix=""):
    if isinstance(tree, dict):
        for key, val in tree.items():
            yield from _leaves(val, f"{prefix}{key}.")
    else:
        yield prefix[:-1], tree


def _run_damage(expected: Callable[[Path], dict | None]) -> Callable[[Path], str | None]:
    def damage(ws: Path) -> str | None:
        from admbench.train.checkpoint import load_checkpoint

        want = expected(ws)
        if want is None:
            return "exit 0 although the config does not parse as a mapping"
        cfg = load_checkpoint(ws / "run2")["config"]
        stored = dict(_leaves(cfg))
        for key, val in _leaves(want):
            if key != "train.epochs" and stored.get(key, "<missing>") != val:
                return f"trained with {key}={stored.get(key, '<missing>')!r}, the config says {val!r}"
        history = ws / "run2" / "history.json"
        if history.is_file() and not all(math.isfinite(v) for v in _numbers(json.loads(history.read_text()))):
            return "non-finite values in the training history"
        return None
    return damage


def _config_file(ws: Path) -> dict | None:
    try:
        cfg = yaml.safe_load((ws / "config.yaml").read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError):
        return None
    return cfg if isinstance(cfg, dict) else None


def _config_with_overrides(ws: Path) -> dict | None:
    cfg = _config_file(ws)
    text = (ws / "overrides.txt").read_bytes().decode("utf-8", errors="surrogateescape")
    for line in (line for line in text.split("\n") if line):
        key, _, raw = line.partition("=")
        node = cfg
        parts = key.strip().split(".")
        for part in parts[:-1]:
            node = node[part]
        node[parts[-1]] = yaml.safe_load(raw)
    return cfg


def _checkpoint_damage(ws: Path) -> str | None:
    ours, clean = ws / "pred/trajectories/c.txt", ws / "clean_pred/trajectories/c.txt"
    if not ours.is_file() or ours.read_bytes() != clean.read_bytes():
        return "exit 0 with a trajectory other than the intact checkpoint's"
    return None


KITTI = dict(base="kitti", argv=_preprocess_kitti)
#: A config error is clear when it names the file or the config key at fault (model checks name the key).
CONFIG_NAMES = ("config.yaml", "model.", "model:", "train.", "loss.", "data.")
#: A results spec error may name the spec or the prediction / ground-truth path the spec points at.
SPEC_NAMES = ("spec.yaml", "ws/orb", "ws/poses")
KINDS: dict[str, FileKind] = {k.name: k for k in [
    FileKind("kitti_bin", target=str(SEQ / "velodyne/000001.bin"), binary=True, damage=_kitti_damage(), **KITTI),
    FileKind("calib", target=str(SEQ / "calib.txt"), binary=False, damage=_kitti_damage(_calib_match), **KITTI),
    FileKind("poses", target=str(ODO / "poses/00.txt"), binary=False, damage=_kitti_damage(_poses_match), **KITTI),
    FileKind("times", target=str(SEQ / "times.txt"), binary=False, damage=_kitti_damage(_times_valid), **KITTI),
    FileKind("png", target=str(SEQ / "image_2/000002.png"), binary=True, damage=_kitti_damage(_png_decodes),
             **KITTI),
    FileKind("oxts_packet", target=str(EXTRACT / "data/0000000012.txt"), binary=False, damage=_kitti_damage(),
             **KITTI),
    FileKind("oxts_timestamps", target=str(EXTRACT / "timestamps.txt"), binary=False, damage=_kitti_damage(),
             names=("timestamps.txt", "oxts"), **KITTI),
    FileKind("frame_timestamps", target=str(SYNC_VELO / "timestamps.txt"), binary=False, damage=_kitti_damage(),
             **KITTI),
    FileKind("mapping", target="k/odometry/mapping.txt", binary=False, damage=_kitti_damage(_mapping_match),
             **KITTI),
    FileKind("carla_pickle", base="carla", target="c/Town05/common_data.pkl", binary=True,
             argv=_preprocess_carla, damage=_store_damage),
    FileKind("kitti_prediction", base="eval", target="kitti/00.txt", binary=False, argv=_eval("kitti"),
             damage=_eval_damage("kitti", 12)),
    FileKind("tum_prediction", base="eval", target="tum/00.txt", binary=False, argv=_eval("tum"),
             damage=_eval_damage("tum", 8)),
    FileKind("results_spec", base="eval", target="spec.yaml", binary=False,
             argv=lambda ws: ["eval", "--table", str(ws / "spec.yaml"), "--out", str(ws / "tables"), "--format",
                              "csv"], damage=_spec_damage, names=SPEC_NAMES),
    FileKind("config_yaml", base="train", target="config.yaml", binary=False, argv=_train,
             damage=_run_damage(_config_file), names=CONFIG_NAMES),
    FileKind("set_values", base="train", target="overrides.txt", binary=False, argv=_train_with_overrides,
             damage=_run_damage(_config_with_overrides), names=("override",) + CONFIG_NAMES),
    FileKind("checkpoint", base="train", target="run/checkpoints/epoch_0001.pt", binary=True, argv=_predict,
             damage=_checkpoint_damage),
]}
