"""Every command's examples, shown at the end of its `--help` (one runnable command per line).

One table for the whole CLI, so the examples read alike and are kept in one place; `apply` copies each
entry into its command's epilog when the app is built. Lines are printed as written (no rewrapping, rich
markup escaped), so each can be copied into a shell; `tests/test_cli_examples.py` parses every one with its
command's own parser, so an example cannot name an option the command does not have. Keep lines under 76
characters: `--help` at 80 columns shows them whole.
"""

from __future__ import annotations

import typer

#: Command path (below `admbench`) -> example command lines.
EXAMPLES: dict[str, list[str]] = {
    "": ["admbench demo -o demo-out",
         "admbench preprocess kitti KITTI/dataset --raw KITTI_RAW -o kitti.zarr",
         "admbench view kitti.zarr -s 05 -o kitti05.rrd"],
    "synth": ["admbench synth kitti -o synth/kitti -s 00,05 --frames 250",
              "admbench synth carla-loc -o synth/carla --town Town01 --town Town05"],
    "synth kitti": ["admbench synth kitti -o synth/kitti -s 00,05 --frames 250",
                    "admbench synth kitti -o synth/kitti --frames 100 --seed 3 -j 2",
                    "admbench synth kitti -o synth/bags --frames 100 --format rosbag1"],
    "synth carla-loc": ["admbench synth carla-loc -o synth/carla --town Town01 --town Town05",
                        "admbench synth carla-loc -o synth/carla --frames 300 --weather ClearNoon",
                        "admbench synth carla-loc -o synth/carla --dynamics static -j 2 -q"],
    "check": ["admbench check kitti KITTI/dataset --raw KITTI_RAW",
              "admbench check carla-loc DynaCARLA --json"],
    "check kitti": ["admbench check kitti KITTI/dataset --raw KITTI_RAW",
                    "admbench check kitti KITTI --imu-source sync --json"],
    "check carla-loc": ["admbench check carla-loc DynaCARLA",
                        "admbench check carla-loc DynaCARLA --key camera_dir=cam_l"],
    "preprocess": ["admbench preprocess kitti KITTI/dataset --raw KITTI_RAW -o kitti.zarr",
                   "admbench preprocess carla-loc DynaCARLA -o carla.zarr",
                   "admbench preprocess rosbag run.bag -o bag.zarr --gt poses.txt"],
    "preprocess kitti": ["admbench preprocess kitti KITTI/dataset --raw KITTI_RAW -o kitti.zarr",
                         "admbench preprocess kitti KITTI/dataset --raw KITTI_RAW -o k05.zarr -s 05",
                         "admbench preprocess kitti KITTI/dataset -o lidar.zarr --sensors lidar,rgb"],
    "preprocess carla-loc": ["admbench preprocess carla-loc DynaCARLA -o carla.zarr",
                             "admbench preprocess carla-loc DynaCARLA -o town05.zarr --towns Town05",
                             "admbench preprocess carla-loc synth/carla -o carla.zarr -j 2 --resume"],
    "preprocess rosbag": ["admbench preprocess rosbag run.bag -o bag.zarr --gt poses.txt",
                          "admbench preprocess rosbag run.bag -o bag.zarr --imu-topic /imu --gt-topic /gt"],
    "inspect": ["admbench inspect kitti.zarr",
                "admbench inspect carla.zarr --check"],
    "train": ["admbench train tiny --store carla.zarr --out runs/pretrain",
              "admbench train tiny --store kitti.zarr --out runs/ft --init-from runs/pretrain",
              "admbench train tiny --store kitti.zarr --out runs/ft --resume --epochs 80"],
    "runs": ["admbench runs runs/",
             "admbench runs compare runs/pre runs/ft"],
    "runs list": ["admbench runs list runs/",
                  "admbench runs list /shared/runs"],
    "runs compare": ["admbench runs compare runs/pre runs/ft",
                     "admbench runs compare runs/s/seed-0 runs/s/seed-1"],
    "predict": ["admbench predict runs/kitti kitti.zarr -o preds/ -s 05,07,10",
                "admbench predict runs/kitti kitti.zarr -o best/ -s 05 --checkpoint best",
                "admbench predict runs/k k.zarr -o d/ --degrade imu=noise:2 --degrade-span 20"],
    "baseline": ["admbench baseline kiss-icp KITTI/dataset -o kiss/ -s 05,07,10",
                 "admbench baseline kiss-icp DynaCARLA -o kiss_carla/ --dataset carla-loc"],
    "baseline kiss-icp": ["admbench baseline kiss-icp KITTI/dataset -o kiss/ -s 05,07,10",
                          "admbench baseline kiss-icp DynaCARLA -o kiss_carla/ --dataset carla-loc"],
    "benchmark": ["admbench benchmark robustness --store kitti.zarr --runs runs/kitti -o bench/",
                  "admbench benchmark robustness --store k.zarr --runs runs/a,runs/b -o b/ -s 05"],
    "benchmark robustness": [
        "admbench benchmark robustness --store kitti.zarr --runs runs/kitti -o bench/",
        "admbench benchmark robustness --store k.zarr --raw KITTI/dataset -o b/ -j 2",
        "admbench benchmark robustness --store k.zarr --runs runs/s -o b/ --seeds 0,1",
        "admbench benchmark robustness --store k.zarr -o b/ --severities light,heavy",
        "admbench benchmark robustness --store k.zarr -o b/ --predictions orb:VO=preds"],
    "benchmark export": [
        "admbench benchmark export --store kitti.zarr -o export/",
        "admbench benchmark export --store k.zarr -o ex/ --condition-seeds 0-4 -s 05"],
    "eval": ["admbench eval preds/trajectories --gt KITTI/dataset/poses --json r.json",
             "admbench eval preds/ --gt kitti.zarr -s 05 --plot plots/",
             "admbench eval --table results.yaml --out tables/"],
    "experiment": ["admbench experiment routing kitti.zarr -o runs/routing --degrade imu=noise:2",
                   "admbench experiment routing k.zarr -o runs/r --test-sequences 05 --seeds 0,1"],
    "experiment learning-curve": [
        "admbench experiment learning-curve k.zarr t.zarr -o lc --test-sequences 05",
        "admbench experiment learning-curve k t -o lc --test-sequences 05 --seeds 0-2"],
    "experiment routing": ["admbench experiment routing kitti.zarr -o runs/routing --degrade imu=noise:2",
                           "admbench experiment routing k.zarr -o runs/r --test-sequences 05 --seeds 0,1",
                           "admbench experiment routing k.zarr -o runs/r --degrade-span 25 --epochs 3 -q"],
    "view": ["admbench view kitti.zarr -s 05 -o kitti05.rrd",
             "admbench view preds/ -s 05 --every 2 --max-points 8000",
             "admbench view runs/kitti --spawn"],
    "demo": ["admbench demo -o demo-out",
             "admbench demo -o demo-quick --quick",
             "admbench demo -o demo-out --device cpu -q"],
}


def examples(*lines: str) -> str:
    """The epilog text of a command: a heading and its example command lines."""
    from rich.markup import escape

    return "Examples:\n\n" + "\n".join(escape(line) for line in lines)


def apply(app: typer.Typer, prefix: str = "") -> None:
    """Give ``app``, every registered command and every group its examples (an epilog already set is kept)."""
    if not prefix and EXAMPLES.get("") and not app.info.epilog:
        app.info.epilog = examples(*EXAMPLES[""])
    for info in app.registered_commands:
        name = info.name or (info.callback.__name__.replace("_", "-") if info.callback else "")
        lines = EXAMPLES.get(f"{prefix}{name}")
        if lines and not info.epilog:
            info.epilog = examples(*lines)
    for group in app.registered_groups:
        name = group.name or group.typer_instance.info.name
        lines = EXAMPLES.get(f"{prefix}{name}")
        if lines and not group.epilog and not group.typer_instance.info.epilog:
            group.epilog = examples(*lines)
        apply(group.typer_instance, f"{prefix}{name} ")
