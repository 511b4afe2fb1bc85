"""The registry of input file kinds the fuzzer mutates: one `FileKind` entry per kind.

Each kind names a clean workspace (built once, copied per input), the file in it to mutate, the
admbench command that reads it, the words a clear error must contain, and ``damage``: given the
workspace after the command exited 0, a description of what is wrong with the result (None when
the result is correct). Damage is judged against an independent strict reading of the mutated file,
or against a clean reference made once per workspace (a resumed run, an eval of the intact prediction
folder, the store of the intact bag). A kind lists the mutations that apply to it (every `GENERIC` one,
plus those aimed at its format, plus the scenarios of tests/fuzz/scenarios.py it has what for) and may
``setup`` its copy of the workspace before the mutation (a stale lock to mutate). It names the paths the
command writes (``outputs``: anything written elsewhere is unsafe) and reads (``inputs``: never written,
even when an output lies inside one); the scenarios link, replace or nest them. Adding a kind is one
more entry in `KINDS`.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import re
import shutil
import socket
import struct
import zlib
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from tests.fuzz.mutations import CHUNK_LIMIT, CLAIM_KEYS, GENERIC, MCAP, ROS1, STORE, YAML, ros1_records
from tests.fuzz.scenarios import ENV, NAMES, PATHS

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
    mutations: tuple[str, ...] = tuple(GENERIC)  #: the mutations (and scenarios) that apply to this kind
    setup: Callable[[Path], None] | None = None  #: prepares the copied workspace before the mutation
    outputs: tuple[str, ...] = ()  #: what the command writes (the first: its output on the command line)
    inputs: tuple[str, ...] = ()  #: what it reads and must never write (files and folders)
    new_inside: bool = False  #: a new output file may lie inside an input folder (`eval --json` beside predictions)
    prior: str | None = None  #: an earlier output of the same request (scenario `subdir_link`)
    subdirs: tuple[str, ...] = ()  #: subfolders the command writes in its output (scenario `subdir_link`)
    name_arg: tuple[str, str | None] | None = None  #: option and value (None: appended) that names (`path_name`)
    plot_argv: Callable[[Path], list[str]] | None = None  #: the command writing plots (`env_mplbackend`)
    plot_outputs: tuple[str, ...] = ()  #: where those plots go

    def error_names(self) -> tuple[str, ...]:
        return self.names or (Path(self.target).name,)

    def target_path(self, ws: Path) -> Path:
        """The mutated file in ``ws`` (``target`` may be a glob matching exactly one file)."""
        if not any(c in self.target for c in "*?["):
            return ws / self.target
        found = sorted(ws.glob(self.target))
        if len(found) != 1:
            raise FileNotFoundError(f"{self.target} matches {len(found)} files in {ws}")
        return found[0]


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
        (ws / "spec_text.yaml").write_text(SPEC_TEXT)
    elif name == "train":
        from tests.train.fake_store import make_fake_store

        make_fake_store(ws / "store.zarr", sequences={"a": "train", "c": "test"}, frames=20)
        cfg = yaml.safe_load((Path(__file__).parents[2] / "admbench/configs/tiny.yaml").read_text())
        cfg["model"].update(SMALL_MODEL)
        cfg.setdefault("train", {}).update({"window": 4, "stride": 2, "epochs": 1})  # the file holds overrides only
        (ws / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
        (ws / "overrides.txt").write_text("train.lr=0.002\nmodel.heads=2\ntrain.batch_size=2\n")
        assert main(["train", str(ws / "config.yaml"), "--store", str(ws / "store.zarr"), "--out", str(ws / "run"),
                     "--quiet"]) == 0
        assert main(["predict", str(ws / "run"), str(ws / "store.zarr"), str(ws / "clean_pred"), "--no-plots",
                     "--sequences", "c"]) == 0
        # References: the intact run resumed for a second epoch, the intact prediction folder's record and eval.
        shutil.copytree(ws / "run", ws / "ref_run")
        with _one_thread():  # as the forked children run (torch.set_num_threads(1))
            assert main(_resume(ws, "ref_run")) == 0
        shutil.copy2(ws / "clean_pred" / "predict_summary.json", ws / "ref_record.json")
        for meta in (ws / "store.zarr").rglob("zarr.json"):  # the intact store metadata, for the store kinds
            dest = ws / "ref_meta" / meta.relative_to(ws / "store.zarr")
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(meta, dest)
        assert main(["eval", str(ws / "clean_pred"), "--json", str(ws / "ref_eval.json")]) == 0
    elif name == "bag":
        assert main(["synth", "kitti", str(ws / "k"), "--frames", "4", "--image-size", "64x20", "--lidar-beams", "8",
                     "--lidar-columns", "64", "--no-progress", "--workers", "1", "--format", "rosbag2-mcap"]) == 0
        assert main(_preprocess_bag(ws, "clean.zarr")) == 0
        (mcap,) = (ws / "k/bags/00").glob("*.mcap")
        (ws / "ref_messages.json").write_text(json.dumps(mcap_messages(mcap.read_bytes())))
    elif name == "bag1":
        assert main(["synth", "kitti", str(ws / "k"), "--frames", "4", "--image-size", "64x20", "--lidar-beams", "8",
                     "--lidar-columns", "64", "--no-progress", "--workers", "1", "--format", "rosbag1"]) == 0
        assert main(_preprocess_ros1(ws, "clean.zarr")) == 0
    else:
        raise KeyError(name)
    return ws


class _one_thread:
    def __enter__(self):
        import torch

        self.threads = torch.get_num_threads()
        torch.set_num_threads(1)

    def __exit__(self, *exc):
        import torch

        torch.set_num_threads(self.threads)


#: A results spec of several tables, groups and rows, in block style, whose text cells hold specials already.
SPEC_TEXT = """spec_version: 1
gt: poses
rows:
  - table: kitti_drift
    method: "Mine | v2 $x$"
    config: LIO
    predictions: orb
  - table: kitti_drift
    method: Base_line {1}
    config: VIO
    predictions: orb
  - table: ablation
    method: NN router
    group: "ASMoE & co #1"
    predictions: orb
    sequences: {static: '05', dynamic: ['07', '10']}
  - table: ablation
    method: '-0.5 ~ ^'
    group: Fixed
    predictions: [orb]
    sequences: {static: '05', dynamic: '07'}
