"""Every example that a command's `--help` shows (`admbench/cli/examples.py`) runs, through
`admbench.cli.main.main`, against small data the project generates; `tests/test_cli_examples.py` only parses them.

One workspace is built per module, in pipeline order, by running the examples themselves where they make what
later ones use. First the raw data the examples name, from `admbench.synth`: a synthetic KITTI (odometry tree
``KITTI/dataset``: training drive 00 of 30 frames, held-out 05, 07, 10 of 26; raw drives ``KITTI_RAW``, also
seen as ``KITTI/raw``) and a 12-frame CARLA-Loc of Town01 and Town05 (``DynaCARLA``). Then the examples in
``PRODUCERS``: ``synth/bags`` (its bag of 00 is ``run.bag``, its poses ``poses.txt``), ``synth/carla``,
``kitti.zarr``, ``carla.zarr``, ``runs/pretrain`` and ``runs/ft`` (pretrained, fine-tuned, resumed), ``preds/``
and ``export/``. What no example makes is made from those: ``runs/kitti`` and ``runs/k`` (copies of
``runs/ft``), ``runs/pre`` (of ``runs/pretrain``), the seed set ``runs/s`` (``train --seeds 0,1``) and
``runs/a``, ``runs/b`` (copies of its seeds), ``k.zarr``, ``t.zarr``, ``k`` and ``t`` (copies of
``kitti.zarr``), ``results.yaml`` (Table I from ``preds/``) and ``shared/runs`` (``runs/`` by another path).

Every other example runs in the workspace, except those in ``OWN_FOLDER``: they write what another example
writes, or read a name that holds something else there, so each runs in a folder of its own that links every
workspace entry but the one it writes. Each example is its own test: exit status 0 and no traceback in what it
printed or logged. ``ADJUSTED`` is the one table of the examples run otherwise than as written, with the reason.
"""

from __future__ import annotations

import contextlib
import io
import logging
import re
import shlex
import shutil
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from admbench.cli.examples import EXAMPLES
from admbench.cli.main import main

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("cli-examples-run")]   # one worker, one workspace


@dataclass(frozen=True)
class Adjust:
    """How an example runs here: ``append`` added to its line, ``replace`` (old, new) in it ({ws}: the
    workspace), or not at all (``run=False``: only parsed); ``why``: the reason."""

    why: str
    append: str = ""
    replace: tuple[str, str] | None = None
    run: bool = True


SYNTH_K = "--frames 12 --image-size 160x48 --lidar-beams 16 --lidar-columns 256 --no-shadows"
SYNTH_C = "--frames 12 --camera-size 32x24 --lidar-channels 16 --lidar-points-per-second 57600 --no-shadows"
WHY_SYNTH = "100-300 full-size frames per sequence take minutes to ray-cast: 12 small frames"
STORE_K = "--lidar-height 16 --lidar-width 128 --rgb-height 32 --rgb-width 96"
STORE_C = "--rgb-height 32 --rgb-width 48 --radar-resolution 4"
WHY_STORE = "the store trained on below: small range images and camera frames keep training to seconds"
WHY_EPOCHS = "tiny.yaml trains 50 epochs: one"
WHY_BENCH = "all 14 conditions take minutes: one (clean is always included)"
WHY_DEMO = "the full demo takes up to 8 minutes on 2 cores (README): --quick, about 1 minute"

