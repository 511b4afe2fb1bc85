"""The benchmark's methods: one registry entry each (a factory that turns the command's inputs into rows).

A `Method` is one table row: the sensors it reads (a condition on any other sensor leaves it unaffected, and
the table says so instead of repeating a number), its replicates (training seeds of a learned method; one for
a classical method) and `predict`, which returns the trajectories of one cell (the base class and the cell's
`Job` / `Prediction` are in `method_base`; the learned row, `AdmFusion`, in `learned`). To add a method, write
its class and add its factory to `FACTORIES` (one line); `--methods` names factories.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from admbench.benchmark.method_base import Inputs, Job, Method, Prediction, degraded_stream, store_ground_truth
from admbench.errors import AdmbenchError, ConfigError


class ZeroMotion(Method):
    key, label, note = "zero-motion", "zero motion", "never moves (t_rel 100 % by construction)"

    def predict(self, job: Job, replicate: str) -> Prediction:
        from admbench.train.baselines import zero_motion

        gt = store_ground_truth(job.store, job.sequences)
        return Prediction({q: zero_motion(g) for q, g in gt.items()}, gt)


class ConstantVelocity(Method):
    key, label = "constant-velocity", "constant velocity"

    def __init__(self, prior_store: Path | None, store: Path):
        self.prior_store = prior_store
        self.note = (f"mean ground-truth motion of {prior_store} (train split, or all its sequences)" if prior_store
                     else f"mean ground-truth motion of the evaluated store {store} itself (an oracle prior; give "
                          "--prior-store for a fair one)")

    def fingerprint(self, replicate: str) -> dict[str, Any]:
        """The prior store by path and content (its poses are what this row is computed from)."""
        if not self.prior_store:
            return {"prior_store": None}
        from admbench.benchmark.cells import store_identity
        from admbench.store import open_store

        store = open_store(self.prior_store, verify=False)
        return {"prior_store": str(self.prior_store), "identity": store_identity(self.prior_store, store.sequences())}

    def _step(self, store: Path) -> np.ndarray:
        from admbench.store import open_store
        from admbench.train.baselines import mean_motion

        s = open_store(self.prior_store or store, verify=False)
        train = [q for q in s.sequences() if s[q].attrs.get("split") == "train"] or s.sequences()
        return mean_motion([s[q].read("pose") for q in train])

    def predict(self, job: Job, replicate: str) -> Prediction:
        from admbench.train.baselines import constant_velocity

        gt = store_ground_truth(job.store, job.sequences)
        step = self._step(job.store)
        return Prediction({q: constant_velocity(g, step) for q, g in gt.items()}, gt)


class KissIcpImages(Method):
    """KISS-ICP on the points of the store's (degraded) vertex images: the scans the learned model sees."""

    key, label, sensors = "kiss-icp", "KISS-ICP", ("lidar",)
    note = ("on the points of the store's LiDAR vertex images (degraded as the model's); through an outage it "
            "coasts on its own constant-velocity prediction")

    def __init__(self, kitti_correction: bool | None = None):
        self.kitti_correction = kitti_correction

    def fingerprint(self, replicate: str) -> dict[str, Any]:
        import kiss_icp

        return {"kiss_icp": kiss_icp.__version__, "kitti_correction": self.kitti_correction}

    def predict(self, job: Job, replicate: str) -> Prediction:
        from admbench.benchmark.kiss_images import kiss_on_images

        poses, gt = {}, {}
        for q in job.sequences:
            poses[q], gt[q] = kiss_on_images(job, q, self.kitti_correction)
        return Prediction(poses, gt)


class KissIcpRaw(Method):
    """KISS-ICP as `admbench baseline kiss-icp` runs it, on the raw scans (clean only): the image's cost."""

    key, label, sensors, clean_only = "kiss-icp-raw", "KISS-ICP (raw scans)", ("lidar",), True

    def __init__(self, raw: Path, dataset: str):
        self.raw, self.dataset = Path(raw), dataset
        self.note = f"`admbench baseline kiss-icp` on the raw scans of {raw}; clean data only"

    def fingerprint(self, replicate: str) -> dict[str, Any]:
        import kiss_icp

        return {"raw": str(self.raw.resolve()), "raw_files": _listing_digest(self.raw),
                "kiss_icp": kiss_icp.__version__}

    def predict(self, job: Job, replicate: str) -> Prediction:
        from admbench.baseline.kiss import run_kiss_icp
        from admbench.eval.trajectory_io import prediction_file, read_kitti
        from admbench.preprocess.readers.kitti import open_kitti

        if self.dataset != "kitti":
            raise ConfigError(f"--raw: KISS-ICP on raw scans is wired for KITTI stores, this store is {self.dataset}")
        spec = open_kitti(self.raw, list(job.sequences), sensors=("lidar",))
        out = job.scratch / "kiss_raw"
        run_kiss_icp(spec, out, data_path=str(self.raw), progress=False)
        poses = {q: read_kitti(prediction_file(out / "trajectories", q)).poses for q in job.sequences}
        return Prediction(poses, store_ground_truth(job.store, job.sequences))


def _sequences_under_condition(job: Job):
    """(store, sequence name, view, condition context) of each of the job's sequences."""
    from admbench.degrade.context import context_of
    from admbench.store import open_store

    store = open_store(job.store, verify=False)
    params = (store.attrs.get("params") or {}).get("lidar") or {}
    for q in job.sequences:
        yield store, q, store[q], context_of(store[q], job.condition_seed, params)


