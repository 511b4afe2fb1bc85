"""Does the camera router weight follow the weather? Pretrain a config on a CARLA-Loc store, report per weather.

Trains ``--config`` with ``--sensors`` on the store's train towns for ``--epochs`` (seed and stride as the
demo), predicts the train and test towns and prints the mean router weight of --sensor (default the camera,
the sensor weather changes) per weather and branch
(the number `admbench demo` reports for its 5-epoch run). Example, on a finished demo folder:

    .venv/bin/python scripts/routing_by_weather.py demo-out/stores/carla_loc.zarr runs/fog15 --epochs 15
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from admbench.config import load_sections
from admbench.demo import DemoSettings
from admbench.demo_analyses import routing_by_condition
from admbench.predict.run import run_prediction
from admbench.store.splits import split_sequences
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store", type=Path, help="CARLA-Loc store (e.g. demo-out/stores/carla_loc.zarr)")
    ap.add_argument("run_dir", type=Path, help="new run folder")
    ap.add_argument("--epochs", type=int, default=15)
    ap.add_argument("--config", default="tiny")
    ap.add_argument("--sensors", default="RLVIO")
    ap.add_argument("--sensor", default="rgb", help="whose weight to report")
    args = ap.parse_args()
    demo = DemoSettings()
    sections = load_sections(args.config, [f"train.seed={demo.seed}", f"train.stride={demo.stride}",
                                           f"model.sensors={args.sensors}"])
    run_training(sections, TrainingRequest(run_dir=args.run_dir, stores=[args.store], epochs=args.epochs,
                                           progress=True))
    for split in ("train", "test"):
        sequences = split_sequences([args.store], split)
        folder = args.run_dir / f"predictions_{split}"
        run_prediction(args.run_dir, [args.store], folder, sequences=sequences)
        print(split, json.dumps(routing_by_condition(folder / "router_weights", sequences, args.sensor)), flush=True)


if __name__ == "__main__":
    main()