#: The one table of every example that does not run here exactly as written, and why.
ADJUSTED: dict[str, Adjust] = {
    "admbench synth kitti -o synth/kitti -s 00,05 --frames 250": Adjust(WHY_SYNTH, SYNTH_K),
    "admbench synth kitti -o synth/kitti --frames 100 --seed 3 -j 2": Adjust(WHY_SYNTH, SYNTH_K),
    "admbench synth kitti -o synth/bags --frames 100 --format rosbag1": Adjust(WHY_SYNTH, SYNTH_K),
    "admbench synth carla-loc -o synth/carla --town Town01 --town Town05": Adjust(WHY_SYNTH, SYNTH_C),
    "admbench synth carla-loc -o synth/carla --frames 300 --weather ClearNoon": Adjust(WHY_SYNTH, SYNTH_C),
    "admbench synth carla-loc -o synth/carla --dynamics static -j 2 -q": Adjust(WHY_SYNTH, SYNTH_C),
    "admbench preprocess kitti KITTI/dataset --raw KITTI_RAW -o kitti.zarr": Adjust(WHY_STORE, STORE_K),
    "admbench preprocess carla-loc DynaCARLA -o carla.zarr": Adjust(WHY_STORE, STORE_C),
    "admbench train tiny --store carla.zarr --out runs/pretrain": Adjust(WHY_EPOCHS, "--epochs 1"),
    "admbench train tiny --store kitti.zarr --out runs/ft --init-from runs/pretrain": Adjust(WHY_EPOCHS, "--epochs 1"),
    "admbench train tiny --store kitti.zarr --out runs/ft --resume --epochs 80": Adjust(
        "80 epochs take long: the run (1 epoch) resumes to epoch 2", "--epochs 2"),
    "admbench runs list /shared/runs": Adjust(
        "an absolute folder outside the workspace: the same kind of path, inside it (runs/ seen from there)",
        replace=("/shared/runs", "{ws}/shared/runs")),
    **{line: Adjust(WHY_BENCH, "--conditions lidar-dropout") for line in (
        "admbench benchmark robustness --store kitti.zarr --runs runs/kitti -o bench/",
        "admbench benchmark robustness --store k.zarr --runs runs/a,runs/b -o b/ -s 05",
        "admbench benchmark robustness --store k.zarr --raw KITTI/dataset -o b/ -j 2",
        "admbench benchmark robustness --store k.zarr --runs runs/s -o b/ --seeds 0,1",
        "admbench benchmark robustness --store k.zarr -o b/ --severities light,heavy")},
    "admbench benchmark robustness --store k.zarr -o b/ --predictions orb:VO=preds": Adjust(
        WHY_BENCH + "; camera-dark, as the external method (VO) reads the camera only", "--conditions camera-dark"),
    "admbench experiment routing kitti.zarr -o runs/routing --degrade imu=noise:2": Adjust(
        "two models of 4 epochs each: of 1", "--epochs 1"),
    "admbench experiment routing k.zarr -o runs/r --test-sequences 05 --seeds 0,1": Adjust(
        "two models of 4 epochs per seed: of 1", "--epochs 1"),
    "admbench experiment routing k.zarr -o runs/r --degrade-span 25 --epochs 3 -q": Adjust(
        "two models of 3 epochs: of 1", "--epochs 1"),
    "admbench experiment learning-curve k t -o lc --test-sequences 05 --seeds 0-2": Adjust(
        "budgets of 1, 2 and 4 epochs for 3 seeds (21 epochs): of 1", "--budgets 1"),
    "admbench demo -o demo-out": Adjust(
        WHY_DEMO + "; as that is `demo -o demo-quick --quick`, demo-out starts as a copy of its finished folder "
        "(the same settings): this run is the rerun that reuses every step", "--quick"),
    "admbench demo -o demo-out --device cpu -q": Adjust(
        WHY_DEMO + "; demo-out starts as a copy of the finished `demo -o demo-quick --quick` (the rerun reuses "
        "every step)", "--quick"),
    "admbench view runs/kitti --spawn": Adjust(
        "opens the rerun viewer, a GUI that needs a display and stays open: not run, only parsed", run=False),
}

