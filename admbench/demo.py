"""`admbench demo`: the whole pipeline on an embedded default, in minutes on a CPU.

The paper's recipe at toy scale: synthesise small datasets in the real CARLA-Loc and KITTI layouts,
preprocess them into stores, pretrain the tiny ADM-Fusion with all four sensors on CARLA-Loc
(Town01; test Town05's six conditions), fine-tune it on KITTI without radar (seven training drives;
test 05/07/10), predict the held-out sequences, and write the paper's tables (measured rows next to
the paper's reported ones), plots and a summary into one folder. The routing experiment asks whether
the router follows a degraded sensor: the pretraining sees the IMU degraded (still fed, but noisy) on a
fraction of its windows; the main fine-tuning is clean (degraded windows cost the tiny model about half
its accuracy at this budget), and a twin continues it for an epoch with the IMU degraded on half of its
windows; both predict the held-out sequences clean and with the IMU degraded on every other span, and
the summary reports the IMU's weight there, clean vs degraded, and the drift of each, next to the
camera's weight by weather on Town05 (weather changes only the cameras). Every step reuses what a previous,
interrupted run of the same settings finished, so re-running resumes.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from admbench import json_io
from admbench.atomic import write_text_atomic
from admbench.config.preprocess import DYNAMICS, WEATHERS
from admbench.demo_analyses import heldout_results, log_undefined_drift, routing_by_condition, summarise_routing
from admbench.demo_spec import write_results_spec
from admbench.errors import AdmbenchError
from admbench.store.splits import split_sequences

#: The classical IMU reference's name in the summary and tables (`admbench.baseline.imu_strapdown`).
IMU_REFERENCE = "IMU strapdown (ground-truth start)"
#: The model's priors alone (`admbench.baseline.gyro_scan`): what the learned row starts from.
PRIORS_REFERENCE = "gyro + scan alignment (no learning)"

#: Importable from here as ever (scripts and tests use them); they live in `admbench.demo_analyses` and
#: `admbench.store.splits`.
__all__ = ["DemoSettings", "log_undefined_drift", "routing_by_condition", "run_demo", "split_sequences"]


@dataclass(frozen=True)
class DemoSettings:
    """Sizes of the embedded default (small enough for 2 CPU cores)."""

    seed: int = 0        #: the synthetic worlds and drives
    #: The synthetic street: "street" (the generators' default, where scan matching is well posed: KISS-ICP's t_rel
    #: on every demo drive is <= 1.5 %) or "plain" (flat facades in a valley, where KISS-ICP stalls; the street of
    #: the demo's figures before, kept for comparison).
    world: str = "street"
    train_seed: int = 0  #: initial weights, window order, augmentation (the seed a learned result varies with)
    kitti_train: tuple[str, ...] = ("00", "01", "02", "04", "06", "08", "09")  #: every drive with GT and raw IMU
    kitti_test: tuple[str, ...] = ("05", "07", "10")                           #: but the held-out ones (03 has none)
    kitti_train_frames: int = 250  #: 1750 training frames: with 1050 the held-out drift was ~2x the training drift
    kitti_frames: int = 250  #: per held-out sequence: ~200 m of path, so KITTI drift has 100-200 m segments
    carla_train: tuple[str, ...] = ("Town01",)
    carla_test: tuple[str, ...] = ("Town05",)
    carla_frames: int = 120
    image_size: tuple[int, int] = (310, 94)  #: synthetic KITTI camera (w, h): 1241x376 / 4
    carla_image_size: tuple[int, int] = (320, 240)
    lidar_beams: int = 32
    lidar_columns: int = 512
    store_lidar_hw: tuple[int, int] = (32, 256)
    store_rgb_hw: tuple[int, int] = (64, 192)
    config: str = "tiny"
    pretrain_sensors: str = "RLVIO"
    finetune_sensors: str = "LVIO"
    pretrain_epochs: int = 2
    finetune_epochs: int = 3
    stride: int = 2
    finetune_schedule: str = "cosine"  #: lr annealed to 0 over the fine-tuning
    #: the fine-tuning's windows mirrored left-right with this probability (`data.augment.mirror_prob`): the
    #: seven short drives turn unevenly, and a model fits the turns it saw (held-out t_rel 7.6 -> 4.6 % at seed 0)
    finetune_mirror: float = 0.5
    #: the fine-tuning validates on the last 10 % of each training drive (held in, never a test drive) and the
    #: held-out drives are predicted with the checkpoint that validation chose
    finetune_checkpoint: str = "best"
    pretrain_degrade: str = "imu=noise:0.5"  #: pretraining sees the IMU degraded (still fed, but noisy) ...
    pretrain_degrade_prob: float = 0.25      #: ... on this fraction of its windows
    degrade: str = "imu=noise:2"    #: routing experiment: the sensor the model relies on (a noisy camera costs it
    degrade_prob: float = 0.5       #: nothing), on this fraction of the degradation-trained twin's windows, which
    routing_epochs: int = 1         #: continues the clean fine-tuning for this many epochs
    degrade_span: int = 25          #: test time: degrade every other span of this many frames
    workers: int = 2

    @classmethod
    def quick(cls) -> DemoSettings:
        """A much smaller run (smoke tests): one short sequence per split, one epoch each."""
        return cls(kitti_train=("00",), kitti_test=("05",), kitti_train_frames=60, kitti_frames=60, carla_frames=40,
                   pretrain_epochs=1, degrade_span=10,
                   finetune_epochs=1, image_size=(208, 63), carla_image_size=(160, 120), lidar_columns=384,
                   store_lidar_hw=(32, 192), store_rgb_hw=(48, 160))


class _Steps:
    """Numbered progress lines with the time each step took.

    Times are recorded in ``record`` as steps finish; a step that a re-run reuses keeps the time of
    the run that did it, so the summary of a resumed demo still says what each step cost.
    """

    def __init__(self, total: int, log: Callable[[str], None], record: Path):
        self.total, self.log, self.i, self.record = total, log, 0, record
        self.timings: dict[str, float] = json.loads(record.read_text()) if record.is_file() else {}
        self._name, self._t0, self._reused = None, 0.0, False

    def start(self, name: str, text: str) -> None:
        self._close()
        self.i += 1
        self._name, self._t0, self._reused = name, time.perf_counter(), False
        self.log(f"[{self.i}/{self.total}] {text}")

    def reused(self) -> None:
        """The current step's work was all found done: keep the time recorded when it was done."""
        self._reused = True
        self.log("      already done, reused")

    def _close(self) -> None:
        if self._name:
            key = f"{self._name}_s"
            if not (self._reused and key in self.timings):
                self.timings[key] = round(time.perf_counter() - self._t0, 2)
                write_text_atomic(self.record, json_io.dumps(self.timings, indent=2))

    def finish(self) -> dict[str, float]:
        self._close()
        self._name = None
        return dict(self.timings)


