"""KISS-ICP (Vizzo et al., RA-L 2023) over a dataset's LiDAR scans, as a classical baseline row.

Scans come from admbench's readers (the same frames, ground truth and extrinsics that the store
holds), are registered with KISS-ICP's Python API frame by frame (``register_frame``; per-point
times, where the reader has them, deskew the sweep), and the LiDAR poses are mapped into the
dataset's body frame: ``T_k = T_gt0 · T_body_lidar · L_k · T_body_lidar⁻¹`` (KITTI: body = cam0 via
``Tr``, as `poses/NN.txt`). KISS-ICP's own pipeline and writers are not used.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from admbench import __version__
from admbench.atomic import write_text_atomic
from admbench.errors import ConfigError, InputError
from admbench.output_paths import output_file


@dataclass
class KissIcpResult:
    """What one run wrote and how fast it ran."""

    out: Path
    sequences: dict[str, dict[str, Any]] = field(default_factory=dict)  #: per sequence: frames, seconds, fps

    @property
    def frames_per_second(self) -> float:
        frames = sum(s["frames"] for s in self.sequences.values())
        seconds = sum(s["seconds"] for s in self.sequences.values())
        return frames / seconds if seconds > 0 else float("nan")


def kiss_config(overrides: dict[str, Any] | None = None, config_file: Path | None = None):
    """KISS-ICP's own configuration (``kiss_icp.config.load_config``) with dotted overrides applied."""
    from kiss_icp.config import load_config

    if config_file is not None and not Path(config_file).is_file():
        raise InputError("KISS-ICP config file not found", path=config_file)
    try:
        base = load_config(Path(config_file) if config_file else None).model_dump()
    except (ValueError, TypeError) as exc:  # pydantic validation and YAML errors
        raise ConfigError(f"{config_file}: not a valid KISS-ICP configuration: {exc}".replace("\n", " ")) from None
    explicit_voxel = False
    for key, value in (overrides or {}).items():
        section, _, name = key.partition(".")
        if section not in base or not isinstance(base[section], dict) or name not in base[section]:
            raise ConfigError(f"unknown KISS-ICP setting {key!r}")
        base[section][name] = value
        explicit_voxel |= key == "mapping.voxel_size"
    if "data.max_range" in (overrides or {}) and not explicit_voxel and not config_file:
        base["mapping"]["voxel_size"] = float(base["data"]["max_range"]) / 100.0  # KISS-ICP's own rule
    from kiss_icp.config import KISSConfig

    return KISSConfig(**base)


def lidar_extrinsic(attrs: dict[str, Any]) -> tuple[np.ndarray, str]:
    """``T_body_lidar`` of a sequence from its reader attributes, and where it came from."""
    if "T_cam0_velo" in attrs:
        return np.asarray(attrs["T_cam0_velo"], dtype=np.float64), "calib.txt Tr (LiDAR -> rectified cam0)"
    for where in (attrs, attrs.get("extrinsics") or {}):
        if "T_body_lidar" in where:
            return np.asarray(where["T_body_lidar"], dtype=np.float64), "extrinsics T_body_lidar"
    return np.eye(4), "none given: LiDAR frame = body frame"


def to_body_frame(lidar_poses: np.ndarray, t_body_lidar: np.ndarray, first_pose: np.ndarray) -> np.ndarray:
    """LiDAR poses relative to scan 0 -> body poses in the ground truth's world frame (starting at its first pose)."""
    inv = np.linalg.inv(t_body_lidar)
    return first_pose @ t_body_lidar @ lidar_poses @ inv


def _select(sources: list, wanted: Sequence[str] | None) -> list:
    if not wanted:
        return sources
    names = [s.name for s in sources]
    chosen = [s for s in sources if any(s.name == w or s.name.startswith(w.rstrip("/") + "/") for w in wanted)]
    missing = [w for w in wanted if not any(n == w or n.startswith(w.rstrip("/") + "/") for n in names)]
    if missing:
        raise InputError(f"sequence(s) {', '.join(missing)} not in the data; present: {', '.join(names)}")
    return chosen


