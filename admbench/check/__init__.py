"""`admbench check`: before a long preprocess, what a real dataset folder holds, what it lacks and where to get it.

`admbench.check.kitti.check_kitti` and `admbench.check.carla_loc.check_carla_loc` return a
`admbench.check.report.Report` (per sequence: frame counts per sensor, problems naming their files, for KITTI
the archives to fetch; the default preprocess command and the variants that still run). Each is imported on
its own (the CARLA-Loc reader brings scipy, the KITTI one pykitti).
"""
