"""The scan prior (`model.lidar_prior: scan`): the alignment on real and synthetic scans, the window's prior
(mirrored, degraded, cached), the model's composition, and the reference built from the two priors alone."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from admbench.errors import ConfigError, InputError
from admbench.geometry.se3 import MIRROR_Y, relative_motions
from admbench.models.config import ModelConfig
from admbench.models.model import ADMFusion
from admbench.preprocess.transforms.lidar import DEFAULTS, lidar_image
from admbench.windows.motion_frame import pose_frame_rotation, to_body
from admbench.windows.scan_alignment import Projection, align_scans, lidar_pose_in_pose_frame, scan_motion


def _kitti_calib(root):
    rows = {}
    for line in (root / "sequences" / "00" / "calib.txt").read_text().splitlines():
        key, _, values = line.partition(":")
        rows[key] = np.array(values.split(), dtype=np.float64)
    tr = np.eye(4)
    tr[:3] = rows["Tr"].reshape(3, 4)
    return tr


def test_real_kitti_scans_align_as_kiss_icp_registers_them(real_fixtures, tmp_path):
    """The six real HDL-64E scans of seq 00, projected as the store does (64 x 1024): each step's translation
    agrees with KISS-ICP's registration of the same scans (which finds ~0.70 m a step where the poses say 0.86:
    tests/baseline/test_kiss_icp.py) to within 6 cm; measured 0.9-3.3 cm."""
    from admbench.cli.main import main

    root = real_fixtures / "kitti_odom_seq00_velodyne"
    assert main(["baseline", "kiss-icp", str(root), "-o", str(tmp_path / "kiss"), "--no-progress"]) == 0
    kiss = np.loadtxt(tmp_path / "kiss" / "trajectories" / "00.txt").reshape(-1, 3, 4)
    kiss = np.concatenate([kiss, np.tile([[[0.0, 0.0, 0.0, 1.0]]], (len(kiss), 1, 1))], axis=1)
    kiss_steps = relative_motions(kiss)[:, :3, 3]
    scans = sorted((root / "sequences" / "00" / "velodyne").glob("*.bin"))
    images = [lidar_image(np.fromfile(f, np.float32).reshape(-1, 4)[:, :3], DEFAULTS)[0]["lidar"].astype(np.float32)
              for f in scans]
    projection = Projection(DEFAULTS["height"], DEFAULTS["width"], DEFAULTS["fov_up_deg"], DEFAULTS["fov_down_deg"])
    tr = _kitti_calib(root)
    for k in range(1, len(images)):
        ours = tr @ align_scans(images[k], images[k - 1], projection) @ np.linalg.inv(tr)   # cam0 axes, as KITTI
        assert ours[2, 3] > 0.6, ours                                                      # forward is cam0 +z
        assert np.linalg.norm(ours[:3, 3] - kiss_steps[k - 1]) < 0.06, (k, ours[:3, 3], kiss_steps[k - 1])


@pytest.fixture(scope="module")
def synthetic_store(tmp_path_factory):
    """A short synthetic KITTI-layout drive (LiDAR and IMU), preprocessed at the demo's 32 x 256."""
    from admbench.preprocess.pipeline import PreprocessRequest, run_preprocess
    from admbench.preprocess.readers.kitti import open_kitti
    from admbench.synth import generate_kitti

    tmp = tmp_path_factory.mktemp("scan_prior")
    raw = tmp / "raw"
    generate_kitti(raw, sequences=("00",), frames=40, seed=0, image_size=(310, 94), lidar_beams=32,
                   lidar_columns=512, overwrite=True)
    spec = open_kitti(raw / "odometry" / "dataset", raw_root=raw / "raw", sensors=("lidar", "imu"))
    store = tmp / "kitti.zarr"
    run_preprocess({"lidar": {"height": 32, "width": 256}}, PreprocessRequest(spec, store, workers=1, progress=False))
    return store


def test_synthetic_scans_give_the_ground_truth_translation(synthetic_store):
    """On the synthetic drive the alignment's translation, in the body axes by the store's T_cam0_velo, is the
    ground truth's to 2.5 cm rms (measured 0.5 cm here, 0.5-0.6 cm on the demo's held-out drives; steps of
    0.35-1 m)."""
    from admbench.store import open_store

    store = open_store(synthetic_store)
    view = store["00"]
    lidar = view.read("lidar").astype(np.float32)
    c = pose_frame_rotation("kitti")
    axes = np.eye(4)
    axes[:3, :3] = c
    e = np.linalg.inv(axes) @ lidar_pose_in_pose_frame("kitti", dict(view.attrs))
    projection = Projection.of_store(store.attrs, lidar.shape)
    got = np.array([scan_motion(lidar[k - 1], lidar[k], projection, e)[:3, 3] for k in range(1, len(lidar))])
    want = to_body(relative_motions(view.read("pose")), c)[:, :3, 3]
    moving = np.linalg.norm(want, axis=1) > 0.05
    assert moving.sum() > 20
    rms = float(np.sqrt(np.mean(np.sum((got - want) ** 2, axis=1))))
    assert rms < 0.025, rms