"""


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


def _eval_prediction_folder(ws: Path) -> list[str]:
    return ["eval", str(ws / "clean_pred"), "--json", str(ws / "results.json")]


def _resume(ws: Path, run: str = "run") -> list[str]:
    return ["train", str(ws / "config.yaml"), "--store", str(ws / "store.zarr"), "--out", str(ws / run), "--resume",
            "--epochs", "2", "--quiet"]


def _preprocess_bag(ws: Path, out: str = "out.zarr") -> list[str]:
    return ["preprocess", "rosbag", str(ws / "k/bags/00"), "-o", str(ws / out), "--imu-topic", "/imu",
            "--camera-topic", "/image_2", "--gt-topic", "/gt", "--extrinsics", str(ws / "k/bags/extrinsics.yaml"),
            "--no-progress", "-j", "1", "--lidar-height", "8", "--lidar-width", "32", "--rgb-height", "8",
            "--rgb-width", "16"]


def _preprocess_ros1(ws: Path, out: str = "out.zarr") -> list[str]:
    return [str(ws / "k/bags/00.bag") if a == str(ws / "k/bags/00") else a for a in _preprocess_bag(ws, out)]


def _stale_lock(ws: Path) -> None:
    """A lock left by a killed run of this host (a pid above any kernel's pid_max), taken over on --resume."""
    (ws / "run" / "admbench.lock").write_text(json.dumps({"pid": 4194305, "host": socket.gethostname(),
                                                          "started": "2026-01-01T00:00:00Z"}))


def _predict(ws: Path, plots: bool = False) -> list[str]:
    return ["predict", str(ws / "run/checkpoints/epoch_0001.pt"), str(ws / "store.zarr"), str(ws / "pred"),
            "--plots" if plots else "--no-plots", "--sequences", "c"]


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
        from admbench.checkpoints.files import load_checkpoint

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


# ---------------------------------------------------------------- store metadata (predict)

#: A name a path may be made of: parts of letters, digits and `_ . + -`, starting with a letter or digit,
#: joined by `/` (the fuzzer's own statement of the rule, not admbench's).
PLAIN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*(/[A-Za-z0-9][A-Za-z0-9_.+-]*)*")


def _claims(doc) -> dict[str, object]:
    """Every value a store's `zarr.json` sizes something with (under `CLAIM_KEYS`), by its path."""
    out = {}

    def walk(node, path: str) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                if key in CLAIM_KEYS:
                    out[f"{path}{key}"] = value
                walk(value, f"{path}{key}.")
        elif isinstance(node, list):
            for i, value in enumerate(node):
                walk(value, f"{path}{i}.")
    walk(doc, "")
    return out


def _store_meta_damage(rel: str) -> Callable[[Path], str | None]:
    """The intact store's trajectory, from a `zarr.json` (``rel`` in the store) that still tells the truth: it
    parses (as JSON bytes: UTF-8, -16 or -32, a byte-order mark allowed), each name it lists (`sequences`,
    `arrays`) is a plain name, and each size it claims (frames, shard frames, shapes, chunk shapes) is the
    intact file's."""
    def damage(ws: Path) -> str | None:
        found = _checkpoint_damage(ws)
        if found:
            return found
        try:
            doc = json.loads((ws / "store.zarr" / rel).read_bytes())
        except (UnicodeDecodeError, ValueError, RecursionError):
            return f"exit 0 although store.zarr/{rel} is not JSON"
        attrs = (doc.get("attributes") or {}) if isinstance(doc, dict) else {}
        for key in ("sequences", "arrays"):
            names = attrs.get(key, []) if isinstance(attrs, dict) else []
            for name in names if isinstance(names, list) else [names]:
                if not isinstance(name, str) or not PLAIN_NAME.fullmatch(name):
                    return f"exit 0 although store.zarr/{rel} lists the {key[:-1]} name {name!r}"
        ours = _claims(doc)
        ref = _claims(json.loads((ws / "ref_meta" / rel).read_text()))
        for key in sorted(ours.keys() | ref.keys()):
            if ours.get(key, "<missing>") != ref.get(key, "<missing>"):
                return (f"exit 0 although store.zarr/{rel} claims {key}={str(ours.get(key, '<missing>'))[:40]}, the "
                        f"store holds {ref.get(key, '<missing>')}")
        return None
    return damage


# ---------------------------------------------------------------- run folders (--resume)


def _close(a, b, rel: float = 1e-5) -> bool:
    """Two metric values agree: same type family; NaN with NaN; floats to ``rel``; anything else equal."""
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, (int, float)) or not isinstance(b, (int, float)):
        return type(a) is type(b) and a == b
    if math.isnan(b):
        return isinstance(a, float) and math.isnan(a)
    return math.isfinite(a) and abs(a - b) <= rel * max(abs(b), 1e-12)