def _check_settings(out: Path, s: DemoSettings) -> None:
    """Reuse of finished steps is only sound for the same settings: refuse a folder made with others."""
    path = out / "demo_settings.json"
    mine = json.loads(json.dumps(asdict(s)))
    if path.is_file():
        theirs = json.loads(path.read_text())
        if theirs != mine:
            diff = ", ".join(f"{k}: {theirs.get(k)!r} there, {v!r} now" for k, v in mine.items() if theirs.get(k) != v)
            raise AdmbenchError(f"{out}: holds a demo run with other settings ({diff}); use a new folder")
    else:
        path.write_text(json_io.dumps(mine, indent=2))


def _done(out: Path, step: str) -> bool:
    return (out / "steps" / f"{step}.json").is_file()


def _mark(out: Path, step: str, info: dict) -> None:
    """Record a finished step (with the generator's summary) so that a re-run reuses it."""
    write_text_atomic(out / "steps" / f"{step}.json", json_io.dumps(info, indent=2, default=str))


def _store_done(path: Path) -> bool:
    from admbench.store import open_store

    return path.exists() and open_store(path, allow_incomplete=True).complete


def _train(sections, run_dir: Path, epochs: int, log: Callable[[str], None], **kwargs) -> bool:
    """Train, resume an interrupted run, or reuse a finished one (returns False); one line per epoch."""
    from admbench.checkpoints.files import load_checkpoint
    from admbench.train.request import TrainingRequest
    from admbench.train.run import run_training

    def epoch_line(r: dict) -> None:
        from admbench.train.epoch_summary import describe_epoch

        log(f"      {describe_epoch(r, epochs)}")

    done = load_checkpoint(run_dir)["epoch"] if (run_dir / "checkpoints" / "latest").is_file() else 0
    if done < epochs:   # a folder of this demo killed before its first checkpoint is started again
        run_training(sections, TrainingRequest(run_dir=run_dir, resume=done > 0,
                                               overwrite=done == 0 and run_dir.exists(), epochs=epochs,
                                               progress=False, on_epoch=epoch_line, **kwargs))
        return True
    return False


