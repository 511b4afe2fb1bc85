"""Plots: each sequence drawn in its dataset's ground plane (KITTI cam0 x-z, CARLA-Loc / bags x-y, `--plot-mode`
overrides), every file written said, empty plots saying why, the error plot naming the run."""

from __future__ import annotations

import numpy as np
import pytest

from admbench.cli.main import main
from admbench.eval import plots, write_kitti
from admbench.eval.plot_plane import choose_planes, record_datasets, store_dataset
from admbench.predict import folder as pf
from tests.curves import curve

#: KITTI's world (cam0: x right, y down, z forward) -> a z-up world (x forward, y left, z up).
TO_Z_UP = np.array([[0.0, 0.0, 1.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


def z_up(poses: np.ndarray) -> np.ndarray:
    return TO_Z_UP @ poses @ TO_Z_UP.T


def climbing(poses: np.ndarray, axis: int, metres: float) -> np.ndarray:
    """The same path climbing ``metres`` along ``axis``: its flattest axis is no longer the up axis."""
    out = poses.copy()
    out[:, axis, 3] += np.linspace(0.0, metres, len(poses))
    return out


def prediction_folder(root, name: str, poses: dict, dataset: str, run: str = "runA"):
    """An `admbench predict` folder (marker, trajectories, ground truth, completion record) of a run ``run``."""
    out = root / name
    request = {"checkpoint": {"path": f"/x/{run}/checkpoints/epoch_0002.pt"}, "identity": {"name": name}}
    pf.prepare(out, request)
    for seq, p in poses.items():
        write_kitti(out / pf.TRAJECTORIES / f"{seq}.txt", p)
        write_kitti(out / pf.GROUND_TRUTH / f"{seq}.txt", p)
    pf.write_record(out, {"checkpoint": f"/x/{run}/checkpoints/epoch_0002.pt", "sequences": list(poses),
                          "poses": {s: len(p) for s, p in poses.items()},
                          "stores": [{"path": "/gone.zarr", "dataset": dataset,
                                      "content_hash": dict.fromkeys(poses, "h")}],
                          "request": {"degrade": []}, "sha256": pf.content_digests(out, list(poses))})
    return out


@pytest.fixture
def captured(monkeypatch):
    """The trajectory figures `plot_trajectories` draws (title -> ground-truth line's data)."""
    drawn = {}
    original = plots.trajectory_figure

    def spy(gt, estimates, plane, title, **kw):
        fig = original(gt, estimates, plane, title, **kw)
        ax = fig.axes[0]
        drawn[title] = {"gt": ax.lines[0].get_xydata(), "labels": [ln.get_label() for ln in ax.lines],
                        "xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel()}
        return fig

    monkeypatch.setattr(plots, "trajectory_figure", spy)
    return drawn


def test_default_plane_is_the_widest_plane_without_a_record(tmp_path, captured):
    gt, est = tmp_path / "gt", tmp_path / "est"
    kitti, carla = curve(200), z_up(curve(200))
    assert np.ptp(carla[:, 2, 3]) == 0 and np.ptp(carla[:, 1, 3]) > 20     # z up, the curve in x-y
    for name, poses in (("kitti", kitti), ("carla", carla)):
        write_kitti(gt / f"{name}.txt", poses)
        write_kitti(est / f"{name}.txt", poses)
    assert main(["eval", str(est), "--gt", str(gt), "--plot", str(tmp_path / "p")]) == 0
    carla_line = captured["sequence carla"]
    assert carla_line["xlabel"] == "x (m)" and carla_line["ylabel"] == "y (m)"
    np.testing.assert_allclose(carla_line["gt"], carla[:, [0, 1], 3])
    kitti_line = captured["sequence kitti"]
    assert kitti_line["xlabel"] == "x (m)" and kitti_line["ylabel"] == "z (m)"
    np.testing.assert_allclose(kitti_line["gt"], kitti[:, [0, 2], 3])


def test_recorded_dataset_decides_the_plane_and_plot_mode_overrides(tmp_path, captured, capsys):
    # each path climbs so much that its widest plane is not its ground plane: only the record can tell
    carla = climbing(z_up(curve(150)), 2, 400.0)
    kitti = climbing(curve(150), 1, -400.0)
    a = prediction_folder(tmp_path, "carla_preds", {"c": carla}, "carla-loc")
    b = prediction_folder(tmp_path, "kitti_preds", {"k": kitti}, "kitti")
    for folder, seq, cols in ((a, "c", [0, 1]), (b, "k", [0, 2])):
        assert main(["eval", str(folder), "--plot", str(tmp_path / "p")]) == 0
        np.testing.assert_allclose(captured[f"sequence {seq}"]["gt"], (carla if seq == "c" else kitti)[:, cols, 3])
    assert main(["eval", str(a), "--plot", str(tmp_path / "p"), "--plot-mode", "yz"]) == 0
    assert captured["sequence c"]["xlabel"] == "y (m)"
    np.testing.assert_allclose(captured["sequence c"]["gt"], carla[:, [1, 2], 3])
    capsys.readouterr()
    assert main(["eval", str(a), "--plot", str(tmp_path / "p"), "--plot-mode", "top"]) == 2
    assert "--plot-mode must be one of xy, xz, yz" in capsys.readouterr().err


def test_plane_choice_per_dataset_and_store_attribute(tmp_path):
    import zarr

    from admbench.store.format import FORMAT_KEY, FORMAT_VERSION

    flat_z, flat_y = z_up(curve(50)), curve(50)
    gt = {"a": flat_z, "b": flat_y, "c": flat_y}
    assert choose_planes(gt, "abc", {"a": "kitti", "b": "rosbag"}) == {"a": "xz", "b": "xy", "c": "xz"}
    assert choose_planes(gt, "abc", {"a": "kitti"}, override="yz") == dict.fromkeys("abc", "yz")
    store = tmp_path / "s.zarr"
    zarr.open_group(str(store), mode="w", zarr_format=3).attrs.update({FORMAT_KEY: FORMAT_VERSION,
                                                                       "dataset": "carla-loc"})
    assert store_dataset(store) == "carla-loc" and store_dataset(tmp_path) is None
    record = {"stores": [{"path": str(store), "content_hash": {"x": "h"}}, {"path": "/gone", "dataset": "kitti",
                                                                          "content_hash": {"y": "h"}}]}
    assert record_datasets(record) == {"x": "carla-loc", "y": "kitti"}


def test_tensorboard_image_uses_the_given_plane(monkeypatch, captured):
    from admbench.predict.stitch import SequencePrediction
    from admbench.predict.trajectory_plot import trajectory_image

    poses = climbing(z_up(curve(80)), 2, 200.0)
    pred = SequencePrediction("s", poses, poses, {}, [], 0.0)
    image = trajectory_image(pred, "xy")
    assert image.ndim == 3 and image.shape[2] == 3
    np.testing.assert_allclose(captured["sequence s"]["gt"], poses[:, [0, 1], 3])


def test_every_plot_written_is_said_and_an_empty_drift_plot_says_why(tmp_path, capsys, monkeypatch):
    gt, est = tmp_path / "gt", tmp_path / "est"
    write_kitti(gt / "s.txt", curve(60))            # 60 m: no 100 m segment
    write_kitti(est / "s.txt", curve(60, seed=1, noise=0.05))
    notes = []
    original = plots.drift_figure

    def spy(bins, note):
        fig = original(bins, note)
        notes.append([t.get_text() for t in fig.texts])
        return fig

    monkeypatch.setattr(plots, "drift_figure", spy)
    out = tmp_path / "p"
    assert main(["eval", str(est), "--gt", str(gt), "--plot", str(out)]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("wrote ")]
    assert sorted(lines[:2]) == [f"wrote {out / 'trajectory_error_est_s.png'}", f"wrote {out / 'trajectory_s.png'}"]
    assert lines[2].startswith(f"wrote {out / 'drift_by_length.png'} (empty: no drift segment")
    assert len(lines) == 3 == len(list(out.iterdir()))
    assert notes and "shorter than 100 m" in notes[0][0]


def test_single_segment_length_is_on_the_devkit_axis_with_a_note():
    bins = {"A": [{"length_m": 100.0, "segments": 5, "t_rel_percent": 2.0, "r_rel_deg_per_100m": 1.0}],
            "B": [{"length_m": 100.0, "segments": 5, "t_rel_percent": 3.0, "r_rel_deg_per_100m": 2.0}]}
    note = plots._drift_note(bins, 10)
    fig = plots.drift_figure(bins, note)
    left, right = fig.axes[0].get_xlim()
    assert left <= 100 and right >= 800                  # not a 96-104 m axis around the only length
    assert "one segment length only (100 m)" in note and note in [t.get_text() for t in fig.texts]
    full = {"A": [dict(bins["A"][0], length_m=float(L)) for L in (100, 200, 300)]}
    assert plots._drift_note(full, 15) == ""


def test_error_plot_names_the_run_and_labels_its_colourbar(tmp_path, monkeypatch):
    gt, est = tmp_path / "gt", tmp_path / "trajectories"
    write_kitti(gt / "s.txt", curve(80))
    write_kitti(est / "s.txt", curve(80, seed=2, noise=0.1))
    seen = []
    original = plots.error_figure
    monkeypatch.setattr(plots, "error_figure", lambda *a: seen.append(fig := original(*a)) or fig)
    out = tmp_path / "p"
    assert main(["eval", str(est), "--gt", str(gt), "--plot", str(out), "--name", "orb slam"]) == 0
    (fig,) = seen
    ax, bar = fig.axes
    assert ax.get_title() == "orb slam, sequence s"
    assert bar.get_ylabel() == "ATE raw per pose (m)"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["ground truth"]
    assert (out / "trajectory_error_orb slam_s.png").is_file()