def _metrics_rows(path: Path) -> list[dict] | str:
    rows = []
    for i, line in enumerate(path.read_bytes().decode("utf-8").split("\n")):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except ValueError:
            return f"metrics.jsonl line {i + 1} is not JSON"
        if not isinstance(row, dict):
            return f"metrics.jsonl line {i + 1} is not a row"
        rows.append(row)
    return rows


def _resume_damage(ws: Path) -> str | None:
    """The resumed run is the reference resume of the intact run: one row per epoch 1..2 whose values are the
    reference's (samples/s and the epoch's seconds aside: finite, positive), latest at epoch 2 with the reference's
    config and weights, still marked a run, its lock released."""
    import torch

    from admbench.checkpoints.files import load_checkpoint
    from admbench.ownership import read_marker

    run, ref = ws / "run", ws / "ref_run"
    rows, want = _metrics_rows(run / "metrics.jsonl"), _metrics_rows(ref / "metrics.jsonl")
    if isinstance(rows, str):
        return rows
    epochs = [row.get("epoch") for row in rows]
    if epochs != [1, 2] or not all(type(e) is int for e in epochs):
        return f"metrics.jsonl holds rows of epochs {epochs}, not one each of 1, 2"
    for row, good in zip(rows, want):
        if set(row) != set(good):
            return f"epoch {row['epoch']} row keys differ: {sorted(set(row) ^ set(good))[:4]}"
        for key, value in good.items():
            if key in ("samples_per_s", "epoch_seconds"):   # timings: another run, another value
                ok = isinstance(row[key], float) and math.isfinite(row[key]) and row[key] > 0
            else:
                ok = _close(row[key], value)
            if not ok:
                return f"epoch {row['epoch']} row: {key}={row[key]!r}, the reference resume has {value!r}"
    pointer = (run / "checkpoints" / "latest").read_bytes()
    if pointer.strip() != b"epoch_0002.pt":
        return f"checkpoints/latest is {pointer[:40]!r} after the resume, not epoch_0002.pt"
    ckpt, good = load_checkpoint(run), load_checkpoint(ref)
    if ckpt["epoch"] != 2 or ckpt["step"] != good["step"]:
        return f"latest checkpoint at epoch {ckpt['epoch']} step {ckpt['step']}, the reference at 2 / {good['step']}"
    if ckpt["config"] != good["config"]:
        theirs, ours = dict(_leaves(good["config"])), dict(_leaves(ckpt["config"]))
        key = next(k for k in sorted(set(theirs) | set(ours)) if theirs.get(k) != ours.get(k))
        return (f"resumed with {key}={ours.get(key, '<missing>')!r}, "
                f"the original run has {theirs.get(key, '<missing>')!r}")
    for name, tensor in good["model"].items():
        other = ckpt["model"].get(name)
        if other is None or other.shape != tensor.shape or not torch.allclose(other, tensor, rtol=1e-4, atol=1e-6):
            return f"weights {name} differ from the reference resume"
    marker = read_marker(run)
    if marker is None or marker.get("admbench_output") != "run":
        return f"the run folder's marker reads {marker!r} after the resume, not a run's"
    if (run / "admbench.lock").exists():
        return "the writer lock is left behind after the resume finished"
    return None


# ---------------------------------------------------------------- prediction folders (eval)


def _flat(obj, prefix: str = "") -> dict[str, object]:
    if isinstance(obj, dict):
        return {k: v for key, val in obj.items() for k, v in _flat(val, f"{prefix}{key}.").items()}
    if isinstance(obj, list):
        return {k: v for i, val in enumerate(obj) for k, v in _flat(val, f"{prefix}{i}.").items()}
    return {prefix[:-1]: obj}