class ImuStrapdown(Method):
    """The classical IMU reference (`admbench.baseline.imu_strapdown`) on the store's IMU windows, degraded as the
    learned model's IMU input is; a window the condition leaves without data holds velocity and attitude."""

    key, label, sensors = "imu-strapdown", "IMU strapdown (ground-truth start)", ("imu",)
    note = ("gyro and accelerometer integrated from the ground truth's pose, velocity and gravity at frame 1; "
            "degraded as the model's IMU input")

    def predict(self, job: Job, replicate: str) -> Prediction:
        from admbench.baseline.imu_strapdown import strapdown_from_arrays

        poses, gt = {}, {}
        for store, q, view, ctx in _sequences_under_condition(job):
            imu, valid = degraded_stream(view, job, ctx, "imu", "imu", "imu_valid")
            gt[q] = view.read("pose")
            poses[q] = strapdown_from_arrays(view, store.attrs.get("dataset"), imu, valid).poses
        return Prediction(poses, gt)


class GyroScan(Method):
    """The model's two priors alone (`admbench.baseline.gyro_scan`): gyro rotation, scan-alignment translation, on
    the store's LiDAR images and IMU windows degraded as the learned model's inputs are."""

    key, label, sensors = "gyro-scan", "gyro + scan alignment (no learning)", ("lidar", "imu")
    note = ("each step: the gyro's integrated rotation and the translation of a point-to-plane alignment of its two "
            "scans (the learned model's priors), chained from the ground truth's frame 0; degraded as the model's "
            "inputs")

    def predict(self, job: Job, replicate: str) -> Prediction:
        from admbench.baseline.gyro_scan import gyro_scan_from_arrays

        poses, gt = {}, {}
        for store, q, view, ctx in _sequences_under_condition(job):
            lidar, lidar_ok = degraded_stream(view, job, ctx, "lidar", "lidar", "lidar_valid")
            imu, imu_ok = degraded_stream(view, job, ctx, "imu", "imu", "imu_valid")
            gt[q] = view.read("pose")
            poses[q] = gyro_scan_from_arrays(view, store.attrs, lidar, lidar_ok, imu, imu_ok).poses
        return Prediction(poses, gt)


def _has(store: Path, *arrays: str) -> bool:
    from admbench.store import open_store

    s = open_store(store, verify=False)
    return all(a in s[q] for q in s.sequences() for a in arrays)


def _listing_digest(root: Path) -> str:
    """Digest of every file's relative path, size and modification time under ``root`` (the raw scans' contents
    would take minutes to hash; a replaced or edited scan changes its size or time)."""
    from admbench.digests import canonical_json_sha256

    files = sorted(p for p in Path(root).rglob("*") if p.is_file())
    return canonical_json_sha256([[str(p.relative_to(root)), p.stat().st_size, p.stat().st_mtime_ns]
                                  for p in files])[:16]


def _kiss(inputs: Inputs) -> list[Method]:
    return [KissIcpImages()]


def _kiss_raw(inputs: Inputs) -> list[Method]:
    if inputs.raw is None:
        return []
    if not Path(inputs.raw).is_dir():
        raise ConfigError(f"--raw {inputs.raw}: no such folder (the KITTI odometry 'dataset' folder the store "
                          "was built from)")
    from admbench.store import open_store

    return [KissIcpRaw(inputs.raw, str(open_store(inputs.store, verify=False).attrs.get("dataset")))]


def _has_imu(store: Path) -> bool:
    from admbench.store import open_store

    s = open_store(store, verify=False)
    return all("imu" in s[q] for q in s.sequences())


def _adm(inputs: Inputs) -> list[Method]:
    from admbench.benchmark.runs import learned_methods

    return learned_methods(inputs.runs, inputs.seeds, inputs.say)


#: factory name -> (inputs -> rows); the table lists rows in this order.
FACTORIES: dict[str, Callable[[Inputs], list[Method]]] = {
    "adm-fusion": _adm,
    "kiss-icp": _kiss,
    "kiss-icp-raw": _kiss_raw,
    "imu-strapdown": lambda inputs: [ImuStrapdown()] if _has_imu(inputs.store) else [],
    "gyro-scan": lambda inputs: [GyroScan()] if _has(inputs.store, "lidar", "imu") else [],
    "constant-velocity": lambda inputs: [ConstantVelocity(inputs.prior_store, inputs.store)],
    "zero-motion": lambda inputs: [ZeroMotion()],
    "predictions": lambda inputs: _external(inputs),
}


def _external(inputs: Inputs) -> list[Method]:
    from admbench.benchmark.external import ExternalPredictions

    return [ExternalPredictions(name, sensors, folder) for name, sensors, folder in inputs.predictions]


def build_methods(inputs: Inputs, names: list[str] | None = None) -> list[Method]:
    """The rows for ``names`` (factory names; default all) in registry order; keys must be unique."""
    wanted = list(FACTORIES) if not names else names
    for n in wanted:
        if n not in FACTORIES:
            raise ConfigError(f"--methods: unknown method {n!r}; known: {', '.join(FACTORIES)}")
    rows = [m for n in FACTORIES if n in wanted for m in FACTORIES[n](inputs)]
    keys = [m.key for m in rows]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise AdmbenchError(f"two methods share the name {', '.join(dup)}; give runs with different folder names")
    if not rows:
        raise ConfigError("no method to run (--methods, --runs)")
    return rows