#: Examples the workspace is built from, in this order (each makes what the later ones, or other examples, use).
PRODUCERS = (
    "admbench synth kitti -o synth/bags --frames 100 --format rosbag1",
    "admbench synth carla-loc -o synth/carla --town Town01 --town Town05",
    "admbench preprocess kitti KITTI/dataset --raw KITTI_RAW -o kitti.zarr",
    "admbench preprocess carla-loc DynaCARLA -o carla.zarr",
    "admbench train tiny --store carla.zarr --out runs/pretrain",
    "admbench train tiny --store kitti.zarr --out runs/ft --init-from runs/pretrain",
    "admbench train tiny --store kitti.zarr --out runs/ft --resume --epochs 80",
    "admbench predict runs/kitti kitti.zarr -o preds/ -s 05,07,10",
    "admbench benchmark export --store kitti.zarr -o export/",
)
DEMO_QUICK = "admbench demo -o demo-quick --quick"
#: Examples run at a pseudo-terminal (a process of their own), and what is checked there beyond exit 0 and no
#: traceback: the quick demo's numbered steps in order and its closing summary line (the suite's only
#: `demo` at a terminal; its pipe form is CI's own demo run).
AT_A_TERMINAL = {DEMO_QUICK}


def _cam_l(ws: Workspace, folder: Path) -> None:
    """A CARLA-Loc whose left-camera folders are named cam_l (what `--key camera_dir=cam_l` is for)."""
    shutil.copytree(ws.root / "DynaCARLA", folder / "DynaCARLA")
    for cam in sorted((folder / "DynaCARLA").rglob("stereo_l")):
        cam.rename(cam.with_name("cam_l"))


def _external_predictions(ws: Workspace, folder: Path) -> None:
    """``preds`` as a method run outside admbench writes it on `benchmark export`'s folders: a trajectory per
    exported folder and sequence (here each folder's own ground truth)."""
    for poses in sorted((ws.root / "export").rglob("dataset/poses")):
        target = folder / "preds" / poses.parent.parent.relative_to(ws.root / "export")
        shutil.copytree(poses, target)


def _demo_out(ws: Workspace, folder: Path) -> None:
    ws.result(DEMO_QUICK)
    shutil.copytree(ws.root / "demo-quick", folder / "demo-out", symlinks=True)


#: Examples that run in a folder of their own (linking every workspace entry but the one they write), with
#: what else it holds: they write what another example writes, or read a name that holds something else here.
OWN_FOLDER: dict[str, Callable[[Workspace, Path], None] | None] = {
    "admbench synth kitti -o synth/kitti --frames 100 --seed 3 -j 2": None,
    "admbench synth carla-loc -o synth/carla --frames 300 --weather ClearNoon": None,
    "admbench synth carla-loc -o synth/carla --dynamics static -j 2 -q": None,
    "admbench check carla-loc DynaCARLA --key camera_dir=cam_l": _cam_l,
    "admbench preprocess carla-loc synth/carla -o carla.zarr -j 2 --resume": None,
    "admbench preprocess rosbag run.bag -o bag.zarr --imu-topic /imu --gt-topic /gt": None,
    "admbench benchmark robustness --store k.zarr --raw KITTI/dataset -o b/ -j 2": None,
    "admbench benchmark robustness --store k.zarr --runs runs/s -o b/ --seeds 0,1": None,
    "admbench benchmark robustness --store k.zarr -o b/ --severities light,heavy": None,
    "admbench benchmark robustness --store k.zarr -o b/ --predictions orb:VO=preds": _external_predictions,
    "admbench experiment routing k.zarr -o runs/r --degrade-span 25 --epochs 3 -q": None,
    "admbench experiment learning-curve k t -o lc --test-sequences 05 --seeds 0-2": None,
    "admbench demo -o demo-out": _demo_out,
    "admbench demo -o demo-out --device cpu -q": _demo_out,
}


@dataclass
class Result:
    code: int | str
    output: str
    seconds: float


def _out_name(argv: list[str]) -> str | None:
    """The workspace entry an example writes: the first part of its -o/--out path."""
    for flag, value in zip(argv, argv[1:]):
        if flag in ("-o", "--out"):
            return Path(value).parts[0]
    return None