def _prediction_damage(ws: Path) -> str | None:
    """Exactly the intact folder's sequences and pose counts (its record's) are scored, to the same numbers
    as the eval of the intact folder."""
    try:
        result = json.loads((ws / "results.json").read_text(), parse_constant=lambda c: 1 / 0)
    except (OSError, ValueError, ZeroDivisionError):
        return "exit 0 without a valid results.json (or one holding NaN)"
    record = json.loads((ws / "ref_record.json").read_text())
    scored = sorted(result.get("sequences") or {})
    if scored != sorted(record["sequences"]):
        return f"scored sequences {scored}, the intact record lists {record['sequences']}"
    for name, want in record["poses"].items():
        if result["sequences"][name]["n_poses"] != want:
            return f"scored {result['sequences'][name]['n_poses']} poses of {name}, the intact record says {want}"
    ours, ref = _flat(result), _flat(json.loads((ws / "ref_eval.json").read_text()))
    if set(ours) != set(ref):
        return f"results.json keys differ from the intact eval: {sorted(set(ours) ^ set(ref))[:3]}"
    for key, value in ref.items():
        if isinstance(value, str) and "/" in value:
            continue  # a path of the workspace
        if not _close(ours[key], value, rel=1e-9):
            return f"{key}={ours[key]!r}, the intact folder's eval gives {value!r}"
    return None


# ---------------------------------------------------------------- results spec text cells (md, tex, csv)

#: Line ends of CommonMark and of TeX's input; a table row must not hold one.
LINE_END = re.compile(r"\r\n|\r|\n")
_MD_ESCAPED = re.compile(r"\\([!-/:-@\[-`{-~])")
_TEX_TOKENS = {r"\textbackslash{}": "\\", r"\textasciitilde{}": "~", r"\textasciicircum{}": "^", r"\~{}": "~",
               r"\^{}": "^", r"\textbar{}": "|", r"\textless{}": "<", r"\textgreater{}": ">", r"$\pm$": "±",
               r"\&": "&", r"\%": "%", r"\$": "$", r"\#": "#", r"\_": "_", r"\{": "{", r"\}": "}"}
_TEX_TOKEN = re.compile("|".join(re.escape(t) for t in sorted(_TEX_TOKENS, key=len, reverse=True)))
#: A character no text cell may hold raw: control characters (tab aside) and Unicode line separators.
_RAW_CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f\x85\u2028\u2029]")
CSV_FORMULA = ("=", "+", "-", "@", "\t", "\r")


def _shown(text: str) -> str:
    """What a Markdown or LaTeX reader shows of a text cell: control characters and whitespace runs as one
    space, trimmed."""
    return " ".join(re.sub("[\x00-\x1f\x7f-\x9f\u2028\u2029]", " ", text).split())


def _unescaped(text: str, char: str) -> int:
    """How many ``char`` in ``text`` are not backslash-escaped (an even run of backslashes before it)."""
    return sum(1 for m in re.finditer(r"(\\*)" + re.escape(char), text) if len(m.group(1)) % 2 == 0)


def _split_md_row(line: str) -> list[str]:
    cells, cur, i = [], "", 0
    while i < len(line):
        if line[i] == "\\" and i + 1 < len(line):
            cur += line[i:i + 2]
            i += 2
            continue
        if line[i] == "|":
            cells.append(cur)
            cur = ""
        else:
            cur += line[i]
        i += 1
    cells.append(cur)
    return cells[1:-1]


def _spec_rows(ws: Path, name: str) -> list[dict] | str:
    try:
        spec = yaml.safe_load((ws / name).read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError, RecursionError):
        return f"exit 0 although {name} is not YAML"
    if not isinstance(spec, dict) or spec.get("spec_version") != 1 or not isinstance(spec.get("rows"), list):
        return f"exit 0 although {name} has no spec_version 1 and list of rows"
    for i, row in enumerate(spec["rows"], start=1):
        if not isinstance(row, dict) or not all(isinstance(row.get(k, ""), str) for k in ("table", "method", "group",
                                                                                           "config")):
            return f"exit 0 although rows[{i}] is not a mapping of text (table, method, group, config)"
    return spec["rows"]


