"""The learned method (`AdmFusion`, a trained ADM-Fusion row) and one cell of it: the project's prediction path
(`admbench predict`'s model, dataset and stitching) with the dataset seen through the condition."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from admbench.benchmark.conditioned_data import ConditionedDataset
from admbench.benchmark.method_base import Job, Method, Prediction
from admbench.digests import file_sha256


def predict_learned(checkpoint: Path, job: Job) -> Prediction:
    from admbench.device import resolve_device
    from admbench.predict.model import check_input_shapes, load_model
    from admbench.predict.stitch import predict_sequence
    from admbench.windows.from_config import make_dataset

    model, sections, ckpt = load_model(checkpoint)
    data = make_dataset(sections, [job.store], job.sequences, augment=False,
                        statistics=(ckpt.get("inputs") or {}).get("statistics"))
    check_input_shapes(ckpt, data, str(job.store))
    model.to(resolve_device(job.device, option="--device"))
    data = ConditionedDataset.wrap(data, job.condition, job.severity, job.condition_seed)
    window = sections.train.window
    poses, gt, weights = {}, {}, {}
    sensors: list[str] = []
    for si, name in data.sequence_names:
        p = predict_sequence(model, data, si, name, window)
        poses[name], gt[name], weights[name], sensors = p.poses, p.gt, p.weights, p.sensors
    return Prediction(poses, gt, weights, sensors)


class AdmFusion(Method):
    """A trained ADM-Fusion model (one or more training seeds of the same configuration)."""

    learned = True

    def __init__(self, label: str, key: str, checkpoints: dict[str, Path], sensors: tuple[str, ...], note: str):
        self.label, self.key, self.checkpoints, self.sensors, self.note = label, key, checkpoints, sensors, note
        self.replicates = tuple(checkpoints)

    def fingerprint(self, replicate: str) -> dict[str, Any]:
        path = self.checkpoints[replicate]
        return {"checkpoint": str(path), "sha256": file_sha256(path)}

    def cell_fingerprint(self, job: Job) -> dict[str, Any]:
        """The device: a model's numbers differ between CPU and GPU kernels."""
        return {"device": str(job.device)}

    def predict(self, job: Job, replicate: str) -> Prediction:
        return predict_learned(self.checkpoints[replicate], job)