def test_the_window_prior_is_cached_mirrored_and_degraded(synthetic_store):
    from admbench.config.data import Augment
    from admbench.degrade.window import Degradation
    from admbench.windows.dataset import WindowDataset
    from admbench.windows.scan_alignment import aligned_steps

    plain = WindowDataset([synthetic_store], ["lidar", "imu"], window=5, stride=5, scan_prior=True)
    before = aligned_steps()
    a = plain[2]["inputs"]["scan_translation"].numpy()
    assert a.shape == (5, 3) and a.dtype == np.float32
    assert aligned_steps() == before + 5
    assert np.array_equal(plain[2]["inputs"]["scan_translation"].numpy(), a)         # cached: the same again
    assert aligned_steps() == before + 5
    assert "scan_translation" not in WindowDataset([synthetic_store], ["lidar", "imu"], window=5)[2]["inputs"]
    mirrored = WindowDataset([synthetic_store], ["lidar", "imu"], window=5, stride=5, scan_prior=True,
                             augment=Augment(mirror_prob=1.0))
    np.testing.assert_allclose(mirrored[2]["inputs"]["scan_translation"].numpy(), a @ MIRROR_Y, atol=1e-6)
    noisy = WindowDataset([synthetic_store], ["lidar", "imu"], window=5, stride=5, scan_prior=True)
    noisy.test_degradations = [(Degradation.parse("lidar=noise:3"), None)]
    b = noisy[2]["inputs"]["scan_translation"].numpy()
    assert not np.array_equal(a, b)                     # aligned from the degraded scans as fed
    assert aligned_steps() == before + 5                # and not cached as the clean scans' alignment
    assert np.all(np.abs(b[:, 0] - a[:, 0]) < 0.5)      # still a translation of the same order


def _model(prior: str) -> ADMFusion:
    torch.manual_seed(0)
    return ADMFusion(dict(sensors=["lidar"], d_model=8, heads=2, lidar_channels=[4], lidar_motion_channels=[4],
                          mamba_d_state=4, expert_hidden=8, router_hidden=8, ffn_hidden=8, head_hidden=8,
                          lidar_prior=prior, head_init_scale=1e-6))


def test_a_fresh_model_with_the_prior_predicts_the_scans_translation():
    prior = torch.randn(2, 3, 3)
    batch = {"lidar": torch.randn(2, 4, 6, 8, 16), "scan_translation": prior,
             "valid": {"lidar": torch.tensor([[True, True, False], [True, True, True]])}}
    got = _model("scan")(batch)["translation"]
    assert torch.allclose(got[0, :2], prior[0, :2], atol=1e-4) and torch.allclose(got[1], prior[1], atol=1e-4)
    assert got[0, 2].abs().max() < 1e-4     # an invalid LiDAR step: no prior
    assert _model("none")(batch)["translation"].abs().max() < 1e-4
    with pytest.raises(InputError, match="scan_translation"):
        _model("scan")({"lidar": torch.randn(1, 3, 6, 8, 16)})
    with pytest.raises(ConfigError, match="lidar_prior"):
        ModelConfig.from_dict({"lidar_prior": "icp"})


def test_fine_tuning_refuses_another_lidar_prior():
    from admbench.config import load_sections
    from admbench.train.trainer import check_init_compatible

    sections = load_sections("tiny", ["model.lidar_prior=scan"])
    with pytest.raises(ConfigError, match="lidar_prior"):
        check_init_compatible(sections, {"path": "x.pt", "config": {"model": {"imu_prior": "gyro",
                                                                               "lidar_prior": "none"}}})


def test_the_two_priors_alone_track_the_synthetic_drive(synthetic_store):
    """The reference the learned row starts from: gyro rotation + scan translation, chained from frame 0."""
    from admbench.baseline.gyro_scan import gyro_scan_sequence
    from admbench.store import open_store

    store = open_store(synthetic_store)
    result = gyro_scan_sequence(store["00"], store.attrs)
    gt = store["00"].read("pose")
    assert result.steps_without_scan == 0 and result.steps_without_gyro == 0
    np.testing.assert_array_equal(result.poses[0], gt[0])
    drift = np.linalg.norm(result.poses[-1, :3, 3] - gt[-1, :3, 3])
    length = np.sum(np.linalg.norm(np.diff(gt[:, :3, 3], axis=0), axis=1))
    assert drift < 0.02 * length, (drift, length)   # measured 0.47 % (0.07 m over 15.2 m)


def test_a_kitti_store_without_the_lidar_calibration_has_no_prior():
    assert lidar_pose_in_pose_frame("kitti", {}) is None
    np.testing.assert_array_equal(lidar_pose_in_pose_frame("carla-loc", {}), np.eye(4))
    t = np.eye(4)
    t[2, 3] = 2.4
    np.testing.assert_array_equal(lidar_pose_in_pose_frame("carla-loc", {"extrinsics": {"T_body_lidar": t.tolist()}}),
                                  t)


def test_too_few_points_give_no_alignment():
    empty = np.zeros((6, 8, 16), np.float32)
    assert align_scans(empty, empty, Projection(8, 16, 3.0, -25.0)) is None
