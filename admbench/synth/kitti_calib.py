"""KITTI calibration of the synthetic car: real values, written in KITTI's own file formats.

The rectified projections P0..P3 are those of odometry sequence 00 (2011_10_03 calibration); the
unrectified intrinsics, rectifying rotations and the IMU -> Velodyne extrinsic are those of the
2011_09_26 raw calibration; the Velodyne -> unrectified cam0 rotation is chosen so that
R_rect_00 * T_cam0_velo equals sequence 00's Tr. Every transform used by the generator is parsed
back from the text it writes, so odometry and raw readers see exactly the same geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from admbench.geometry.se3 import make_pose

KITTI_IMAGE_SIZE = (1241, 376)
"""(width, height) of odometry sequences 00-02."""

_P = {
    0: [718.856, 0.0, 607.1928, 0.0, 0.0, 718.856, 185.2157, 0.0, 0.0, 0.0, 1.0, 0.0],
    1: [718.856, 0.0, 607.1928, -386.1448, 0.0, 718.856, 185.2157, 0.0, 0.0, 0.0, 1.0, 0.0],
    2: [718.856, 0.0, 607.1928, 45.38225, 0.0, 718.856, 185.2157, -0.1130887, 0.0, 0.0, 1.0, 0.003779761],
    3: [718.856, 0.0, 607.1928, -337.2877, 0.0, 718.856, 185.2157, 2.369057, 0.0, 0.0, 1.0, 0.004915215],
}
_TR_SEQ00 = np.array([
    [4.276802385584e-04, -9.999672484946e-01, -8.084491683471e-03, -1.198459927713e-02],
    [-7.210626507497e-03, 8.081198471645e-03, -9.999413164504e-01, -5.403984729748e-02],
    [9.999738645903e-01, 4.859485810390e-04, -7.206933692422e-03, -2.921968648686e-01],
    [0.0, 0.0, 0.0, 1.0]])
_R_RECT = {
    0: [9.999239e-01, 9.837760e-03, -7.445048e-03, -9.869795e-03, 9.999421e-01, -4.278459e-03,
        7.402527e-03, 4.351614e-03, 9.999631e-01],
    1: [9.996878e-01, -8.976826e-03, 2.331651e-02, 8.876121e-03, 9.999508e-01, 4.418952e-03,
        -2.335503e-02, -4.210612e-03, 9.997184e-01],
    2: [9.998817e-01, 1.511453e-02, -2.841595e-03, -1.511724e-02, 9.998853e-01, -9.338510e-04,
        2.827154e-03, 9.766976e-04, 9.999955e-01],
    3: [9.998321e-01, -7.193136e-03, 1.685599e-02, 7.232804e-03, 9.999712e-01, -2.293585e-03,
        -1.683901e-02, 2.415116e-03, 9.998553e-01],
}
_UNRECT = {  # K, D, R, T of the unrectified cameras (2011_09_26); unused by rectified images, kept for realism
    0: ([9.842439e+02, 0, 6.900000e+02, 0, 9.808141e+02, 2.331966e+02, 0, 0, 1],
        [-3.728755e-01, 2.037299e-01, 2.219027e-03, 1.383707e-03, -7.233722e-02],
        [1, 0, 0, 0, 1, 0, 0, 0, 1], [2.573699e-16, -1.059758e-16, 1.614870e-16]),
    1: ([9.895267e+02, 0, 7.020000e+02, 0, 9.878386e+02, 2.455590e+02, 0, 0, 1],
        [-3.644661e-01, 1.790019e-01, 1.148107e-03, -6.298563e-04, -5.314062e-02],
        [9.993513e-01, 1.860866e-02, -3.083487e-02, -1.887662e-02, 9.997863e-01, -8.421873e-03,
         3.067156e-02, 8.998467e-03, 9.994890e-01], [-5.370000e-01, 4.822061e-03, -1.252488e-02]),
    2: ([9.597910e+02, 0, 6.960217e+02, 0, 9.569251e+02, 2.241806e+02, 0, 0, 1],
        [-3.691481e-01, 1.968681e-01, 1.353473e-03, 5.677587e-04, -6.770705e-02],
        [9.999758e-01, -5.267463e-03, -4.552439e-03, 5.251945e-03, 9.999804e-01, -3.413835e-03,
         4.570332e-03, 3.389843e-03, 9.999838e-01], [5.956621e-02, 2.900141e-04, 2.577209e-03]),
    3: ([9.037596e+02, 0, 6.957519e+02, 0, 9.019653e+02, 2.242509e+02, 0, 0, 1],
        [-3.639558e-01, 1.788651e-01, 6.029694e-04, -3.922424e-04, -5.382460e-02],
        [9.995599e-01, 1.699522e-02, -2.431313e-02, -1.704422e-02, 9.998531e-01, -1.809756e-03,
         2.427880e-02, 2.223358e-03, 9.997028e-01], [-4.731050e-01, 5.551470e-03, -5.250882e-03]),
}
_IMU_TO_VELO_R = [9.999976e-01, 7.553071e-04, -2.035826e-03, -7.854027e-04, 9.998898e-01, -1.482298e-02,
                  2.024406e-03, 1.482454e-02, 9.998881e-01]
_IMU_TO_VELO_T = [-8.086759e-01, 3.195559e-01, -7.997231e-01]

VELO_HEIGHT = 1.73
"""m above the road: the HDL-64E mounting height on the KITTI car."""


def _fmt(values, spec: str = "%e") -> str:
    return " ".join(spec % float(v) for v in np.ravel(values))


def _parse(text: str) -> dict[str, np.ndarray]:
    """KITTI calib text -> arrays, the way pykitti reads it (lines that are not numbers are skipped)."""
    out = {}
    for line in text.splitlines():
        key, _, rest = line.partition(":")
        try:
            out[key] = np.array([float(x) for x in rest.split()])
        except ValueError:
            continue
    return out


def _pose(R, T) -> np.ndarray:
    """A calibration's rotation (9 numbers or 3x3) and translation as a 4x4 pose."""
    return make_pose(np.reshape(R, (3, 3)), T)