def _world(name: str):
    """The generators' world options for a DemoSettings.world name."""
    from admbench.synth.world import WorldOptions

    if name == "plain":
        return WorldOptions.plain()
    if name == "street":
        return WorldOptions()
    raise ValueError(f"demo world must be plain or street, got {name!r}")


@dataclass
class _Demo:
    """What the demo's steps share: the settings, the folder and its paths, and what earlier steps found."""

    out: Path
    s: DemoSettings
    log: Callable[[str], None]
    device: str | None
    steps: _Steps
    name: str = ""                      #: the step running now (`STEPS`)
    carla_seqs: list[str] | None = None  #: CARLA-Loc test sequences (step predict)
    predict_fps: float = 0.0            #: frames/s of the held-out predictions (step predict)
    routing_headline: dict | None = None  #: the routing experiment's answer (step routing)
    kiss_icp: Any = None                #: KISS-ICP's predictions (step baselines)
    summary: dict[str, Any] | None = None  #: what `run_demo` returns (step summary)

    def start(self, text: str) -> None:
        """The numbered progress line of the step running now."""
        self.steps.start(self.name, text)

    @property
    def motion(self):
        """Keep the short drives moving: drift needs > 100 m of path."""
        from admbench.synth.trajectory import MotionLimits

        return MotionLimits(stop_probability=0.0)

    @property
    def store_params(self) -> dict:
        s = self.s
        return {"lidar": {"height": s.store_lidar_hw[0], "width": s.store_lidar_hw[1]},
                "rgb": {"height": s.store_rgb_hw[0], "width": s.store_rgb_hw[1]}}

    @property
    def base(self) -> list[str]:
        """Config overrides of both trainings."""
        return [f"train.seed={self.s.train_seed}", f"train.stride={self.s.stride}"]

    raw_carla = property(lambda self: self.out / "raw" / "carla_loc")
    raw_kitti = property(lambda self: self.out / "raw" / "kitti")
    raw_kitti_test = property(lambda self: self.out / "raw" / "kitti_test")
    store_carla = property(lambda self: self.out / "stores" / "carla_loc.zarr")
    store_kitti = property(lambda self: self.out / "stores" / "kitti.zarr")
    store_kitti_test = property(lambda self: self.out / "stores" / "kitti_test.zarr")
    pre_run = property(lambda self: self.out / "runs" / f"carla_{self.s.pretrain_sensors.lower()}")
    fine_run = property(lambda self: self.out / "runs" / f"kitti_{self.s.finetune_sensors.lower()}")
    pred_carla = property(lambda self: self.out / "predictions" / f"carla_{self.s.pretrain_sensors.lower()}")
    pred_kitti = property(lambda self: self.out / "predictions" / f"kitti_{self.s.finetune_sensors.lower()}")
    routing_dir = property(lambda self: self.out / "routing")