class Workspace:
    def __init__(self, root: Path):
        self.root, self.results = root, {}

    def argv(self, line: str) -> list[str]:
        adjust = ADJUSTED.get(line)
        if adjust is not None:
            if adjust.replace:
                old, new = adjust.replace
                line = line.replace(old, new.format(ws=self.root))
            line = f"{line} {adjust.append}"
        return shlex.split(line)[1:]

    def run(self, argv: list[str], folder: Path) -> Result:
        buf, started = io.StringIO(), time.perf_counter()
        logged = logging.StreamHandler(buf)
        logging.getLogger().addHandler(logged)
        try:
            with contextlib.chdir(folder), contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
                try:
                    code = main(argv)
                except BaseException:   # noqa: BLE001 - what escaped main is the result
                    code = "exception"
                    traceback.print_exc(file=buf)
        finally:
            logging.getLogger().removeHandler(logged)
        return Result(code, buf.getvalue(), time.perf_counter() - started)

    def must(self, *argv: str) -> None:
        """A step of the workspace that is no example."""
        result = self.run(list(argv), self.root)
        assert result.code == 0, result.output[-3000:]

    def own_folder(self, line: str, argv: list[str]) -> Path:
        folder = self.root.parent / "own" / line.replace("/", "_").replace(" ", "_")[9:80]
        folder.mkdir(parents=True)
        prepare = OWN_FOLDER[line]
        if prepare is not None:
            prepare(self, folder)
        for entry in self.root.iterdir():
            if entry.name != _out_name(argv) and not (folder / entry.name).exists():
                (folder / entry.name).symlink_to(entry)
        return folder

    def run_at_a_terminal(self, argv: list[str], folder: Path) -> Result:
        """The command in a process of its own at a pseudo-terminal, where its progress bars draw."""
        from tests.terminal import at_a_terminal

        started = time.perf_counter()
        code, text = at_a_terminal([sys.executable, "-m", "admbench.cli.main", *argv], folder)
        return Result(code, text, time.perf_counter() - started)

    def result(self, line: str) -> Result:
        """The example's result, run once (in its own folder where `OWN_FOLDER` says; at a pseudo-terminal where
        `AT_A_TERMINAL` says)."""
        if line not in self.results:
            argv = self.argv(line)
            folder = self.own_folder(line, argv) if line in OWN_FOLDER else self.root
            run = self.run_at_a_terminal if line in AT_A_TERMINAL else self.run
            self.results[line] = run(argv, folder)
        return self.results[line]

    def build(self) -> None:
        from admbench.synth import generate_carla_loc, generate_kitti
        from admbench.synth.carla_loc import CarlaSensors

        root, gen = self.root, self.root.parent / "synth_kitti"
        size = dict(image_size=(160, 48), lidar_beams=16, lidar_columns=256, shadows=False, workers=1)
        generate_kitti(gen / "train", sequences=("00",), frames=30, seed=8, **size)   # 30: 9 training windows
        generate_kitti(gen / "test", sequences=("05", "07", "10"), frames=26, seed=9, first_drive=2, **size)
        (gen / "train" / "odometry").rename(root / "KITTI")    # KITTI/dataset, KITTI/mapping.txt
        (gen / "train" / "raw").rename(root / "KITTI_RAW")
        test = gen / "test"
        for part in ("sequences", "poses"):                    # the held-out drives join the tree
            for item in sorted((test / "odometry" / "dataset" / part).iterdir()):
                item.rename(root / "KITTI" / "dataset" / part / item.name)
        for drive in sorted((test / "raw").glob("*/*_drive_*")):
            drive.rename(root / "KITTI_RAW" / drive.parent.name / drive.name)
        with (root / "KITTI" / "mapping.txt").open("a") as mapping:
            mapping.writelines((test / "odometry" / "mapping.txt").read_text().splitlines(True)[1:])
        (root / "KITTI" / "raw").symlink_to("../KITTI_RAW")    # the raw/ beside the tree `check kitti KITTI` finds
        generate_carla_loc(root / "DynaCARLA", towns=("Town01", "Town05"), frames=12, shadows=False, workers=1,
                           sensors=CarlaSensors(lidar_channels=16, lidar_points_per_second=16 * 360 * 10,
                                                camera_width=32, camera_height=24))
        for line in PRODUCERS:
            if line.startswith("admbench predict"):
                shutil.copytree(root / "runs" / "ft", root / "runs" / "kitti")
                shutil.copytree(root / "runs" / "ft", root / "runs" / "k")
                shutil.copytree(root / "runs" / "pretrain", root / "runs" / "pre")
                self.must("train", "tiny", "--store", "kitti.zarr", "--out", "runs/s", "--seeds", "0,1",
                          "--epochs", "1", "-q")
                shutil.copytree(root / "runs" / "s" / "seed-0", root / "runs" / "a")
                shutil.copytree(root / "runs" / "s" / "seed-1", root / "runs" / "b")
                (root / "shared").mkdir()
                (root / "shared" / "runs").symlink_to(root / "runs")
                for name in ("k.zarr", "t.zarr", "k", "t"):
                    shutil.copytree(root / "kitti.zarr", root / name)
            result = self.result(line)
            assert result.code == 0, f"{line}: exit {result.code}\n{result.output[-3000:]}"
            if "--format rosbag1" in line:   # a bag of sequence 00 and its ground truth, one pose per sweep
                shutil.copy(root / "synth" / "bags" / "bags" / "00.bag", root / "run.bag")
                shutil.copy(root / "synth" / "bags" / "odometry" / "dataset" / "poses" / "00.txt", root / "poses.txt")
        (root / "results.yaml").write_text(
            "spec_version: 1\ngt: KITTI/dataset/poses\nrows:\n"
            "  - {table: kitti_drift, method: ADM-Fusion tiny, config: LIO, predictions: preds/trajectories}\n")