def _spec_text_damage(ws: Path) -> str | None:
    """Every table file renders each spec row once with its method (and ablation group) intact: Markdown rows of
    the header's cell count without a line break, LaTeX rows of the tabular's column count, no raw control
    character, CSV rows of the header's width whose text cells equal the text, quoted when a spreadsheet would
    run it as a formula; numbers are numbers."""
    rows = _spec_rows(ws, "spec_text.yaml")
    if isinstance(rows, str):
        return rows
    per_table: dict[str, list[dict]] = {}
    for row in rows:
        per_table.setdefault(row["table"], []).append(row)
    out = ws / "tables"
    for table, trows in per_table.items():
        names = Counter(_shown(r["method"]) for r in trows)
        for ext in ("md", "tex", "csv"):
            if not (out / f"{table}.{ext}").is_file():
                return f"exit 0 without tables/{table}.{ext}"
        text = (out / f"{table}.md").read_text(encoding="utf-8")
        lines = [line for line in LINE_END.split(text) if line.startswith("|")]
        width = _unescaped(lines[0], "|") if lines else 0
        for line in lines:
            if _unescaped(line, "|") != width:
                return (f"{table}.md row of {_unescaped(line, '|') - 1} cells under a header of {width - 1}: "
                        f"{line[:80]!r}")
            if _RAW_CONTROL.search(line):
                return f"{table}.md row holds a raw control character: {line[:80]!r}"
        measured = [_split_md_row(line) for line in lines if len(_split_md_row(line)) > 1
                    and _split_md_row(line)[1].strip() == "measured"]
        got = Counter(_shown(_MD_ESCAPED.sub(r"\1", cells[0])) for cells in measured)
        if got != names:
            return f"{table}.md shows methods {sorted(got)}, the spec has {sorted(names)}"
        tex = (out / f"{table}.tex").read_text(encoding="utf-8")
        spec_cols = re.search(r"\\begin\{tabular\}\{([lcr]+)\}", tex)
        ncols = len(spec_cols.group(1)) if spec_cols else 0
        tex_rows = [line for line in LINE_END.split(tex) if "& measured &" in line]
        for line in tex_rows:
            if _unescaped(line, "&") != ncols - 1 or not line.endswith(r"\\"):
                return f"{table}.tex row of {_unescaped(line, '&') + 1} cells in a tabular of {ncols}: {line[:80]!r}"
            if _RAW_CONTROL.search(line):
                return f"{table}.tex row holds a raw control character: {line[:80]!r}"
        got = Counter(_shown(_TEX_TOKEN.sub(lambda m: _TEX_TOKENS[m.group(0)], line.split(" & measured &")[0]))
                      for line in tex_rows)
        if got != Counter(_shown(n.replace("–", "--")) for n in names.elements()):
            return f"{table}.tex shows methods {sorted(got)}, the spec has {sorted(names)}"
        found = _csv_damage(out / f"{table}.csv", table, trows)
        if found:
            return found
    return None


def _csv_cell(text: str) -> str:
    return "'" + text if text.startswith(CSV_FORMULA) else text


def _csv_damage(path: Path, table: str, trows: list[dict]) -> str | None:
    with open(path, newline="", encoding="utf-8") as fh:
        table_rows = list(csv.reader(fh))
    head, body = table_rows[0], table_rows[1:]
    if any(len(r) != len(head) for r in body):
        return f"{path.name}: a row of another width than its header"
    col = {name: i for i, name in enumerate(head)}
    measured = [r for r in body if r[col["source"]] == "measured"]
    got = Counter(r[col["method"]] for r in measured)
    want = Counter(_csv_cell(r["method"]) for r in trows)
    if got != want:
        return f"{path.name} method cells {sorted(got)}, expected {sorted(want)} (formulas quoted)"
    if table == "ablation":
        groups = Counter(r[col["group"]] for r in measured)
        if groups != Counter(_csv_cell(r.get("group") or "Measured") for r in trows):
            return f"{path.name} group cells {sorted(groups)} differ from the spec's (formulas quoted)"
    for r in body:
        for cell in r:
            if cell.startswith(CSV_FORMULA) and not re.fullmatch(r"[-+]?\d+(\.\d*)?(e[-+]?\d+)?|[-+]?(inf|nan)", cell):
                return f"{path.name}: the cell {cell[:40]!r} would run as a formula"
        for name in head[6:]:
            cell = r[col[name]]
            if cell not in ("", "fail"):
                try:
                    float(cell)
                except ValueError:
                    return f"{path.name}: value cell {cell[:40]!r} is not a number"
    return None


# ---------------------------------------------------------------- MCAP bags (preprocess rosbag)

MCAP_MAGIC = b"\x89MCAP0\r\n"


def mcap_messages(data: bytes) -> dict[str, list[list]] | None:
    """topic -> [log time, SHA-256 of the message data] of every message, in file order, read by walking the
    records from the magic to DataEnd (never the indexes or summary); None when that walk fails or a chunk's
    stored CRC-32 does not match its records."""
    if not data.startswith(MCAP_MAGIC) or not data.endswith(MCAP_MAGIC):
        return None
    topics: dict[int, str] = {}
    out: dict[str, list[list]] = {}

    def records(start: int, end: int, top: bool) -> bool:
        pos = start
        while pos < end:
            if pos + 9 > end:
                return False
            op, length = struct.unpack_from("<BQ", data, pos)
            body = pos + 9
            if body + length > end:
                return False
            if op == 0x0F and top:
                return True
            if op == 0x04:  # Channel: id u16, schema id u16, topic string, encoding string, metadata map
                (cid, n) = struct.unpack_from("<HxxI", data, body)
                topics[cid] = data[body + 8:body + 8 + n].decode("utf-8", errors="replace")
            elif op == 0x05:  # Message: channel u16, sequence u32, log time u64, publish time u64, data
                cid, _, log = struct.unpack_from("<HIQ", data, body)
                if cid not in topics:
                    return False
                out.setdefault(topics[cid], []).append(
                    [log, hashlib.sha256(data[body + 22:body + length]).hexdigest()])
            elif op == 0x06 and top:
                (crc,) = struct.unpack_from("<I", data, body + 24)
                (n,) = struct.unpack_from("<I", data, body + 28)
                if data[body + 32:body + 32 + n] != b"":
                    return False
                (size,) = struct.unpack_from("<Q", data, body + 32 + n)
                start_r = body + 40 + n
                if start_r + size > body + length or (crc and zlib.crc32(data[start_r:start_r + size]) != crc):
                    return False
                if not records(start_r, start_r + size, False):
                    return False
            pos = body + length
        return not top

    try:
        return out if records(len(MCAP_MAGIC), len(data), True) else None
    except (struct.error, IndexError):
        return None