def _orthonormalize(R: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(R)
    return u @ vt


@dataclass(frozen=True)
class KittiCalib:
    """The text of the three raw calib files and of the odometry calib.txt, and the geometry they encode."""

    cam_to_cam: str
    velo_to_cam: str
    imu_to_velo: str
    odometry: str
    P: dict[int, np.ndarray]       # rectified 3x4 projections of cams 0..3 (scaled to the image size)
    Tr: np.ndarray                 # 4x4 velodyne -> rectified cam0
    T_velo_imu: np.ndarray         # 4x4 IMU -> velodyne
    image_size: tuple[int, int]    # (width, height)

    @property
    def T_cam0_imu(self) -> np.ndarray:
        return self.Tr @ self.T_velo_imu

    @property
    def T_imu_velo(self) -> np.ndarray:
        return np.linalg.inv(self.T_velo_imu)

    def cam_offset(self, i: int) -> np.ndarray:
        """Position of rectified camera i's centre in the rectified cam0 frame (-K^-1 P[:, 3])."""
        return -np.linalg.solve(self.P[i][:, :3], self.P[i][:, 3])


def build_calib(image_size: tuple[int, int] = KITTI_IMAGE_SIZE) -> KittiCalib:
    """Calibration text for an image of ``image_size``; intrinsics scale with the image."""
    w, h = image_size
    sx, sy = w / KITTI_IMAGE_SIZE[0], h / KITTI_IMAGE_SIZE[1]
    scale = np.diag([sx, sy, 1.0])
    P = {i: scale @ np.reshape(_P[i], (3, 4)) for i in range(4)}
    R_rect0 = np.reshape(_R_RECT[0], (3, 3))
    T_cam0u_velo = np.linalg.inv(_pose(R_rect0, np.zeros(3))) @ _TR_SEQ00
    T_cam0u_velo[:3, :3] = _orthonormalize(T_cam0u_velo[:3, :3])

    lines = ["calib_time: 09-Jan-2012 13:57:47", "corner_dist: 9.950000e-02"]
    for i in range(4):
        K, D, R, T = _UNRECT[i]
        lines += [f"S_0{i}: 1.392000e+03 5.120000e+02", f"K_0{i}: {_fmt(K)}", f"D_0{i}: {_fmt(D)}",
                  f"R_0{i}: {_fmt(R)}", f"T_0{i}: {_fmt(T)}", f"S_rect_0{i}: {_fmt([w, h])}",
                  f"R_rect_0{i}: {_fmt(_R_RECT[i])}", f"P_rect_0{i}: {_fmt(P[i])}"]
    cam_to_cam = "\n".join(lines) + "\n"
    velo_to_cam = ("calib_time: 15-Mar-2012 11:37:16\n"
                   f"R: {_fmt(T_cam0u_velo[:3, :3])}\nT: {_fmt(T_cam0u_velo[:3, 3])}\n"
                   "delta_f: 0.000000e+00 0.000000e+00\ndelta_c: 0.000000e+00 0.000000e+00\n")
    imu_to_velo = f"calib_time: 25-May-2012 16:47:16\nR: {_fmt(_IMU_TO_VELO_R)}\nT: {_fmt(_IMU_TO_VELO_T)}\n"

    # Geometry as a reader parses it back from the text.
    c2c, v2c, i2v = _parse(cam_to_cam), _parse(velo_to_cam), _parse(imu_to_velo)
    P_read = {i: c2c[f"P_rect_0{i}"].reshape(3, 4) for i in range(4)}
    Tr = _pose(c2c["R_rect_00"], np.zeros(3)) @ _pose(v2c["R"], v2c["T"])
    odometry = "".join(f"P{i}: {_fmt(P_read[i], '%.12e')}\n" for i in range(4)) + f"Tr: {_fmt(Tr[:3], '%.12e')}\n"
    odo = _parse(odometry)
    Tr = np.vstack([odo["Tr"].reshape(3, 4), [0, 0, 0, 1]])
    return KittiCalib(cam_to_cam, velo_to_cam, imu_to_velo, odometry,
                      {i: odo[f"P{i}"].reshape(3, 4) for i in range(4)}, Tr,
                      _pose(i2v["R"], i2v["T"]), (w, h))