@pytest.fixture(scope="module")
def ws(tmp_path_factory) -> Workspace:
    workspace = Workspace(tmp_path_factory.mktemp("examples") / "ws")
    workspace.root.mkdir()
    workspace.build()
    return workspace


#: Every distinct example line, in the order of the table (a group's examples repeat its commands').
LINES = list(dict.fromkeys(line for lines in EXAMPLES.values() for line in lines))
#: Known bugs of admbench an example runs into: line -> the bug (each case xfails, strictly).
BUGS: dict[str, str] = {}


def _case(line: str):
    marks = [pytest.mark.xfail(strict=True, reason=BUGS[line])] if line in BUGS else []
    return pytest.param(line, id=line.removeprefix("admbench "), marks=marks)


@pytest.mark.parametrize("line", [_case(line) for line in LINES])
def test_example_runs(request, line):
    adjust = ADJUSTED.get(line)
    if adjust is not None and not adjust.run:
        from tests.test_cli_examples import ROOT, example_problem

        assert example_problem(ROOT, line) is None
        return
    ws = request.getfixturevalue("ws")
    result = ws.result(line)
    shown = f"{' '.join(ws.argv(line))}: exit {result.code} after {result.seconds:.1f} s\n{result.output[-4000:]}"
    assert result.code == 0, shown
    assert "Traceback" not in result.output, shown
    if line in AT_A_TERMINAL:
        from tests.terminal import BAD_OUTPUT

        assert not any(bad in result.output for bad in BAD_OUTPUT), shown
        steps = re.findall(r"^\[(\d+)/(\d+)\] ", result.output, re.M)
        assert steps and [int(i) for i, _ in steps] == list(range(1, int(steps[0][1]) + 1)), steps
        assert "summary: " in result.output.splitlines()[-1], shown


def test_the_tables_name_only_examples():
    assert not set(ADJUSTED) - set(LINES), "adjustments of no example"
    assert not set(OWN_FOLDER) - set(LINES), "own folders of no example"
    assert not set(PRODUCERS) - set(LINES) and DEMO_QUICK in LINES and AT_A_TERMINAL <= set(LINES)
