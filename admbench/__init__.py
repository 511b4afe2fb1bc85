"""admbench: learned multi-sensor ego-motion estimation, from raw KITTI / CARLA-Loc to the ADM-Fusion tables."""

__version__ = "0.1.0"
