"""Readers: one module (or package) per raw format, each with a typed entry point (`kitti.open_kitti`,
`carla_loc.open_carla_loc`, `rosbag.open_rosbag`) that turns a raw root into a `DatasetSpec` of sequences whose
frames the transforms then convert."""
