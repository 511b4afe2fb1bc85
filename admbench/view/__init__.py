"""A rerun recording of a store, a prediction folder or a run, for looking at the data before trusting numbers.

One timeline (`frame`, and `time` in seconds where a store gives it) carries the LiDAR points of each frame
placed in the world by the ground-truth pose, the camera frames, the radar bird's-eye grid, the ground-truth
and predicted trajectories, the router weights and the per-frame errors. `record_view` is what
`admbench view` runs; rerun-sdk is an optional dependency (`admbench[view]`), imported only here.
"""

from admbench.view.record import record_view

__all__ = ["record_view"]
