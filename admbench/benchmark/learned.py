"""One cell of a learned method: the project's prediction path (`admbench predict`'s model, dataset and
stitching) with the dataset seen through the condition."""

from __future__ import annotations

from pathlib import Path

from admbench.benchmark.conditioned_data import ConditionedDataset
from admbench.benchmark.methods import Job, Prediction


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