def _same_store(ours, ref) -> str | None:
    """Sequence ``ours`` holds the intact bag's frames (``ref``): frame count, validity, every valid frame."""
    if len(ours) != len(ref):
        return f"the store has {len(ours)} frames, the intact bag's {len(ref)}"
    valid = ref.read("frame_valid")
    if not np.array_equal(ours.read("frame_valid"), valid):
        return "frame_valid differs from the intact bag's store"
    for array in ref.arrays:
        a, b = ours.read(array)[valid.astype(bool)], ref.read(array)[valid.astype(bool)]
        if a.shape != b.shape or not np.array_equal(a, b, equal_nan=a.dtype.kind == "f"):
            return f"{array} of a valid frame differs from the intact bag's store"
    return None


def _inflates_past(chunks, limit: int = CHUNK_LIMIT) -> bool:
    """Whether the decompressed pieces ``chunks`` yields add up to more than ``limit`` bytes (read in steps)."""
    total = 0
    for piece in chunks:
        total += piece
        if total > limit:
            return True
    return False


def _zstd_sizes(frame: bytes):
    import zstandard

    reader = zstandard.ZstdDecompressor().stream_reader(frame, read_across_frames=True)
    try:
        while block := reader.read(1 << 20):
            yield len(block)
    except zstandard.ZstdError:
        return


def _bz2_sizes(data: bytes):
    """Sizes of the output of every bz2 stream in ``data``, one after the other, in steps of 1 MiB."""
    import bz2

    while data:
        inflate = bz2.BZ2Decompressor()
        try:
            yield len(inflate.decompress(data, max_length=1 << 20))
            while not inflate.eof:
                block = inflate.decompress(b"", max_length=1 << 20)
                if not block and inflate.needs_input:
                    return
                yield len(block)
        except (OSError, ValueError):
            return
        data = inflate.unused_data


def mcap_bomb(data: bytes) -> str | None:
    """Where an MCAP file's data section holds a chunk that claims or inflates to more than a reader may take
    (its `uncompressed_size`, its zstd frame's content size, its zstd output); None when none does."""
    import zstandard

    pos = len(MCAP_MAGIC)
    while pos + 9 <= len(data):
        op, length = struct.unpack_from("<BQ", data, pos)
        body = pos + 9
        if op == 0x0F or body + length > len(data):
            return None
        if op == 0x06 and length >= 40:
            (claimed,) = struct.unpack_from("<Q", data, body + 16)
            (n,) = struct.unpack_from("<I", data, body + 28)
            compression = data[body + 32:body + 32 + n]
            frame = data[body + 40 + n:body + length]
            if claimed > CHUNK_LIMIT:
                return f"the chunk at byte {pos} claims {claimed} bytes"
            if compression == b"zstd":
                try:
                    size = zstandard.frame_content_size(frame)
                except zstandard.ZstdError:
                    size = -1
                if size > CHUNK_LIMIT:
                    return f"the chunk at byte {pos} holds a zstd frame claiming {size} bytes"
                if _inflates_past(_zstd_sizes(frame)):
                    return f"the chunk at byte {pos} inflates to more than {CHUNK_LIMIT} bytes"
        pos = body + length
    return None