def _synth_carla(c: _Demo) -> None:
    from admbench.synth import generate_carla_loc
    from admbench.synth.carla_loc import CarlaSensors

    s, out, towns = c.s, c.out, c.s.carla_train + c.s.carla_test
    c.start(f"synthesising CARLA-Loc-layout data: {', '.join(towns)} x {'/'.join(WEATHERS)} x "
            f"{'/'.join(DYNAMICS)}, {s.carla_frames} frames")
    if not _done(out, "synth_carla"):
        w, h = s.carla_image_size
        sensors = CarlaSensors(lidar_channels=s.lidar_beams, camera_width=w, camera_height=h,
                               lidar_points_per_second=s.lidar_beams * s.lidar_columns * 10)
        _mark(out, "synth_carla", generate_carla_loc(c.raw_carla, towns=towns, frames=s.carla_frames, seed=s.seed,
                                                     sensors=sensors, motion=c.motion, world=_world(s.world),
                                                     overwrite=True))
    else:
        c.steps.reused()


def _synth_kitti(c: _Demo) -> None:
    from admbench.synth import generate_kitti

    s, out = c.s, c.out
    c.start(f"synthesising KITTI-layout data: training drives {', '.join(s.kitti_train)} "
            f"({s.kitti_train_frames} frames each), held-out {', '.join(s.kitti_test)} ({s.kitti_frames} frames "
            f"each); odometry tree + raw drives with 100 Hz OXTS")
    if not _done(out, "synth_kitti"):
        common = dict(seed=s.seed, image_size=s.image_size, lidar_beams=s.lidar_beams, lidar_columns=s.lidar_columns,
                      motion=c.motion, world=_world(s.world), overwrite=True)
        summary = {"train": generate_kitti(c.raw_kitti, sequences=s.kitti_train, frames=s.kitti_train_frames,
                                           **common),
                   "test": generate_kitti(c.raw_kitti_test, sequences=s.kitti_test, frames=s.kitti_frames,
                                          first_drive=1 + len(s.kitti_train), **common)}
        _mark(out, "synth_kitti", summary)
    else:
        c.steps.reused()


def _preprocess(c: _Demo) -> None:
    from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
    from admbench.preprocess.readers.carla_loc import open_carla_loc
    from admbench.preprocess.readers.kitti import open_kitti

    s, raw_carla, store_carla, store_params = c.s, c.raw_carla, c.store_carla, c.store_params
    store_kitti, store_kitti_test = c.store_kitti, c.store_kitti_test
    c.start("preprocessing both into Zarr stores (LiDAR vertex/normal images, radar BEV, RGB, IMU windows, poses)")
    if all(_store_done(p) for p in (store_carla, store_kitti, store_kitti_test)):
        c.steps.reused()
    if not _store_done(store_carla):
        run_preprocess(store_params, PreprocessRequest(open_carla_loc(raw_carla, test_towns=s.carla_test),
                                                       store_carla, workers=s.workers, progress=False))
    for raw, store in ((c.raw_kitti, store_kitti), (c.raw_kitti_test, store_kitti_test)):
        if not _store_done(store):
            run_preprocess(store_params, PreprocessRequest(open_kitti(raw / "odometry" / "dataset",
                                                                      raw_root=raw / "raw"),
                                                           store, workers=s.workers, progress=False))


def _pretrain(c: _Demo) -> None:
    from admbench.config import load_sections

    s, log, device, base, pre_run, store_carla = c.s, c.log, c.device, c.base, c.pre_run, c.store_carla
    c.start(f"pretraining {s.config} ADM-Fusion ({s.pretrain_sensors}) on CARLA-Loc "
            f"{', '.join(s.carla_train)} for {s.pretrain_epochs} epochs")
    degraded = [f"data.augment.degrade=[{s.pretrain_degrade}]", f"data.augment.degrade_prob={s.pretrain_degrade_prob}"]
    if not _train(load_sections(s.config, base + degraded + [f"model.sensors={s.pretrain_sensors}"]), pre_run,
                  s.pretrain_epochs, log, stores=[store_carla], val_sequences=[],  # scored once below
                  device=device, config_name=s.config):
        c.steps.reused()


