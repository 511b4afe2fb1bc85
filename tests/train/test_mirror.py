"""Mirror augmentation: a reflected window must be a physically consistent drive, not just flipped arrays."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from admbench.errors import AdmbenchError
from admbench.preprocess.transforms.lidar import lidar_image
from admbench.windows.dataset import Augment, WindowDataset
from admbench.windows.mirror import mirror_motions, mirror_sensor
from admbench.windows.motion_frame import POSE_FRAME_ROTATION, from_body, to_body
from tests.train.fake_store import make_fake_store

LIDAR = {"height": 64, "width": 1024, "fov_up_deg": 3.0, "fov_down_deg": -25.0, "min_range": 0.5,
         "max_range": 120.0, "max_depth_jump": 0.2}


def test_mirrored_lidar_image_is_the_image_of_the_mirrored_scan(real_fixtures):
    """On a real KITTI scan: flipping the stored image equals projecting the scan reflected in y."""
    scan = real_fixtures / "kitti_odom_seq00_velodyne" / "sequences" / "00" / "velodyne" / "000000.bin"
    points = np.fromfile(scan, dtype=np.float32).reshape(-1, 4)[:, :3]
    image = lidar_image(points, LIDAR)[0]["lidar"].astype(np.float32)
    reflected = lidar_image(points * np.float32([1, -1, 1]), LIDAR)[0]["lidar"].astype(np.float32)
    mirrored = mirror_sensor("lidar", image[None])[0]
    filled = (reflected[3:] != 0).any(axis=0)
    inner = np.zeros_like(filled)
    inner[:, 2:-2] = True  # azimuth +-pi, the seam of the projection, may fall one column either way
    same_vertex = np.isclose(mirrored[3:], reflected[3:], atol=1e-3).all(axis=0)
    same_normal = np.isclose(mirrored[:3], reflected[:3], atol=2e-2).all(axis=0)
    assert filled.sum() > 30000
    assert same_vertex[inner].mean() > 0.995, same_vertex[inner].mean()   # a few float32 pixel-edge ties
    assert same_normal[inner & filled].mean() > 0.99, same_normal[inner & filled].mean()
    assert not np.signbit(mirrored[:, ~(image[3:] != 0).any(axis=0)[:, ::-1]]).any()  # empty pixels stay +0
    # the reflection is not a no-op: the scan is not left-right symmetric
    unchanged = np.isclose(mirrored[3:], image[3:], atol=1e-3).all(axis=0)[inner & filled].mean()
    assert unchanged < 0.5, unchanged


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """Poses already in body axes (x forward, y left, z up), gyro = the true body rates."""
    return make_fake_store(tmp_path_factory.mktemp("m") / "b.zarr", {"c": "train"}, frames=60)


@pytest.fixture(scope="module")
def kitti_store(tmp_path_factory):
    """The same kind of store labelled KITTI: its poses are read as cam0 axes, converted for training."""
    return make_fake_store(tmp_path_factory.mktemp("k") / "k.zarr", {"c": "train"}, frames=60, dataset="kitti")


def _gyro_and_target_rotation(item):
    gyro = item["inputs"]["imu"].double().numpy()[:, :, :3].mean(axis=1) * 0.1
    return gyro, Rotation.from_matrix(item["target"].double().numpy()[:, :3, :3]).as_rotvec()


def test_mirrored_windows_keep_imu_and_targets_consistent(store, kitti_store):
    """Integrated gyro still equals the target's rotation after the mirror (a wrong sign would flip it),
    turns reverse, forward motion stays, and body and native targets describe the same mirrored motion."""
    plain = WindowDataset([store], ["lidar", "imu"], window=10, stride=5)
    mirror = WindowDataset([store], ["lidar", "imu"], window=10, stride=5, augment=Augment(mirror_prob=1.0))
    body = WindowDataset([kitti_store], ["imu"], window=10, stride=5, augment=Augment(mirror_prob=1.0))
    native = WindowDataset([kitti_store], ["imu"], window=10, stride=5, augment=Augment(mirror_prob=1.0),
                           motion_frame="native")
    for i in range(len(plain)):
        a, b = plain[i], mirror[i]
        gyro, rot = _gyro_and_target_rotation(b)
        np.testing.assert_allclose(gyro, rot, atol=0.01)
        t_a, t_b = a["target"].double().numpy(), b["target"].double().numpy()
        np.testing.assert_allclose(Rotation.from_matrix(t_b[:, :3, :3]).as_rotvec()[:, 2],
                                   -Rotation.from_matrix(t_a[:, :3, :3]).as_rotvec()[:, 2], atol=1e-6)
        np.testing.assert_allclose(t_b[:, :3, 3], t_a[:, :3, 3] * [1, -1, 1], atol=1e-6)
        np.testing.assert_array_equal(b["inputs"]["lidar"].numpy()[..., 0], a["inputs"]["lidar"].numpy()[..., -1]
                                      * np.array([1, -1, 1, 1, -1, 1], np.float32)[None, :, None])
        np.testing.assert_allclose(to_body(native[i]["target"].double().numpy(), POSE_FRAME_ROTATION["kitti"]),
                                   body[i]["target"].double().numpy(), atol=1e-5)
    assert abs(_gyro_and_target_rotation(plain[0])[1][:, 2]).max() > 0.005   # the drive does turn


def test_mirror_is_drawn_per_window_and_epoch_and_leaves_other_draws_alone(store):
    half = WindowDataset([store], ["imu"], window=10, stride=2, augment=Augment(mirror_prob=0.5), seed=1)
    again = WindowDataset([store], ["imu"], window=10, stride=2, augment=Augment(mirror_prob=0.5), seed=1)
    plain = WindowDataset([store], ["imu"], window=10, stride=2)

    def flipped(data, epoch):
        return [not np.allclose(data[(epoch, i)]["target"][:, 1, 3], plain[i]["target"][:, 1, 3])
                for i in range(len(data))]

    first = flipped(half, 0)
    assert first == flipped(again, 0) and 0.2 < np.mean(first) < 0.8 and first != flipped(half, 1)
    noisy = Augment(imu_noise=0.1)
    both = WindowDataset([store], ["imu"], window=10, augment=Augment(imu_noise=0.1, mirror_prob=1.0), seed=2)
    only_noise = WindowDataset([store], ["imu"], window=10, augment=noisy, seed=2)
    noise_a = both[0]["inputs"]["imu"].numpy() - mirror_sensor("imu", plain[0]["inputs"]["imu"].numpy())
    noise_b = only_noise[0]["inputs"]["imu"].numpy() - plain[0]["inputs"]["imu"].numpy()
    np.testing.assert_allclose(noise_a, noise_b, atol=1e-6)


def test_motions_mirror_in_their_own_axes():
    rel = np.eye(4)
    rel[:3, :3] = Rotation.from_rotvec([0.01, 0.02, 0.3]).as_matrix()
    rel[:3, 3] = [1.0, 0.2, 0.05]
    body = mirror_motions(rel, np.eye(3))
    assert np.allclose(Rotation.from_matrix(body[:3, :3]).as_rotvec(), [-0.01, 0.02, -0.3])
    assert np.allclose(body[:3, 3], [1.0, -0.2, 0.05])
    C = POSE_FRAME_ROTATION["kitti"]
    in_cam0 = from_body(rel, C)                     # the same motion in KITTI cam0 axes
    np.testing.assert_allclose(to_body(mirror_motions(in_cam0, C), C), body, atol=1e-12)


def test_radar_mirror_needs_a_symmetric_grid(tmp_path):
    path = make_fake_store(tmp_path / "r.zarr", {"c": "train"}, frames=20,
                           params={"radar": {"y_min": -20.0, "y_max": 40.0}})
    with pytest.raises(AdmbenchError, match="symmetric in y"):
        WindowDataset([path], ["radar"], window=5, augment=Augment(mirror_prob=0.5))