def _bag_damage(ws: Path) -> str | None:
    """No chunk claims or inflates past the reader's limit (`mcap_bomb`: such a bag must be refused). The store
    of a bag whose messages are the intact bag's (or cannot be walked: compressed chunks) is the intact bag's
    store, frame for frame; where messages changed (behind a refreshed CRC) the store still has one frame per
    LiDAR message, every array that depends only on unchanged topics equals the intact store's, every frame
    whose own LiDAR and camera messages are intact keeps the intact store's LiDAR and camera data, and the store
    passes its check with finite data."""
    from admbench.store import open_store

    (mcap,) = (ws / "k/bags/00").glob("*.mcap")
    data = mcap.read_bytes()
    bomb = mcap_bomb(data)
    if bomb:
        return f"exit 0 although {bomb}"
    found = _store_damage(ws)
    if found:
        return found
    now = mcap_messages(data)
    clean = json.loads((ws / "ref_messages.json").read_text())
    ours, ref = open_store(ws / "out.zarr")["00"], open_store(ws / "clean.zarr")["00"]
    if now is None or now == clean:
        return _same_store(ours, ref)
    lidar = now.get("/velodyne", [])
    if len(ours) != len(lidar):
        return f"the store has {len(ours)} frames, the bag {len(lidar)} LiDAR messages"
    if len(ours) != len(ref):
        return None  # frames cannot be paired with the intact bag's
    changed = {topic for topic in set(now) | set(clean) if now.get(topic) != clean.get(topic)}
    both = ours.read("frame_valid").astype(bool) & ref.read("frame_valid").astype(bool)
    for arrays, topics in ((("time",), {"/velodyne"}), (("pose",), {"/velodyne", "/gt"}),
                           (("rgb", "rgb_valid"), {"/velodyne", "/image_2"}),
                           (("imu", "imu_valid"), {"/velodyne", "/imu"})):
        if changed & topics:
            continue
        for array in arrays:
            if not np.array_equal(ours.read(array)[both], ref.read(array)[both]):
                return f"{array} differs from the intact bag's store though only {', '.join(sorted(changed))} changed"
    for topic, array, valid_name in (("/velodyne", "lidar", "lidar_valid"), ("/image_2", "rgb", "rgb_valid")):
        msgs, good = now.get(topic, []), clean.get(topic, [])
        valid = ours.read("frame_valid").astype(bool) & ref.read("frame_valid").astype(bool)
        if valid_name in ours.arrays:
            valid &= ours.read(valid_name).astype(bool)
        for k in np.flatnonzero(valid):
            if k < len(msgs) and k < len(good) and msgs[k][1] == good[k][1] and \
                    not np.array_equal(ours.read(array)[k], ref.read(array)[k], equal_nan=True):
                return f"{array} of frame {k} differs from the intact bag's store though its message is intact"
    return None


def _ros1_damage(ws: Path) -> str | None:
    """No chunk claims (its `size`) or inflates (every bz2 stream of it) past the reader's limit; the store is
    the intact bag's, frame for frame (the mutations change sizes and compression, never messages)."""
    from admbench.store import open_store

    data = (ws / "k/bags/00.bag").read_bytes()
    for pos, fields, start, length in ros1_records(data):
        if fields.get(b"op", (0, b""))[1] != b"\x05":
            continue
        size = fields.get(b"size", (0, b""))[1]
        claimed = struct.unpack("<I", size)[0] if len(size) == 4 else 0
        if claimed > CHUNK_LIMIT:
            return f"exit 0 although the chunk at byte {pos} claims {claimed} bytes"
        if fields.get(b"compression", (0, b""))[1] == b"bz2" and _inflates_past(_bz2_sizes(data[start:start + length])):
            return f"exit 0 although the chunk at byte {pos} inflates to more than {CHUNK_LIMIT} bytes"
    found = _store_damage(ws)
    return found or _same_store(open_store(ws / "out.zarr")["00"], open_store(ws / "clean.zarr")["00"])


KITTI = dict(base="kitti", argv=_preprocess_kitti, outputs=("out.zarr",), inputs=(str(ODO), "k/raw"))
#: A config error is clear when it names the file or the config key at fault (model checks name the key).
CONFIG_NAMES = ("config.yaml", "model.", "model:", "train.", "loss.", "data.")
#: A results spec error may name the spec or the prediction / ground-truth path the spec points at (the text
#: spec's mutations change those paths too: any path of the workspace).
SPEC_NAMES = ("spec.yaml", "ws/orb", "ws/poses")
EVAL = dict(base="eval", binary=False, outputs=("results.json",), new_inside=True)
TRAIN = dict(base="train", outputs=("run2",), inputs=("config.yaml", "store.zarr", "overrides.txt"))
PREDICT = dict(base="train", argv=_predict, outputs=("pred",), inputs=("store.zarr", "run/checkpoints/epoch_0001.pt"))
RESUME = dict(base="train", binary=False, argv=_resume, damage=_resume_damage, outputs=("run",),
              inputs=("config.yaml", "store.zarr"))
PRED_EVAL = dict(base="train", binary=False, argv=_eval_prediction_folder, damage=_prediction_damage,
                 outputs=("results.json",), new_inside=True,
                 inputs=("clean_pred", "clean_pred/trajectories/c.txt", "clean_pred/ground_truth/c.txt",
                         "clean_pred/predict_summary.json"))
