"""Old home of the CARLA handedness conventions, now `admbench.preprocess.carla_loc.conventions`; kept for importers."""

from admbench.preprocess.carla_loc.conventions import (MIRROR_Y, YawAgreement, carla_poses_to_right_handed,
                                                       carla_rotation_matrix, gyro_to_right_handed,
                                                       poses_passthrough, radar_to_right_handed, rebase,
                                                       vectors_to_right_handed, yaw_rate_agreement)

__all__ = ["MIRROR_Y", "YawAgreement", "carla_poses_to_right_handed", "carla_rotation_matrix", "gyro_to_right_handed",
           "poses_passthrough", "radar_to_right_handed", "rebase", "vectors_to_right_handed", "yaw_rate_agreement"]