def run_kiss_icp(spec, out: Path, *, sequences: Sequence[str] | None = None, overrides: dict[str, Any] | None = None,
                 config_file: Path | None = None, kitti_correction: bool | None = None, data_path: str = "",
                 progress: bool = True, log: Callable[[str], None] | None = None) -> KissIcpResult:
    """Run KISS-ICP on every (selected) sequence of a reader's `DatasetSpec` into ``out``.

    Writes ``out/trajectories/<seq>.txt`` and ``out/ground_truth/<seq>.txt`` (KITTI format, body frame)
    and, last, ``out/config.yaml`` (settings, versions, extrinsics used, frames/s): a folder without
    config.yaml is an unfinished run.
    """
    import kiss_icp
    from kiss_icp.kiss_icp import KissICP
    from kiss_icp.pybind import kiss_icp_pybind
    from tqdm import tqdm

    from admbench.eval.trajectory_io import prediction_file, write_kitti

    out = Path(out)
    config = kiss_config(overrides, config_file)
    # KITTI's vertical-angle correction is for the HDL-64E's real scans, not synthetic ones in KITTI's layout
    real_kitti = spec.dataset == "kitti" and spec.attrs.get("recorded", "sensor") != "synthetic"
    correct = real_kitti if kitti_correction is None else kitti_correction
    sources = _select(list(spec.sources), sequences)
    write_text_atomic(out / "config.yaml.partial", "unfinished KISS-ICP run\n")
    (out / "config.yaml").unlink(missing_ok=True)
    result = KissIcpResult(out)
    per_seq: dict[str, Any] = {}
    for src in sources:
        attrs = src.attrs()
        t_body_lidar, ext_source = lidar_extrinsic(attrs)
        odom = KissICP(config)
        n = len(src)
        lidar = np.empty((n, 4, 4))
        gt = np.empty((n, 4, 4))
        deskew = "none (the reader has no per-point times)"
        t0 = time.perf_counter()
        bar = tqdm(total=n, desc=f"KISS-ICP {src.name}", unit="frame", disable=not progress, dynamic_ncols=True)
        for k in range(n):
            frame = src.frame(k)
            if frame.points is None or len(frame.points) == 0:
                raise InputError("frame has no LiDAR points", frame=k, path=getattr(src, "seq_dir", src.name))
            pts = np.ascontiguousarray(frame.points[:, :3], dtype=np.float64)
            if correct:
                pts = np.asarray(kiss_icp_pybind._correct_kitti_scan(kiss_icp_pybind._Vector3dVector(pts)))
            stamps = getattr(frame, "point_times", None)
            if stamps is not None and config.data.deskew:
                deskew = "per-point times from the reader"
                stamps = np.asarray(stamps, dtype=np.float64)
            else:
                stamps = np.array([])
            odom.register_frame(pts, stamps)
            lidar[k], gt[k] = odom.last_pose, frame.pose
            bar.update(1)
        bar.close()
        seconds = time.perf_counter() - t0
        poses = to_body_frame(lidar, t_body_lidar, gt[0])
        write_kitti(output_file(out, prediction_file("trajectories", src.name)), poses)   # never through a link
        write_kitti(output_file(out, prediction_file("ground_truth", src.name)), gt)
        result.sequences[src.name] = {"frames": n, "seconds": seconds, "frames_per_second": n / seconds}
        per_seq[src.name] = {"frames": n, "seconds": round(seconds, 3), "frames_per_second": round(n / seconds, 2),
                             "T_body_lidar": t_body_lidar.tolist(), "extrinsic_source": ext_source,
                             "deskew": deskew if config.data.deskew else "off"}
        if log:
            log(f"{src.name}: {n} frames in {seconds:.1f} s ({n / seconds:.1f} frames/s)")
    record = {"method": "KISS-ICP", "kiss_icp_version": kiss_icp.__version__, "admbench_version": __version__,
              "dataset": spec.dataset, "data": data_path, "kitti_scan_correction": bool(correct),
              "pose_convention": "T_world_body as the dataset's ground truth; starts at the first ground-truth pose",
              "kiss_icp": config.model_dump(exclude={"out_dir"}), "sequences": per_seq,
              "frames_per_second": round(result.frames_per_second, 2)}
    write_text_atomic(out / "config.yaml", yaml.safe_dump(record, sort_keys=False))
    (out / "config.yaml.partial").unlink(missing_ok=True)
    return result