def _finetune(c: _Demo) -> None:
    from admbench.config import load_sections

    s, log, device, base = c.s, c.log, c.device, c.base
    pre_run, fine_run, store_kitti = c.pre_run, c.fine_run, c.store_kitti
    c.start(f"fine-tuning on KITTI {', '.join(s.kitti_train)} as {s.finetune_sensors} "
            f"(initialised from the CARLA-Loc run) for {s.finetune_epochs} epochs")
    finetune = [f"model.sensors={s.finetune_sensors}", f"train.schedule={s.finetune_schedule}",
                f"data.augment.mirror_prob={s.finetune_mirror}"]
    if not _train(load_sections(s.config, base + finetune), fine_run,
                  s.finetune_epochs, log, stores=[store_kitti], train_sequences=list(s.kitti_train),
                  init_from=pre_run, device=device, config_name=s.config):  # validation: held in (train.val_fraction)
        c.steps.reused()


def _predict(c: _Demo) -> None:
    from admbench.predict.run import run_prediction

    s, device, fine_run, pred_carla, pred_kitti = c.s, c.device, c.fine_run, c.pred_carla, c.pred_kitti
    c.start("predicting the held-out sequences (trajectories + router weights per frame)")
    c.carla_seqs = split_sequences([c.store_carla], "test")
    todo = [(run, store, folder, seqs) for run, store, folder, seqs in
            ((c.pre_run, c.store_carla, pred_carla, c.carla_seqs),
             (fine_run, c.store_kitti_test, pred_kitti, list(s.kitti_test)))
            if not (folder / "predict_summary.json").is_file()]
    if not todo:
        c.steps.reused()
    for run, store, folder, seqs in todo:
        run_prediction(run, [store], folder, sequences=seqs, device=device,
                       which=s.finetune_checkpoint if run == fine_run else "latest")
    predicted = [json.loads((f / "predict_summary.json").read_text()) for f in (pred_carla, pred_kitti)]
    c.predict_fps = sum(p["frames"] for p in predicted) / max(sum(p["seconds"] for p in predicted), 1e-9)


def _routing(c: _Demo) -> None:
    from admbench.checkpoints.files import resolve_checkpoint
    from admbench.experiments.routing import RoutingSetup, run_routing_experiment

    s, out, routing_dir = c.s, c.out, c.routing_dir
    c.start(f"routing experiment: the fine-tuned model continued for {s.routing_epochs} epoch(s) with "
            f"{s.degrade} on {s.degrade_prob:.0%} of its windows; both predict the held-out sequences clean and "
            f"with {s.degrade} on every other {s.degrade_span} frames")
    if (routing_dir / "routing.json").is_file():
        c.steps.reused()
    setup = RoutingSetup(config=s.config, sensors=s.finetune_sensors, degrade=s.degrade, degrade_prob=s.degrade_prob,
                         epochs=s.routing_epochs, span=s.degrade_span, seed=s.train_seed, stride=s.stride,
                         overrides=(f"train.schedule={s.finetune_schedule}",))
    experiment = run_routing_experiment(c.store_kitti, routing_dir, train_sequences=list(s.kitti_train),
                                        test_sequences=list(s.kitti_test), setup=setup,
                                        init_from=resolve_checkpoint(c.fine_run, s.finetune_checkpoint),
                                        clean_run=c.fine_run, test_store=c.store_kitti_test, device=c.device,
                                        clean_predictions=c.pred_kitti, clean_checkpoint=s.finetune_checkpoint,
                                        log=lambda line: None)
    routing_plot = _copy_plot(experiment["plot"], out / "plots" / "routing_fig5.png")
    c.routing_headline = summarise_routing(experiment, s, routing_plot, routing_dir / "routing.json")


def _copy_plot(plot: Path, target: Path) -> Path:
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(plot, target)
    return target