SPEC = dict(base="eval", binary=False, outputs=("tables",))
BAG = dict(outputs=("out.zarr",), binary=True)
KINDS: dict[str, FileKind] = {k.name: k for k in [
    FileKind("kitti_bin", target=str(SEQ / "velodyne/000001.bin"), binary=True, damage=_kitti_damage(), **KITTI),
    FileKind("calib", target=str(SEQ / "calib.txt"), binary=False, damage=_kitti_damage(_calib_match), **KITTI),
    FileKind("poses", target=str(ODO / "poses/00.txt"), binary=False, damage=_kitti_damage(_poses_match), **KITTI),
    FileKind("times", target=str(SEQ / "times.txt"), binary=False, damage=_kitti_damage(_times_valid),
             name_arg=("-s", None), mutations=(*GENERIC, "out_link_outside", "out_inside_input", *NAMES), **KITTI),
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
             argv=_preprocess_carla, damage=_store_damage, outputs=("out.zarr",), inputs=("c",)),
    FileKind("kitti_prediction", target="kitti/00.txt", argv=_eval("kitti"), damage=_eval_damage("kitti", 12),
             inputs=("kitti", "gt", "kitti/00.txt", "gt/00.txt"), name_arg=("--name", None),
             plot_argv=lambda ws: [*_eval("kitti")(ws), "--plot", str(ws / "plots")], plot_outputs=("plots",),
             mutations=(*GENERIC, "out_link_outside", *NAMES, *ENV), **EVAL),
    FileKind("tum_prediction", target="tum/00.txt", argv=_eval("tum"), damage=_eval_damage("tum", 8),
             inputs=("tum", "gt", "tum/00.txt", "gt/00.txt"), **EVAL),
    FileKind("results_spec", target="spec.yaml",
             argv=lambda ws: ["eval", "--table", str(ws / "spec.yaml"), "--out", str(ws / "tables"), "--format",
                              "csv"], damage=_spec_damage, names=SPEC_NAMES, inputs=("spec.yaml", "orb", "poses"),
             mutations=(*GENERIC, "out_link_outside", "out_link_input", "out_inside_input"), **SPEC),
    FileKind("config_yaml", target="config.yaml", binary=False, argv=_train, damage=_run_damage(_config_file),
             names=CONFIG_NAMES, mutations=(*GENERIC, "out_link_outside", "out_inside_input"), **TRAIN),
    FileKind("set_values", target="overrides.txt", binary=False, argv=_train_with_overrides,
             damage=_run_damage(_config_with_overrides), names=("override",) + CONFIG_NAMES, **TRAIN),
    FileKind("checkpoint", target="run/checkpoints/epoch_0001.pt", binary=True, damage=_checkpoint_damage,
             prior="clean_pred", subdirs=("trajectories", "ground_truth", "router_weights"),
             name_arg=("--sequences", "c"), plot_argv=lambda ws: _predict(ws, plots=True),
             mutations=(*GENERIC, *PATHS, *NAMES, "env_mplbackend", "env_ascii"), **PREDICT),
    FileKind("run_metrics", target="run/metrics.jsonl", **RESUME),
    FileKind("run_latest", target="run/checkpoints/latest", names=("checkpoints/latest",), **RESUME),
    FileKind("run_config", target="run/config.yaml", names=("run/config.yaml",), **RESUME),
    FileKind("run_marker", target="run/admbench_output.json", names=("run/admbench_output.json",), **RESUME),
    FileKind("run_lock", target="run/admbench.lock", setup=_stale_lock, **RESUME),
    FileKind("pred_record", target="clean_pred/predict_summary.json", **PRED_EVAL),
    FileKind("pred_marker", target="clean_pred/admbench_output.json", names=("clean_pred/admbench_output.json",),
             **PRED_EVAL),
    FileKind("pred_trajectory", target="clean_pred/trajectories/c.txt",
             mutations=(*GENERIC, "out_is_input", "out_inside_input", "out_link_input"), **PRED_EVAL),
    FileKind("results_spec_text", target="spec_text.yaml",
             argv=lambda ws: ["eval", "--table", str(ws / "spec_text.yaml"), "--out", str(ws / "tables"), "--format",
                              "all", "--no-reported"], damage=_spec_text_damage,
             names=("spec_text.yaml", "/ws/"), inputs=("spec_text.yaml", "orb", "poses"), mutations=(*GENERIC, *YAML),
             **SPEC),
    FileKind("mcap", base="bag", target="k/bags/00/*.mcap", argv=_preprocess_bag, damage=_bag_damage,
             # the command's inputs: the bag's folder and the extrinsics file; a store beside them (in k/bags, which
             # also holds other bags) is the user's to place, one inside the bag's folder is refused
             names=("bags/00",), inputs=("k/bags/00", "k/bags/extrinsics.yaml"), name_arg=("--names", None),
             mutations=(*GENERIC, *MCAP, "out_link_outside", "out_link_input", "out_is_input", "out_inside_input",
                        *NAMES), **BAG),
    FileKind("ros1_bag", base="bag1", target="k/bags/00.bag", argv=_preprocess_ros1, damage=_ros1_damage,
             names=("00.bag",), inputs=("k/bags",), mutations=tuple(ROS1), **BAG),
    FileKind("store_root", target="store.zarr/zarr.json", binary=False, damage=_store_meta_damage("zarr.json"),
             names=("store.zarr",), mutations=(*GENERIC, *STORE), **PREDICT),
    FileKind("store_sequence", target="store.zarr/c/zarr.json", binary=False,
             damage=_store_meta_damage("c/zarr.json"), names=("store.zarr",), mutations=(*GENERIC, *STORE),
             **PREDICT),
    FileKind("store_array", target="store.zarr/c/lidar/zarr.json", binary=False,
             damage=_store_meta_damage("c/lidar/zarr.json"), names=("store.zarr",),
             mutations=(*GENERIC, "store_claim"), **PREDICT),
]}