def _baselines(c: _Demo) -> None:
    from admbench.baseline.demo_step import run_demo_kiss_icp

    s, out = c.s, c.out
    c.start("zero-motion, constant-velocity, IMU strapdown and gyro + scan alignment baselines; KISS-ICP on the "
            "held-out LiDAR scans")
    if all((out / "predictions" / f"kiss_icp_{d}" / "config.yaml").is_file() for d in ("kitti", "carla")):
        c.steps.reused()  # KISS-ICP is the step's cost; the other baselines are recomputed in seconds
    _write_baselines(out, c.store_kitti, c.store_kitti_test, s.kitti_train, s.kitti_test)
    c.kiss_icp = run_demo_kiss_icp(out, c.raw_kitti_test / "odometry" / "dataset", c.raw_carla, s.kitti_test,
                                   s.carla_test)


def _tables(c: _Demo) -> None:
    from admbench.eval.tables import render_tables

    out = c.out
    c.start("evaluating (evo ATE/RPE, KITTI devkit t_rel/r_rel) and writing the paper's tables")
    spec_path = write_results_spec(out, c.s, c.pred_kitti, c.pred_carla, c.carla_seqs)
    c.kiss_icp.add_to_spec(spec_path)
    plots: list = []
    render_tables(spec_path, out / "tables", plot_dir=out / "plots", plots=plots)
    for plot in plots:
        if plot.note:
            c.log(f"      {plot.describe()}")


def _summary(c: _Demo) -> None:
    s, out, pred_kitti = c.s, c.out, c.pred_kitti
    c.start("summary")
    results = heldout_results({f"ADM-Fusion {s.finetune_sensors}": pred_kitti / "trajectories",
                               "zero motion": out / "predictions" / "zero_motion",
                               "constant velocity": out / "predictions" / "constant_velocity",
                               IMU_REFERENCE: out / "predictions" / "imu_strapdown",
                               PRIORS_REFERENCE: out / "predictions" / "gyro_scan"},
                              pred_kitti / "ground_truth", s.kitti_test)
    camera_weights = routing_by_condition(c.pred_carla / "router_weights", c.carla_seqs, "rgb")
    c.summary = summary = _summary_record(c, results, camera_weights)
    write_text_atomic(out / "summary.json", json_io.dumps(summary, indent=2))
    _log_heldout(c.log, results)
    _log_routing(c.log, s, camera_weights, c.routing_headline)
    _log_paths(c.log, out, summary["claims"]["statements"])


def _summary_record(c: _Demo, results: dict, camera_weights: dict) -> dict[str, Any]:
    """summary.json: the settings, the held-out results, routing, timings (the summary step's closed here),
    paths, and the claims the measured spread supports."""
    from admbench.demo_claims import claims, code_fingerprint, figures_of, measured_spread

    s, out = c.s, c.out
    summary = {"settings": asdict(s), "kitti_test": results, "carla_camera_weights": camera_weights,
               "routing_headline": c.routing_headline,
               "predict_frames_per_s": c.predict_fps, "kiss_icp": c.kiss_icp.summary, "timings": c.steps.finish(),
               "paths": {"raw": str(out / "raw"), "stores": str(out / "stores"), "runs": str(out / "runs"),
                         "predictions": str(out / "predictions"), "tables": str(out / "tables"),
                         "plots": str(out / "plots")}}
    summary["code_fingerprint"] = code_fingerprint()   # the code these figures were measured with
    summary["claims"] = claims(figures_of(summary), measured_spread(), asdict(s))
    return summary


def _log_heldout(log: Callable[[str], None], results: dict) -> None:
    log("      held-out KITTI-layout sequences (pooled drift, mean ATE):")
    for method, r in results.items():
        log(f"      {method:>22}: t_rel {r['t_rel_percent']:7.2f} %  r_rel {r['r_rel_deg_per_100m']:7.2f} deg/100m"
            f"  ATE {r['ate_raw_m']:6.2f} m  ATE* {r['ate_aligned_m']:6.2f} m")
    log_undefined_drift(results, log)


def _log_routing(log: Callable[[str], None], s: DemoSettings, camera_weights: dict, routing_headline: dict) -> None:
    for branch, by_weather in camera_weights.items():
        text = ", ".join(f"{w} {v:.3f}" for w, v in by_weather.items())
        log(f"      mean camera router weight ({branch}) on Town05: {text}")
    for branch, w in routing_headline["weights"].items():
        clean = routing_headline["weights_clean_trained"][branch]
        log(f"      {routing_headline['sensor']} router weight ({branch}) on held-out steps with {s.degrade}: "
            f"clean {w['clean']:.3f}, degraded {w['degraded']:.3f} (x{w['ratio']:.2f}); "
            f"model fine-tuned clean: x{clean['ratio']:.2f}")
    d, dc = routing_headline["drift"], routing_headline["drift_clean_trained"]
    log(f"      t_rel clean / with {s.degrade} on every other span: fine-tuned with it "
        f"{d['clean']['t_rel_percent']:.2f} / {d['degraded']['t_rel_percent']:.2f} %, fine-tuned clean "
        f"{dc['clean']['t_rel_percent']:.2f} / {dc['degraded']['t_rel_percent']:.2f} %")


def _log_paths(log: Callable[[str], None], out: Path, statements: list[str]) -> None:
    for line in statements:
        log(f"      packaged spread (measured before, not by this run): {line}")
    n_plots = sum(1 for p in (out / "plots").iterdir() if p.is_file())
    log(f"tables: {out / 'tables'}   plots: {out / 'plots'} ({n_plots} file{'' if n_plots == 1 else 's'})   "
        f"summary: {out / 'summary.json'}")


#: The demo, in order: (name, step). The name keys the step's time in summary.json (`<name>_s`); each step says
#: what it does in a numbered line, reuses what a previous run of the same settings finished, and leaves what
#: later steps need in the shared `_Demo`.
STEPS: list[tuple[str, Callable[[_Demo], None]]] = [
    ("synth_carla", _synth_carla),
    ("synth_kitti", _synth_kitti),
    ("preprocess", _preprocess),
    ("pretrain", _pretrain),
    ("finetune", _finetune),
    ("predict", _predict),
    ("routing", _routing),
    ("baselines", _baselines),
    ("tables", _tables),
    ("summary", _summary),
]


def run_demo(out: Path, settings: DemoSettings | None = None, log: Callable[[str], None] = print,
             device: str | None = None) -> dict[str, Any]:
    """Run the demo into ``out`` (training and prediction on ``device``, default `train.device`: auto);
    returns the summary also written to ``out/summary.json``."""
    s = settings or DemoSettings()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _check_settings(out, s)
    demo = _Demo(out, s, log, device, _Steps(len(STEPS), log, out / "steps" / "timings.json"))
    for name, step in STEPS:
        demo.name = name
        step(demo)
    return demo.summary


def _write_baselines(out: Path, train_store: Path, test_store: Path, train: tuple[str, ...],
                     test: tuple[str, ...]) -> None:
    from admbench.baseline.gyro_scan import gyro_scan_sequence
    from admbench.baseline.imu_strapdown import strapdown_sequence
    from admbench.eval.trajectory_io import prediction_file, write_kitti
    from admbench.store import open_store
    from admbench.train import baselines

    store = open_store(train_store)
    step = baselines.mean_motion([store[q].read("pose") for q in train])
    store = open_store(test_store)
    for q in test:
        gt = store[q].read("pose")
        write_kitti(prediction_file(out / "predictions" / "zero_motion", q), baselines.zero_motion(gt))
        write_kitti(prediction_file(out / "predictions" / "constant_velocity", q),
                    baselines.constant_velocity(gt, step))
        write_kitti(prediction_file(out / "predictions" / "imu_strapdown", q),
                    strapdown_sequence(store[q], store.attrs.get("dataset")).poses)
        write_kitti(prediction_file(out / "predictions" / "gyro_scan", q),
                    gyro_scan_sequence(store[q], store.attrs).poses)
